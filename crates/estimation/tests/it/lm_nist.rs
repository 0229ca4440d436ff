//! The solver on NIST StRD's higher-difficulty problems MGH10 (Meyer's function) and BoxBOD,
//! from both of NIST's starts, against the certified values and against MINPACK: the
//! `levenberg-marquardt` crate, a port of MINPACK's `lmder`, runs on the same problems in the
//! same test, and its evaluation counts are the bounds.
//!
//! On BoxBOD from NIST's first start MINPACK stops after a few evaluations, reporting convergence
//! at a point on a plateau (`b2` so large that `exp(-b2 x)` vanishes) with nine times the
//! certified residual sum of squares. Its count there bounds nothing, so the bound for that
//! start is the fewest evaluations MINPACK needs with another initial step bound from the range
//! its documentation recommends (a smaller first trust region, which is how a MINPACK user gets
//! past the plateau).

use crate::common::lm as lm_common;

use lm_common::{Minpack, MinpackOutcome, Nist, NistModel};
use rollgrasp_estimation::{
    LeastSquaresProblem, LevenbergMarquardt, StepControl, Termination, check_jacobian,
    covariance_at, residual_variance,
};

const MODELS: [NistModel; 2] = [NistModel::Mgh10, NistModel::BoxBod];

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

fn worst_param_error(x: &[f64], p: &Nist) -> f64 {
    x.iter()
        .zip(&p.certified)
        .map(|(a, b)| rel(*a, *b))
        .fold(0.0, f64::max)
}

/// The largest cosine between the residual vector and a column of the Jacobian at `x`
/// (MINPACK's `gtol` measure of stationarity: zero at a minimum with non-zero residuals).
pub fn gradient_cosine(p: &mut Nist, x: &[f64]) -> f64 {
    let (m, n) = (p.num_residuals(), p.num_params());
    let mut r = vec![0.0; m];
    p.residuals(x, &mut r);
    let mut j = faer::Mat::<f64>::zeros(m, n);
    p.jacobian(x, j.as_mut());
    let rnorm = r.iter().map(|v| v * v).sum::<f64>().sqrt();
    (0..n)
        .map(|c| {
            let dot: f64 = (0..m).map(|i| j[(i, c)] * r[i]).sum();
            let norm = (0..m).map(|i| j[(i, c)].powi(2)).sum::<f64>().sqrt();
            dot.abs() / (norm * rnorm)
        })
        .fold(0.0, f64::max)
}

/// MINPACK's residual evaluations to the certified values from `start`: its own count at its
/// default settings when it gets there; otherwise the fewest it needs with another initial
/// step bound in the range its documentation recommends (0.1 to 100 times the scaled start;
/// the default is 100). Panics if it never gets there.
fn minpack_bound(p: &Nist, start: &[f64]) -> (usize, MinpackOutcome) {
    let at_minimum = |o: &MinpackOutcome| o.converged && rel(o.cost, p.certified_rss) < 1e-8;
    let default = Minpack::run(p.clone(), start);
    if at_minimum(&default) {
        return (default.evaluations, default);
    }
    let best = [0.1, 1.0, 10.0]
        .into_iter()
        .map(|bound| {
            let solver = levenberg_marquardt::LevenbergMarquardt::new().with_stepbound(bound);
            let outcome = Minpack::run_with(solver, p.clone(), start);
            eprintln!(
                "{}: MINPACK port with step bound {bound}: {} evaluations, rss {:.11e}, {}",
                p.name, outcome.evaluations, outcome.cost, outcome.termination
            );
            outcome
        })
        .filter(at_minimum)
        .map(|o| o.evaluations)
        .min()
        .unwrap_or_else(|| {
            panic!(
                "{}: MINPACK never reaches the minimum from {start:?}",
                p.name
            )
        });
    (best, default)
}

/// Solves from `start` at default settings and checks the certified parameters, residual sum
/// of squares and standard deviations, stationarity, and that the solve took at most `bound`
/// residual evaluations.
fn check_certified(p: &mut Nist, label: &str, start: &[f64], bound: usize) {
    let sol = LevenbergMarquardt::new()
        .minimize(p, start)
        .expect("well-posed problem");
    let report = sol.report;
    let worst = worst_param_error(&sol.x, p);
    eprintln!(
        "{} {label}: {} residual / {} Jacobian evaluations (MINPACK {bound}), worst rel param \
         error {worst:.1e}, rss {:.11e} (certified {:.11e}), {:?}",
        p.name,
        report.residual_evaluations,
        report.jacobian_evaluations,
        report.final_cost,
        p.certified_rss,
        report.termination
    );
    assert!(
        report.termination.is_converged(),
        "{} {label}: {report:?}",
        p.name
    );
    assert!(worst < 1e-7, "{} {label}: {:?}", p.name, sol.x);
    assert!(
        rel(report.final_cost, p.certified_rss) < 1e-10,
        "{} {label}: rss {}",
        p.name,
        report.final_cost
    );
    assert!(
        report.residual_evaluations <= bound,
        "{} {label}: {} evaluations, MINPACK needs {bound}",
        p.name,
        report.residual_evaluations
    );
    let cosine = gradient_cosine(p, &sol.x);
    assert!(
        cosine < 1e-5,
        "{} {label}: gradient cosine {cosine}",
        p.name
    );
    // Standard deviations: NIST uses sigma^2 = RSS / (m - n) and (J^T J)^-1.
    let (m, n) = (p.num_residuals(), p.num_params());
    let s2 = residual_variance(report.final_cost, m, n).expect("m > n");
    let cov = covariance_at(p, &sol.x, s2).expect("full rank at the solution");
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

#[test]
fn data_match_their_certified_residual_sum_of_squares() {
    // Guards the copy of the data: the certified parameters must reproduce the certified RSS
    // (to the 11 digits NIST gives) on the stored observations.
    for model in MODELS {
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
        for (_, start) in p.clone().starts() {
            let check = check_jacobian(&mut p, start, 1e-6).expect("valid point");
            assert!(check.passes(1e-6), "{}: {check:?}", p.name);
        }
    }
}

/// The certified values from both starts at default settings, in no more residual
/// evaluations than MINPACK.
#[test]
fn certified_values_from_both_starts_within_minpacks_evaluations() {
    for model in MODELS {
        let mut p = Nist::load(model);
        for (label, start) in p.clone().starts() {
            let (bound, minpack) = minpack_bound(&p, start);
            eprintln!(
                "{} {label}: MINPACK port {} evaluations, rss {:.11e}, {}",
                p.name, minpack.evaluations, minpack.cost, minpack.termination
            );
            check_certified(&mut p, label, start, bound);
        }
    }
}

/// BoxBOD from NIST's first start: MINPACK's trust region, started with its default first
/// radius, lands on a plateau where `b2` has no influence left and reports convergence there.
/// This solver, started the same way, passes the plateau and reaches the minimum; stopped
/// after any number of evaluations, it claims convergence only at the certified minimum.
#[test]
fn boxbod_no_convergence_claimed_on_the_plateau() {
    let mut p = Nist::load(NistModel::BoxBod);
    let start = p.start1.clone();

    // The trap is real: the MINPACK port claims convergence at a point that is not stationary,
    // with several times the certified residual sum of squares.
    let minpack = Minpack::run(p.clone(), &start);
    assert!(minpack.converged, "{minpack:?}");
    assert!(minpack.cost > 5.0 * p.certified_rss, "{minpack:?}");
    let cosine = gradient_cosine(&mut p, &minpack.x);
    assert!(cosine > 0.1, "cosine {cosine} at {:?}", minpack.x);

    // MINPACK's first radius (100 times the scaled start) takes this solver onto the plateau
    // too; at every budget a convergence claim comes only with the certified answer.
    let lm = LevenbergMarquardt::new().with_initial_step_bound(100.0);
    let full = lm.minimize(&mut p, &start).expect("well-posed problem");
    assert!(full.report.termination.is_converged(), "{:?}", full.report);
    assert!(worst_param_error(&full.x, &p) < 1e-7, "{:?}", full.x);
    let mut plateau_seen = false;
    for budget in 1..=full.report.residual_evaluations {
        let sol = lm
            .with_max_evaluations(budget)
            .minimize(&mut p, &start)
            .expect("well-posed problem");
        let at_minimum = rel(sol.report.final_cost, p.certified_rss) < 1e-8;
        if sol.report.termination.is_converged() {
            assert!(
                at_minimum,
                "budget {budget}: {:?} at {:?}",
                sol.report, sol.x
            );
        } else {
            assert_eq!(sol.report.termination, Termination::MaxEvaluations);
        }
        plateau_seen |= rel(sol.report.final_cost, minpack.cost) < 1e-6;
    }
    assert!(plateau_seen, "the iteration never visits the plateau");
}

/// Started on MINPACK's plateau point itself, with tight or loose tolerances: the trust region
/// leaves the plateau and reaches the minimum, and Nielsen's damping, which cannot, does not
/// claim convergence there.
#[test]
fn started_on_the_plateau_the_solver_leaves_it_or_says_it_did_not_converge() {
    let mut p = Nist::load(NistModel::BoxBod);
    let minpack = Minpack::run(p.clone(), &p.start1.clone());
    for (ftol, xtol) in [(1e-6, 1e-9), (1e-10, 1e-6), (1e-14, 1e-12)] {
        let lm = LevenbergMarquardt::new().with_ftol(ftol).with_xtol(xtol);
        let sol = lm
            .with_gtol(1e-6)
            .minimize(&mut p, &minpack.x)
            .expect("well-posed problem");
        eprintln!(
            "from the plateau, ftol {ftol}, xtol {xtol}: {:?}",
            sol.report
        );
        assert!(sol.report.termination.is_converged(), "{:?}", sol.report);
        assert!(
            rel(sol.report.final_cost, p.certified_rss) < 1e-4,
            "ftol {ftol}, xtol {xtol}: {:?} at {:?}",
            sol.report,
            sol.x
        );
        let nielsen = lm
            .with_step_control(StepControl::Nielsen)
            .minimize(&mut p, &minpack.x)
            .expect("well-posed problem");
        let at_minimum = rel(nielsen.report.final_cost, p.certified_rss) < 1e-4;
        assert!(
            at_minimum || !nielsen.report.termination.is_converged(),
            "ftol {ftol}, xtol {xtol}: Nielsen claims {:?} at {:?}",
            nielsen.report,
            nielsen.x
        );
    }
}

/// Every convergence claim on the NIST problems, by either step control and from either start,
/// is at a stationary point, whether the solve reaches the certified values or not.
#[test]
fn every_convergence_claim_is_at_a_stationary_point() {
    let models = [
        NistModel::Misra1a,
        NistModel::Thurber,
        NistModel::Mgh09,
        NistModel::Mgh10,
        NistModel::BoxBod,
    ];
    for model in models {
        let mut p = Nist::load(model);
        for (label, start) in p.clone().starts() {
            for control in [StepControl::TrustRegion, StepControl::Nielsen] {
                for bound in [0.1, 1.0, 100.0] {
                    let sol = LevenbergMarquardt::new()
                        .with_step_control(control)
                        .with_initial_step_bound(bound)
                        .minimize(&mut p, start)
                        .expect("well-posed problem");
                    if sol.report.termination.is_converged() {
                        let cosine = gradient_cosine(&mut p, &sol.x);
                        assert!(
                            cosine < 1e-5,
                            "{} {label} {control:?} bound {bound}: {:?} with cosine {cosine}",
                            p.name,
                            sol.report
                        );
                    }
                }
            }
        }
    }
}
