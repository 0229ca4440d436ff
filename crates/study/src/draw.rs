//! The draw of one trial's random scene: a seeded object, two fingers, starting contacts,
//! rates and a noise level.

use crate::config::{NoiseSource, StudyConfig};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rollgrasp_geometry::{Curve, Shape, ShapeSpec, wrap};
use rollgrasp_kinematics::{Initial, Motion, Profile};
use rollgrasp_sim::{Noise, Scene, Sensing};
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

/// The seed of trial `index` of a study seeded `seed`: a SplitMix64 mix of both, so that
/// neighbouring trials and neighbouring studies get unrelated streams.
pub fn trial_seed(seed: u64, index: u64) -> u64 {
    fn mix(mut z: u64) -> u64 {
        z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    mix(mix(seed) ^ index)
}

/// The kind of object a trial drew; in rows, `ellipse`, `spline`, or `scene` for the one
/// scene of a study of a given scene ([`StudyConfig::scene`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ObjectKind {
    /// An ellipse (2-fold symmetric: four equally good answers).
    Ellipse,
    /// A star-shaped closed spline.
    Spline,
    /// The given scene's object (a study of one scene).
    Scene,
}

impl ObjectKind {
    /// The name in rows and tables.
    pub fn as_str(self) -> &'static str {
        match self {
            ObjectKind::Ellipse => "ellipse",
            ObjectKind::Spline => "spline",
            ObjectKind::Scene => "scene",
        }
    }
}

/// One trial's scene, as drawn.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialScene {
    /// The trial's index.
    pub index: u64,
    /// Its seed ([`trial_seed`]); also the scene's sensing seed.
    pub seed: u64,
    /// What kind of object it drew.
    pub object: ObjectKind,
    /// The noise level `sigma` of its noisy readings: the level it drew, or for a given scene
    /// with its own noise model the largest of that model's standard deviations.
    pub noise: f64,
    /// The scene, with the noise level in `sensing.noise`.
    pub scene: Scene,
    /// The shapes the draw built from the scene's descriptions (object, finger, second
    /// finger), for [`Scene::build_with_shapes`]; `None` where it built none or the build
    /// failed.
    pub shapes: [Option<Shape>; 3],
}

/// The least and most a contact travels along the object over the sensing phase, as fractions
/// of the perimeter. Both contacts travel the same way round, so the gap between them changes
/// by at most the width of `TRAVEL`: with starting contacts at least `MIN_APART` apart the
/// fingers stay 0.15 L apart, more than two fingers of at most `FINGER.end` times the object's
/// mean radius need (contacts travelling either way, with fingers as large as the object, make
/// about a third of the scenes collide). The least travel gives the readings enough rolling to
/// tell the contacts apart.
const TRAVEL: std::ops::Range<f64> = 0.1..0.35;
/// Starting contacts are `MIN_APART..1 - MIN_APART` of the perimeter apart (roughly opposite).
const MIN_APART: f64 = 0.4;
/// A finger's mean radius as a fraction of the object's mean radius `L / 2 pi`.
const FINGER: std::ops::Range<f64> = 0.15..0.45;

/// Draws trial `index` of the study (see the [crate documentation](crate)), from its own
/// generator seeded by [`trial_seed`]. The shapes are built here to know their perimeters
/// (sizes and rates are relative to them); a shape that cannot be built gives a scene that
/// [`Scene::build`] refuses, and the study counts it as rejected.
///
/// A study of a given scene ([`StudyConfig::scene`]) returns that scene with the trial's seed
/// as its sensing seed; when the scene's sensors are exact, the trial draws a noise level
/// (readings, rotations and offsets alike) as a random scene does.
pub fn trial_scene(config: &StudyConfig, index: u64) -> TrialScene {
    let seed = trial_seed(config.seed, index);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let rng = &mut rng;
    if let Some(given) = &config.scene {
        let mut scene = given.clone();
        scene.sensing.seed = seed;
        let noise = match config.noise_source() {
            NoiseSource::Scene => {
                let n = &scene.sensing.noise;
                n.u.max(n.theta).max(n.offset.unwrap_or(0.0))
            }
            NoiseSource::Levels => {
                let level = config.noise_levels[rng.random_range(0..config.noise_levels.len())];
                scene.sensing.noise = Noise::new(level, level).with_offsets(level);
                level
            }
        };
        return TrialScene {
            index,
            seed,
            object: ObjectKind::Scene,
            noise,
            scene,
            shapes: [None, None, None],
        };
    }
    let (kind, object) = if rng.random_bool(0.4) {
        let a = rng.random_range(1.0..2.5);
        let b = a * rng.random_range(0.35..0.8);
        (ObjectKind::Ellipse, ShapeSpec::Ellipse { a, b })
    } else {
        (ObjectKind::Spline, random_star(rng))
    };
    let object_shape = object.build().ok();
    // Sizes relative to the object: fingers of an absolute size can be as large as a small
    // object, and then collide with each other.
    let radius = object_shape.as_ref().map_or(1.0, |o| o.perimeter() / TAU);
    let fingers = [(); 2].map(|()| random_finger(rng, radius));
    let finger_shapes = fingers.clone().map(|f| f.build().ok());
    let l = object_shape.as_ref().map_or(1.0, Shape::perimeter);
    let omega_object: f64 = rng.random_range(-1.0..1.0);
    // Each finger's rate relative to the object sets how far its contact travels: a contact
    // rolls at `s' = (omega_object - omega) / (k_object + k_finger)`, which with mean
    // curvatures `2 pi / L` and `2 pi / L_finger` moves it `travel L` in the sensing phase.
    let duration = 3.0;
    let direction = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
    let relative = finger_shapes.clone().map(|f| {
        let lf = f.as_ref().map_or(1.0, Shape::perimeter);
        let travel = rng.random_range(TRAVEL);
        direction * travel * TAU * (1.0 + l / lf) / duration
    });
    let s_frac: f64 = rng.random();
    let apart: f64 = rng.random_range(MIN_APART..1.0 - MIN_APART);
    let (u_frac, u_bar_frac): (f64, f64) = (rng.random(), rng.random());
    let intervals = rng.random_range(9..=24u32);
    let noise = config.noise_levels[rng.random_range(0..config.noise_levels.len())];
    let finger_perimeter = |i: usize| finger_shapes[i].as_ref().map_or(1.0, Shape::perimeter);
    let [finger, finger_bar] = fingers;
    let perimeters = [finger_perimeter(0), finger_perimeter(1)];
    let [finger_shape, finger_bar_shape] = finger_shapes;
    let scene = Scene::new(
        format!("study trial {index}"),
        object,
        (finger, finger_bar),
        Initial {
            s: s_frac * l,
            s_bar: wrap((s_frac + apart) * l, l),
            u: u_frac * perimeters[0],
            u_bar: u_bar_frac * perimeters[1],
            theta_object: 0.0,
        },
        Motion::Prescribed {
            omega: Profile::Constant(omega_object - relative[0]),
            omega_bar: Profile::Constant(omega_object - relative[1]),
            omega_object: Profile::Constant(omega_object),
        },
        Sensing {
            duration,
            interval: duration / f64::from(intervals),
            // One sigma for everything the hand measures: readings, rotations, offsets.
            noise: Noise::new(noise, noise).with_offsets(noise),
            seed,
        },
    );
    TrialScene {
        index,
        seed,
        object: kind,
        noise,
        scene,
        shapes: [object_shape, finger_shape, finger_bar_shape],
    }
}

/// A star-shaped spline: 7 to 14 points at equal angles, radius `r (1 + a few random
/// harmonics)` with a little jitter, so that no spline is symmetric by accident. The harmonics
/// make it mildly concave in places.
fn random_star(rng: &mut ChaCha8Rng) -> ShapeSpec {
    let n = rng.random_range(7..=14);
    let r = rng.random_range(0.8..2.0);
    let harmonics: Vec<(f64, f64, f64)> = (0..3)
        .map(|_| {
            (
                rng.random_range(2.0..5.0f64).floor(),
                rng.random_range(0.0..0.12),
                rng.random_range(0.0..TAU),
            )
        })
        .collect();
    let theta0: f64 = rng.random_range(0.0..TAU);
    let points = (0..n)
        .map(|i| {
            let th = theta0 + TAU * f64::from(i) / f64::from(n);
            let mut rad = 1.0;
            for &(f, a, p) in &harmonics {
                rad += a * (f * th + p).sin();
            }
            rad *= 1.0 + rng.random_range(-0.06..0.06);
            (r * rad * th.cos(), r * rad * th.sin())
        })
        .collect();
    ShapeSpec::ClosedSpline { points }
}

/// A finger whose mean radius is `FINGER` times `object_radius`: a disk, or
/// (one in five) an ellipse.
fn random_finger(rng: &mut ChaCha8Rng, object_radius: f64) -> ShapeSpec {
    let r = object_radius * rng.random_range(FINGER);
    if rng.random_bool(0.2) {
        // Semi-axes around r (their geometric mean is r).
        let ratio: f64 = rng.random_range(0.6..0.95);
        ShapeSpec::Ellipse {
            a: r / ratio.sqrt(),
            b: r * ratio.sqrt(),
        }
    } else {
        ShapeSpec::Disk { radius: r }
    }
}
