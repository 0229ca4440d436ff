//! Criterion benchmarks of finger localization on the Figure 6 problem (18 equations): the
//! residuals and Jacobian, Levenberg-Marquardt from a guess near the truth (this solver with its
//! default trust region and with Nielsen's damping, and the `levenberg-marquardt` crate, a
//! MINPACK port, on the same problem, with the same answer), and the strategies end to end
//! (`Global` also with Nielsen's damping in both of its solvers); the strategies on noisy
//! Figure 6 data with the noise model (the generalized least-squares estimate, with the
//! residual covariance in factored form); and `Global` on the ellipse of the fused tests (16
//! equations, two equally good answers once the two physically impossible ones are
//! discarded), whose evaluations call sine and cosine; and, per kind of object, finger and
//! motion model, the certified global search beside one Levenberg-Marquardt solve started at
//! the truth.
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
    GridOptions, LevenbergMarquardt, LocalizationProblem, LocalizeOptions, Localizer,
    MultiStartOptions, NoiseModel, SingleStartOptions, StepControl, Strategy, Workspace,
};

fn benches<M: Measurement>(c: &mut Criterion<M>) {
    let scene = common::figure6("figure6", 0.0);
    let samples = &scene.samples;
    let mut problem = LocalizationProblem::new(&scene.hand, samples).expect("problem");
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
    let nielsen = LevenbergMarquardt::new().with_step_control(StepControl::Nielsen);
    g.bench_function("lm_near_guess/rollgrasp-nielsen", |b| {
        b.iter(|| {
            x = near;
            let report = nielsen.minimize_in_place(&mut problem, &mut x, &mut ws);
            black_box((x[0], report.map(|r| r.final_cost).ok()))
        })
    });
    g.bench_function("lm_near_guess/levenberg-marquardt", |b| {
        b.iter(|| black_box(Minpack::solve(problem.clone(), &near)))
    });

    let global = Strategy::Global(GridOptions::default());
    let mut localizer = Localizer::new(LocalizeOptions::new(global)).expect("options");
    // The same search with Nielsen's damping in both of its solvers, for comparison.
    let defaults = LocalizeOptions::new(global);
    let mut nielsen_localizer = Localizer::new(
        defaults
            .with_solver(defaults.solver.with_step_control(StepControl::Nielsen))
            .with_screening(defaults.screening.with_step_control(StepControl::Nielsen)),
    )
    .expect("options");
    g.bench_function("global-nielsen", |b| {
        b.iter(|| {
            black_box(
                nielsen_localizer
                    .localize(&scene.hand, samples)
                    .map(|l| l.s0)
                    .ok(),
            )
        })
    });
    for (name, strategy) in [
        (
            "single_start_near",
            Strategy::SingleStart(SingleStartOptions::new(Some((near[0], near[1])), 0)),
        ),
        ("global", global),
        (
            "multi_start_20",
            Strategy::MultiStart(MultiStartOptions::new(20, 1)),
        ),
    ] {
        localizer.set_strategy(strategy).expect("strategy");
        g.bench_function(name, |b| {
            b.iter(|| black_box(localizer.localize(&scene.hand, samples).map(|l| l.s0).ok()))
        });
    }
    g.bench_function("global_from_samples", |b| {
        b.iter(|| {
            black_box(
                Localizer::new(LocalizeOptions::new(global))
                    .and_then(|mut l| l.localize(&scene.hand, black_box(samples)))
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
    let options =
        LocalizeOptions::new(global).with_noise(NoiseModel::new(noisy.sigma, noisy.sigma));
    let mut weighted = Localizer::new(options).expect("options");
    let mut g = common::group(c, "localization/figure6_noisy");
    for (name, strategy) in [
        (
            "single_start_near",
            Strategy::SingleStart(SingleStartOptions::new(Some((near[0], near[1])), 0)),
        ),
        ("global", global),
    ] {
        weighted.set_strategy(strategy).expect("strategy");
        g.bench_function(name, |b| {
            b.iter(|| {
                black_box(
                    weighted
                        .localize(&noisy.hand, &noisy.samples)
                        .map(|l| l.s0)
                        .ok(),
                )
            })
        });
    }
    g.finish();

    // The ellipse: the same search, on an object whose evaluations need sine and cosine, and
    // whose half-turn symmetry gives every answer three copies.
    let ellipse = common::ellipse();
    let mut problem = LocalizationProblem::new(&ellipse.hand, &ellipse.samples).expect("problem");
    localizer.set_strategy(global).expect("strategy");
    let found = localizer
        .localize(&ellipse.hand, &ellipse.samples)
        .expect("localizes");
    assert_eq!(found.equivalent, 2, "{:?}", found.solutions);
    let mut g = common::group(c, "localization/ellipse");
    common::residuals_and_jacobian(&mut g, &mut problem, ellipse.truth);
    g.bench_function("global", |b| {
        b.iter(|| {
            black_box(
                localizer
                    .localize(&ellipse.hand, &ellipse.samples)
                    .map(|l| l.s0)
                    .ok(),
            )
        })
    });
    g.finish();

    // The global search beside one Levenberg-Marquardt solve started at the truth, on every
    // kind of object, finger and motion: the least any method that checks its answer pays.
    let mut g = common::group(c, "localization/kinds");
    for case in common::kinds() {
        let mut problem = LocalizationProblem::new(&case.hand, &case.samples).expect("problem");
        localizer.set_strategy(global).expect("strategy");
        let found = localizer
            .localize(&case.hand, &case.samples)
            .expect("localizes");
        assert!(
            found.certificate.is_some_and(|c| c.complete) && found.cost < 1e-20,
            "{}: {found:?}",
            case.name
        );
        g.bench_function(format!("{}/global", case.name), |b| {
            b.iter(|| {
                black_box(
                    localizer
                        .localize(&case.hand, &case.samples)
                        .map(|l| l.s0)
                        .ok(),
                )
            })
        });
        let truth = [case.truth.0, case.truth.1];
        g.bench_function(format!("{}/lm_from_truth", case.name), |b| {
            b.iter(|| {
                let mut x = truth;
                let report = lm.minimize_in_place(&mut problem, &mut x, &mut ws);
                black_box((x[0], report.map(|r| r.final_cost).ok()))
            })
        });
    }
    g.finish();
}

fn main() {
    common::criterion_main_with_cpu_clock!(benches);
}
