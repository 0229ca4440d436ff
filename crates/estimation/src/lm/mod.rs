//! A Levenberg-Marquardt solver for small dense nonlinear least-squares problems, on faer.
//!
//! # Cost convention
//!
//! The cost is `C(x) = sum_i r_i(x)^2`, **without** the factor one half that many texts (and
//! the `levenberg-marquardt` crate) use, so that it is equation (12) of the paper as it stands.
//! With a robust [`Loss`] it is `sum_i rho(r_i^2)`, which equals the former for small residuals.
//! [`Report::initial_cost`] and [`Report::final_cost`] are in this convention.
//!
//! # Algorithm
//!
//! Each step solves the damped least-squares problem with **Marquardt's scaling**
//!
//! ```text
//! min |J dx + r|^2 + lambda |D^1/2 dx|^2,     D = diag(J^T J)  (running maximum over iterations)
//! ```
//!
//! rather than `lambda I`, so that the iteration does not depend on the units of the parameters
//! (the NIST Misra1a problem has sensitivities that differ by five orders of magnitude). `D` is
//! kept as its running maximum, as in MINPACK (Moré, *The Levenberg-Marquardt algorithm:
//! implementation and theory*, 1978), and floored at `1e-30 max(D)` so that a parameter with no
//! influence yet (a zero column) cannot make the system singular. [`StepControl`] says how the
//! damping `lambda` is chosen.
//!
//! **Moré's trust region** ([`StepControl::TrustRegion`], the default; MINPACK's `lmder` and
//! `lmpar`): `J` is factored once per Jacobian by Householder QR with column pivoting; the solver
//! keeps a region `|D^1/2 dx| <= delta` and takes the Gauss-Newton step (`lambda = 0`) when it
//! fits, otherwise the damping whose step is as long as the region (a safeguarded Newton search on
//! `lambda`, each try a Givens update of `R`, usually one to three tries). With the gain ratio
//! `rho = (C(x) - C(x + dx)) / (L(0) - L(dx))` of actual to predicted reduction, `delta` becomes
//! twice the step's length when `rho >= 3/4` (or the step was Gauss-Newton) and shrinks by a factor
//! between 1/10 and 1/2 when `rho <= 1/4`; a step is taken when `rho >= 1e-4`. The first region is
//! [`DEFAULT_INITIAL_STEP_BOUND`] (1) times `|D^1/2 x0|`, not MINPACK's 100: on NIST's BoxBOD from
//! its first start, the long first steps that 100 allows take the exponential `exp(-b2 x)` to where
//! it vanishes, where MINPACK stops and this solver needs a detour (below); with 1 the reference
//! problems need about as many evaluations, or far fewer (MGH09 from its first start), see
//! `docs/results.md`. Controlling the step length rather than the damping is what a long curved
//! valley needs: on NIST's MGH10 from its first start Nielsen's update (below) settles on a far
//! plateau of the valley and spends thousands of evaluations, where the trust region needs fewer
//! than MINPACK.
//!
//! **A plateau**: when a step does not raise the cost and changes it by less than `ftol` although
//! the point is not stationary (see Termination) — the linear model promises a reduction that
//! short steps cannot show, as where an exponential has vanished — the region grows tenfold
//! instead of shrinking, and once a longer step has failed it is bisected geometrically between
//! the two lengths, until a step reduces the cost (on BoxBOD this finds the way back from
//! MINPACK's stopping point) or the two lengths are within 10 % of each other
//! ([`Termination::NoImprovement`]).
//!
//! **Nielsen's update** ([`StepControl::Nielsen`]; Madsen, Nielsen and Tingleff, *Methods for
//! non-linear least squares problems*, 2004, section 3.2), from `lambda =`
//! [`DEFAULT_INITIAL_DAMPING`]: a step is taken iff the cost decreases; then
//! `lambda *= max(1/3, 1 - (2 rho - 1)^3)` and `nu = 2`; otherwise `lambda *= nu` and
//! `nu *= 2`. It is a smooth function of `rho` with no thresholds to tune and one linear solve
//! per trial, and on well-conditioned problems it needs about as many evaluations as the trust
//! region (each of its trials costs less, see `docs/results.md`); it cannot leave a plateau
//! (the damping only grows there) and is slow in curved valleys.
//!
//! With either, a trial point where the residuals are not finite counts as a failed step, so
//! that models which are undefined in places (exponentials that overflow) are handled by
//! shortening the step. A robust loss is handled by iteratively reweighted least squares, see
//! [`Loss`].
//!
//! # Termination
//!
//! Every claim of convergence means a stationary point. The point is **stationary** when the
//! full Gauss-Newton step of the linear model at it would reduce `|r|^2` by at most
//! `max(ftol, 1e-10)` of it (the cosine between `r` and the range of `J` is at most `1e-5`
//! for the default `ftol`; tighter would be below the rounding of the cost on some of NIST's
//! problems), or when that step is at most `xtol |D^1/2 x|` long (the test that applies
//! when the residuals vanish at the solution, where the cosine stays of order one).
//!
//! * [`Termination::GradientConverged`]: the cosine between `r` and every column of `J` is at
//!   most `gtol` (MINPACK's scale-invariant test).
//! * [`Termination::CostConverged`]: the actual and the predicted relative reduction of a step
//!   are at most `ftol` (MINPACK's test), at a stationary point.
//! * [`Termination::StepConverged`]: the trust region's radius (Nielsen: the scaled step) is at
//!   most `xtol |D^1/2 x|`, at a stationary point.
//! * [`Termination::ResidualsZero`].
//!
//! A small reduction or a short step alone also happens away from a minimum: on BoxBOD's
//! plateau, at nine times the certified residual sum of squares, MINPACK stops with its cost
//! test; this solver goes on. Failure: [`Termination::MaxEvaluations`], or
//! [`Termination::NoImprovement`] (no representable step reduces the cost: Nielsen's damping
//! grew beyond `1e16`, or the trust region's last step moved no parameter by more than `xtol`
//! of itself, or its plateau search closed). Misuse (wrong dimensions, non-finite start,
//! invalid settings) is an [`LmError`], never a panic.
//!
//! # Speed and accuracy of the linear algebra
//!
//! All buffers live in a [`Workspace`]; [`LevenbergMarquardt::minimize_in_place`] with a
//! workspace of the right size performs no allocation. The trust region's QR and Givens
//! updates are hand-written (MINPACK's `qrfac`, `lmpar`, `qrsolv`). For Nielsen's update the
//! [`NormalSolver`] chooses: for a handful of parameters faer's per-call overhead exceeds the
//! arithmetic, so [`NormalSolver::Auto`] uses a hand-written Householder QR of the stacked
//! matrix `[J; sqrt(lambda D)]` up to [`SMALL_MAX_PARAMS`] parameters, and faer beyond: `J^T J`
//! and `J^T r` by faer's `matmul`, the damped system by faer's blocked Cholesky. QR works with
//! the condition number of `J`; the normal equations square it, which on Powell's singular
//! function stalls the iteration near `|x| ~ 1e-8`. On well-posed problems both paths give
//! the same answers (the NIST tests run both); their speed is compared in `benches/lm.rs`
//! (group `normal_solver`, numbers in `docs/results.md`).
//!
//! The [`covariance`] uses the SVD of `J`, never `(J^T J)^-1`, where squaring the condition
//! number would cost digits of the answer itself.
//!
//! # Example
//!
//! See [`LevenbergMarquardt`].

mod dense;
mod error;
mod loss;
mod solver;
mod stats;
mod trust;

pub use dense::{NormalSolver, SMALL_MAX_PARAMS};
pub use error::LmError;
pub use loss::Loss;
pub use solver::{
    DEFAULT_EVALUATIONS_PER_PARAM, DEFAULT_FTOL, DEFAULT_GTOL, DEFAULT_INITIAL_DAMPING,
    DEFAULT_INITIAL_STEP_BOUND, DEFAULT_XTOL, LevenbergMarquardt, Report, Solution, StepControl,
    Termination, Workspace,
};
pub use stats::{
    JacobianCheck, check_jacobian, covariance, covariance_at, finite_difference_jacobian,
    residual_variance,
};

/// A nonlinear least-squares problem: minimize `sum_i rho(r_i(x)^2)` over `x`.
///
/// The solver calls [`jacobian`](Self::jacobian) only at a point where it has just called
/// [`residuals`](Self::residuals), so an implementation may cache intermediate results of the
/// residuals for the Jacobian (compare `x` to be safe: helpers such as [`check_jacobian`] do not
/// make that promise).
pub trait LeastSquaresProblem {
    /// Number of parameters `n` (the length of `x`).
    fn num_params(&self) -> usize;
    /// Number of residuals `m`.
    fn num_residuals(&self) -> usize;
    /// Writes the residuals at `x` into `out` (length [`num_residuals`](Self::num_residuals)).
    ///
    /// Non-finite values are allowed at trial points (the step is then rejected) but not at the
    /// starting point.
    fn residuals(&mut self, x: &[f64], out: &mut [f64]);
    /// Writes the Jacobian `d r_i / d x_j` at `x` into `out` (`m x n`, zero-filled on entry by
    /// the solver, so a sparse Jacobian need only write its non-zeros).
    fn jacobian(&mut self, x: &[f64], out: faer::MatMut<'_, f64>);
}

impl<P: LeastSquaresProblem + ?Sized> LeastSquaresProblem for &mut P {
    fn num_params(&self) -> usize {
        (**self).num_params()
    }
    fn num_residuals(&self) -> usize {
        (**self).num_residuals()
    }
    fn residuals(&mut self, x: &[f64], out: &mut [f64]) {
        (**self).residuals(x, out);
    }
    fn jacobian(&mut self, x: &[f64], out: faer::MatMut<'_, f64>) {
        (**self).jacobian(x, out);
    }
}
