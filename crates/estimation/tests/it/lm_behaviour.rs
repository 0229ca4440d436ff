//! Solver behaviour beyond the reference problems: robust losses, covariance, the Jacobian
//! checker, misuse errors and the evaluation budget.

use crate::common::lm as lm_common;

use faer::MatMut;
use lm_common::Rosenbrock;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr_free::normal;
use rollgrasp_estimation::{
    LeastSquaresProblem, LevenbergMarquardt, LmError, Loss, NormalSolver, StepControl, Termination,
    Workspace, check_jacobian, covariance, covariance_at, residual_variance,
};

/// Box-Muller, so that the test needs no extra dependency for Gaussian noise.
mod rand_distr_free {
    use rand::Rng;
    pub fn normal(rng: &mut impl Rng) -> f64 {
        let u1: f64 = rng.random_range(f64::MIN_POSITIVE..1.0);
        let u2: f64 = rng.random();
        (-2.0 * u1.ln()).sqrt() * (2.0 * core::f64::consts::PI * u2).cos()
    }
}

/// Straight line `y = a + b t` through data: residuals `a + b t_i - y_i`.
#[derive(Clone)]
struct Line {
    t: Vec<f64>,
    y: Vec<f64>,
}

impl LeastSquaresProblem for Line {
    fn num_params(&self) -> usize {
        2
    }
    fn num_residuals(&self) -> usize {
        self.t.len()
    }
    fn residuals(&mut self, x: &[f64], out: &mut [f64]) {
        for ((o, t), y) in out.iter_mut().zip(&self.t).zip(&self.y) {
            *o = x[0] + x[1] * t - y;
        }
    }
    fn jacobian(&mut self, _x: &[f64], mut out: MatMut<'_, f64>) {
        for (i, t) in self.t.iter().enumerate() {
            out[(i, 0)] = 1.0;
            out[(i, 1)] = *t;
        }
    }
}

fn noisy_line(seed: u64, n: usize) -> Line {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let t: Vec<f64> = (0..n).map(|i| i as f64 / (n - 1) as f64 * 10.0).collect();
    let y = t
        .iter()
        .map(|t| 1.5 - 0.7 * t + 0.05 * normal(&mut rng))
        .collect();
    Line { t, y }
}

#[test]
fn robust_losses_reduce_the_pull_of_an_outlier() {
    let clean = noisy_line(7, 30);
    let mut dirty = clean.clone();
    dirty.y[12] += 50.0; // one gross outlier
    let start = [0.0, 0.0];
    let fit = |loss: Loss, p: &mut Line| {
        LevenbergMarquardt::new()
            .with_loss(loss)
            .minimize(p, &start)
            .expect("well-posed")
    };
    let reference = fit(Loss::Squared, &mut clean.clone()).x;
    let squared = fit(Loss::Squared, &mut dirty.clone());
    let err = |x: &[f64]| ((x[0] - reference[0]).powi(2) + (x[1] - reference[1]).powi(2)).sqrt();
    let e_sq = err(&squared.x);
    assert!(
        e_sq > 0.5,
        "the outlier should spoil plain least squares: {e_sq}"
    );
    for loss in [Loss::Huber { delta: 0.1 }, Loss::Cauchy { scale: 0.1 }] {
        let robust = fit(loss, &mut dirty.clone());
        assert!(
            robust.report.termination.is_converged(),
            "{loss:?}: {:?}",
            robust.report
        );
        let e = err(&robust.x);
        assert!(e < 0.05 * e_sq, "{loss:?}: error {e} vs squared {e_sq}");
        // The reported cost is the robust one, smaller than the squared cost of the same point.
        let mut r = vec![0.0; dirty.t.len()];
        dirty.clone().residuals(&robust.x, &mut r);
        let sq: f64 = r.iter().map(|v| v * v).sum();
        let rc: f64 = r.iter().map(|&v| loss.cost(v)).sum();
        assert!((robust.report.final_cost - rc).abs() <= 1e-12 * rc);
        assert!(rc < sq);
    }
}

#[test]
fn losses_agree_with_squares_for_small_residuals() {
    for loss in [Loss::Huber { delta: 1.0 }, Loss::Cauchy { scale: 1.0 }] {
        let r = 1e-4;
        assert!((loss.cost(r) - r * r).abs() < 1e-6 * r * r, "{loss:?}");
        assert!((loss.weight(r) - 1.0).abs() < 1e-7, "{loss:?}");
        assert!(loss.weight(100.0) < 0.02, "{loss:?}");
    }
}

#[test]
fn covariance_matches_the_linear_regression_closed_form() {
    let mut line = noisy_line(11, 25);
    let sol = LevenbergMarquardt::new()
        .minimize(&mut line, &[0.0, 0.0])
        .expect("well-posed");
    let n = line.t.len() as f64;
    // Closed form for y = a + b t: var(b) = s2 / Sxx, var(a) = s2 (1/n + tbar^2 / Sxx),
    // cov(a, b) = -s2 tbar / Sxx, with s2 = RSS / (n - 2).
    let tbar = line.t.iter().sum::<f64>() / n;
    let sxx: f64 = line.t.iter().map(|t| (t - tbar).powi(2)).sum();
    let s2 = residual_variance(sol.report.final_cost, line.t.len(), 2).expect("n > 2");
    let cov = covariance_at(&mut line, &sol.x, s2).expect("full rank");
    let expect = [
        [s2 * (1.0 / n + tbar * tbar / sxx), -s2 * tbar / sxx],
        [-s2 * tbar / sxx, s2 / sxx],
    ];
    for i in 0..2 {
        for j in 0..2 {
            let (got, want) = (cov[(i, j)], expect[i][j]);
            assert!(
                (got - want).abs() < 1e-12 * want.abs(),
                "({i},{j}): {got} vs {want}"
            );
        }
    }
    // The fit itself is the closed-form regression.
    let ybar = line.y.iter().sum::<f64>() / n;
    let sxy: f64 = line
        .t
        .iter()
        .zip(&line.y)
        .map(|(t, y)| (t - tbar) * (y - ybar))
        .sum();
    let b = sxy / sxx;
    assert!((sol.x[1] - b).abs() < 1e-10 && (sol.x[0] - (ybar - b * tbar)).abs() < 1e-10);
}

#[test]
fn covariance_rejects_a_rank_deficient_jacobian() {
    // Two identical columns: only their sum is observable.
    let j = faer::mat![[1.0, 1.0], [2.0, 2.0], [3.0, 3.0]];
    assert!(matches!(
        covariance(j.as_ref(), 1.0),
        Err(LmError::RankDeficient { .. })
    ));
    let ok = faer::mat![[1.0, 0.0], [0.0, 2.0], [0.0, 0.0]];
    let c = covariance(ok.as_ref(), 4.0).expect("full rank");
    assert!((c[(0, 0)] - 4.0).abs() < 1e-14 && (c[(1, 1)] - 1.0).abs() < 1e-14);
    assert!(matches!(
        covariance(ok.as_ref(), f64::NAN),
        Err(LmError::InvalidConfig { .. })
    ));
}

/// Rosenbrock with a sign error in one Jacobian entry.
struct WrongJacobian;
impl LeastSquaresProblem for WrongJacobian {
    fn num_params(&self) -> usize {
        2
    }
    fn num_residuals(&self) -> usize {
        2
    }
    fn residuals(&mut self, x: &[f64], out: &mut [f64]) {
        Rosenbrock.residuals(x, out);
    }
    fn jacobian(&mut self, x: &[f64], mut out: MatMut<'_, f64>) {
        Rosenbrock.jacobian(x, out.as_mut());
        out[(1, 0)] = 1.0; // should be -1
    }
}

#[test]
fn check_jacobian_accepts_the_right_one_and_flags_a_wrong_one() {
    let x = [0.3, -0.8];
    let good = check_jacobian(&mut Rosenbrock, &x, 1e-6).expect("valid point");
    assert!(good.passes(1e-7), "{good:?}");
    let bad = check_jacobian(&mut WrongJacobian, &x, 1e-6).expect("valid point");
    assert!(!bad.passes(1e-3), "{bad:?}");
    assert_eq!(bad.worst, (1, 0));
    assert!((bad.worst_analytic - 1.0).abs() < 1e-12 && (bad.worst_numeric + 1.0).abs() < 1e-6);
    assert!((bad.max_abs_error - 2.0).abs() < 1e-6);
}

#[test]
fn misuse_is_an_error() {
    let lm = LevenbergMarquardt::new();
    assert!(matches!(
        lm.minimize(&mut Rosenbrock, &[1.0, 2.0, 3.0]),
        Err(LmError::DimensionMismatch {
            expected: 2,
            found: 3,
            ..
        })
    ));
    assert!(matches!(
        lm.minimize(&mut Rosenbrock, &[f64::NAN, 1.0]),
        Err(LmError::NonFiniteStart { index: 0, .. })
    ));
    assert!(matches!(
        lm.with_ftol(-1.0).minimize(&mut Rosenbrock, &[0.0, 0.0]),
        Err(LmError::InvalidConfig {
            setting: "ftol",
            ..
        })
    ));
    for bound in [0.0, -1.0, f64::INFINITY, f64::NAN] {
        assert!(matches!(
            lm.with_initial_step_bound(bound)
                .minimize(&mut Rosenbrock, &[0.0, 0.0]),
            Err(LmError::InvalidConfig {
                setting: "initial_step_bound",
                ..
            })
        ));
    }
    assert!(matches!(
        lm.with_loss(Loss::Huber { delta: 0.0 })
            .minimize(&mut Rosenbrock, &[0.0, 0.0]),
        Err(LmError::InvalidConfig { .. })
    ));
    assert!(matches!(
        check_jacobian(&mut Rosenbrock, &[0.0], 1e-6),
        Err(LmError::DimensionMismatch { .. })
    ));
    // The residuals of sqrt(x) at x = -1 are NaN: an error at the start, a rejected step later.
    struct Sqrt;
    impl LeastSquaresProblem for Sqrt {
        fn num_params(&self) -> usize {
            1
        }
        fn num_residuals(&self) -> usize {
            1
        }
        fn residuals(&mut self, x: &[f64], out: &mut [f64]) {
            out[0] = x[0].sqrt() - 0.1;
        }
        fn jacobian(&mut self, x: &[f64], mut out: MatMut<'_, f64>) {
            out[(0, 0)] = 0.5 / x[0].sqrt();
        }
    }
    assert!(matches!(
        lm.minimize(&mut Sqrt, &[-1.0]),
        Err(LmError::NonFiniteInitialResidual { index: 0, .. })
    ));
    // From x = 4 the first Gauss-Newton step overshoots below zero; the solver must recover,
    // with either step control.
    for lm in [lm, lm.with_step_control(StepControl::Nielsen)] {
        let sol = lm.minimize(&mut Sqrt, &[4.0]).expect("finite start");
        assert!(sol.report.termination.is_converged(), "{:?}", sol.report);
        assert!((sol.x[0] - 0.01).abs() < 1e-10, "{:?}", sol.x);
    }
}

#[test]
fn the_evaluation_budget_gives_a_non_converged_termination() {
    let sol = LevenbergMarquardt::new()
        .with_max_evaluations(5)
        .minimize(&mut Rosenbrock, &[-1.2, 1.0])
        .expect("valid");
    assert_eq!(sol.report.termination, Termination::MaxEvaluations);
    assert!(!sol.report.termination.is_converged());
    assert_eq!(sol.report.residual_evaluations, 5);
    // The returned point is the best seen, never worse than the start.
    assert!(sol.report.final_cost <= sol.report.initial_cost);
}

#[test]
fn a_reused_workspace_gives_identical_results() {
    let lm = LevenbergMarquardt::new();
    let fresh = lm.minimize(&mut Rosenbrock, &[-1.2, 1.0]).expect("valid");
    let mut ws = Workspace::new();
    // Use the workspace for a differently sized problem first.
    lm.minimize_with(&mut noisy_line(1, 10), &[0.0, 0.0], &mut ws)
        .expect("valid");
    let mut x = [-1.2, 1.0];
    let report = lm
        .minimize_in_place(&mut Rosenbrock, &mut x, &mut ws)
        .expect("valid");
    assert_eq!(report, fresh.report);
    assert_eq!(x.to_vec(), fresh.x);
}

/// Nielsen's damping with either normal-equation implementation, and the trust region, find
/// the same minimum.
#[test]
fn both_normal_solvers_and_both_step_controls_find_the_same_minimum() {
    let mut line = noisy_line(3, 40);
    let nielsen = LevenbergMarquardt::new().with_step_control(StepControl::Nielsen);
    let a = nielsen
        .with_normal_solver(NormalSolver::Small)
        .minimize(&mut line, &[5.0, 5.0])
        .expect("valid");
    let b = nielsen
        .with_normal_solver(NormalSolver::Faer)
        .minimize(&mut line, &[5.0, 5.0])
        .expect("valid");
    let c = LevenbergMarquardt::new()
        .minimize(&mut line, &[5.0, 5.0])
        .expect("valid");
    for other in [&b, &c] {
        assert!(
            other.report.termination.is_converged(),
            "{:?}",
            other.report
        );
        for (u, v) in a.x.iter().zip(&other.x) {
            assert!((u - v).abs() < 1e-10, "{:?} vs {:?}", a.x, other.x);
        }
    }
}

/// Fewer residuals than parameters: `x0 + x1 = 3` and `x0 - x1 = 1` in one residual each with a
/// third parameter that no residual sees. Both step controls reach a zero residual, and the
/// unseen parameter stays where it started (to rounding: Nielsen's update damps its zero column
/// by the floor of the scaling only).
#[test]
fn an_underdetermined_problem_converges_with_either_step_control() {
    struct Under;
    impl LeastSquaresProblem for Under {
        fn num_params(&self) -> usize {
            3
        }
        fn num_residuals(&self) -> usize {
            2
        }
        fn residuals(&mut self, x: &[f64], out: &mut [f64]) {
            out[0] = x[0] + x[1] - 3.0;
            out[1] = (x[0] - x[1] - 1.0) * (1.0 + x[0] * x[0]);
        }
        fn jacobian(&mut self, x: &[f64], mut out: MatMut<'_, f64>) {
            let d = x[0] - x[1] - 1.0;
            out[(0, 0)] = 1.0;
            out[(0, 1)] = 1.0;
            out[(1, 0)] = 1.0 + x[0] * x[0] + 2.0 * x[0] * d;
            out[(1, 1)] = -(1.0 + x[0] * x[0]);
        }
    }
    for control in [StepControl::TrustRegion, StepControl::Nielsen] {
        let sol = LevenbergMarquardt::new()
            .with_step_control(control)
            .minimize(&mut Under, &[0.0, 0.0, 5.0])
            .expect("valid");
        assert!(
            sol.report.termination.is_converged(),
            "{control:?}: {:?}",
            sol.report
        );
        assert!(
            sol.report.final_cost < 1e-20,
            "{control:?}: {:?}",
            sol.report
        );
        assert!((sol.x[0] - 2.0).abs() < 1e-9 && (sol.x[1] - 1.0).abs() < 1e-9);
        assert!((sol.x[2] - 5.0).abs() < 1e-9, "{control:?}: {:?}", sol.x);
    }
}
