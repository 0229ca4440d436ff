//! What both laws keep from the start to the end of the control: the timing, the goal, the
//! contact tracker and the object-rate estimator.

use super::{Command, ControlOptions, ControlStart, Observation};
use crate::contact::{ContactEstimate, ContactTracker};
use crate::error::{ControlError, finite, positive};
use crate::plan::GraspPlan;
use crate::rate::{ObjectMotion, ObjectRateEstimator};
use rollgrasp_geometry::{Curve, Hand, shortest_step};

/// The state both laws share.
#[derive(Debug, Clone)]
pub(super) struct LawState {
    pub(super) hand: Hand,
    /// The contacts at the control start.
    pub(super) start: ContactEstimate,
    /// The unwrapped goal positions on the object.
    pub(super) goal: (f64, f64),
    /// The arrival time, a whole number of periods.
    pub(super) tau: f64,
    /// The control period.
    pub(super) dt: f64,
    /// The largest relative rate `|omega - omega_object|` the feedback law commands.
    pub(super) rate_limit: f64,
    /// How long the feedback law keeps correcting after `tau`.
    pub(super) settle: f64,
    tracker: ContactTracker,
    estimator: ObjectRateEstimator,
    last_t: Option<f64>,
}

impl LawState {
    /// Checks the options, the start and the plan, and rounds `tau` up to whole periods.
    pub(super) fn new(
        hand: &Hand,
        plan: &GraspPlan,
        start: &ControlStart,
        model: ObjectMotion,
        options: &ControlOptions,
    ) -> Result<LawState, ControlError> {
        options.validate()?;
        start.contacts.validate(0.0)?;
        positive("plan.tau", plan.tau)?;
        positive("plan.omega_max", plan.omega_max)?;
        let dt = options.period();
        let requested = options.tau.unwrap_or(plan.tau);
        // A hair below a whole number of periods counts as that number.
        let steps = ((requested / dt) - 1e-9).ceil().max(1.0);
        // Checked before anything is sized by it: the caller runs (and may store) every step.
        // `requested` and `dt` are finite and positive, so `steps` is not NaN (at worst inf).
        if steps > crate::MAX_CONTROL_STEPS as f64 {
            return Err(ControlError::TooManySteps {
                tau: requested,
                rate_hz: options.rate_hz,
                steps: requested * options.rate_hz,
                max: crate::MAX_CONTROL_STEPS as f64,
            });
        }
        let tau = steps * dt;
        let (goal, goal_bar) = (
            start.contacts.s + plan.delta.0,
            start.contacts.s_bar + plan.delta.1,
        );
        // Keep the plan's targets even if the start was re-estimated since planning: the goal
        // is the plan's target in the lift nearest the planned displacement.
        let l = hand.object.perimeter();
        let goal = (
            goal + shortest_step(goal, plan.goal().0, l),
            goal_bar + shortest_step(goal_bar, plan.goal().1, l),
        );
        let rate_limit = options.saturation * plan.omega_max * (plan.tau / tau).max(1.0);
        Ok(LawState {
            hand: hand.clone(),
            start: start.contacts,
            goal,
            tau,
            dt,
            rate_limit,
            settle: options.settle,
            tracker: ContactTracker::new(
                start.contacts,
                hand.finger.perimeter(),
                hand.finger_bar.perimeter(),
            ),
            estimator: ObjectRateEstimator::new(model, options.rate_window, start.omega_object)?,
            last_t: None,
        })
    }

    /// Takes the readings in: unwraps them and feeds the rate estimator; returns the contacts
    /// the readings say.
    pub(super) fn sense(
        &mut self,
        observation: &Observation,
    ) -> Result<ContactEstimate, ControlError> {
        let t = finite("observation t", observation.t, observation.t)?;
        finite("observation u", observation.u, t)?;
        finite("observation u_bar", observation.u_bar, t)?;
        finite("observation theta", observation.theta, t)?;
        finite("observation theta_bar", observation.theta_bar, t)?;
        if let Some(previous) = self.last_t
            && t <= previous
        {
            return Err(ControlError::TimeNotIncreasing { previous, t });
        }
        self.last_t = Some(t);
        let sensed = self.tracker.update(observation.u, observation.u_bar);
        self.estimator.observe(
            &self.hand,
            t,
            &sensed,
            observation.theta,
            observation.theta_bar,
        )?;
        Ok(sensed)
    }

    /// The command that adds the relative rates `relative = (w, w_bar)` to the object's rate
    /// estimated at the contacts `at`, reporting the `sensed` contacts.
    pub(super) fn command(
        &self,
        sensed: &ContactEstimate,
        at: &ContactEstimate,
        relative: (f64, f64),
    ) -> Command {
        let omega_object = self.estimator.estimate(&self.hand, at, relative);
        Command {
            omega: omega_object + relative.0,
            omega_bar: omega_object + relative.1,
            omega_object,
            s: sensed.s,
            s_bar: sensed.s_bar,
        }
    }
}
