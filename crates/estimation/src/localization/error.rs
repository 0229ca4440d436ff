//! What can go wrong when the fingers are localized.

use thiserror::Error;

use crate::lm::LmError;

/// Why a localization could not be carried out.
///
/// Each variant names the sample, the field or the option at fault, so that whoever wrote the
/// measurements can find it.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum LocalizationError {
    /// Fewer than 3 samples: two unknowns need at least two equations, and each equation
    /// compares a sample with sample 0.
    #[error("localization needs at least 3 samples (2 equations for 2 unknowns), got {count}")]
    TooFewSamples {
        /// Number of samples given.
        count: usize,
    },
    /// A sample holds a NaN or an infinite value.
    #[error("sample {index}: {field} is not finite ({value})")]
    NonFinite {
        /// Zero-based index of the sample.
        index: usize,
        /// The field, one of `t`, `u`, `u_bar`, `theta`, `theta_bar`, `offset.x`, `offset.y`.
        field: &'static str,
        /// The offending value.
        value: f64,
    },
    /// [`Strategy::Fused`](super::Strategy::Fused) needs every sample's measured offset.
    #[error(
        "sample {index} has no offset: the fused localization needs the measured finger offset of every sample"
    )]
    MissingOffset {
        /// Zero-based index of the first sample without an offset.
        index: usize,
    },
    /// Sample times must strictly increase.
    #[error(
        "sample {index}: time t = {time} does not come after the previous sample's t = {previous}; sample times must strictly increase"
    )]
    TimeNotIncreasing {
        /// Zero-based index of the sample whose time is not larger than its predecessor's.
        index: usize,
        /// Time of sample `index - 1`.
        previous: f64,
        /// Time of sample `index`.
        time: f64,
    },
    /// The object's boundary has constant curvature (a disk): every placement of the fingers
    /// explains the data equally well.
    #[error(
        "the object has constant curvature {curvature} (a disk): rolling on it looks the same everywhere, so the fingers cannot be localized"
    )]
    ConstantCurvature {
        /// The object's curvature.
        curvature: f64,
    },
    /// Neither finger's reading ever changes: no equation depends on the contacts.
    #[error(
        "neither finger rolled (every reading equals the first one), so the data say nothing about where the fingers are"
    )]
    NoRolling,
    /// An option is out of its valid range.
    #[error("invalid localization option {option} = {value}: {reason}")]
    InvalidOption {
        /// Name of the option, for example `noise.u`.
        option: &'static str,
        /// The value given.
        value: f64,
        /// What the valid range is.
        reason: &'static str,
    },
    /// The least-squares solver refused the problem (a bug rather than bad input: the inputs
    /// are validated before the solver sees them).
    #[error("the least-squares solver failed: {0}")]
    Solver(#[from] LmError),
}
