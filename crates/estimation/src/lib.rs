//! Estimation layer of rollgrasp: a reusable Levenberg-Marquardt solver on faer, used to locate
//! the fingers on the object from tactile data (equations 11 and 12 of the paper).
//!
//! The solver ([`LevenbergMarquardt`], problems implement [`LeastSquaresProblem`]) knows
//! nothing about grasping; see the [`lm`] module for its algorithm, cost convention
//! (`sum r_i^2`, no factor one half) and the measured speed trade-offs.
//!
//! ```
//! use rollgrasp_estimation::{LeastSquaresProblem, LevenbergMarquardt, Termination};
//!
//! /// Rosenbrock's function as residuals: r = (10 (y - x^2), 1 - x), minimum 0 at (1, 1).
//! struct Rosenbrock;
//! impl LeastSquaresProblem for Rosenbrock {
//!     fn num_params(&self) -> usize { 2 }
//!     fn num_residuals(&self) -> usize { 2 }
//!     fn residuals(&mut self, p: &[f64], out: &mut [f64]) {
//!         out[0] = 10.0 * (p[1] - p[0] * p[0]);
//!         out[1] = 1.0 - p[0];
//!     }
//!     fn jacobian(&mut self, p: &[f64], mut out: faer::MatMut<'_, f64>) {
//!         out[(0, 0)] = -20.0 * p[0];
//!         out[(0, 1)] = 10.0;
//!         out[(1, 0)] = -1.0;
//!     }
//! }
//!
//! let solution = LevenbergMarquardt::new().minimize(&mut Rosenbrock, &[-1.2, 1.0])?;
//! assert!(solution.report.termination.is_converged());
//! assert!((solution.x[0] - 1.0).abs() < 1e-10 && (solution.x[1] - 1.0).abs() < 1e-10);
//! # Ok::<(), rollgrasp_estimation::LmError>(())
//! ```
#![deny(missing_docs)]

pub mod lm;
pub mod localization;
pub mod online;

pub use lm::{
    JacobianCheck, LeastSquaresProblem, LevenbergMarquardt, LmError, Loss, NormalSolver, Report,
    Solution, Termination, Workspace, check_jacobian, covariance, covariance_at,
    finite_difference_jacobian, residual_variance,
};
pub use localization::{
    FusedOptions, FusedProblem, Localizable, Localization, LocalizationError, LocalizationProblem,
    LocalizationWarning, LocalizeOptions, Localizer, NoiseModel, Placement, Sample, Strategy,
    localize, localize_fused, localize_fused_from,
};
pub use online::{Estimate, OnlineLocalizer, OnlineOptions, Update, symmetry_order};
