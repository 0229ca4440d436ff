//! The error type of the simulation layer.

use rollgrasp_geometry::GeometryError;
use rollgrasp_kinematics::KinematicsError;
use std::path::PathBuf;
use thiserror::Error;

/// Everything that can go wrong when a scene or a data file is read or a simulation is run.
///
/// Every message names where the problem is: the file (its path, or a name such as
/// `scene "figure6"` when the text did not come from a file), and the line and column for a
/// parse error, the field for a semantic error, or the time and finger for a motion that cannot
/// be carried out. Wrapped lower-layer errors are kept as typed fields (`error`), and their
/// text is part of this error's message, so printing this error alone says everything.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum SimError {
    /// A file could not be read.
    #[error("cannot read {}: {error}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        error: std::io::Error,
    },
    /// A file is not valid RON for the expected type: a syntax error, an unknown, missing or
    /// duplicated field, a value of the wrong type, or an early end of the text.
    #[error("{origin}:{line}:{column}: {message}")]
    Parse {
        /// The file (or name of the text) that failed to parse.
        origin: String,
        /// One-based line of the error.
        line: usize,
        /// One-based column of the error.
        column: usize,
        /// What the parser found wrong.
        message: String,
    },
    /// A scene parsed but one of its values is unusable.
    #[error("{origin}: {field}: {reason}")]
    InvalidScene {
        /// The file (or name) of the scene.
        origin: String,
        /// The field at fault, e.g. `sensing.interval` or `initial.u`.
        field: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A shape of the scene cannot be built.
    #[error("{origin}: {field}: {error}")]
    Shape {
        /// The file (or name) of the scene.
        origin: String,
        /// Which shape: `object`, `fingers.0` or `fingers.1`.
        field: &'static str,
        /// The geometry layer's reason.
        error: GeometryError,
    },
    /// The motion is invalid or cannot be carried out (contact lost, a collision, a singular
    /// gripper configuration): the kinematics error names the time, the finger and where the
    /// contacts were on the object, and the message ends with what in the scene to change
    /// ([`sensing_advice`]).
    #[error("{origin}: {error}{}", sensing_advice(error))]
    Motion {
        /// The file (or name) of the scene.
        origin: String,
        /// The kinematics layer's reason.
        error: KinematicsError,
    },
    /// A value could not be written as RON (not expected for the types of this crate).
    #[error("cannot format {what} as RON: {message}")]
    Format {
        /// What was being formatted.
        what: &'static str,
        /// The serializer's reason.
        message: String,
    },
}

/// What to change in a scene whose sensing motion fails with `error`, as the end of a
/// sentence (`"; to keep F1 in contact: shorten sensing.duration to below 0.906 s, ..."`), or
/// nothing for an error that is not a motion failure. The advice names the scene's fields:
/// `sensing.duration` (the motion is valid up to the failure time), the rates in `motion`,
/// and the start positions `initial.s` / `initial.s_bar`, with the place on the object the
/// finger cannot follow.
pub fn sensing_advice(error: &KinematicsError) -> String {
    let Some(t) = error.time() else {
        return String::new();
    };
    // Up to the failure the motion is valid: a sensing phase that ends before it works.
    let mut options = Vec::new();
    if t > 0.0 {
        options.push(format!("shorten sensing.duration to below {t:.3} s"));
    }
    let place = error.place();
    let what = match error.cause() {
        KinematicsError::ContactLost { finger, .. }
        | KinematicsError::FingerObjectCollision { finger, .. } => {
            let n = finger.number();
            let field = finger.pick(("initial.s", "initial.s_bar"));
            let near = place
                .map(|p| format!(" near {}", p.describe(*finger)))
                .unwrap_or_default();
            options.push(format!(
                "change the rates in motion so that F{n} does not roll there"
            ));
            options.push(format!("move {field} away from the concave part{near}"));
            options.push(format!("give F{n} a smaller, more curved shape"));
            if matches!(error.cause(), KinematicsError::ContactLost { .. }) {
                format!("to keep F{n} in contact")
            } else {
                format!("to keep F{n} out of the object")
            }
        }
        KinematicsError::FingerFingerCollision { .. } => {
            let apart = place
                .map(|p| {
                    let d = (p.s - p.s_bar).abs();
                    format!(
                        ", here {:.4} apart along the boundary",
                        d.min(p.perimeter - d)
                    )
                })
                .unwrap_or_default();
            options.push(format!(
                "start the fingers further apart (initial.s and initial.s_bar{apart})"
            ));
            options.push("change the rates in motion so that the contacts do not meet".into());
            "to keep the fingers apart".into()
        }
        KinematicsError::Singular { .. } => {
            options.push("move initial.s or initial.s_bar".into());
            options.push("change the rates in motion".into());
            "to keep the gripper away from this configuration".into()
        }
        _ => {
            options.push("lower the rates in motion".into());
            "to make the motion followable".into()
        }
    };
    format!("; {what}: {}", alternatives(&options))
}

/// `"a"`, `"a or b"`, `"a, b or c"`.
fn alternatives(options: &[String]) -> String {
    match options {
        [] => String::new(),
        [one] => one.clone(),
        [init @ .., last] => format!("{} or {last}", init.join(", ")),
    }
}

impl SimError {
    /// A stable machine-readable name of the kind of error, in snake case, for tables and
    /// JSON outputs (the message is for people and may change):
    ///
    /// | code | variant |
    /// |---|---|
    /// | `read` | [`SimError::Read`] |
    /// | `parse` | [`SimError::Parse`] |
    /// | `invalid_scene` | [`SimError::InvalidScene`] |
    /// | `invalid_shape` | [`SimError::Shape`] |
    /// | `motion` | [`SimError::Motion`] |
    /// | `format` | [`SimError::Format`] |
    pub fn code(&self) -> &'static str {
        match self {
            SimError::Read { .. } => "read",
            SimError::Parse { .. } => "parse",
            SimError::InvalidScene { .. } => "invalid_scene",
            SimError::Shape { .. } => "invalid_shape",
            SimError::Motion { .. } => "motion",
            SimError::Format { .. } => "format",
        }
    }

    /// Turns a RON parse error into [`SimError::Parse`], naming `origin`.
    pub(crate) fn from_ron(origin: &str, error: ron::error::SpannedError) -> SimError {
        SimError::Parse {
            origin: origin.to_string(),
            line: error.span.start.line,
            column: error.span.start.col,
            message: error.code.to_string(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rollgrasp_geometry::Finger;
    use rollgrasp_kinematics::FailurePlace;

    fn motion(error: KinematicsError) -> String {
        SimError::Motion {
            origin: "scene.ron".into(),
            error: error.located(FailurePlace::new(2.78, 6.41, 9.928)),
        }
        .to_string()
    }

    #[test]
    fn a_lost_contact_says_when_where_which_finger_and_what_to_change() {
        let text = motion(KinematicsError::ContactLost {
            t: 0.906,
            finger: Finger::First,
            relative_curvature: -0.01,
        });
        for part in [
            "scene.ron: finger 1 loses contact at t = 0.906000 s",
            "F1 touches the object at s = 2.7800 (0.2800 L)",
            "to keep F1 in contact: shorten sensing.duration to below 0.906 s",
            "move initial.s away from the concave part near s = 2.7800 (0.2800 L)",
            "give F1 a smaller, more curved shape",
        ] {
            assert!(text.contains(part), "{part:?} missing from {text}");
        }
    }

    #[test]
    fn a_finger_in_the_object_names_the_other_start_field_for_finger_2() {
        let text = motion(KinematicsError::FingerObjectCollision {
            t: 1.25,
            finger: Finger::Second,
            depth: 0.01,
        });
        for part in [
            "finger 2 penetrates the object away from its contact at t = 1.250000 s",
            "F2 touches the object at s_bar = 6.4100",
            "to keep F2 out of the object: shorten sensing.duration to below 1.250 s",
            "move initial.s_bar away from the concave part near s_bar = 6.4100",
        ] {
            assert!(text.contains(part), "{part:?} missing from {text}");
        }
    }

    #[test]
    fn colliding_fingers_at_the_start_are_told_to_start_further_apart() {
        let text = motion(KinematicsError::FingerFingerCollision { t: 0.0, gap: -0.1 });
        assert!(
            text.contains("the two fingers collide at t = 0.000000 s"),
            "{text}"
        );
        // At t = 0 no duration helps.
        assert!(!text.contains("sensing.duration"), "{text}");
        assert!(
            text.contains("to keep the fingers apart: start the fingers further apart (initial.s and initial.s_bar, here 3.6300 apart along the boundary)"),
            "{text}"
        );
    }

    #[test]
    fn too_fast_a_motion_is_told_to_lower_the_rates() {
        let text = motion(KinematicsError::TooManySteps { t: 0.5, steps: 100 });
        assert!(text.contains("the motion is too fast to follow"), "{text}");
        assert!(
            text.ends_with(
                "to make the motion followable: shorten sensing.duration to below 0.500 s or lower the rates in motion"
            ),
            "{text}"
        );
        let singular = motion(KinematicsError::Singular {
            t: 2.0,
            denominator: 0.0,
        });
        assert!(
            singular.contains("shorten sensing.duration to below 2.000 s, move initial.s or initial.s_bar or change the rates in motion"),
            "{singular}"
        );
    }

    #[test]
    fn a_refused_profile_gets_no_motion_advice() {
        let text = SimError::Motion {
            origin: "scene.ron".into(),
            error: KinematicsError::InvalidProfile {
                field: "motion.omega".into(),
                value: f64::NAN,
                reason: "must be finite",
            },
        }
        .to_string();
        assert_eq!(text, "scene.ron: motion.omega = NaN: must be finite");
    }
}
