//! The sensors: tactile readings wrapped into each finger's perimeter, finger rotations since
//! the first sample and the measured finger offsets, each with seeded Gaussian noise.

use crate::data::{MeasurementSample, Measurements, Truth, TruthSample};
use crate::scene::Noise;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use rollgrasp_geometry::Finger;
use rollgrasp_geometry::{Short, wrap};
use rollgrasp_kinematics::{Rolling, State};

/// A sign that the measurements cannot be unwrapped: between two samples a finger's reading
/// moved by more than half that finger's perimeter, so the shortest step between the wrapped
/// readings is not the true one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorWarning {
    /// Which finger.
    pub finger: Finger,
    /// Index of the later of the two samples (`k >= 1`).
    pub sample: usize,
    /// Time of sample `k - 1`.
    pub t_from: f64,
    /// Time of sample `k`.
    pub t_to: f64,
    /// How far the (noisy, unwrapped) reading moved.
    pub step: f64,
    /// Half the finger's perimeter.
    pub half_perimeter: f64,
}

impl std::fmt::Display for SensorWarning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{}'s reading moves by {:.4} between t = {:.6} s and t = {:.6} s (samples {} and {}), \
             more than half its perimeter ({:.4}): the readings can no longer be unwrapped; \
             sample more often",
            self.finger,
            Short(self.step),
            Short(self.t_from),
            Short(self.t_to),
            self.sample - 1,
            self.sample,
            Short(self.half_perimeter)
        )
    }
}

/// What the sensors read along `states` (one state per sample time, in order), and warnings
/// about readings that move too far between samples.
///
/// `finger_perimeters` are the perimeters of finger 1 and finger 2. Readings are
/// `u_k + e` wrapped into `[0, L)` with `e ~ N(0, noise.u^2)` for every `k`, and rotations
/// `theta_k - theta_0 + e` with `e ~ N(0, noise.theta^2)` for `k >= 1` (the first rotation is
/// exactly 0, the reference of all others). The draws come from a ChaCha8 generator seeded
/// with `seed`, in the order `u, u_bar, theta, theta_bar` per sample (`theta`s skipped at
/// `k = 0`), so a scene always gives the same data and zero noise gives exact readings.
pub fn sense(
    states: &[State],
    finger_perimeters: (f64, f64),
    noise: &Noise,
    seed: u64,
) -> (Measurements, Vec<SensorWarning>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut normal = move || -> f64 { rng.sample(StandardNormal) };
    let (l, l_bar) = finger_perimeters;
    let mut samples = Vec::with_capacity(states.len());
    let mut warnings = Vec::new();
    let mut previous: Option<(f64, f64, f64)> = None;
    let (theta0, theta_bar0) = states
        .first()
        .map_or((0.0, 0.0), |s| (s.theta, s.theta_bar));
    for (k, state) in states.iter().enumerate() {
        // Noise is scaled from one standard draw, so zero noise adds exactly zero.
        let u = state.u + noise.u * normal();
        let u_bar = state.u_bar + noise.u * normal();
        let (theta, theta_bar) = if k == 0 {
            (0.0, 0.0)
        } else {
            (
                state.theta - theta0 + noise.theta * normal(),
                state.theta_bar - theta_bar0 + noise.theta * normal(),
            )
        };
        if let Some((t_prev, u_prev, u_bar_prev)) = previous {
            for (finger, step, period) in [
                (Finger::First, u - u_prev, l),
                (Finger::Second, u_bar - u_bar_prev, l_bar),
            ] {
                if step.abs() > 0.5 * period {
                    warnings.push(SensorWarning {
                        finger,
                        sample: k,
                        t_from: t_prev,
                        t_to: state.t,
                        step,
                        half_perimeter: 0.5 * period,
                    });
                }
            }
        }
        previous = Some((state.t, u, u_bar));
        samples.push(MeasurementSample {
            t: state.t,
            u: wrap(u, l),
            u_bar: wrap(u_bar, l_bar),
            theta,
            theta_bar,
            offset: None,
        });
    }
    (Measurements { samples }, warnings)
}

/// The true states as a [`Truth`] file: positions unwrapped, finger rotations counted from the
/// first state, the object's orientation absolute.
pub fn truth(states: &[State], object_perimeter: f64) -> Truth {
    let (theta0, theta_bar0) = states
        .first()
        .map_or((0.0, 0.0), |s| (s.theta, s.theta_bar));
    Truth {
        perimeter: object_perimeter,
        samples: states
            .iter()
            .map(|s| TruthSample {
                t: s.t,
                u: s.u,
                u_bar: s.u_bar,
                s: s.s,
                s_bar: s.s_bar,
                theta: s.theta - theta0,
                theta_bar: s.theta_bar - theta_bar0,
                theta_object: s.theta_object,
            })
            .collect(),
    }
}

/// The noise stream of the offsets, apart from the readings' so that adding offsets leaves the
/// other readings of a scene unchanged.
const OFFSET_STREAM: u64 = 0x6f66_6673_6574;

/// Writes the measured offset into every sample of `measurements` (one per state): the exact
/// [`Rolling::offset`] (finger 2's frame origin in finger 1's frame) plus independent Gaussian
/// noise of standard deviation `sigma` on each coordinate, drawn from `seed` on a stream of its
/// own (two draws per sample, `x` then `y`), so that the other readings do not change.
/// [`simulate`](crate::simulate) calls it with the scene's `noise.offset`.
pub fn add_offsets(
    measurements: &mut Measurements,
    rolling: &Rolling,
    states: &[State],
    sigma: f64,
    seed: u64,
) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(OFFSET_STREAM);
    for (sample, state) in measurements.samples.iter_mut().zip(states) {
        let o = rolling.offset(state);
        let ex: f64 = rng.sample(StandardNormal);
        let ey: f64 = rng.sample(StandardNormal);
        sample.offset = Some((o.x + sigma * ex, o.y + sigma * ey));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// States of a made-up motion: the contacts move linearly, the fingers turn linearly from
    /// a non-zero start angle.
    fn states(n: usize, du: f64) -> Vec<State> {
        (0..n)
            .map(|k| {
                let t = k as f64 * 0.1;
                State {
                    t,
                    u: 0.3 + du * k as f64,
                    u_bar: -0.2 - 2.0 * du * k as f64,
                    s: 1.0 - du * k as f64,
                    s_bar: 2.0 + 2.0 * du * k as f64,
                    theta: 1.0 + 0.5 * t,
                    theta_bar: -2.0 + 1.5 * t,
                    theta_object: 0.25 - 0.4 * t,
                }
            })
            .collect()
    }

    const EXACT: Noise = Noise::new(0.0, 0.0);

    #[test]
    fn exact_readings_are_wrapped_and_rotations_cumulative() {
        let l = 2.0;
        let st = states(40, 0.13);
        let (m, warnings) = sense(&st, (l, l), &EXACT, 7);
        assert!(warnings.is_empty());
        assert_eq!(m.samples.len(), st.len());
        for (s, x) in m.samples.iter().zip(&st) {
            assert!(
                (0.0..l).contains(&s.u) && (0.0..l).contains(&s.u_bar),
                "{s:?}"
            );
            // The wrapped reading is the true one modulo the perimeter.
            let laps = (x.u - s.u) / l;
            assert!((laps - laps.round()).abs() < 1e-12, "{s:?} {x:?}");
            let laps = (x.u_bar - s.u_bar) / l;
            assert!((laps - laps.round()).abs() < 1e-12, "{s:?} {x:?}");
            assert!((s.theta - 0.5 * x.t).abs() < 1e-12);
            assert!((s.theta_bar - 1.5 * x.t).abs() < 1e-12);
        }
        assert_eq!((m.samples[0].theta, m.samples[0].theta_bar), (0.0, 0.0));
    }

    #[test]
    fn noise_is_reproducible_by_seed_and_spares_theta_0() {
        let noise = Noise::new(0.01, 0.02);
        let st = states(30, 0.01);
        let (a, _) = sense(&st, (3.0, 3.0), &noise, 42);
        let (b, _) = sense(&st, (3.0, 3.0), &noise, 42);
        let (c, _) = sense(&st, (3.0, 3.0), &noise, 43);
        assert_eq!(a, b);
        assert_ne!(a, c);
        for m in [&a, &c] {
            assert_eq!((m.samples[0].theta, m.samples[0].theta_bar), (0.0, 0.0));
            assert_ne!(m.samples[0].u, st[0].u, "u_0 is noisy too");
        }
    }

    #[test]
    fn noise_has_the_requested_standard_deviation() {
        // With the contacts fixed in mid-finger, the readings minus the truth are the noise.
        let n = 20_000;
        let st: Vec<State> = (0..n)
            .map(|k| State {
                t: k as f64,
                u: 5.0,
                u_bar: 5.0,
                s: 0.0,
                s_bar: 0.0,
                theta: 0.0,
                theta_bar: 0.0,
                theta_object: 0.0,
            })
            .collect();
        let noise = Noise::new(0.05, 0.2);
        let (m, _) = sense(&st, (10.0, 10.0), &noise, 3);
        let stats = |xs: Vec<f64>| {
            let n = xs.len() as f64;
            let mean = xs.iter().sum::<f64>() / n;
            let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
            (mean, var.sqrt(), n)
        };
        for (xs, sigma) in [
            (
                m.samples.iter().map(|s| s.u - 5.0).collect::<Vec<_>>(),
                0.05,
            ),
            (m.samples.iter().map(|s| s.u_bar - 5.0).collect(), 0.05),
            (m.samples[1..].iter().map(|s| s.theta).collect(), 0.2),
            (m.samples[1..].iter().map(|s| s.theta_bar).collect(), 0.2),
        ] {
            let (mean, sd, n) = stats(xs);
            // Five standard errors of the mean and of the standard deviation.
            assert!(mean.abs() < 5.0 * sigma / n.sqrt(), "mean {mean}");
            assert!(
                (sd - sigma).abs() < 5.0 * sigma / (2.0 * n).sqrt(),
                "sd {sd}"
            );
        }
        // The two fingers' noises are independent draws.
        let corr: f64 = m
            .samples
            .iter()
            .map(|s| (s.u - 5.0) * (s.u_bar - 5.0))
            .sum::<f64>()
            / (n as f64 * 0.05 * 0.05);
        assert!(corr.abs() < 5.0 / (n as f64).sqrt(), "correlation {corr}");
    }

    #[test]
    fn warns_when_a_reading_moves_more_than_half_a_perimeter() {
        // Finger 2 moves twice as fast as finger 1: with L = 2, a step of 0.6 warns for finger
        // 2 only (1.2 > 1.0 but 0.6 < 1.0).
        let st = states(4, 0.6);
        let (_, warnings) = sense(&st, (2.0, 2.0), &EXACT, 0);
        assert_eq!(warnings.len(), 3);
        assert!(warnings.iter().all(|w| w.finger == Finger::Second));
        assert_eq!(warnings[0].sample, 1);
        let text = warnings[0].to_string();
        assert!(
            text.contains("finger 2") && text.contains("t = 0.000000 s"),
            "{text}"
        );
    }

    #[test]
    fn truth_counts_rotations_from_the_first_sample() {
        let st = states(5, 0.1);
        let truth = truth(&st, 9.0);
        assert_eq!(truth.perimeter, 9.0);
        assert_eq!(truth.samples[0].theta, 0.0);
        assert!((truth.samples[4].theta_bar - 1.5 * 0.4).abs() < 1e-12);
        assert_eq!(truth.samples[4].u, st[4].u);
        assert_eq!(truth.samples[4].theta_object, st[4].theta_object);
    }
}
