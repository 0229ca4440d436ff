//! A scene whose values are checked and whose shapes are built.

use super::{GraspSettings, MAX_INTERVALS, Noise, Scene, Sensing};
use crate::error::SimError;
use rollgrasp_geometry::{Curve, Hand, Shape, ShapeSpec, Short};
use rollgrasp_kinematics::{Initial, Motion};
use std::path::Path;

/// A checked scene: every value of the [`Scene`] is known to be usable, its three shapes are
/// built (the [`Hand`]) and its sample times are known. The only way to get one is
/// [`Scene::build`] (or [`Experiment::load`]), so code that takes an `Experiment` never
/// checks a scene again.
///
/// It also holds the scene's origin (its file's path, or a name), which every later error
/// names.
#[derive(Debug, Clone)]
pub struct Experiment {
    scene: Scene,
    origin: String,
    hand: Hand,
    times: Vec<f64>,
}

/// The perimeters of a scene's shapes that the simulation and the grasp planner support,
/// in any unit of length: their tolerances are absolute below and above it (the geometry and
/// the localization alone take far larger and smaller shapes).
pub const SCENE_PERIMETERS: std::ops::RangeInclusive<f64> = 1e-3..=1e6;

impl Experiment {
    /// Reads, parses and builds a scene file ([`Scene::load`], then [`Scene::build`] with the
    /// file's path as the origin).
    pub fn load(path: impl AsRef<Path>) -> Result<Experiment, SimError> {
        let path = path.as_ref();
        Scene::load(path)?.build(&path.display().to_string())
    }

    /// The checks of [`Scene::build`]: every shape's perimeter within [`SCENE_PERIMETERS`]
    /// among them.
    ///
    /// A shape of `built` whose description ([`Shape::spec`]) is the scene's is used as it is
    /// instead of being built again.
    pub(super) fn new(
        scene: Scene,
        origin: &str,
        built: [Option<Shape>; 3],
    ) -> Result<Experiment, SimError> {
        let invalid = |field: &str, reason: String| SimError::InvalidScene {
            origin: origin.to_string(),
            field: field.to_string(),
            reason,
        };
        let shape = |field: &'static str, spec: &ShapeSpec, built: Option<Shape>| match built {
            Some(shape) if shape.spec() == *spec => Ok(shape),
            _ => spec.build().map_err(|error| SimError::Shape {
                origin: origin.to_string(),
                field,
                error,
            }),
        };
        let [object, finger, finger_bar] = built;
        let hand = Hand {
            object: shape("object", &scene.object, object)?,
            finger: shape("fingers.0", &scene.fingers.0, finger)?,
            finger_bar: shape("fingers.1", &scene.fingers.1, finger_bar)?,
        };
        for (field, s) in [
            ("object", &hand.object),
            ("fingers.0", &hand.finger),
            ("fingers.1", &hand.finger_bar),
        ] {
            let l = s.perimeter();
            if !SCENE_PERIMETERS.contains(&l) {
                return Err(invalid(
                    field,
                    format!(
                        "the perimeter is {l:.3e}; the motion and the grasp planner support \
                         perimeters from 1e-3 to 1e6 (in any unit of length: rescale the scene)"
                    ),
                ));
            }
        }

        let initial = &scene.initial;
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

        scene.motion.validate().map_err(|error| SimError::Motion {
            origin: origin.to_string(),
            error,
        })?;

        let sensing = &scene.sensing;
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
            ("sensing.noise.offset", sensing.noise.offset.unwrap_or(0.0)),
        ] {
            // The localizer weights its equations by these levels, so a scene holds only the
            // levels it can compute with.
            if !(value == 0.0 || rollgrasp_estimation::NOISE_LEVELS.contains(&value)) {
                return Err(invalid(
                    field,
                    format!(
                        "a standard deviation {}, got {}",
                        rollgrasp_estimation::NOISE_LEVELS_ALLOWED,
                        Short(value)
                    ),
                ));
            }
        }
        scene.grasp.check(origin)?;
        let times = sensing.sample_times();
        Ok(Experiment {
            scene,
            origin: origin.to_string(),
            hand,
            times,
        })
    }

    /// The scene as it was written.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The scene's name.
    pub fn name(&self) -> &str {
        &self.scene.name
    }

    /// What errors name: the scene file's path, or the name given to [`Scene::build`].
    pub fn origin(&self) -> &str {
        &self.origin
    }

    /// The object and the two fingers, built.
    pub fn hand(&self) -> &Hand {
        &self.hand
    }

    /// The object's perimeter `L`.
    pub fn perimeter(&self) -> f64 {
        self.hand.object.perimeter()
    }

    /// The perimeters of finger 1 and finger 2.
    pub fn finger_perimeters(&self) -> (f64, f64) {
        (
            self.hand.finger.perimeter(),
            self.hand.finger_bar.perimeter(),
        )
    }

    /// The contacts (and the object's orientation) at `t = 0`.
    pub fn initial(&self) -> &Initial {
        &self.scene.initial
    }

    /// How the fingers and the object turn.
    pub fn motion(&self) -> &Motion {
        &self.scene.motion
    }

    /// The sensing plan.
    pub fn sensing(&self) -> &Sensing {
        &self.scene.sensing
    }

    /// The sensor noise.
    pub fn noise(&self) -> &Noise {
        &self.scene.sensing.noise
    }

    /// The seed of the sensor noise (and of every other draw of a run on this scene).
    pub fn seed(&self) -> u64 {
        self.scene.sensing.seed
    }

    /// The sample times `t_k = k * interval`, `k = 0 ..= n`: at least three, in increasing
    /// order.
    pub fn sample_times(&self) -> &[f64] {
        &self.times
    }

    /// How the whole procedure localizes, plans, controls and checks the grasp.
    pub fn grasp(&self) -> &GraspSettings {
        &self.scene.grasp
    }
}
