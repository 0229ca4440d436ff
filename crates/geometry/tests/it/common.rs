//! Set-up of this crate's tests that the shared test-support crate does not have: a seeded
//! proptest configuration and random star-shaped splines.

use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use rollgrasp_geometry::ClosedSpline;
use std::f64::consts::TAU;

/// A modest, seeded proptest configuration so that runs are reproducible and quick.
pub fn config(cases: u32) -> Config {
    Config {
        cases,
        rng_seed: RngSeed::Fixed(0x5eed_0002),
        failure_persistence: None,
        ..Config::default()
    }
}

/// Harmonic amplitudes and phases of a star-shaped radius `r(a) = 1 + sum c_m cos(m a + p_m)`,
/// m = 2..=4.
pub fn harmonics(max_amplitude: f64) -> impl Strategy<Value = [(f64, f64); 3]> {
    prop::array::uniform3((0.0..max_amplitude, 0.0..TAU))
}

/// Points of the star-shaped curve with the given harmonics, `n` of them, counter-clockwise.
pub fn star_points(h: &[(f64, f64); 3], n: usize, rotation: f64) -> Vec<(f64, f64)> {
    (0..n)
        .map(|i| {
            let a = TAU * i as f64 / n as f64 + rotation;
            let r = 1.0
                + h.iter()
                    .enumerate()
                    .map(|(k, (c, p))| c * ((k as f64 + 2.0) * a + p).cos())
                    .sum::<f64>();
            (r * a.cos(), r * a.sin())
        })
        .collect()
}

/// A star-shaped spline, or None if the points do not make a valid curve.
pub fn star(h: &[(f64, f64); 3], n: usize, rotation: f64) -> Option<ClosedSpline> {
    ClosedSpline::new(&star_points(h, n, rotation)).ok()
}
