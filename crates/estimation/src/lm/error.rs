//! Misuse of the solver: wrong dimensions, non-finite inputs, invalid settings.

use thiserror::Error;

/// Why a solve, a covariance or a Jacobian check could not even be attempted.
///
/// These are *misuse* errors: the problem or the configuration is inconsistent. A solve that ran
/// but did not converge is not an error; it returns a [`Report`](crate::lm::Report) whose
/// [`Termination`](crate::lm::Termination) says so.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum LmError {
    /// A vector or matrix handed over does not have the size the problem declares.
    #[error("{what} has length {found}, but the problem declares {expected}")]
    DimensionMismatch {
        /// Which quantity has the wrong size (for example `"x0"`).
        what: &'static str,
        /// The size the problem declares.
        expected: usize,
        /// The size that was given.
        found: usize,
    },
    /// The problem has no parameters or no residuals, so there is nothing to minimize.
    #[error("empty problem: {num_params} parameters and {num_residuals} residuals")]
    EmptyProblem {
        /// `num_params()` of the problem.
        num_params: usize,
        /// `num_residuals()` of the problem.
        num_residuals: usize,
    },
    /// A starting parameter is NaN or infinite.
    #[error("starting parameter x0[{index}] is not finite ({value})")]
    NonFiniteStart {
        /// Index of the offending parameter.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// A residual is NaN or infinite at the starting point (or at the point given to a helper).
    #[error("residual {index} is not finite ({value}) at the starting point")]
    NonFiniteInitialResidual {
        /// Index of the offending residual.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// A Jacobian entry is NaN or infinite at a point where the residuals are finite.
    #[error(
        "Jacobian entry ({row}, {col}) is not finite ({value}) at iteration {iteration}, \
         where the residuals are finite"
    )]
    NonFiniteJacobian {
        /// Residual index.
        row: usize,
        /// Parameter index.
        col: usize,
        /// The entry's value.
        value: f64,
        /// Number of accepted steps before this Jacobian (0 = at the start).
        iteration: usize,
    },
    /// A residual evaluated by a helper (not the solver's trial steps, which are simply
    /// rejected) is NaN or infinite.
    #[error(
        "residual {index} is not finite ({value}) at a finite-difference point of parameter {param}"
    )]
    NonFiniteResidual {
        /// Index of the offending residual.
        index: usize,
        /// Its value.
        value: f64,
        /// The parameter that was perturbed.
        param: usize,
    },
    /// A configuration value is out of its valid range.
    #[error("invalid setting {setting} = {value}: {reason}")]
    InvalidConfig {
        /// Name of the setting (for example `"ftol"`).
        setting: &'static str,
        /// The value that was given.
        value: f64,
        /// What the valid range is.
        reason: &'static str,
    },
    /// `J^T J` is singular (to working precision), so the covariance does not exist: some
    /// combination of parameters does not influence the residuals.
    #[error(
        "the Jacobian is rank deficient: singular value ratio {ratio:e} is below {threshold:e} \
         (some parameter combination is not observable)"
    )]
    RankDeficient {
        /// Smallest over largest singular value of the Jacobian.
        ratio: f64,
        /// The threshold below which it counts as zero.
        threshold: f64,
    },
    /// faer's singular value decomposition did not converge.
    #[error("the singular value decomposition of the Jacobian did not converge")]
    DecompositionFailed,
}
