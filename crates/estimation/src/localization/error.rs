//! What can go wrong when the fingers are localized.

use thiserror::Error;

use crate::lm::LmError;

/// Why a localization could not be carried out.
///
/// Each variant names the sample, the field or the option at fault, so that whoever wrote the
/// measurements can find it, and has a stable machine-readable [`code`](Self::code).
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
    /// A tactile reading lies far off its finger: a position on a finger is in
    /// `[0, L_finger)` as a sensor reports it (a log may unwrap it over a few turns), and one
    /// more than [`MAX_READING_TURNS`](crate::MAX_READING_TURNS) perimeters from it is no
    /// reading.
    #[error(
        "sample {index}: {field} = {} lies {} perimeters of its finger (L_finger = {:.4}) from the finger; a reading is a position on the finger, in [0, L_finger)",
        rollgrasp_geometry::Short(*value),
        rollgrasp_geometry::Short(value.abs() / perimeter),
        rollgrasp_geometry::Short(*perimeter)
    )]
    ReadingOffFinger {
        /// Zero-based index of the sample.
        index: usize,
        /// `u` or `u_bar`.
        field: &'static str,
        /// The reading.
        value: f64,
        /// The finger's perimeter.
        perimeter: f64,
    },
    /// A streamed sample's rotation or offset is too large to be a hand's (an online stream
    /// refuses it rather than let it spoil every later update).
    #[error(
        "sample {index}: {field} = {} is beyond {:.4}, more than a hand's {what} can be",
        rollgrasp_geometry::Short(*value),
        rollgrasp_geometry::Short(*limit)
    )]
    BeyondHand {
        /// Zero-based index of the sample.
        index: usize,
        /// `theta`, `theta_bar`, `offset.x` or `offset.y`.
        field: &'static str,
        /// What the field is: `rotation` or `offset`.
        what: &'static str,
        /// The value.
        value: f64,
        /// Its largest magnitude.
        limit: f64,
    },
    /// [`Strategy::Fused`](crate::Strategy::Fused) needs every sample's measured offset.
    #[error(
        "sample {index} has no offset: the fused localization needs the measured finger offset of every sample"
    )]
    MissingOffset {
        /// Zero-based index of the first sample without an offset.
        index: usize,
    },
    /// Sample times must strictly increase.
    #[error(
        "sample {index}: time t = {} does not come after the previous sample's t = {}; sample times must strictly increase",
        rollgrasp_geometry::Short(*time),
        rollgrasp_geometry::Short(*previous)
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
        "the object has constant curvature {:.4} (a disk): rolling on it looks the same everywhere, so the fingers cannot be localized", rollgrasp_geometry::Short(*.curvature)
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
    /// The answer holds a number that is not finite (the cost, an estimate or a 1-sigma):
    /// readings or noise levels too large to compute with. Never returned as an answer.
    #[error("the {what} of the estimate is not finite ({value}): {cause}")]
    NonFiniteResult {
        /// Which number: `cost`, `s0`, `s0_bar` or `1-sigma`.
        what: &'static str,
        /// Its value.
        value: f64,
        /// The likely cause in the user's terms: the largest reading (naming its sample and
        /// field) or the noise setting.
        cause: String,
    },
    /// An option is out of its valid range.
    #[error("invalid localization option {option} = {}: {reason}", rollgrasp_geometry::Short(*.value))]
    InvalidOption {
        /// Name of the option, for example `noise.u`.
        option: &'static str,
        /// The value given.
        value: f64,
        /// What the valid range is.
        reason: &'static str,
    },
    /// The [`OnlineLocalizer`](crate::OnlineLocalizer) certifies its answers by a global
    /// search, so its strategy is [`Global`](crate::Strategy::Global) or
    /// [`Fused`](crate::Strategy::Fused).
    #[error(
        "the online localizer needs the Global or the Fused strategy, whose global search certifies its answers; got {strategy}"
    )]
    OnlineStrategy {
        /// The strategy given.
        strategy: &'static str,
    },
    /// The least-squares solver refused the problem (a bug rather than bad input: the inputs
    /// are validated before the solver sees them).
    #[error("the least-squares solver failed: {0}")]
    Solver(#[from] LmError),
}

impl LocalizationError {
    /// A stable, machine-readable name of the kind of error, in snake case, for tables and
    /// JSON outputs (the message may change; the code does not):
    ///
    /// | variant | code |
    /// |---|---|
    /// | [`TooFewSamples`](Self::TooFewSamples) | `too_few_samples` |
    /// | [`NonFinite`](Self::NonFinite) | `non_finite` |
    /// | [`MissingOffset`](Self::MissingOffset) | `missing_offset` |
    /// | [`TimeNotIncreasing`](Self::TimeNotIncreasing) | `time_not_increasing` |
    /// | [`ConstantCurvature`](Self::ConstantCurvature) | `constant_curvature` |
    /// | [`NoRolling`](Self::NoRolling) | `no_rolling` |
    /// | [`InvalidOption`](Self::InvalidOption) | `invalid_option` |
    /// | [`OnlineStrategy`](Self::OnlineStrategy) | `online_strategy` |
    /// | [`Solver`](Self::Solver) | `solver` |
    /// | [`NonFiniteResult`](Self::NonFiniteResult) | `non_finite_result` |
    ///
    /// ```
    /// use rollgrasp_estimation::LocalizationError;
    /// assert_eq!(LocalizationError::NoRolling.code(), "no_rolling");
    /// ```
    #[must_use]
    pub fn code(&self) -> &'static str {
        match self {
            Self::TooFewSamples { .. } => "too_few_samples",
            Self::NonFinite { .. } => "non_finite",
            Self::MissingOffset { .. } => "missing_offset",
            Self::ReadingOffFinger { .. } => "reading_off_finger",
            Self::BeyondHand { .. } => "beyond_hand",
            Self::TimeNotIncreasing { .. } => "time_not_increasing",
            Self::ConstantCurvature { .. } => "constant_curvature",
            Self::NoRolling => "no_rolling",
            Self::InvalidOption { .. } => "invalid_option",
            Self::OnlineStrategy { .. } => "online_strategy",
            Self::Solver(_) => "solver",
            Self::NonFiniteResult { .. } => "non_finite_result",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One value of every variant.
    fn every_variant() -> Vec<LocalizationError> {
        vec![
            LocalizationError::TooFewSamples { count: 2 },
            LocalizationError::NonFinite {
                index: 1,
                field: "u",
                value: f64::NAN,
            },
            LocalizationError::MissingOffset { index: 3 },
            LocalizationError::TimeNotIncreasing {
                index: 2,
                previous: 1.0,
                time: 1.0,
            },
            LocalizationError::ConstantCurvature { curvature: 2.0 },
            LocalizationError::NoRolling,
            LocalizationError::InvalidOption {
                option: "starts",
                value: 0.0,
                reason: "must be at least 1",
            },
            LocalizationError::OnlineStrategy {
                strategy: "SingleStart",
            },
            LocalizationError::Solver(LmError::DecompositionFailed),
            LocalizationError::NonFiniteResult {
                what: "cost",
                value: f64::INFINITY,
                cause: "sample 2's theta = 1e300 is too large".into(),
            },
        ]
    }

    #[test]
    fn every_variant_has_its_own_snake_case_code() {
        let errors = every_variant();
        let codes: Vec<&str> = errors.iter().map(LocalizationError::code).collect();
        for (e, code) in errors.iter().zip(&codes) {
            assert!(
                !code.is_empty() && code.chars().all(|c| c.is_ascii_lowercase() || c == '_'),
                "{e:?}: {code}"
            );
            assert!(!e.to_string().is_empty(), "{e:?}");
        }
        let mut distinct = codes.clone();
        distinct.sort_unstable();
        distinct.dedup();
        assert_eq!(distinct.len(), codes.len(), "{codes:?}");
        // The documented codes, which tables and JSON outputs rely on.
        assert_eq!(
            codes,
            [
                "too_few_samples",
                "non_finite",
                "missing_offset",
                "time_not_increasing",
                "constant_curvature",
                "no_rolling",
                "invalid_option",
                "online_strategy",
                "solver",
                "non_finite_result",
            ]
        );
    }
}
