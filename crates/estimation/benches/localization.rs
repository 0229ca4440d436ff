//! Criterion benchmarks of finger localization on the Figure 6 problem (18 equations): the
//! residuals and Jacobian, Levenberg-Marquardt from a guess near the truth (this solver and the
//! `levenberg-marquardt` crate, a MINPACK port, on the same problem, with the same answer), and
//! the strategies end to end.
//!
//! Run with `cargo bench -p rollgrasp-estimation --bench localization`. On a shared machine
//! wall-clock times include the time other processes hold the core; with
//! `ROLLGRASP_BENCH_CPU=1` criterion measures this thread's CPU time instead (from
//! `/proc/thread-self/schedstat`, Linux only, accurate to a scheduler tick per sample).

#[path = "../tests/lm_common/mod.rs"]
mod lm_common;
#[path = "../tests/localization_common/mod.rs"]
mod localization_common;

use std::hint::black_box;

use criterion::Criterion;
use criterion::measurement::{Measurement, ValueFormatter, WallTime};
use lm_common::Minpack;
use rollgrasp_estimation::{
    LeastSquaresProblem, LevenbergMarquardt, LocalizationProblem, LocalizeOptions, Localizer,
    Strategy, Workspace, localize,
};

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
    let scene = localization_common::figure6();
    let samples = localization_common::samples(&scene).expect("figure 6 is valid");
    let mut problem =
        LocalizationProblem::new(&scene.object, &scene.finger, &scene.finger_bar, &samples)
            .expect("problem");
    let truth = [scene.s0, scene.s0_bar];
    let near = [scene.s0 + 0.1, scene.s0_bar - 0.1];

    let mut g = c.benchmark_group("localization/figure6");
    if std::env::var_os("ROLLGRASP_BENCH_CPU").is_some() {
        // Equal, long samples: the CPU clock only advances at scheduler ticks.
        g.sampling_mode(criterion::SamplingMode::Flat);
    }
    let mut r = vec![0.0; problem.num_residuals()];
    let mut j = faer::Mat::<f64>::zeros(problem.num_residuals(), 2);
    let mut k = 0u32;
    g.bench_function("residuals+jacobian", |b| {
        b.iter(|| {
            // A different point each time, so that no cache can answer.
            k = k.wrapping_add(1);
            let x = [truth[0] + 1e-9 * f64::from(k % 1024), truth[1]];
            problem.residuals(black_box(&x), &mut r);
            problem.jacobian(&x, j.as_mut());
            black_box((r[0], j[(0, 0)]))
        })
    });

    // The same answer from both solvers, checked before timing them.
    let lm = LevenbergMarquardt::new();
    let mut ws = Workspace::new();
    let mut x = near;
    lm.minimize_in_place(&mut problem, &mut x, &mut ws)
        .expect("solves");
    let (xm, _, ok) = Minpack::solve(problem.clone(), &near);
    assert!(ok, "the MINPACK port failed on the localization problem");
    for (a, b) in x.iter().zip(&xm) {
        assert!((a - b).abs() < 1e-9, "solvers disagree: {x:?} vs {xm:?}");
    }
    g.bench_function("lm_near_guess/rollgrasp", |b| {
        b.iter(|| {
            x = near;
            let report = lm.minimize_in_place(&mut problem, &mut x, &mut ws);
            black_box((x[0], report.map(|r| r.final_cost).ok()))
        })
    });
    g.bench_function("lm_near_guess/levenberg-marquardt", |b| {
        b.iter(|| black_box(Minpack::solve(problem.clone(), &near)))
    });

    let mut localizer = Localizer::new(LocalizeOptions::default()).expect("options");
    for (name, strategy) in [
        (
            "single_start_near",
            Strategy::SingleStart {
                guess: Some((near[0], near[1])),
                seed: 0,
            },
        ),
        ("global", Strategy::Global),
        (
            "multi_start_20",
            Strategy::MultiStart {
                starts: 20,
                seed: 1,
            },
        ),
    ] {
        g.bench_function(name, |b| {
            b.iter(|| black_box(localizer.solve(&mut problem, &strategy).map(|l| l.s0).ok()))
        });
    }
    g.bench_function("global_from_samples", |b| {
        b.iter(|| {
            black_box(
                localize(
                    &scene.object,
                    &scene.finger,
                    &scene.finger_bar,
                    black_box(&samples),
                    &Strategy::Global,
                    &LocalizeOptions::default(),
                )
                .map(|l| l.s0)
                .ok(),
            )
        })
    });
    g.finish();
}

fn main() {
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
