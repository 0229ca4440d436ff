//! The scene file: shapes, starting contacts, motion, sensing and the grasp settings; and the
//! checked [`Experiment`] that a scene builds into.

mod experiment;
mod grasp;

pub use experiment::{Experiment, SCENE_PERIMETERS};
pub use grasp::GraspSettings;

use crate::error::SimError;
use crate::ronfmt;
use rollgrasp_estimation::{LocalizeOptions, NoiseModel, Strategy};
use rollgrasp_geometry::{FIGURE6_POINTS, Shape, ShapeSpec};
use rollgrasp_kinematics::{Initial, Motion, Profile};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use std::path::Path;

/// Everything a simulation needs, as written in a scene file: parsed, not yet checked.
/// [`Scene::build`] checks every value once and gives the [`Experiment`] that the
/// simulation, the whole procedure and the study run.
///
/// The RON file:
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
/// Unknown and missing fields are errors. A few fields are optional: `initial.theta_object`
/// (default 0), `sensing.noise.offset` ([`Noise::offset`], absent: no offsets measured) and the `grasp` block
/// ([`GraspSettings`]); written scenes leave them out when they hold their defaults, so a
/// scene reads back and writes out byte for byte.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[non_exhaustive]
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
/// `offset` is optional and says whether the hand measures the finger offsets at all: absent
/// (`noise: (u: 0.001, theta: 0.002)`), the samples carry no offsets, as in the paper; present
/// (`offset: 0.002`, or `offset: 0.0` for exact ones), every sample carries one with that
/// noise.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Noise {
    /// On every tactile reading `u_k`, `u_bar_k`, in arc length.
    pub u: f64,
    /// On every finger rotation `theta_k`, `theta_bar_k` with `k >= 1`, in radians.
    pub theta: f64,
    /// When present, the hand measures the finger offset (finger 2's frame origin in finger
    /// 1's frame, from its joint encoders) at every sample, with this standard deviation on
    /// each coordinate, in length; absent, it measures none (the paper's setting).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub offset: Option<f64>,
}

impl Noise {
    /// Noise of standard deviation `u` on the readings and `theta` on the rotations, and no
    /// offset sensor; code that builds noise should use this rather than a struct literal, so
    /// that an optional field added later does not break it.
    pub const fn new(u: f64, theta: f64) -> Noise {
        Noise {
            u,
            theta,
            offset: None,
        }
    }

    /// This noise, with the finger offsets measured at standard deviation `sigma`.
    #[must_use]
    pub const fn with_offsets(mut self, sigma: f64) -> Noise {
        self.offset = Some(sigma);
        self
    }

    /// Whether the hand measures the finger offsets.
    pub const fn measures_offsets(&self) -> bool {
        self.offset.is_some()
    }

    /// The localization options for data read with this noise: `strategy` with the readings'
    /// and rotations' standard deviations as the noise model, and, when it is fused, the
    /// offsets' standard deviation as its offset noise.
    pub(crate) fn localize_options(&self, strategy: Strategy) -> LocalizeOptions {
        let strategy = match strategy {
            Strategy::Fused(fused) => {
                Strategy::Fused(fused.with_offset_noise(self.offset.unwrap_or(0.0)))
            }
            other => other,
        };
        LocalizeOptions::new(strategy).with_noise(NoiseModel::new(self.u, self.theta))
    }
}

/// More samples than this is surely a typo, not a sensing plan: a million samples already make
/// measurement and truth files of a few hundred megabytes (see `docs/errors.md`).
pub(crate) const MAX_INTERVALS: f64 = 1_000_000.0;

impl Sensing {
    /// The number of sampling intervals, `n = round(duration / interval)` (halves away from
    /// zero); samples are `k = 0 ..= n`.
    pub fn intervals(&self) -> f64 {
        (self.duration / self.interval).round()
    }

    /// The sample times `t_k = k * interval`, `k = 0 ..= n` (empty when the sensing block is
    /// invalid; [`Scene::build`] reports why).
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

impl Scene {
    /// A scene from its required fields; every optional field takes its default. Code that
    /// builds scenes uses this (the type is `#[non_exhaustive]`), so that adding an optional
    /// field does not break it.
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

    /// The paper's Figure 6 scene (section 5), the scene of `rollgrasp demo` and of the
    /// `figure6` fixture: the 12-point spline object
    /// ([`FIGURE6_POINTS`](rollgrasp_geometry::FIGURE6_POINTS)), two disk fingers of radius
    /// 0.4 starting at `s = 2.44`, `s_bar = 6.41`, the fingers turning at `pi/4` and
    /// `3 pi/2` rad/s and the object at `-0.4` rad/s, sampled every 1/6 s for 3 s, exact
    /// sensors, seed 1.
    pub fn figure6() -> Scene {
        Scene::new(
            "figure6",
            ShapeSpec::ClosedSpline {
                points: FIGURE6_POINTS.to_vec(),
            },
            (
                ShapeSpec::Disk { radius: 0.4 },
                ShapeSpec::Disk { radius: 0.4 },
            ),
            Initial {
                s: 2.44,
                s_bar: 6.41,
                u: 0.0,
                u_bar: 0.0,
                theta_object: 0.0,
            },
            Motion::Prescribed {
                omega: Profile::Constant(PI / 4.0),
                omega_bar: Profile::Constant(3.0 * PI / 2.0),
                omega_object: Profile::Constant(-0.4),
            },
            Sensing {
                duration: 3.0,
                interval: 1.0 / 6.0,
                noise: Noise::new(0.0, 0.0),
                seed: 1,
            },
        )
    }

    /// Parses a scene from RON text; `origin` names the text in messages (usually the file's
    /// path). Only the syntax and the types are checked here ([`Scene::build`] checks the
    /// values), so a command that needs only the shapes can read any scene.
    pub fn parse(text: &str, origin: &str) -> Result<Scene, SimError> {
        ronfmt::from_str(text).map_err(|e| SimError::from_ron(origin, e))
    }

    /// Reads and parses a scene file (as [`Scene::parse`], naming the file in messages).
    pub fn load(path: impl AsRef<Path>) -> Result<Scene, SimError> {
        let path = path.as_ref();
        let text = crate::read::read_text(path)?;
        Scene::parse(&text, &path.display().to_string())
    }

    /// Checks every value once and builds the shapes: the [`Experiment`] that the rest of the
    /// library runs. The checks: the shapes build, the initial values are finite, the motion's
    /// profiles are valid, the sensing block gives 2 to 1,000,000 intervals, noise levels are
    /// finite and non-negative, and the grasp settings are in range. Each error names `origin`
    /// and the field (`sensing.interval`, `fingers.1`, `motion.omega_bar.Steps[1].duration`).
    pub fn build(self, origin: &str) -> Result<Experiment, SimError> {
        Experiment::new(self, origin, [None, None, None])
    }

    /// [`Scene::build`], using the shapes of `built` (object, finger, second finger) that were
    /// already built from this scene's descriptions: a shape whose [`Shape::spec`] is the
    /// scene's is taken as it is, any other is built. The checks are those of
    /// [`Scene::build`]; only the work of building a shape twice is saved.
    pub fn build_with_shapes(
        self,
        origin: &str,
        built: [Option<Shape>; 3],
    ) -> Result<Experiment, SimError> {
        Experiment::new(self, origin, built)
    }

    /// The scene as RON text in the file's layout (`Scene(...)`, one field per line), ending
    /// with a newline.
    pub fn to_ron_string(&self) -> Result<String, SimError> {
        ronfmt::named_pretty("Scene", self, 1, "scene")
    }
}
