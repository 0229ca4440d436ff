//! The solver on reference problems with known answers: Rosenbrock, Powell's singular function,
//! and NIST StRD nonlinear regression problems from both of NIST's starting points, checked
//! against the certified parameters, standard deviations and residual sums of squares.

use crate::common::lm as lm_common;

use lm_common::{Minpack, Nist, NistModel, PowellSingular, Rosenbrock};
use rollgrasp_estimation::{
    LeastSquaresProblem, LevenbergMarquardt, NormalSolver, StepControl, Termination,
    check_jacobian, covariance_at, residual_variance,
};

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn rosenbrock_reaches_the_minimum() {
    let sol = LevenbergMarquardt::new()
        .minimize(&mut Rosenbrock, &[-1.2, 1.0])
        .expect("well-posed problem");
    eprintln!("Rosenbrock: {:?} {:?}", sol.x, sol.report);
    assert!(sol.report.termination.is_converged(), "{:?}", sol.report);
    assert!((sol.x[0] - 1.0).abs() < 1e-10 && (sol.x[1] - 1.0).abs() < 1e-10);
    assert!(sol.report.final_cost < 1e-20);
    assert!(sol.report.initial_cost > 24.0, "cost at (-1.2, 1) is 24.2");
}

#[test]
fn powell_singular_reaches_zero_at_the_origin() {
    let sol = LevenbergMarquardt::new()
        .minimize(&mut PowellSingular, &[3.0, -1.0, 0.0, 1.0])
        .expect("well-posed problem");
    eprintln!("Powell: {:?} {:?}", sol.x, sol.report);
    assert!(sol.report.termination.is_converged(), "{:?}", sol.report);
    // The Jacobian is singular at the solution, so convergence is only linear and the cost
    // behaves like |x|^4: a tiny cost with a merely small x is the expected outcome.
    assert!(sol.report.final_cost < 1e-30, "{}", sol.report.final_cost);
    assert!(sol.x.iter().all(|v| v.abs() < 1e-6), "{:?}", sol.x);
}

#[test]
fn nist_data_matches_its_certified_residual_sum_of_squares() {
    // Guards the transcription of the data: the certified parameters must reproduce the
    // certified RSS (to the 11 digits NIST gives) on the stored observations.
    for model in [NistModel::Misra1a, NistModel::Thurber, NistModel::Mgh09] {
        let mut p = Nist::load(model);
        let mut r = vec![0.0; p.num_residuals()];
        let b = p.certified.clone();
        p.residuals(&b, &mut r);
        let rss: f64 = r.iter().map(|v| v * v).sum();
        assert!(
            rel(rss, p.certified_rss) < 1e-9,
            "{}: RSS at certified values {rss} vs certified {}",
            p.name,
            p.certified_rss
        );
    }
}

#[test]
fn nist_jacobians_are_right() {
    for model in [NistModel::Misra1a, NistModel::Thurber, NistModel::Mgh09] {
        let mut p = Nist::load(model);
        for (_, start) in p.clone().starts() {
            let check = check_jacobian(&mut p, start, 1e-6).expect("valid point");
            assert!(check.passes(1e-6), "{}: {check:?}", p.name);
        }
    }
}

/// Solves one NIST problem from both starts and checks parameters, RSS and standard deviations,
/// by default (the trust region) and with Nielsen's damping on the normal solver `solver`.
fn check_nist(model: NistModel, param_tol: f64, solver: NormalSolver) {
    let nielsen = LevenbergMarquardt::new()
        .with_step_control(StepControl::Nielsen)
        .with_normal_solver(solver);
    for lm in [LevenbergMarquardt::new(), nielsen] {
        check_nist_with(model, param_tol, lm);
    }
}

fn check_nist_with(model: NistModel, param_tol: f64, lm: LevenbergMarquardt) {
    let mut p = Nist::load(model);
    let (m, n) = (p.num_residuals(), p.num_params());
    for (label, start) in p.clone().starts() {
        let sol = lm.minimize(&mut p, start).expect("well-posed problem");
        let worst = sol
            .x
            .iter()
            .zip(&p.certified)
            .map(|(a, b)| rel(*a, *b))
            .fold(0.0, f64::max);
        eprintln!(
            "{} {label} ({lm:?}): worst rel param error {worst:.2e}, rss {:.11e} (cert {:.11e}), {:?}",
            p.name, sol.report.final_cost, p.certified_rss, sol.report
        );
        assert!(
            sol.report.termination.is_converged(),
            "{} {label}: {:?}",
            p.name,
            sol.report
        );
        assert!(worst < param_tol, "{} {label}: {:?}", p.name, sol.x);
        assert!(
            rel(sol.report.final_cost, p.certified_rss) < 1e-10,
            "{} {label}: rss {}",
            p.name,
            sol.report.final_cost
        );
        // Standard deviations: NIST uses sigma^2 = RSS / (m - n) and (J^T J)^-1.
        let s2 = residual_variance(sol.report.final_cost, m, n).expect("m > n");
        let cov = covariance_at(&mut p, &sol.x, s2).expect("full rank at the solution");
        for j in 0..n {
            let sd = cov[(j, j)].sqrt();
            assert!(
                rel(sd, p.certified_sd[j]) < 1e-5,
                "{} {label}: sd of b{} = {sd} vs certified {}",
                p.name,
                j + 1,
                p.certified_sd[j]
            );
        }
    }
}

#[test]
fn misra1a_from_both_starts() {
    check_nist(NistModel::Misra1a, 1e-8, NormalSolver::Auto);
}

#[test]
fn thurber_from_both_starts() {
    check_nist(NistModel::Thurber, 1e-7, NormalSolver::Auto);
}

#[test]
fn thurber_with_faer_normal_equations() {
    check_nist(NistModel::Thurber, 1e-7, NormalSolver::Faer);
}

/// MGH09's parameters are poorly determined (the standard deviation of b2 exceeds b2 itself):
/// a relative change of the RSS of 1e-15, its rounding level, moves them by about 1e-7
/// relative, so that is the accuracy a double-precision solver can reach.
#[test]
fn mgh09_from_both_starts() {
    check_nist(NistModel::Mgh09, 1e-6, NormalSolver::Auto);
}

/// Solves `problem` from `start` with this solver and with the `levenberg-marquardt` crate
/// (MINPACK's algorithm) and checks that both find the same minimum.
fn same_as_minpack<P: LeastSquaresProblem + Clone>(name: &str, problem: &P, start: &[f64]) {
    let ours = LevenbergMarquardt::new()
        .minimize(&mut problem.clone(), start)
        .expect("well-posed problem");
    let (theirs, their_cost, ok) = Minpack::solve(problem.clone(), start);
    assert!(ok, "{name}: the MINPACK port did not converge");
    let our_cost = ours.report.final_cost;
    let worst = ours
        .x
        .iter()
        .zip(&theirs)
        .map(|(a, b)| (a - b).abs() / b.abs().max(1e-300))
        .fold(0.0, f64::max);
    eprintln!(
        "{name}: ours {our_cost:.12e}, minpack {their_cost:.12e}, worst rel diff {worst:.1e}"
    );
    assert!(worst < 1e-7, "{name}: {:?} vs {theirs:?}", ours.x);
    assert!(
        (our_cost - their_cost).abs() <= 1e-10 * their_cost || our_cost.max(their_cost) < 1e-20,
        "{name}: cost {our_cost} vs {their_cost}"
    );
}

/// The same answers as the MINPACK port on every problem of the benchmark.
#[test]
fn same_answers_as_the_minpack_port() {
    same_as_minpack("Rosenbrock", &Rosenbrock, &[-1.2, 1.0]);
    for model in [NistModel::Misra1a, NistModel::Thurber] {
        let p = Nist::load(model);
        for (label, start) in p.starts() {
            same_as_minpack(&format!("{} {label}", p.name), &p, start);
        }
    }
}

#[test]
fn termination_reasons_tell_convergence_from_failure() {
    assert!(Termination::CostConverged.is_converged());
    assert!(Termination::ResidualsZero.is_converged());
    assert!(!Termination::MaxEvaluations.is_converged());
    assert!(!Termination::NoImprovement.is_converged());
}
