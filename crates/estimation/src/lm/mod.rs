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
//! Each iteration solves the damped normal equations with **Marquardt's scaling**
//!
//! ```text
//! (J^T J + lambda D) dx = -J^T r,      D = diag(J^T J)  (running maximum over iterations)
//! ```
//!
//! rather than `lambda I`, so that the iteration does not depend on the units of the parameters
//! (the NIST Misra1a problem has sensitivities that differ by five orders of magnitude). `D` is
//! kept as its running maximum, as in MINPACK (Moré, 1978), and floored at `1e-30 max(D)` so
//! that a parameter with no influence yet (a zero column) cannot make the system singular.
//!
//! The damping follows **Nielsen's update** (Madsen, Nielsen and Tingleff, *Methods for
//! non-linear least squares problems*, 2004, section 3.2): with the gain ratio
//! `rho = (C(x) - C(x + dx)) / (L(0) - L(dx))` of actual to predicted reduction, a step is taken
//! iff the cost decreases; then `lambda *= max(1/3, 1 - (2 rho - 1)^3)` and `nu = 2`; otherwise
//! `lambda *= nu` and `nu *= 2`. This is a smooth function of `rho` with no thresholds to tune,
//! cheaper per iteration than the Moré trust region of MINPACK (one Cholesky solve per trial, no
//! inner iteration for the trust-region radius), and converges on the same reference problems
//! (`tests/lm_reference.rs`). A trial point where the residuals are not finite counts as a
//! failed step, so that models which are undefined in places (exponentials that overflow) are
//! handled by shortening the step.
//!
//! A robust loss is handled by iteratively reweighted least squares, see [`Loss`].
//!
//! # Termination
//!
//! Convergence, in the spirit of MINPACK's tests (all are scale-invariant):
//! [`Termination::CostConverged`] when the actual and the predicted relative reduction are both
//! at most `ftol`; [`Termination::StepConverged`] when `|D^1/2 dx| <= xtol |D^1/2 x|`;
//! [`Termination::GradientConverged`] when the cosine between `r` and every column of `J` is at
//! most `gtol`; [`Termination::ResidualsZero`]. Failure: [`Termination::MaxEvaluations`] or
//! [`Termination::NoImprovement`]. Misuse (wrong dimensions, non-finite start, invalid
//! settings) is an [`LmError`], never a panic.
//!
//! # Speed and accuracy of the linear algebra
//!
//! All buffers live in a [`Workspace`]; [`LevenbergMarquardt::minimize_in_place`] with a
//! workspace of the right size performs no allocation. For a handful of parameters faer's
//! per-call overhead (about 0.4 us for a 2x2 Cholesky solve through its high-level API) exceeds
//! the arithmetic, so [`NormalSolver::Auto`] uses a hand-written Householder QR of the stacked
//! matrix `[J; sqrt(lambda D)]` (as MINPACK does) up to [`SMALL_MAX_PARAMS`] parameters, and
//! faer beyond: `J^T J` and `J^T r` by faer's `matmul`, the damped system by faer's blocked
//! Cholesky. QR works with the condition number of `J`; the normal equations square it, which
//! on Powell's singular function stalls the iteration near `|x| ~ 1e-8`. On well-posed
//! problems both paths give the same answers (the NIST tests run both); their speed is
//! compared in `benches/lm.rs` (group `normal_solver`): on the 7-parameter Thurber problem they
//! are within 10 % of each other.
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

pub use dense::{NormalSolver, SMALL_MAX_PARAMS};
pub use error::LmError;
pub use loss::Loss;
pub use solver::{
    DEFAULT_EVALUATIONS_PER_PARAM, DEFAULT_FTOL, DEFAULT_GTOL, DEFAULT_INITIAL_DAMPING,
    DEFAULT_XTOL, LevenbergMarquardt, Report, Solution, Termination, Workspace,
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
