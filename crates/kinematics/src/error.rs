//! The error type of the kinematics layer, with a stable machine-readable code per variant.

use rollgrasp_geometry::{Finger, wrap};
use thiserror::Error;

/// Where both contacts sat on the object when a motion failed: arc lengths on the object's
/// boundary, wrapped into `[0, L)`, and the perimeter `L` they are measured along.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FailurePlace {
    /// Finger 1's (F1's) contact on the object, in `[0, L)`.
    pub s: f64,
    /// Finger 2's (F2's) contact on the object, in `[0, L)`.
    pub s_bar: f64,
    /// The object's perimeter `L`.
    pub perimeter: f64,
}

impl FailurePlace {
    /// The place of contacts at `s` and `s_bar` (any lift) on an object of perimeter `L`.
    pub fn new(s: f64, s_bar: f64, perimeter: f64) -> FailurePlace {
        FailurePlace {
            s: wrap(s, perimeter),
            s_bar: wrap(s_bar, perimeter),
            perimeter,
        }
    }

    /// `finger`'s contact on the object (`s` for finger 1, `s_bar` for finger 2).
    pub fn on_object(&self, finger: Finger) -> f64 {
        finger.pick((self.s, self.s_bar))
    }

    /// `finger`'s contact as a fraction of the perimeter, in `[0, 1)`.
    pub fn fraction(&self, finger: Finger) -> f64 {
        self.on_object(finger) / self.perimeter
    }

    /// `"s = 2.7810 (0.2801 L)"` for finger 1, `"s_bar = ..."` for finger 2.
    pub fn describe(&self, finger: Finger) -> String {
        format!(
            "{} = {:.4} ({:.4} L)",
            finger.pick(("s", "s_bar")),
            self.on_object(finger),
            self.fraction(finger)
        )
    }
}

/// `finger` first, then the other one: `"F1 at s = ... and F2 at s_bar = ..., L = ..."`.
fn describe_place(place: &FailurePlace, finger: Option<Finger>) -> String {
    let first = finger.unwrap_or(Finger::First);
    let second = first.other();
    format!(
        "F{} touches the object at {} and F{} at {}, L = {:.4}",
        first.number(),
        place.describe(first),
        second.number(),
        place.describe(second),
        place.perimeter
    )
}

/// Everything that can stop a rolling motion or reject its description.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum KinematicsError {
    /// A profile has a non-finite number, an empty step list or a non-positive duration.
    #[error("{field} = {}: {reason}", rollgrasp_geometry::Short(*value))]
    InvalidProfile {
        /// Where, e.g. `motion.omega.Steps[1].duration`.
        field: String,
        /// The offending value.
        value: f64,
        /// What is wrong.
        reason: &'static str,
    },
    /// An initial value is not finite.
    #[error("initial.{field} must be finite, got {value}")]
    NonFiniteInitial {
        /// The field name.
        field: &'static str,
        /// The value.
        value: f64,
    },
    /// The contact condition `k_alpha(u) + k_beta(s) > 0` fails.
    #[error(
        "{finger} loses contact at t = {t:.6} s: relative curvature k_alpha + k_beta = {relative_curvature:.3e} is not positive"
    )]
    ContactLost {
        /// When.
        t: f64,
        /// Which finger.
        finger: Finger,
        /// The relative curvature there.
        relative_curvature: f64,
    },
    /// A finger passes through the object away from its contact.
    #[error(
        "{finger} penetrates the object away from its contact at t = {t:.6} s (depth {depth:.3e})"
    )]
    FingerObjectCollision {
        /// When.
        t: f64,
        /// Which finger.
        finger: Finger,
        /// Penetration depth.
        depth: f64,
    },
    /// The two fingers touch or overlap.
    #[error("the two fingers collide at t = {t:.6} s (gap {gap:.3e})")]
    FingerFingerCollision {
        /// When.
        t: f64,
        /// The gap between them (non-positive or below the margin).
        gap: f64,
    },
    /// `1 + A + B` vanishes in the gripper model.
    #[error(
        "the gripper configuration is singular at t = {t:.6} s (1 + A + B = {denominator:.3e})"
    )]
    Singular {
        /// When.
        t: f64,
        /// The vanishing denominator.
        denominator: f64,
    },
    /// A numerical solve failed to converge.
    #[error("{what} did not converge at t = {t:.6} s")]
    NoConvergence {
        /// Which solve.
        what: &'static str,
        /// When.
        t: f64,
    },
    /// The motion needs more steps than one call may take: the rates are far too fast for the
    /// shapes (the contact would sweep the boundary an absurd number of times).
    #[error(
        "the motion is too fast to follow: more than {steps} steps were needed by t = {t:.6} s (check the angular velocities)"
    )]
    TooManySteps {
        /// When the budget ran out.
        t: f64,
        /// The step budget.
        steps: usize,
    },
    /// A geometry-layer failure (building a shape or a query).
    #[error(transparent)]
    Geometry(#[from] rollgrasp_geometry::GeometryError),
    /// A request outside what the model supports (e.g. times that decrease).
    #[error("{0}")]
    InvalidRequest(String),
    /// A motion failure (contact lost, a collision, a singular configuration, no convergence,
    /// too many steps) with where both contacts sat on the object at that time. The rolling
    /// simulator returns its motion failures in this form; [`KinematicsError::cause`] gives
    /// the failure itself, [`KinematicsError::code`] is the failure's code.
    #[error("{error}; there {}", describe_place(place, error.finger()))]
    Located {
        /// The failure.
        error: Box<KinematicsError>,
        /// Where the contacts were.
        place: FailurePlace,
    },
}

impl KinematicsError {
    /// The failure itself: the wrapped error of [`Located`](Self::Located), else `self`.
    pub fn cause(&self) -> &KinematicsError {
        match self {
            KinematicsError::Located { error, .. } => error.cause(),
            other => other,
        }
    }

    /// Where the contacts were when the motion failed, when known.
    pub fn place(&self) -> Option<&FailurePlace> {
        match self {
            KinematicsError::Located { place, .. } => Some(place),
            _ => None,
        }
    }

    /// The time of a motion failure (`None` for a refused description or request).
    pub fn time(&self) -> Option<f64> {
        match self.cause() {
            KinematicsError::ContactLost { t, .. }
            | KinematicsError::FingerObjectCollision { t, .. }
            | KinematicsError::FingerFingerCollision { t, .. }
            | KinematicsError::Singular { t, .. }
            | KinematicsError::NoConvergence { t, .. }
            | KinematicsError::TooManySteps { t, .. } => Some(*t),
            _ => None,
        }
    }

    /// The finger a motion failure is about (`None` when it concerns both, such as the fingers
    /// touching, or none).
    pub fn finger(&self) -> Option<Finger> {
        match self.cause() {
            KinematicsError::ContactLost { finger, .. }
            | KinematicsError::FingerObjectCollision { finger, .. } => Some(*finger),
            _ => None,
        }
    }

    /// This motion failure with the contacts' place attached (a description or request error,
    /// or one already located, is returned as it is).
    pub fn located(self, place: FailurePlace) -> KinematicsError {
        if self.time().is_none() || self.place().is_some() {
            return self;
        }
        KinematicsError::Located {
            error: Box::new(self),
            place,
        }
    }

    /// A stable machine-readable name of the variant, in snake case, for tables, JSON outputs
    /// and scripts (the message is for people and may gain detail; the code does not change):
    ///
    /// | variant | code |
    /// |---|---|
    /// | [`InvalidProfile`](Self::InvalidProfile) | `invalid_profile` |
    /// | [`NonFiniteInitial`](Self::NonFiniteInitial) | `non_finite_initial` |
    /// | [`ContactLost`](Self::ContactLost) | `contact_lost` |
    /// | [`FingerObjectCollision`](Self::FingerObjectCollision) | `finger_object_collision` |
    /// | [`FingerFingerCollision`](Self::FingerFingerCollision) | `finger_finger_collision` |
    /// | [`Singular`](Self::Singular) | `singular_gripper` |
    /// | [`NoConvergence`](Self::NoConvergence) | `no_convergence` |
    /// | [`TooManySteps`](Self::TooManySteps) | `too_many_steps` |
    /// | [`Geometry`](Self::Geometry) | `geometry` |
    /// | [`InvalidRequest`](Self::InvalidRequest) | `invalid_request` |
    /// | [`Located`](Self::Located) | the wrapped failure's code |
    ///
    /// ```
    /// use rollgrasp_geometry::Finger;
    /// use rollgrasp_kinematics::KinematicsError;
    ///
    /// let e = KinematicsError::ContactLost {
    ///     t: 1.5,
    ///     finger: Finger::First,
    ///     relative_curvature: -0.1,
    /// };
    /// assert_eq!(e.code(), "contact_lost");
    /// ```
    pub fn code(&self) -> &'static str {
        match self {
            KinematicsError::Located { error, .. } => error.code(),
            KinematicsError::InvalidProfile { .. } => "invalid_profile",
            KinematicsError::NonFiniteInitial { .. } => "non_finite_initial",
            KinematicsError::ContactLost { .. } => "contact_lost",
            KinematicsError::FingerObjectCollision { .. } => "finger_object_collision",
            KinematicsError::FingerFingerCollision { .. } => "finger_finger_collision",
            KinematicsError::Singular { .. } => "singular_gripper",
            KinematicsError::NoConvergence { .. } => "no_convergence",
            KinematicsError::TooManySteps { .. } => "too_many_steps",
            KinematicsError::Geometry(_) => "geometry",
            KinematicsError::InvalidRequest(_) => "invalid_request",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashSet;

    /// One error of each variant. The match has no wildcard, so a new variant does not
    /// compile until it is listed here too.
    fn one_of_each() -> Vec<KinematicsError> {
        let all = vec![
            KinematicsError::InvalidProfile {
                field: "motion.omega".into(),
                value: f64::NAN,
                reason: "must be finite",
            },
            KinematicsError::NonFiniteInitial {
                field: "s",
                value: f64::INFINITY,
            },
            KinematicsError::ContactLost {
                t: 1.0,
                finger: Finger::First,
                relative_curvature: -0.5,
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
            KinematicsError::NoConvergence {
                what: "Dop853 integration",
                t: 1.0,
            },
            KinematicsError::TooManySteps { t: 1.0, steps: 10 },
            KinematicsError::Geometry(
                rollgrasp_geometry::Disk::new(-1.0).expect_err("a negative radius"),
            ),
            KinematicsError::InvalidRequest("times[0] = NaN".into()),
            KinematicsError::Located {
                error: Box::new(KinematicsError::Singular {
                    t: 2.0,
                    denominator: 0.0,
                }),
                place: FailurePlace::new(1.0, 2.0, 4.0),
            },
        ];
        let mut seen = HashSet::new();
        for e in &all {
            let variant = match e {
                KinematicsError::InvalidProfile { .. } => 0,
                KinematicsError::NonFiniteInitial { .. } => 1,
                KinematicsError::ContactLost { .. } => 2,
                KinematicsError::FingerObjectCollision { .. } => 3,
                KinematicsError::FingerFingerCollision { .. } => 4,
                KinematicsError::Singular { .. } => 5,
                KinematicsError::NoConvergence { .. } => 6,
                KinematicsError::TooManySteps { .. } => 7,
                KinematicsError::Geometry(_) => 8,
                KinematicsError::InvalidRequest(_) => 9,
                KinematicsError::Located { .. } => 10,
            };
            assert!(seen.insert(variant), "variant {variant} listed twice");
        }
        assert_eq!(seen.len(), 11);
        all
    }

    #[test]
    fn codes_are_distinct_snake_case_names() {
        let mut all = one_of_each();
        // A located failure has its failure's code.
        let located = all.pop().expect("the located one is last");
        assert_eq!(located.code(), "singular_gripper");
        let codes: HashSet<&str> = all.iter().map(KinematicsError::code).collect();
        assert_eq!(codes.len(), all.len(), "{codes:?}");
        for code in codes {
            assert!(
                !code.is_empty()
                    && code.chars().all(|c| c.is_ascii_lowercase() || c == '_')
                    && !code.starts_with('_')
                    && !code.ends_with('_')
                    && !code.contains("__"),
                "{code} is not snake case"
            );
        }
    }

    #[test]
    fn codes_are_the_documented_ones() {
        let codes: Vec<&str> = one_of_each().iter().map(KinematicsError::code).collect();
        assert_eq!(
            codes,
            [
                "invalid_profile",
                "non_finite_initial",
                "contact_lost",
                "finger_object_collision",
                "finger_finger_collision",
                "singular_gripper",
                "no_convergence",
                "too_many_steps",
                "geometry",
                "invalid_request",
                "singular_gripper",
            ]
        );
    }

    fn place() -> FailurePlace {
        // Lifts outside [0, L) are wrapped.
        FailurePlace::new(2.5 + 10.0, -2.5, 10.0)
    }

    #[test]
    fn a_place_wraps_its_positions_and_gives_fractions_of_the_perimeter() {
        let p = place();
        assert!(
            (p.s - 2.5).abs() < 1e-12 && (p.s_bar - 7.5).abs() < 1e-12,
            "{p:?}"
        );
        assert!((p.fraction(Finger::Second) - 0.75).abs() < 1e-12);
        assert_eq!(p.describe(Finger::First), "s = 2.5000 (0.2500 L)");
        assert_eq!(p.describe(Finger::Second), "s_bar = 7.5000 (0.7500 L)");
    }

    /// Each kind of motion failure, located, names its time, the finger it concerns first
    /// (F1 when it concerns both) and both positions on the object as arc length and fraction
    /// of L.
    #[test]
    fn every_motion_failure_names_time_finger_and_place() {
        let cases = [
            (
                KinematicsError::ContactLost {
                    t: 0.906,
                    finger: Finger::Second,
                    relative_curvature: -0.1,
                },
                "finger 2 loses contact at t = 0.906000 s",
                "F2 touches the object at s_bar = 7.5000 (0.7500 L) and F1 at s = 2.5000 (0.2500 L), L = 10.0000",
            ),
            (
                KinematicsError::FingerObjectCollision {
                    t: 1.5,
                    finger: Finger::First,
                    depth: 0.01,
                },
                "finger 1 penetrates the object away from its contact at t = 1.500000 s",
                "F1 touches the object at s = 2.5000 (0.2500 L) and F2 at s_bar = 7.5000 (0.7500 L)",
            ),
            (
                KinematicsError::FingerFingerCollision { t: 2.0, gap: -0.1 },
                "the two fingers collide at t = 2.000000 s",
                "F1 touches the object at s = 2.5000 (0.2500 L) and F2 at s_bar = 7.5000",
            ),
            (
                KinematicsError::Singular {
                    t: 3.0,
                    denominator: 0.0,
                },
                "singular at t = 3.000000 s",
                "F1 touches the object at s = 2.5000",
            ),
            (
                KinematicsError::NoConvergence {
                    what: "contact continuation",
                    t: 4.0,
                },
                "contact continuation did not converge at t = 4.000000 s",
                "F1 touches the object at s = 2.5000",
            ),
            (
                KinematicsError::TooManySteps { t: 5.0, steps: 10 },
                "the motion is too fast to follow: more than 10 steps were needed by t = 5.000000 s",
                "F1 touches the object at s = 2.5000",
            ),
        ];
        for (error, what, place_words) in cases {
            let code = error.code();
            let t = error.time();
            let finger = error.finger();
            let located = error.clone().located(place());
            let text = located.to_string();
            assert!(text.contains(what), "{text}");
            assert!(text.contains(place_words), "{text}");
            assert_eq!(located.code(), code);
            assert_eq!(located.time(), t);
            assert_eq!(located.finger(), finger);
            assert_eq!(located.cause(), &error);
            assert_eq!(located.place(), Some(&place()));
            // Locating twice keeps the first place.
            let again = located.clone().located(FailurePlace::new(0.0, 0.0, 1.0));
            assert_eq!(again, located);
        }
    }

    #[test]
    fn a_description_error_is_not_located() {
        let e = KinematicsError::InvalidRequest("times[0] = NaN".into());
        assert_eq!(e.time(), None);
        assert_eq!(e.clone().located(place()), e);
    }
}
