//! The error type of the kinematics layer, with a stable machine-readable code per variant.

use rollgrasp_geometry::Finger;
use thiserror::Error;

/// Everything that can stop a rolling motion or reject its description.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum KinematicsError {
    /// A profile has a non-finite number, an empty step list or a non-positive duration.
    #[error("{field} = {value}: {reason}")]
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
}

impl KinematicsError {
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
            };
            assert!(seen.insert(variant), "variant {variant} listed twice");
        }
        assert_eq!(seen.len(), 10);
        all
    }

    #[test]
    fn codes_are_distinct_snake_case_names() {
        let all = one_of_each();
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
            ]
        );
    }
}
