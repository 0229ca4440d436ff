//! The error type of the control layer.

use crate::plan::RejectionCounts;
use rollgrasp_geometry::GeometryError;
use thiserror::Error;

/// Everything that can stop grasp planning or a control law.
///
/// Each variant names the value, option or time at fault, and has a stable machine-readable
/// [`code`](ControlError::code).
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
        "no feasible grasp: all {candidates} candidates (antipodal pairs x finger assignments x directions) were rejected ({rejections})"
    )]
    NoFeasibleGrasp {
        /// How many candidates were examined.
        candidates: usize,
        /// How many were rejected for each reason.
        rejections: RejectionCounts,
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
    /// The arrival time at the control rate needs more control periods than
    /// [`MAX_CONTROL_STEPS`](crate::MAX_CONTROL_STEPS): a longer run than any hand makes, and
    /// one whose steps would take hours and gigabytes.
    #[error(
        "tau = {tau:.3e} s at {rate_hz:.3e} Hz is {steps:.3e} control steps; at most {max:.0e} are supported (a shorter tau, a lower control rate or a larger omega_max)"
    )]
    TooManySteps {
        /// The arrival time asked for (the option's or the plan's), seconds.
        tau: f64,
        /// The control rate, Hz.
        rate_hz: f64,
        /// `tau * rate_hz`.
        steps: f64,
        /// The cap, as a number.
        max: f64,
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

impl ControlError {
    /// A stable, machine-readable name of the variant, in snake case, for tables and JSON:
    ///
    /// | variant | code |
    /// |---|---|
    /// | `Geometry` | `geometry` (the inner [`GeometryError::code`] says which) |
    /// | `NoAntipodalPairs` | `no_antipodal_pairs` |
    /// | `NoFeasibleGrasp` | `no_feasible_grasp` |
    /// | `InvalidOption` | `invalid_option` |
    /// | `NonFinite` | `non_finite` |
    /// | `TimeNotIncreasing` | `time_not_increasing` |
    /// | `TooManySteps` | `too_many_steps` |
    ///
    /// A code never changes once given; a new variant gets a new code.
    pub fn code(&self) -> &'static str {
        match self {
            ControlError::Geometry(_) => "geometry",
            ControlError::NoAntipodalPairs => "no_antipodal_pairs",
            ControlError::NoFeasibleGrasp { .. } => "no_feasible_grasp",
            ControlError::InvalidOption { .. } => "invalid_option",
            ControlError::NonFinite { .. } => "non_finite",
            ControlError::TimeNotIncreasing { .. } => "time_not_increasing",
            ControlError::TooManySteps { .. } => "too_many_steps",
        }
    }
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

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeSet;

    /// One value of every variant: the match makes a new variant a compile error here, so it
    /// cannot be added without a code and a place in the distinctness test.
    fn one_of_each() -> Vec<ControlError> {
        let all = vec![
            ControlError::Geometry(GeometryError::ContinuumOfAntipodalPairs),
            ControlError::NoAntipodalPairs,
            ControlError::NoFeasibleGrasp {
                candidates: 0,
                rejections: RejectionCounts::default(),
            },
            ControlError::InvalidOption {
                field: "plan.omega_max",
                value: 0.0,
                reason: "must be a finite positive number",
            },
            ControlError::NonFinite {
                what: "observation u",
                value: f64::NAN,
                t: 0.0,
            },
            ControlError::TimeNotIncreasing {
                previous: 1.0,
                t: 1.0,
            },
            ControlError::TooManySteps {
                tau: 1e9,
                rate_hz: 200.0,
                steps: 2e11,
                max: 1e6,
            },
        ];
        for e in &all {
            match e {
                ControlError::Geometry(_)
                | ControlError::NoAntipodalPairs
                | ControlError::NoFeasibleGrasp { .. }
                | ControlError::InvalidOption { .. }
                | ControlError::NonFinite { .. }
                | ControlError::TimeNotIncreasing { .. }
                | ControlError::TooManySteps { .. } => {}
            }
        }
        all
    }

    #[test]
    fn every_variant_has_its_own_snake_case_code() {
        let all = one_of_each();
        let codes: BTreeSet<&str> = all.iter().map(ControlError::code).collect();
        assert_eq!(codes.len(), all.len(), "{codes:?}");
        for code in codes {
            assert!(
                !code.is_empty()
                    && code
                        .chars()
                        .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
                    && !code.starts_with('_')
                    && !code.ends_with('_'),
                "{code}"
            );
        }
        assert_eq!(
            ControlError::Geometry(GeometryError::ContinuumOfAntipodalPairs).code(),
            "geometry"
        );
    }
}
