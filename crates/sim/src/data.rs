//! The files `simulate` writes: what the sensors read and what really happened.

use crate::error::SimError;
use crate::ronfmt;
use rollgrasp_estimation::Sample;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// One sample of the sensors: two tactile readings and two finger rotations.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeasurementSample {
    /// Sample time in seconds.
    pub t: f64,
    /// Contact position on finger 1, wrapped into `[0, L_finger)`.
    pub u: f64,
    /// Contact position on finger 2, wrapped into `[0, L_finger_bar)`.
    pub u_bar: f64,
    /// Rotation of finger 1 since the first sample, in radians (cumulative, not wrapped).
    pub theta: f64,
    /// Rotation of finger 2 since the first sample, in radians (cumulative, not wrapped).
    pub theta_bar: f64,
    /// Finger 2's frame origin in finger 1's frame, measured by the hand's joint encoders
    /// (`simulate` writes it). Optional: `None`, and not written, when the hand does not
    /// measure it. With it in every sample, `localize` defaults to the fused localization.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub offset: Option<(f64, f64)>,
}

/// Everything the sensors reported during the sensing phase, one row per sample time.
///
/// The measurements file, RON:
/// `Measurements(samples: [(t: 0.0, u: 0.0, u_bar: 0.0, theta: 0.0, theta_bar: 0.0), ...])`,
/// each sample optionally with `offset: Some((x, y))`; the outer name `Measurements` may be
/// left out when reading.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Measurements {
    /// The samples, in time order.
    pub samples: Vec<MeasurementSample>,
}

/// The true state at one sample time, every position unwrapped (continuous in time).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TruthSample {
    /// Sample time in seconds.
    pub t: f64,
    /// Contact position on finger 1.
    pub u: f64,
    /// Contact position on finger 2.
    pub u_bar: f64,
    /// Contact position of finger 1 on the object.
    pub s: f64,
    /// Contact position of finger 2 on the object.
    pub s_bar: f64,
    /// Rotation of finger 1 since the first sample, in radians.
    pub theta: f64,
    /// Rotation of finger 2 since the first sample, in radians.
    pub theta_bar: f64,
    /// The object's orientation in the world, in radians (absolute, from
    /// `initial.theta_object` or, for `Gripper`, from the axis constraint).
    pub theta_object: f64,
}

/// What really happened during the sensing phase, for checking a localization.
///
/// The truth file, RON: `Truth(perimeter: 9.9279, samples: [(t: 0.0, u: 0.0, ...), ...])`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Truth {
    /// The object's perimeter `L`.
    pub perimeter: f64,
    /// The samples, in time order.
    pub samples: Vec<TruthSample>,
}

/// The same reading as the estimation layer takes it; the two types stay apart because the
/// measurements file's format belongs to this crate, not to estimation.
impl From<&MeasurementSample> for Sample {
    fn from(m: &MeasurementSample) -> Sample {
        Sample {
            t: m.t,
            u: m.u,
            u_bar: m.u_bar,
            theta: m.theta,
            theta_bar: m.theta_bar,
            offset: m.offset,
        }
    }
}

impl Measurements {
    /// The samples as the estimation layer takes them (offsets included), in time order.
    #[must_use]
    pub fn estimation_samples(&self) -> Vec<Sample> {
        self.samples.iter().map(Sample::from).collect()
    }

    /// Parses measurements from RON text; `origin` names the text in messages.
    pub fn from_ron_str(text: &str, origin: &str) -> Result<Measurements, SimError> {
        ronfmt::from_str(text).map_err(|e| SimError::from_ron(origin, e))
    }

    /// Reads and parses a measurements file.
    pub fn load(path: impl AsRef<Path>) -> Result<Measurements, SimError> {
        let path = path.as_ref();
        let text = crate::read::read_text(path)?;
        Measurements::from_ron_str(&text, &path.display().to_string())
    }

    /// The file's RON (`Measurements(samples: [...])`), one sample per line, ending with a
    /// newline.
    pub fn to_ron_string(&self) -> Result<String, SimError> {
        ronfmt::named_pretty("Measurements", self, 2, "measurements")
    }
}

impl Truth {
    /// Parses a truth file's RON text; `origin` names the text in messages.
    pub fn from_ron_str(text: &str, origin: &str) -> Result<Truth, SimError> {
        ronfmt::from_str(text).map_err(|e| SimError::from_ron(origin, e))
    }

    /// Reads and parses a truth file.
    pub fn load(path: impl AsRef<Path>) -> Result<Truth, SimError> {
        let path = path.as_ref();
        let text = crate::read::read_text(path)?;
        Truth::from_ron_str(&text, &path.display().to_string())
    }

    /// The file's RON (`Truth(perimeter: .., samples: [...])`), one sample per line, ending
    /// with a newline.
    pub fn to_ron_string(&self) -> Result<String, SimError> {
        ronfmt::named_pretty("Truth", self, 2, "truth")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(t: f64) -> MeasurementSample {
        MeasurementSample {
            t,
            u: 0.1 * t,
            u_bar: 2.0 - t,
            theta: -t / 3.0,
            theta_bar: 1e-20 * t,
            offset: None,
        }
    }

    #[test]
    fn measurements_round_trip_exactly() {
        let m = Measurements {
            samples: (0..5).map(|k| sample(k as f64 / 7.0)).collect(),
        };
        let text = m.to_ron_string().expect("formats");
        assert!(text.starts_with("Measurements(\n    samples: [\n        (t: 0.0, u: 0.0,"));
        assert!(!text.contains("offset"), "{text}");
        assert_eq!(Measurements::from_ron_str(&text, "m").expect("parses"), m);
    }

    #[test]
    fn documented_examples_parse_with_and_without_names() {
        let named = "Measurements(\n    samples: [\n        (t: 0.0, u: 0.0, u_bar: 0.0, theta: 0.0, theta_bar: 0.0),\n        (t: 0.16666666666666666, u: 2.4601, u_bar: 1.9012, theta: 0.1309, theta_bar: 0.7854),\n    ],\n)";
        let m = Measurements::from_ron_str(named, "m").expect("named");
        assert_eq!(m.samples.len(), 2);
        assert_eq!(m.samples[1].u_bar, 1.9012);
        let bare = named.trim_start_matches("Measurements");
        assert_eq!(Measurements::from_ron_str(bare, "m").expect("bare"), m);

        let truth = "Truth(\n    perimeter: 9.9279,\n    samples: [\n        (t: 0.0, u: 0.0, u_bar: 0.0, s: 2.44, s_bar: 6.41, theta: 0.0, theta_bar: 0.0, theta_object: 0.0),\n    ],\n)";
        let t = Truth::from_ron_str(truth, "t").expect("truth");
        assert_eq!(t.perimeter, 9.9279);
        assert_eq!(t.samples[0].s_bar, 6.41);
        let text = t.to_ron_string().expect("formats");
        assert_eq!(Truth::from_ron_str(&text, "t").expect("round trip"), t);
    }

    #[test]
    fn offset_is_optional_and_kept_when_present() {
        let text = "(samples: [(t: 0.0, u: 0.0, u_bar: 0.0, theta: 0.0, theta_bar: 0.0, offset: Some((1.5, -2.0)))])";
        let m = Measurements::from_ron_str(text, "m").expect("parses");
        assert_eq!(m.samples[0].offset, Some((1.5, -2.0)));
        let again = m.to_ron_string().expect("formats");
        assert_eq!(Measurements::from_ron_str(&again, "m").expect("parses"), m);
    }

    #[test]
    fn conversion_to_estimation_samples_keeps_every_field() {
        // Estimation's sample reads the same RON, so parsing each file row into it is an
        // independent account of what the conversion must give.
        let mut m = Measurements {
            samples: (0..4).map(|k| sample(f64::from(k) / 3.0)).collect(),
        };
        m.samples[2].offset = Some((0.25, -1.5));
        let text = m.to_ron_string().expect("formats");
        let parsed: Vec<Sample> = text
            .lines()
            .filter(|line| line.trim_start().starts_with("(t:"))
            .map(|line| ronfmt::from_str(line.trim().trim_end_matches(',')).expect("a sample"))
            .collect();
        assert_eq!(parsed.len(), m.samples.len());
        assert_eq!(m.estimation_samples(), parsed);
        assert_eq!(Sample::from(&m.samples[2]), parsed[2]);
    }

    #[test]
    fn parse_errors_name_origin_line_and_column() {
        let text = "Measurements(\n    samples: [\n        (t: 0.0, u: 0.0, u_bar: 0.0, theta: 0.0, theta_barr: 0.0),\n    ],\n)";
        let e = Measurements::from_ron_str(text, "data/m.ron").expect_err("unknown field");
        let SimError::Parse {
            origin,
            line,
            column,
            message,
        } = &e
        else {
            panic!("not a parse error: {e}");
        };
        assert_eq!(origin, "data/m.ron");
        assert_eq!(*line, 3);
        assert!(*column > 1, "{e}");
        assert!(message.contains("theta_barr"), "{e}");
        assert!(e.to_string().starts_with("data/m.ron:3:"), "{e}");
    }
}
