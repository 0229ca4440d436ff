//! The error type of the kinematics layer.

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
