//! The fixtures' truth obeys the paper's equations, and Figure 6 matches an independent
//! high-accuracy computation.

use rollgrasp_geometry::{Curve, ShapeSpec, wrap};
use rollgrasp_sim::{Measurements, Scene, Truth};
use std::path::PathBuf;

fn fixtures_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../fixtures")
}

/// Every fixture scene with its truth and measurements, as read from disk.
fn fixtures() -> Vec<(Scene, Truth, Measurements)> {
    let mut out = Vec::new();
    for definition in xtask::fixtures::definitions() {
        let name = &definition.scene.name;
        let dir = fixtures_dir();
        let scene = Scene::load(dir.join(format!("{name}.ron"))).expect("scene");
        let truth = Truth::load(dir.join(format!("{name}.truth.ron"))).expect("truth");
        let m = Measurements::load(dir.join(format!("{name}.measurements.ron"))).expect("meas");
        out.push((scene, truth, m));
    }
    assert!(out.len() >= 5);
    out
}

fn build(spec: &ShapeSpec) -> rollgrasp_geometry::Shape {
    spec.build().expect("fixture shapes build")
}

#[test]
fn every_fixture_satisfies_equation_10_to_1e_12() {
    for (scene, truth, _) in fixtures() {
        let object = build(&scene.object);
        let fingers = [build(&scene.fingers.0), build(&scene.fingers.1)];
        assert!((truth.perimeter - object.perimeter()).abs() < 1e-12);
        let first = truth.samples[0];
        for k in &truth.samples {
            let rotation = k.theta_object - first.theta_object;
            let lhs = [
                fingers[0].total_curvature(first.u, k.u) - object.total_curvature(first.s, k.s)
                    + k.theta,
                fingers[1].total_curvature(first.u_bar, k.u_bar)
                    - object.total_curvature(first.s_bar, k.s_bar)
                    + k.theta_bar,
            ];
            for (finger, value) in lhs.into_iter().enumerate() {
                let residual = value - rotation;
                assert!(
                    residual.abs() < 1e-12,
                    "{}: finger {} at t = {}: residual {residual:e}",
                    scene.name,
                    finger + 1,
                    k.t
                );
            }
            // Rolling without slipping: arc lengths on finger and object match.
            assert!(
                (k.s - first.s + (k.u - first.u)).abs() < 1e-12,
                "{}",
                scene.name
            );
            assert!((k.s_bar - first.s_bar + (k.u_bar - first.u_bar)).abs() < 1e-12);
        }
    }
}

#[test]
fn exact_measurements_are_the_wrapped_truth() {
    for (scene, truth, m) in fixtures() {
        assert_eq!(m.samples.len(), truth.samples.len());
        assert_eq!(m.samples.len(), scene.sensing.sample_times().len());
        let l = build(&scene.fingers.0).perimeter();
        let l_bar = build(&scene.fingers.1).perimeter();
        let sigma = scene.sensing.noise;
        for (k, (x, y)) in m.samples.iter().zip(&truth.samples).enumerate() {
            assert_eq!(x.t, y.t);
            assert!((0.0..l).contains(&x.u) && (0.0..l_bar).contains(&x.u_bar));
            // Six standard deviations (zero for exact sensors, up to the rounding of the
            // wrap), measured the short way.
            let du = rollgrasp_geometry::periodic_distance(x.u, y.u, l);
            let du_bar = rollgrasp_geometry::periodic_distance(x.u_bar, y.u_bar, l_bar);
            let bound_u = 6.0 * sigma.u + 1e-12;
            assert!(du <= bound_u && du_bar <= bound_u, "{}: {k}", scene.name);
            let bound = if k == 0 { 0.0 } else { 6.0 * sigma.theta };
            assert!((x.theta - y.theta).abs() <= bound, "{}: {k}", scene.name);
            assert!(
                (x.theta_bar - y.theta_bar).abs() <= bound,
                "{}: {k}",
                scene.name
            );
            if sigma.u == 0.0 {
                assert_eq!(x.u, wrap(y.u, l));
                assert_eq!(x.u_bar, wrap(y.u_bar, l_bar));
            }
        }
    }
}

#[test]
fn figure6_matches_the_independent_computation() {
    let dir = fixtures_dir();
    let truth = Truth::load(dir.join("figure6.truth.ron")).expect("truth");
    let scene = Scene::load(dir.join("figure6.ron")).expect("scene");
    assert!((truth.perimeter - 9.927933570708959).abs() < 1e-9);
    assert_eq!(truth.samples.len(), 19);
    let end = truth.samples[18];
    assert!((end.t - 3.0).abs() < 1e-12);
    for (got, want) in [
        (end.u, -1.381661605975867),
        (end.u_bar, -4.86909710884172),
        (end.s, 3.821661605975867),
        (end.s_bar, 11.27909710884172),
    ] {
        assert!((got - want).abs() < 1e-9, "{got} vs {want}");
    }
    assert!((end.theta - 3.0 * std::f64::consts::FRAC_PI_4).abs() < 1e-12);
    assert!((end.theta_object + 1.2).abs() < 1e-12);
    assert_eq!(scene.sensing.interval, 1.0 / 6.0);
}

#[test]
fn noisy_fixture_is_noisy_but_keeps_theta_0_exact() {
    let (_, truth, m) = fixtures()
        .into_iter()
        .find(|(s, _, _)| s.sensing.noise.u > 0.0)
        .expect("a noisy fixture");
    assert_eq!((m.samples[0].theta, m.samples[0].theta_bar), (0.0, 0.0));
    let moved = m
        .samples
        .iter()
        .zip(&truth.samples)
        .filter(|(x, y)| x.theta != y.theta)
        .count();
    assert_eq!(moved, m.samples.len() - 1);
}
