//! A test-only generator of tactile data, independent of the simulator crate: under the
//! `Prescribed` motion model with constant angular velocities, equation (10) for each finger
//! reads `h(u) = Phi_alpha(u0, u) - Phi_beta(s0, s0 - (u - u0)) = (omega_object - omega) t`, and
//! `h` is strictly monotone while the contact is valid (`k_alpha + k_beta > 0`), so each reading
//! is found by marching and bisection, checking the contact condition densely along the way.
//! The crate's unit tests include this file too (with `#[path]`), so that both kinds of test
//! draw the same scenes.
#![allow(dead_code)]

use std::f64::consts::{PI, TAU};

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rollgrasp_estimation::{GridOptions, LocalizeOptions, Sample, Strategy};
use rollgrasp_geometry::{Curve, Hand, Shape, ShapeSpec, periodic_distance, wrap};
use rollgrasp_test_support::hands;
pub use rollgrasp_test_support::random::{normal, rng};

/// One scene: the hand, true contacts, and the motion.
#[derive(Debug, Clone)]
pub struct Scene {
    pub hand: Hand,
    pub s0: f64,
    pub s0_bar: f64,
    pub u0: f64,
    pub u0_bar: f64,
    pub omega: f64,
    pub omega_bar: f64,
    pub omega_object: f64,
    pub interval: f64,
    pub count: usize,
    /// Rotational symmetry order of the object (2 for an ellipse, 1 for a generic spline).
    pub symmetry: usize,
    pub description: String,
}

/// [`Strategy::Global`] with its default settings, what most tests localize with.
pub fn global() -> LocalizeOptions {
    LocalizeOptions::new(Strategy::Global(GridOptions::default()))
}

/// The Figure 6 scene of the paper (section 5).
pub fn figure6() -> Scene {
    let (s0, s0_bar) = hands::FIGURE6_START;
    Scene {
        hand: hands::figure6(),
        s0,
        s0_bar,
        u0: 0.0,
        u0_bar: 0.0,
        omega: PI / 4.0,
        omega_bar: 1.5 * PI,
        omega_object: -0.4,
        interval: 1.0 / 6.0,
        count: 19,
        symmetry: 1,
        description: "figure 6".into(),
    }
}

/// Finds the reading at which `h(u) = target`, marching from `u_prev` in steps no longer than
/// `step` and checking `k_alpha + k_beta >= margin` at every step. `None` if the contact
/// condition fails on the way.
fn advance(
    alpha: &Shape,
    beta: &Shape,
    (u0, s0): (f64, f64),
    u_prev: f64,
    target: f64,
    (step, margin): (f64, f64),
) -> Option<f64> {
    let h = |u: f64| alpha.total_curvature(u0, u) - beta.total_curvature(s0, s0 - (u - u0));
    let valid = |u: f64| alpha.curvature(u) + beta.curvature(s0 - (u - u0)) >= margin;
    let h_prev = h(u_prev);
    if h_prev == target {
        return Some(u_prev);
    }
    let dir = if target > h_prev { 1.0 } else { -1.0 };
    let mut a = u_prev;
    let mut b;
    let mut guard = 0;
    loop {
        b = a + dir * step;
        if !valid(b) {
            return None;
        }
        if (h(b) - target) * dir >= 0.0 {
            break;
        }
        a = b;
        guard += 1;
        if guard > 100_000 {
            return None;
        }
    }
    // h is monotone on [a, b] (the condition held at every step): bisect.
    let (mut lo, mut hi) = (a, b);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid == lo || mid == hi {
            break;
        }
        if (h(mid) - target) * dir >= 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Some(0.5 * (lo + hi))
}

/// The unwrapped readings of one finger at every sample, or `None` for an invalid scene.
fn readings(
    alpha: &Shape,
    beta: &Shape,
    u0: f64,
    s0: f64,
    rate: f64,
    interval: f64,
    count: usize,
) -> Option<Vec<f64>> {
    let lf = alpha.perimeter();
    let (klo, khi) = beta.curvature_range();
    let (alo, ahi) = alpha.curvature_range();
    let scale = (khi.abs().max(klo.abs())).max(ahi.abs().max(alo.abs()));
    // March finely enough that neither curvature changes much within a step.
    let step = (0.02 / scale).min(0.01 * beta.perimeter()).min(0.01 * lf);
    let mut out = vec![u0];
    for k in 1..count {
        let t = k as f64 * interval;
        let prev = *out.last()?;
        let u = advance(alpha, beta, (u0, s0), prev, rate * t, (step, 0.05 * scale))?;
        // A sensor could not unwrap a step of half the finger or more.
        if (u - prev).abs() >= 0.45 * lf {
            return None;
        }
        out.push(u);
    }
    Some(out)
}

/// The noise-free samples of a scene (readings wrapped into `[0, L_finger)`), or `None` when
/// the scene breaks the contact condition or rolls too fast to unwrap.
pub fn samples(scene: &Scene) -> Option<Vec<Sample>> {
    let u = readings(
        &scene.hand.finger,
        &scene.hand.object,
        scene.u0,
        scene.s0,
        scene.omega_object - scene.omega,
        scene.interval,
        scene.count,
    )?;
    let u_bar = readings(
        &scene.hand.finger_bar,
        &scene.hand.object,
        scene.u0_bar,
        scene.s0_bar,
        scene.omega_object - scene.omega_bar,
        scene.interval,
        scene.count,
    )?;
    let lf = scene.hand.finger.perimeter();
    let lfb = scene.hand.finger_bar.perimeter();
    Some(
        (0..scene.count)
            .map(|k| {
                let t = k as f64 * scene.interval;
                Sample {
                    t,
                    u: wrap(u[k], lf),
                    u_bar: wrap(u_bar[k], lfb),
                    theta: scene.omega * t,
                    theta_bar: scene.omega_bar * t,
                    offset: None,
                }
            })
            .collect(),
    )
}

/// The samples with Gaussian noise as a sensor adds it: `noise_u` on every
/// reading (then wrapped), `noise_theta` on every rotation after the first sample.
pub fn noisy(
    clean: &[Sample],
    scene: &Scene,
    noise_u: f64,
    noise_theta: f64,
    rng: &mut ChaCha8Rng,
) -> Vec<Sample> {
    let lf = scene.hand.finger.perimeter();
    let lfb = scene.hand.finger_bar.perimeter();
    clean
        .iter()
        .enumerate()
        .map(|(k, s)| {
            let mut s = *s;
            s.u = wrap(s.u + noise_u * normal(rng), lf);
            s.u_bar = wrap(s.u_bar + noise_u * normal(rng), lfb);
            if k > 0 {
                s.theta += noise_theta * normal(rng);
                s.theta_bar += noise_theta * normal(rng);
            }
            s
        })
        .collect()
}

/// The truth and its symmetric equivalents: each contact may move by `L / symmetry`.
pub fn equivalents(scene: &Scene) -> Vec<(f64, f64)> {
    let l = scene.hand.object.perimeter();
    let k = scene.symmetry;
    let mut out = Vec::new();
    for a in 0..k {
        for b in 0..k {
            out.push((
                wrap(scene.s0 + a as f64 * l / k as f64, l),
                wrap(scene.s0_bar + b as f64 * l / k as f64, l),
            ));
        }
    }
    out
}

/// The truth's images under the object's rotations, both contacts turned together: always
/// physically possible when the truth is (the whole hand turned with the object).
pub fn joint_equivalents(scene: &Scene) -> Vec<(f64, f64)> {
    let l = scene.hand.object.perimeter();
    let k = scene.symmetry;
    (0..k)
        .map(|a| {
            let shift = a as f64 * l / k as f64;
            (wrap(scene.s0 + shift, l), wrap(scene.s0_bar + shift, l))
        })
        .collect()
}

/// The larger of the two periodic distances between placements.
pub fn placement_error(a: (f64, f64), b: (f64, f64), l: f64) -> f64 {
    periodic_distance(a.0, b.0, l).max(periodic_distance(a.1, b.1, l))
}

/// Error to the nearest symmetric equivalent of the truth.
pub fn error_to_truth(scene: &Scene, s0: f64, s0_bar: f64) -> f64 {
    let l = scene.hand.object.perimeter();
    equivalents(scene)
        .into_iter()
        .map(|e| placement_error(e, (s0, s0_bar), l))
        .fold(f64::INFINITY, f64::min)
}

/// A random star-shaped spline: `n` points at equally spaced angles, radius
/// `r (1 + sum of a few random harmonics)`, counter-clockwise.
fn random_star(rng: &mut ChaCha8Rng) -> Option<Shape> {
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
    let points: Vec<(f64, f64)> = (0..n)
        .map(|i| {
            let th = theta0 + TAU * i as f64 / n as f64;
            let mut rad = 1.0;
            for &(f, a, p) in &harmonics {
                rad += a * (f * th + p).sin();
            }
            // A little jitter so that no spline is symmetric by accident.
            rad *= 1.0 + rng.random_range(-0.06..0.06);
            (r * rad * th.cos(), r * rad * th.sin())
        })
        .collect();
    ShapeSpec::ClosedSpline { points }.build().ok()
}

fn random_finger(rng: &mut ChaCha8Rng) -> Shape {
    if rng.random_bool(0.2) {
        let a = rng.random_range(0.3..0.7);
        let b = a * rng.random_range(0.6..0.95);
        ShapeSpec::Ellipse { a, b }.build().expect("ellipse finger")
    } else {
        let radius = rng.random_range(0.2..0.8);
        ShapeSpec::Disk { radius }.build().expect("disk finger")
    }
}

/// A random valid scene: a random ellipse or star-shaped spline, random fingers (mostly
/// disks, some ellipses), velocities and starting contacts. Invalid draws, and draws whose
/// fingers overlap each other or the object at the truth, are redrawn.
pub fn random_scene(rng: &mut ChaCha8Rng, index: usize) -> (Scene, Vec<Sample>) {
    loop {
        let ellipse = rng.random_bool(0.4);
        let object = if ellipse {
            let a = rng.random_range(1.0..2.5);
            let b = a * rng.random_range(0.35..0.8);
            ShapeSpec::Ellipse { a, b }.build().expect("ellipse object")
        } else {
            match random_star(rng) {
                Some(s) => s,
                None => continue,
            }
        };
        let l = object.perimeter();
        let finger = random_finger(rng);
        let finger_bar = random_finger(rng);
        let omega_object = rng.random_range(-1.0..1.0);
        let mut relative = || {
            let mag = rng.random_range(0.6..3.0);
            if rng.random_bool(0.5) { mag } else { -mag }
        };
        let (r1, r2) = (relative(), relative());
        let count = rng.random_range(10..=25);
        let scene = Scene {
            s0: rng.random_range(0.0..l),
            s0_bar: rng.random_range(0.0..l),
            u0: rng.random_range(0.0..finger.perimeter()),
            u0_bar: rng.random_range(0.0..finger_bar.perimeter()),
            omega: omega_object - r1,
            omega_bar: omega_object - r2,
            omega_object,
            interval: 3.0 / (count - 1) as f64,
            count,
            symmetry: if ellipse { 2 } else { 1 },
            description: format!(
                "scene {index}: {} object, fingers {:?} / {:?}",
                if ellipse { "ellipse" } else { "spline" },
                finger.spec(),
                finger_bar.spec()
            ),
            hand: Hand {
                object,
                finger,
                finger_bar,
            },
        };
        // A hand whose fingers overlap at the truth is no scene: the localizer would rightly
        // discard the truth as impossible.
        if let Some(samples) = samples(&scene) {
            let truth = rollgrasp_estimation::Placement {
                s0: scene.s0,
                s0_bar: scene.s0_bar,
                cost: 0.0,
            };
            if rollgrasp_estimation::physically_possible(&scene.hand, &samples, &truth)
                .unwrap_or(false)
            {
                return (scene, samples);
            }
        }
    }
}

/// The first `count` ellipse scenes of [`random_scene`]'s stream seeded `seed` (about 40 % of
/// its scenes are ellipses), with their samples and their index in the stream.
pub fn random_ellipses(seed: u64, count: usize) -> Vec<(usize, Scene, Vec<Sample>)> {
    const DRAWS: usize = 1000;
    let mut rng = rng(seed);
    let mut found = Vec::with_capacity(count);
    for index in 0..DRAWS {
        if found.len() == count {
            break;
        }
        let (scene, samples) = random_scene(&mut rng, index);
        if matches!(scene.hand.object, Shape::Ellipse(_)) {
            found.push((index, scene, samples));
        }
    }
    assert_eq!(
        found.len(),
        count,
        "only {} ellipses in {DRAWS} random scenes",
        found.len()
    );
    found
}
