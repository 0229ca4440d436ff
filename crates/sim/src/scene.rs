//! The scene file: shapes, starting contacts, motion and sensing (CONTRACT section 4).

use crate::error::SimError;
use crate::procedure::GraspSettings;
use crate::ronfmt;
use rollgrasp_geometry::Hand;
use rollgrasp_geometry::ShapeSpec;
use rollgrasp_kinematics::Initial;
use rollgrasp_kinematics::Motion;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Everything a simulation needs, as written in a scene file.
///
/// RON (CONTRACT section 4):
///
/// ```ron
/// Scene(
///     name: "figure6",
///     object: Ellipse(a: 2.0, b: 1.2),
///     fingers: (Disk(radius: 0.4), Disk(radius: 0.4)),
///     initial: (s: 2.44, s_bar: 6.41, u: 0.0, u_bar: 0.0, theta_object: 0.0),
///     motion: Prescribed(
///         omega: Constant(0.7853981633974483),
///         omega_bar: Constant(4.71238898038469),
///         omega_object: Constant(-0.4),
///     ),
///     sensing: (duration: 3.0, interval: 0.16666666666666666, noise: (u: 0.0, theta: 0.0), seed: 1),
/// )
/// ```
///
/// `sensing.noise` may also hold `offset`, the noise of the measured finger offsets
/// ([`Noise::offset`]). Unknown and missing fields are errors. Fields added after the contract
/// are optional
/// (`#[serde(default, skip_serializing_if = ...)]`), so files written against the contract
/// keep loading and regenerated files do not change.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// A short name, used in messages and reports.
    pub name: String,
    /// The object's boundary, in the object's frame.
    pub object: ShapeSpec,
    /// Finger 1 and finger 2, each in its own frame.
    pub fingers: (ShapeSpec, ShapeSpec),
    /// The contacts (and the object's orientation) at `t = 0`.
    pub initial: Initial,
    /// How the fingers and the object turn.
    pub motion: Motion,
    /// When the sensors are read, and how noisy they are.
    pub sensing: Sensing,
    /// How `run` and `demo` localize, plan, control and check the grasp (optional: every
    /// field has a default).
    #[serde(default, skip_serializing_if = "GraspSettings::is_default")]
    pub grasp: GraspSettings,
}

/// The sensing phase: duration, sampling interval, sensor noise and the noise seed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sensing {
    /// Length of the sensing phase in seconds (positive).
    pub duration: f64,
    /// Time between two samples in seconds (positive).
    pub interval: f64,
    /// Standard deviations of the sensor noise.
    pub noise: Noise,
    /// Seed of the noise generator (ChaCha8), so that a scene always gives the same data.
    pub seed: u64,
}

/// Standard deviations of the Gaussian sensor noise (zero for exact readings).
///
/// `offset` came after the contract: it is optional (`noise: (u: 0.001, theta: 0.002)` means
/// exact offsets) and left out of written scenes when zero.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Noise {
    /// On every tactile reading `u_k`, `u_bar_k`, in arc length.
    pub u: f64,
    /// On every finger rotation `theta_k`, `theta_bar_k` with `k >= 1`, in radians.
    pub theta: f64,
    /// On each coordinate of every measured finger offset (finger 2's frame origin in finger
    /// 1's frame, from the hand's joint encoders), in length; optional, default 0.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub offset: f64,
}

impl Noise {
    /// Noise of standard deviation `u` on the readings and `theta` on the rotations, exact
    /// offsets; code that builds noise should use this rather than a struct literal, so that
    /// an optional field added later does not break it.
    pub const fn new(u: f64, theta: f64) -> Noise {
        Noise {
            u,
            theta,
            offset: 0.0,
        }
    }
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

impl Sensing {
    /// The number of sampling intervals, `n = round(duration / interval)` (halves away from
    /// zero); samples are `k = 0 ..= n`.
    pub fn intervals(&self) -> f64 {
        (self.duration / self.interval).round()
    }

    /// The sample times `t_k = k * interval`, `k = 0 ..= n` (empty when the sensing block is
    /// invalid; [`Scene::validate`] reports why).
    pub fn sample_times(&self) -> Vec<f64> {
        let n = self.intervals();
        if !(n.is_finite() && (0.0..=MAX_INTERVALS).contains(&n)) {
            return Vec::new();
        }
        // `n` is a checked small non-negative integer, so the cast is exact.
        let n = n as usize;
        (0..=n).map(|k| k as f64 * self.interval).collect()
    }
}

/// More samples than this is surely a typo, not a sensing plan: a million samples already make
/// measurement and truth files of a few hundred megabytes (see `docs/errors.md`).
const MAX_INTERVALS: f64 = 1_000_000.0;

impl Scene {
    /// A scene from the fields the contract requires; every optional field (those added after
    /// the contract) takes its default. Code that builds scenes should use this rather than a
    /// struct literal, so that adding an optional field does not break it.
    pub fn new(
        name: impl Into<String>,
        object: ShapeSpec,
        fingers: (ShapeSpec, ShapeSpec),
        initial: Initial,
        motion: Motion,
        sensing: Sensing,
    ) -> Scene {
        Scene {
            name: name.into(),
            object,
            fingers,
            initial,
            motion,
            sensing,
            grasp: GraspSettings::default(),
        }
    }

    /// Parses a scene from RON text without checking its values; `origin` names the text in
    /// messages (usually the file's path).
    ///
    /// Use this where the scene's motion and sensing are not used (`localize` needs only the
    /// shapes); otherwise use [`Scene::from_ron_str`].
    pub fn parse_ron_str(text: &str, origin: &str) -> Result<Scene, SimError> {
        ron::from_str(text).map_err(|e| SimError::from_ron(origin, e))
    }

    /// Parses a scene from RON text and validates it ([`Scene::validate`]); `origin` names the
    /// text in messages.
    pub fn from_ron_str(text: &str, origin: &str) -> Result<Scene, SimError> {
        let scene = Scene::parse_ron_str(text, origin)?;
        scene.validate(origin)?;
        Ok(scene)
    }

    /// Reads, parses and validates a scene file.
    pub fn load(path: impl AsRef<Path>) -> Result<Scene, SimError> {
        let path = path.as_ref();
        let text = crate::read::read_text(path)?;
        Scene::from_ron_str(&text, &path.display().to_string())
    }

    /// Reads and parses a scene file without validating its values (see
    /// [`Scene::parse_ron_str`]).
    pub fn load_unvalidated(path: impl AsRef<Path>) -> Result<Scene, SimError> {
        let path = path.as_ref();
        let text = crate::read::read_text(path)?;
        Scene::parse_ron_str(&text, &path.display().to_string())
    }

    /// Checks every value: the shapes build, the sensing block gives at least two intervals,
    /// noise levels are finite and non-negative, the initial values are finite and the
    /// profiles are valid. Each error names `origin` and the field.
    pub fn validate(&self, origin: &str) -> Result<(), SimError> {
        self.hand(origin).map(drop)
    }

    /// Validates the scene (as [`Scene::validate`]) and builds its shapes.
    pub fn hand(&self, origin: &str) -> Result<Hand, SimError> {
        let invalid = |field: &str, reason: String| SimError::InvalidScene {
            origin: origin.to_string(),
            field: field.to_string(),
            reason,
        };
        let shape = |field: &'static str, spec: &ShapeSpec| {
            spec.build().map_err(|error| SimError::Shape {
                origin: origin.to_string(),
                field,
                error,
            })
        };
        let object = shape("object", &self.object)?;
        let finger = shape("fingers.0", &self.fingers.0)?;
        let finger_bar = shape("fingers.1", &self.fingers.1)?;

        let initial = &self.initial;
        for (field, value) in [
            ("initial.s", initial.s),
            ("initial.s_bar", initial.s_bar),
            ("initial.u", initial.u),
            ("initial.u_bar", initial.u_bar),
            ("initial.theta_object", initial.theta_object),
        ] {
            if !value.is_finite() {
                return Err(invalid(field, format!("must be finite, got {value}")));
            }
        }

        self.motion.validate().map_err(|error| SimError::Motion {
            origin: origin.to_string(),
            error,
        })?;

        let sensing = &self.sensing;
        for (field, value) in [
            ("sensing.duration", sensing.duration),
            ("sensing.interval", sensing.interval),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(invalid(
                    field,
                    format!("must be a finite positive number of seconds, got {value}"),
                ));
            }
        }
        let n = sensing.intervals();
        // `n` is not NaN: duration and interval are finite and positive here.
        if n < 2.0 {
            return Err(invalid(
                "sensing",
                format!(
                    "duration / interval = {} / {} rounds to {n} intervals; at least 2 are needed \
                     (two unknowns need at least two equations)",
                    sensing.duration, sensing.interval
                ),
            ));
        }
        if n > MAX_INTERVALS {
            return Err(invalid(
                "sensing",
                format!(
                    "duration / interval = {} / {} gives {n:e} intervals; at most {MAX_INTERVALS:e} are supported",
                    sensing.duration, sensing.interval
                ),
            ));
        }
        for (field, value) in [
            ("sensing.noise.u", sensing.noise.u),
            ("sensing.noise.theta", sensing.noise.theta),
            ("sensing.noise.offset", sensing.noise.offset),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(invalid(
                    field,
                    format!("a standard deviation must be finite and non-negative, got {value}"),
                ));
            }
        }
        self.grasp.validate(origin)?;
        Ok(Hand {
            object,
            finger,
            finger_bar,
        })
    }

    /// The scene as RON text in the contract's layout (`Scene(...)`, one field per line),
    /// ending with a newline.
    pub fn to_ron_string(&self) -> Result<String, SimError> {
        ronfmt::named_pretty("Scene", self, 1, "scene")
    }
}
