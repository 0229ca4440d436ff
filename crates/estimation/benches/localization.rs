//! Criterion benchmarks of finger localization on the Figure 6 problem (18 equations): the
//! residuals and Jacobian, Levenberg-Marquardt from a guess near the truth (this solver and the
//! `levenberg-marquardt` crate, a MINPACK port, on the same problem, with the same answer), and
//! the strategies end to end; and `Global` on the ellipse of `tests/fused.rs` (16 equations,
//! four equally good answers), whose evaluations call sine and cosine.
//!
//! Run with `cargo bench -p rollgrasp-estimation --bench localization`. On a shared machine
//! wall-clock times include the time other processes hold the core; with
//! `ROLLGRASP_BENCH_CPU=1` criterion measures this thread's CPU time instead (from
//! `/proc/thread-self/schedstat`, Linux only, accurate to a scheduler tick per sample).

mod common;
#[path = "../tests/it/common/lm.rs"]
mod lm_common;

use std::hint::black_box;

use criterion::Criterion;
use criterion::measurement::Measurement;
use lm_common::Minpack;
use rollgrasp_estimation::{
    LevenbergMarquardt, LocalizationProblem, LocalizeOptions, Localizer, Strategy, Workspace,
    localize,
};

fn benches<M: Measurement>(c: &mut Criterion<M>) {
    let scene = common::figure6("figure6", 0.0);
    let samples = &scene.samples;
    let mut problem =
        LocalizationProblem::new(&scene.object, &scene.finger, &scene.finger_bar, samples)
            .expect("problem");
    let near = [scene.truth.0 + 0.1, scene.truth.1 - 0.1];

    let mut g = common::group(c, "localization/figure6");
    common::residuals_and_jacobian(&mut g, &mut problem, scene.truth);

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
                    black_box(samples),
                    &Strategy::Global,
                    &LocalizeOptions::default(),
                )
                .map(|l| l.s0)
                .ok(),
            )
        })
    });
    g.finish();

    // Noisy data with the noise model: every equally good answer is moved to the generalized
    // least-squares estimate (the residuals whitened by their covariance's Cholesky factor
    // at every evaluation), and the uncertainty is the Cramer-Rao bound.
    let noisy = common::figure6("figure6_noisy", 0.003);
    let mut problem = LocalizationProblem::new(
        &noisy.object,
        &noisy.finger,
        &noisy.finger_bar,
        &noisy.samples,
    )
    .expect("problem");
    let mut weighted = Localizer::new(LocalizeOptions {
        noise: rollgrasp_estimation::NoiseModel {
            u: noisy.sigma,
            theta: noisy.sigma,
        },
        ..LocalizeOptions::default()
    })
    .expect("options");
    let mut g = common::group(c, "localization/figure6_noisy");
    for (name, strategy) in [
        (
            "single_start_near",
            Strategy::SingleStart {
                guess: Some((near[0], near[1])),
                seed: 0,
            },
        ),
        ("global", Strategy::Global),
    ] {
        g.bench_function(name, |b| {
            b.iter(|| black_box(weighted.solve(&mut problem, &strategy).map(|l| l.s0).ok()))
        });
    }
    g.finish();

    // The ellipse: the same search, on an object whose evaluations need sine and cosine, and
    // whose half-turn symmetry gives every answer three copies.
    let ellipse = common::ellipse();
    let mut problem = LocalizationProblem::new(
        &ellipse.object,
        &ellipse.finger,
        &ellipse.finger_bar,
        &ellipse.samples,
    )
    .expect("problem");
    let found = localizer
        .solve(&mut problem, &Strategy::Global)
        .expect("localizes");
    assert_eq!(found.equivalent, 4, "{:?}", found.solutions);
    let mut g = common::group(c, "localization/ellipse");
    common::residuals_and_jacobian(&mut g, &mut problem, ellipse.truth);
    g.bench_function("global", |b| {
        b.iter(|| {
            black_box(
                localizer
                    .solve(&mut problem, &Strategy::Global)
                    .map(|l| l.s0)
                    .ok(),
            )
        })
    });
    g.finish();
}

fn main() {
    common::criterion_main_with_cpu_clock!(benches);
}
