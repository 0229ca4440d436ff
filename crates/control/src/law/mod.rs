//! The two control laws that roll both contacts from the plan's start to its targets: what a
//! law sees and returns ([`ControlLaw`]), the state both keep (`state`), and the laws,
//! [`OpenLoop`] and [`Feedback`].

mod feedback;
mod open_loop;
mod options;
mod state;

pub use feedback::Feedback;
pub use open_loop::OpenLoop;
pub use options::ControlOptions;

use crate::contact::ContactEstimate;
use crate::error::ControlError;
use crate::plan::GraspPlan;
use crate::rate::ObjectMotion;
use rollgrasp_geometry::Hand;
use serde::{Deserialize, Serialize};

/// Which control law rolls the fingers to the grasp (a scene field; default `Feedback`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum ControlKind {
    /// The paper's open-loop law, corrected to move from `b` to `a` ([`OpenLoop`]).
    OpenLoop,
    /// Time-to-go feedback on the tactile readings ([`Feedback`]).
    #[default]
    Feedback,
}

/// What the hand reads at one control step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Observation {
    /// Time since the control started, seconds (increasing from call to call).
    pub t: f64,
    /// Finger 1's tactile reading, as the sensor reports it (wrapped into `[0, L_finger)`).
    pub u: f64,
    /// Finger 2's tactile reading, as reported.
    pub u_bar: f64,
    /// Finger 1's cumulative rotation, radians (any fixed origin).
    pub theta: f64,
    /// Finger 2's cumulative rotation, radians.
    pub theta_bar: f64,
}

/// The finger angular velocities to hold over the next control period, with what the law
/// based them on (for reports and plots).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Command {
    /// Finger 1's angular velocity, rad/s.
    pub omega: f64,
    /// Finger 2's angular velocity, rad/s.
    pub omega_bar: f64,
    /// The object's angular velocity the law assumed, rad/s.
    pub omega_object: f64,
    /// The law's estimate of finger 1's object contact from the readings (unwrapped).
    pub s: f64,
    /// The law's estimate of finger 2's object contact from the readings (unwrapped).
    pub s_bar: f64,
}

/// Where the control starts, as the hand knows it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ControlStart {
    /// The contacts at the control start, from the localization
    /// ([`ContactEstimate::from_localization`]); `u`, `u_bar` are the readings then.
    pub contacts: ContactEstimate,
    /// The object's rate to assume until the control's own observations span half the rate
    /// window (under `Prescribed`), e.g. estimated over the sensing phase; `None` differences
    /// the first two observations instead.
    pub omega_object: Option<f64>,
}

/// A control law: one command per observation.
///
/// # What a law sees
///
/// Only what the hand would: at every control step an [`Observation`] (the time since the
/// control started, the two tactile readings as the sensors report them, wrapped, and the two
/// cumulative finger rotations), plus, once at the start, the [`GraspPlan`] and the contact
/// estimate from the localization ([`ControlStart`]). It never sees the simulator's state. It
/// unwraps the readings itself by the shortest step ([`ContactTracker`]) and keeps its own
/// estimate `s = s_start - (u - u_start)` of the object contacts.
///
/// Each call returns a [`Command`] of finger angular velocities meant to be held for one
/// control period `dt = 1 / rate_hz`. Both laws add to the object's estimated rate
/// ([`ObjectRateEstimator`]) the relative rate that moves the contact: rolling without
/// slipping gives `omega - omega_object = K ds/dt` with `K = k_alpha(u) + k_beta(s)`.
///
/// [`ContactTracker`]: crate::ContactTracker
/// [`ObjectRateEstimator`]: crate::ObjectRateEstimator
pub trait ControlLaw {
    /// The command for the period starting at `observation.t`.
    ///
    /// Errors: a non-finite observation, or a time not after the previous one.
    fn command(&mut self, observation: &Observation) -> Result<Command, ControlError>;

    /// Which law this is.
    fn kind(&self) -> ControlKind;

    /// The control period, seconds.
    fn period(&self) -> f64;

    /// The arrival time actually used: the requested `tau` rounded up to whole periods.
    fn tau(&self) -> f64;

    /// The unwrapped goal positions `(b + Delta, b_bar + Delta_bar)` on the object.
    fn goal(&self) -> (f64, f64);
}

/// Builds the law of the given kind, boxed, for a procedure that chooses it at run time.
pub fn control_law(
    kind: ControlKind,
    hand: &Hand,
    plan: &GraspPlan,
    start: &ControlStart,
    model: ObjectMotion,
    options: &ControlOptions,
) -> Result<Box<dyn ControlLaw + Send>, ControlError> {
    Ok(match kind {
        ControlKind::OpenLoop => Box::new(OpenLoop::new(hand, plan, start, model, options)?),
        ControlKind::Feedback => Box::new(Feedback::new(hand, plan, start, model, options)?),
    })
}
