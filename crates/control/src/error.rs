//! The error type of the control layer.

use rollgrasp_geometry::GeometryError;
use thiserror::Error;

/// Everything that can stop grasp planning or a control law.
///
/// Each variant names the value, option or time at fault.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum ControlError {
    /// A geometry-layer failure: building a shape query, or asking for the antipodal pairs of a
    /// disk (a continuum, so no grasp target can be chosen).
    #[error(transparent)]
    Geometry(#[from] GeometryError),
    /// The object has no antipodal pair at all.
    #[error("the object has no antipodal pair: no grasp target exists")]
    NoAntipodalPairs,
    /// Every candidate target was rejected.
    #[error(
        "no feasible grasp: all {candidates} candidates (antipodal pairs x finger assignments x directions) were rejected ({summary})"
    )]
    NoFeasibleGrasp {
        /// How many candidates were examined.
        candidates: usize,
        /// The rejection reasons, counted.
        summary: String,
    },
    /// An option is out of its range.
    #[error("{field} = {value}: {reason}")]
    InvalidOption {
        /// The option, e.g. `control.rate_hz`.
        field: &'static str,
        /// Its value.
        value: f64,
        /// What is wrong.
        reason: &'static str,
    },
    /// An input value (a contact estimate, a reading, a rotation) is NaN or infinite.
    #[error("{what} must be finite, got {value} (t = {t} s)")]
    NonFinite {
        /// Which value.
        what: &'static str,
        /// The value.
        value: f64,
        /// The control time at which it was given (0 outside the control loop).
        t: f64,
    },
    /// Observations must come in increasing time order.
    #[error("observation time {t} s does not come after the previous one ({previous} s)")]
    TimeNotIncreasing {
        /// The previous observation's time.
        previous: f64,
        /// The offending time.
        t: f64,
    },
}

/// Rejects a non-finite value, naming it.
pub(crate) fn finite(what: &'static str, value: f64, t: f64) -> Result<f64, ControlError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(ControlError::NonFinite { what, value, t })
    }
}

/// Rejects a value that is not finite and positive, naming the option.
pub(crate) fn positive(field: &'static str, value: f64) -> Result<f64, ControlError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(ControlError::InvalidOption {
            field,
            value,
            reason: "must be a finite positive number",
        })
    }
}
