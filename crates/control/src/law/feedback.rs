//! Time-to-go feedback on the tactile readings.

use super::state::LawState;
use super::{Command, ControlKind, ControlLaw, ControlOptions, ControlStart, Observation};
use crate::error::ControlError;
use crate::plan::GraspPlan;
use crate::rate::ObjectMotion;
use rollgrasp_geometry::{Curve, Hand, Shape};

/// Time-to-go feedback on the tactile readings.
///
/// The law re-estimates the contacts from the readings at every step and asks each to cover
/// what is left, `a - s`, in the time left, `T = tau - t`, floored at one step: desired speed
/// `v = (a - s) / T`. Because a rate held over a step moves the contact by `d` exactly when
/// `(omega - omega_object) dt = Phi_beta(s, s + d) + Phi_alpha(u - d, u)` (the relative
/// curvature integrated over the step's path, i.e. `K v dt` to first order), the law commands
/// that integral for `d = v dt`. Both contacts then arrive together at `tau` (rounded up to a
/// whole number of steps), and a wrong `omega_object` or localization only leaves the error of
/// the last step, not the sum of all of them. After `tau` it keeps correcting with `T = dt` for
/// `settle` seconds, then holds (`v = 0`). The relative rate is clipped at
/// `saturation * omega_max`, so a large correction cannot spin a finger.
#[derive(Debug, Clone)]
pub struct Feedback {
    state: LawState,
}

impl Feedback {
    /// The law for `plan`, starting from `start`, under the motion model `model`.
    ///
    /// Errors: bad options, a non-finite start, a plan with a non-positive `tau`.
    pub fn new(
        hand: &Hand,
        plan: &GraspPlan,
        start: &ControlStart,
        model: ObjectMotion,
        options: &ControlOptions,
    ) -> Result<Feedback, ControlError> {
        Ok(Feedback {
            state: LawState::new(hand, plan, start, model, options)?,
        })
    }
}

impl ControlLaw for Feedback {
    fn command(&mut self, observation: &Observation) -> Result<Command, ControlError> {
        let sensed = self.state.sense(observation)?;
        let state = &self.state;
        let dt = state.dt;
        // Half a period of slack so that the step starting at tau + settle already holds.
        let (d, d_bar) = if observation.t < state.tau + state.settle - 0.5 * dt {
            let time_to_go = (state.tau - observation.t).max(dt);
            (
                (state.goal.0 - sensed.s) * dt / time_to_go,
                (state.goal.1 - sensed.s_bar) * dt / time_to_go,
            )
        } else {
            (0.0, 0.0)
        };
        let hand = &state.hand;
        let limit = state.rate_limit;
        let relative = (
            step_rate(&hand.object, &hand.finger, sensed.u, sensed.s, d, dt).clamp(-limit, limit),
            step_rate(
                &hand.object,
                &hand.finger_bar,
                sensed.u_bar,
                sensed.s_bar,
                d_bar,
                dt,
            )
            .clamp(-limit, limit),
        );
        Ok(state.command(&sensed, &sensed, relative))
    }

    fn kind(&self) -> ControlKind {
        ControlKind::Feedback
    }

    fn period(&self) -> f64 {
        self.state.dt
    }

    fn tau(&self) -> f64 {
        self.state.tau
    }

    fn goal(&self) -> (f64, f64) {
        self.state.goal
    }
}

/// The relative rate that, held for `dt`, moves the contact from `(u, s)` by `d` along the
/// object: `(Phi_beta(s, s + d) + Phi_alpha(u - d, u)) / dt`.
fn step_rate(object: &Shape, finger: &Shape, u: f64, s: f64, d: f64, dt: f64) -> f64 {
    (object.total_curvature(s, s + d) + finger.total_curvature(u - d, u)) / dt
}
