//! The paper's open-loop law, corrected to move from the present contacts to the targets.

use super::state::LawState;
use super::{Command, ControlKind, ControlLaw, ControlOptions, ControlStart, Observation};
use crate::contact::{ContactEstimate, relative_curvature};
use crate::error::ControlError;
use crate::plan::GraspPlan;
use crate::rate::ObjectMotion;
use rollgrasp_geometry::Hand;

/// The paper's open-loop law, corrected.
///
/// As printed in the paper the law moves each contact from the target `a` to the present
/// position `b`; moving it from `b` to `a` at constant speed in time `tau` needs
///
/// `omega = omega_object + ((a - b) / tau) (k_alpha(u) + k_beta(b + (a - b) t / tau))`,
///
/// and likewise for finger 2, then `omega = omega_object` after `tau`. The law evaluates it at
/// the start of each step with the **planned** finger position `u = u_b - (a - b) t / tau` as
/// well (the planned path is the law's only notion of where the contacts are); the sensors
/// serve only the estimate of `omega_object`. Errors in the localization, in `omega_object` or
/// from holding the rate over a step therefore accumulate; [`Feedback`](crate::Feedback) does
/// not let them.
#[derive(Debug, Clone)]
pub struct OpenLoop {
    state: LawState,
}

impl OpenLoop {
    /// The law for `plan`, starting from `start`, under the motion model `model`.
    ///
    /// Errors: bad options, a non-finite start, a plan with a non-positive `tau`.
    pub fn new(
        hand: &Hand,
        plan: &GraspPlan,
        start: &ControlStart,
        model: ObjectMotion,
        options: &ControlOptions,
    ) -> Result<OpenLoop, ControlError> {
        Ok(OpenLoop {
            state: LawState::new(hand, plan, start, model, options)?,
        })
    }
}

impl ControlLaw for OpenLoop {
    fn command(&mut self, observation: &Observation) -> Result<Command, ControlError> {
        let sensed = self.state.sense(observation)?;
        let state = &self.state;
        let (b, b_bar) = (state.start.s, state.start.s_bar);
        let (delta, delta_bar) = (state.goal.0 - b, state.goal.1 - b_bar);
        let fraction = (observation.t / state.tau).clamp(0.0, 1.0);
        let planned = ContactEstimate {
            s: b + delta * fraction,
            u: state.start.u - delta * fraction,
            s_bar: b_bar + delta_bar * fraction,
            u_bar: state.start.u_bar - delta_bar * fraction,
        };
        let relative = if observation.t < state.tau {
            let hand = &state.hand;
            (
                delta / state.tau
                    * relative_curvature(&hand.object, &hand.finger, planned.u, planned.s),
                delta_bar / state.tau
                    * relative_curvature(
                        &hand.object,
                        &hand.finger_bar,
                        planned.u_bar,
                        planned.s_bar,
                    ),
            )
        } else {
            (0.0, 0.0)
        };
        Ok(state.command(&sensed, &planned, relative))
    }

    fn kind(&self) -> ControlKind {
        ControlKind::OpenLoop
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
