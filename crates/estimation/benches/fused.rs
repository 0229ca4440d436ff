//! Criterion benchmarks of the fused localization (equation 12 plus the measured finger
//! offsets) against equation (12)'s global search on the same data: the Figure 6 scene (19
//! samples, exact and with noise 0.003 on every reading, rotation and offset coordinate, as in
//! the study) and the ellipse of `tests/fused.rs` (17 samples, exact).
//!
//! Run with `cargo bench -p rollgrasp-estimation --bench fused`. With `ROLLGRASP_BENCH_CPU=1`
//! criterion measures this thread's CPU time (from `/proc/thread-self/schedstat`, Linux only)
//! instead of wall time, for a machine shared with other work. With
//! `ROLLGRASP_BENCH_LOOP=N` it skips criterion and prints the process CPU time per solve over
//! `N` solves of each case (the figures in `docs/online.md`); `ROLLGRASP_BENCH_CASE=NAME`
//! keeps one case.

use std::f64::consts::PI;
use std::hint::black_box;

use criterion::Criterion;
use criterion::measurement::{Measurement, ValueFormatter, WallTime};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rollgrasp_estimation::{
    FusedOptions, LocalizeOptions, Localizer, NoiseModel, Sample, Strategy, localize_fused,
};
use rollgrasp_geometry::{Curve, FIGURE6_POINTS, Shape, ShapeSpec, wrap};
use rollgrasp_kinematics::{Hand, Initial, Motion, Profile, Rolling, RollingOptions};

/// One benchmark case: shapes, samples with offsets, and the noise level of the data.
struct Case {
    name: &'static str,
    object: Shape,
    finger: Shape,
    finger_bar: Shape,
    samples: Vec<Sample>,
    sigma: f64,
}

fn normal(rng: &mut ChaCha8Rng) -> f64 {
    // Box-Muller: the benchmark needs no distribution crate.
    let (a, b): (f64, f64) = (rng.random(), rng.random());
    (-2.0 * (1.0 - a).ln()).sqrt() * (2.0 * PI * b).cos()
}

#[allow(clippy::too_many_arguments)] // one scene's description
fn case(
    name: &'static str,
    object: ShapeSpec,
    fingers: (ShapeSpec, ShapeSpec),
    initial: Initial,
    rates: (f64, f64, f64),
    times: Vec<f64>,
    sigma: f64,
) -> Case {
    let hand = Hand {
        object: object.build().expect("object"),
        finger: fingers.0.build().expect("finger"),
        finger_bar: fingers.1.build().expect("finger"),
    };
    let motion = Motion::Prescribed {
        omega: Profile::Constant(rates.0),
        omega_bar: Profile::Constant(rates.1),
        omega_object: Profile::Constant(rates.2),
    };
    let rolling =
        Rolling::new(hand.clone(), initial, motion, RollingOptions::default()).expect("scene");
    let states = rolling.exact(&times).expect("rolls");
    let (l1, l2) = (hand.finger.perimeter(), hand.finger_bar.perimeter());
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let samples = states
        .iter()
        .enumerate()
        .map(|(k, s)| {
            let o = rolling.offset(s);
            let turn = if k == 0 { 0.0 } else { sigma };
            Sample {
                t: s.t,
                u: wrap(s.u + sigma * normal(&mut rng), l1),
                u_bar: wrap(s.u_bar + sigma * normal(&mut rng), l2),
                theta: s.theta - states[0].theta + turn * normal(&mut rng),
                theta_bar: s.theta_bar - states[0].theta_bar + turn * normal(&mut rng),
                offset: Some((
                    o.x + sigma * normal(&mut rng),
                    o.y + sigma * normal(&mut rng),
                )),
            }
        })
        .collect();
    Case {
        name,
        object: hand.object,
        finger: hand.finger,
        finger_bar: hand.finger_bar,
        samples,
        sigma,
    }
}

fn cases() -> Vec<Case> {
    let figure6 = |name, sigma| {
        case(
            name,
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
            (PI / 4.0, 1.5 * PI, -0.4),
            (0..=18).map(|k| k as f64 / 6.0).collect(),
            sigma,
        )
    };
    vec![
        figure6("figure6", 0.0),
        figure6("figure6_noisy", 0.003),
        case(
            "ellipse",
            ShapeSpec::Ellipse { a: 2.0, b: 1.2 },
            (
                ShapeSpec::Disk { radius: 0.4 },
                ShapeSpec::Ellipse { a: 0.5, b: 0.35 },
            ),
            Initial {
                s: 1.0,
                s_bar: 6.0,
                u: 0.0,
                u_bar: 0.3,
                theta_object: 0.3,
            },
            (0.6, 1.1, -0.3),
            (0..=16).map(|k| k as f64 * 0.125).collect(),
            0.0,
        ),
    ]
}

fn options(sigma: f64) -> LocalizeOptions {
    LocalizeOptions {
        noise: NoiseModel {
            u: sigma,
            theta: sigma,
        },
        offset_noise: sigma,
        ..LocalizeOptions::default()
    }
}

/// One fused solve through the public entry point that every version of the crate has.
fn fused(c: &Case) -> Option<f64> {
    let offsets: Vec<(f64, f64)> = c.samples.iter().filter_map(|s| s.offset).collect();
    localize_fused(
        &c.object,
        &c.finger,
        &c.finger_bar,
        &c.samples,
        &offsets,
        &FusedOptions {
            offset_noise: c.sigma,
        },
        &options(c.sigma),
    )
    .ok()
    .map(|l| l.s0)
}

fn global(localizer: &mut Localizer, c: &Case) -> Option<f64> {
    localizer
        .localize(
            &c.object,
            &c.finger,
            &c.finger_bar,
            &c.samples,
            &Strategy::Global,
        )
        .ok()
        .map(|l| l.s0)
}

/// This thread's CPU time in nanoseconds, as a criterion measurement.
struct ThreadCpuTime;

fn thread_cpu_ns() -> u64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|t| t.split_whitespace().next().and_then(|v| v.parse().ok()))
        .unwrap_or(0)
}

static WALL: WallTime = WallTime;

impl Measurement for ThreadCpuTime {
    type Intermediate = u64;
    type Value = std::time::Duration;

    fn start(&self) -> u64 {
        thread_cpu_ns()
    }
    fn end(&self, start: u64) -> std::time::Duration {
        std::time::Duration::from_nanos(thread_cpu_ns().saturating_sub(start))
    }
    fn add(&self, a: &std::time::Duration, b: &std::time::Duration) -> std::time::Duration {
        *a + *b
    }
    fn zero(&self) -> std::time::Duration {
        std::time::Duration::ZERO
    }
    fn to_f64(&self, value: &std::time::Duration) -> f64 {
        value.as_nanos() as f64
    }
    fn formatter(&self) -> &dyn ValueFormatter {
        WALL.formatter()
    }
}

fn benches<M: Measurement>(c: &mut Criterion<M>) {
    let mut g = c.benchmark_group("fused");
    if std::env::var_os("ROLLGRASP_BENCH_CPU").is_some() {
        // Equal, long samples: the CPU clock only advances at scheduler ticks.
        g.sampling_mode(criterion::SamplingMode::Flat);
    }
    for case in cases() {
        let mut localizer = Localizer::new(options(case.sigma)).expect("options");
        g.bench_function(format!("{}/global", case.name), |b| {
            b.iter(|| black_box(global(&mut localizer, &case)))
        });
        g.bench_function(format!("{}/fused", case.name), |b| {
            b.iter(|| black_box(fused(&case)))
        });
    }
    g.finish();
}

/// CPU time of this thread, seconds.
fn cpu_seconds() -> f64 {
    thread_cpu_ns() as f64 * 1e-9
}

fn main() {
    if let Some(n) = std::env::var("ROLLGRASP_BENCH_LOOP")
        .ok()
        .and_then(|v| v.parse::<usize>().ok())
    {
        let only = std::env::var("ROLLGRASP_BENCH_CASE").ok();
        for case in cases() {
            if only.as_deref().is_some_and(|o| o != case.name) {
                continue;
            }
            let mut localizer = Localizer::new(options(case.sigma)).expect("options");
            let start = cpu_seconds();
            for _ in 0..n {
                black_box(global(&mut localizer, &case));
            }
            let g = (cpu_seconds() - start) / n as f64;
            let start = cpu_seconds();
            for _ in 0..n {
                black_box(fused(&case));
            }
            let f = (cpu_seconds() - start) / n as f64;
            println!(
                "{:<14} global {:>9.1} us  fused {:>9.1} us  ratio {:.1}",
                case.name,
                g * 1e6,
                f * 1e6,
                f / g
            );
        }
        return;
    }
    if std::env::var_os("ROLLGRASP_BENCH_CPU").is_some() {
        let mut c = Criterion::default()
            .with_measurement(ThreadCpuTime)
            .configure_from_args();
        benches(&mut c);
        c.final_summary();
    } else {
        let mut c = Criterion::default().configure_from_args();
        benches(&mut c);
        c.final_summary();
    }
}
