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

#[cfg(test)]
mod tests {
    use super::*;
    use rollgrasp_geometry::Finger;
    use rollgrasp_kinematics::FailurePlace;

    #[test]
    fn a_failed_rolling_to_the_grasp_names_the_place_and_suggests_a_gentler_grasp() {
        let e = ProcedureError::Motion {
            origin: "scene.ron".into(),
            law: ControlKind::Feedback,
            error: KinematicsError::ContactLost {
                t: 4.5,
                finger: Finger::Second,
                relative_curvature: -0.2,
            }
            .located(FailurePlace::new(1.0, 3.0, 8.0)),
        };
        let text = e.to_string();
        for part in [
            "scene.ron: rolling to the grasp (feedback law): finger 2 loses contact at t = 4.500000 s",
            "there F2 touches the object at s_bar = 3.0000 (0.3750 L) and F1 at s = 1.0000 (0.1250 L)",
            "to roll to the grasp more gently: give a longer grasp.tau or a lower grasp.omega_max",
        ] {
            assert!(text.contains(part), "{part:?} missing from {text}");
        }
        // The sensing advice is for the sensing phase only.
        assert!(!text.contains("sensing.duration"), "{text}");
        assert_eq!(e.code(), "rolling");
    }
}
