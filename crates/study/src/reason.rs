//! Why a step of a trial failed, as written in a row's `detail`: stable error codes, never the
//! text of a message or of `Debug`.
//!
//! A scene the simulator refuses is named by its code (`contact_lost`, `invalid_shape`,
//! `unwrappable`); a failed localization by the estimation layer's code (`no_rolling`); a
//! failed procedure by the stage's code, a dash and the cause's code
//! (`planning-no_feasible_grasp`, `sensing-finger_object_collision`).
//!
//! The codes of the lower layers' errors (kinematics, estimation, control) are each layer's
//! own `code()`, so a row names a failure as the command line and the error table do.

use rollgrasp_control::ControlError;
use rollgrasp_estimation::LocalizationError;
use rollgrasp_kinematics::KinematicsError;
use rollgrasp_sim::{ProcedureError, SimError};

/// `detail` of a scene whose readings move by more than half a finger between two samples.
pub(crate) const UNWRAPPABLE: &str = "unwrappable";

/// The kinematics layer's code of `e`.
pub(crate) fn kinematics(e: &KinematicsError) -> &'static str {
    e.code()
}

/// The estimation layer's code of `e`.
pub(crate) fn localization(e: &LocalizationError) -> &'static str {
    e.code()
}

/// The control layer's code of `e`.
pub(crate) fn control(e: &ControlError) -> &'static str {
    e.code()
}

/// Why the simulator refuses a scene: the kinematics code of a motion that cannot be carried
/// out, else the simulation error's own code (`invalid_shape` for a shape that cannot be
/// built).
pub(crate) fn rejected(e: &SimError) -> String {
    match e {
        SimError::Motion { error, .. } => kinematics(error).to_string(),
        other => other.code().to_string(),
    }
}

/// The stage that failed and why: `stage-cause`.
pub(crate) fn procedure(e: &ProcedureError) -> String {
    let cause = match e {
        ProcedureError::Sim(SimError::Motion { error, .. }) => Some(kinematics(error)),
        ProcedureError::Localization { error, .. } => Some(localization(error)),
        ProcedureError::RateEstimate { error, .. }
        | ProcedureError::Planning { error, .. }
        | ProcedureError::Law { error, .. }
        | ProcedureError::Check { error, .. } => Some(control(error)),
        ProcedureError::Motion { error, .. } => Some(kinematics(error)),
        _ => None,
    };
    match cause {
        Some(cause) => format!("{}-{cause}", e.code()),
        None => e.code().to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rollgrasp_control::ControlKind;
    use rollgrasp_geometry::Finger;

    fn snake(code: &str) -> bool {
        !code.is_empty() && code.chars().all(|c| c.is_ascii_lowercase() || c == '_')
    }

    #[test]
    fn kinematics_codes_are_distinct_snake_case() {
        let errors = [
            KinematicsError::NonFiniteInitial {
                field: "s",
                value: f64::NAN,
            },
            KinematicsError::ContactLost {
                t: 1.0,
                finger: Finger::First,
                relative_curvature: -1.0,
            },
            KinematicsError::FingerObjectCollision {
                t: 1.0,
                finger: Finger::Second,
                depth: 0.1,
            },
            KinematicsError::FingerFingerCollision { t: 1.0, gap: -0.1 },
            KinematicsError::Singular {
                t: 1.0,
                denominator: 0.0,
            },
            KinematicsError::NoConvergence { what: "x", t: 1.0 },
            KinematicsError::TooManySteps { t: 1.0, steps: 10 },
        ];
        let codes: Vec<&str> = errors.iter().map(kinematics).collect();
        assert!(codes.iter().all(|c| snake(c)), "{codes:?}");
        let mut distinct = codes.clone();
        distinct.sort_unstable();
        distinct.dedup();
        assert_eq!(distinct.len(), codes.len(), "{codes:?}");
        assert_eq!(codes[1], "contact_lost");
    }

    #[test]
    fn a_procedure_failure_names_the_stage_and_the_cause() {
        let origin = || "trial".to_string();
        let planning = ProcedureError::Planning {
            origin: origin(),
            error: ControlError::NoAntipodalPairs,
        };
        assert_eq!(procedure(&planning), "planning-no_antipodal_pairs");
        let rolling = ProcedureError::Motion {
            origin: origin(),
            law: ControlKind::Feedback,
            error: KinematicsError::FingerFingerCollision { t: 1.0, gap: 0.0 },
        };
        assert_eq!(procedure(&rolling), "rolling-finger_finger_collision");
        let sensing = ProcedureError::Sim(SimError::Motion {
            origin: origin(),
            error: KinematicsError::TooManySteps { t: 1.0, steps: 10 },
        });
        assert_eq!(procedure(&sensing), "sensing-too_many_steps");
        let localization = ProcedureError::Localization {
            origin: origin(),
            error: LocalizationError::NoRolling,
        };
        assert_eq!(procedure(&localization), "localization-no_rolling");
        assert_eq!(
            rejected(&SimError::Format {
                what: "x",
                message: String::new()
            }),
            "format"
        );
    }
}
