//! Why the procedure could not complete.

use super::control::kind_name;
use crate::error::SimError;
use rollgrasp_control::{ControlError, ControlKind};
use rollgrasp_estimation::LocalizationError;
use rollgrasp_kinematics::KinematicsError;

/// Why the procedure could not complete: one variant per stage that can fail. Every message
/// names the scene (`origin`), and for a motion that cannot be carried out the time and the
/// finger; [`ProcedureError::code`] names the kind for programs.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ProcedureError {
    /// The sensing phase's motion cannot be carried out ([`SimError::Motion`]), or another
    /// error of the simulation layer.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// The localization failed (too few samples, a disk-shaped object, ...).
    #[error("{origin}: localization: {error}")]
    Localization {
        /// The scene.
        origin: String,
        /// The estimation layer's reason.
        error: LocalizationError,
    },
    /// The object's rate could not be estimated from the sensing phase.
    #[error("{origin}: estimating the object's rate: {error}")]
    RateEstimate {
        /// The scene.
        origin: String,
        /// The control layer's reason.
        error: ControlError,
    },
    /// No grasp could be planned.
    #[error("{origin}: planning the grasp: {error}")]
    Planning {
        /// The scene.
        origin: String,
        /// The control layer's reason.
        error: ControlError,
    },
    /// A control law refused its input.
    #[error("{origin}: rolling to the grasp ({} law): {error}", kind_name(*.law))]
    Law {
        /// The scene.
        origin: String,
        /// The law.
        law: ControlKind,
        /// The control layer's reason.
        error: ControlError,
    },
    /// The controlled rolling broke the contact condition or made a finger collide; the
    /// message ends with what to change in the scene's `grasp` settings.
    #[error(
        "{origin}: rolling to the grasp ({} law): {error}; to roll to the grasp more gently: give a longer grasp.tau or a lower grasp.omega_max",
        kind_name(*.law)
    )]
    Motion {
        /// The scene.
        origin: String,
        /// The law that was driving.
        law: ControlKind,
        /// The kinematics layer's reason (names the time and the finger).
        error: KinematicsError,
    },
    /// The grasp check could not be evaluated at the final contacts.
    #[error("{origin}: checking the grasp: {error}")]
    Check {
        /// The scene.
        origin: String,
        /// The control layer's reason.
        error: ControlError,
    },
}

impl ProcedureError {
    /// A stable machine-readable name of the stage that failed, in snake case, for tables and
    /// JSON outputs (the message is for people and may change):
    ///
    /// | code | variant |
    /// |---|---|
    /// | `sensing` | [`ProcedureError::Sim`] holding [`SimError::Motion`]: the sensing motion |
    /// | the [`SimError::code`] | [`ProcedureError::Sim`] holding another simulation error |
    /// | `localization` | [`ProcedureError::Localization`] |
    /// | `rate_estimate` | [`ProcedureError::RateEstimate`] |
    /// | `planning` | [`ProcedureError::Planning`] |
    /// | `control_law` | [`ProcedureError::Law`] |
    /// | `rolling` | [`ProcedureError::Motion`]: the controlled motion |
    /// | `grasp_check` | [`ProcedureError::Check`] |
    ///
    /// The lower layer's error it wraps (the `error` field) has its own code.
    pub fn code(&self) -> &'static str {
        match self {
            ProcedureError::Sim(SimError::Motion { .. }) => "sensing",
            ProcedureError::Sim(e) => e.code(),
            ProcedureError::Localization { .. } => "localization",
            ProcedureError::RateEstimate { .. } => "rate_estimate",
            ProcedureError::Planning { .. } => "planning",
            ProcedureError::Law { .. } => "control_law",
            ProcedureError::Motion { .. } => "rolling",
            ProcedureError::Check { .. } => "grasp_check",
        }
    }
}
