//! # rollgrasp-estimation: where the fingers touch the object, from tactile data
//!
//! The estimation layer of rollgrasp. Two fingers roll on a planar object; each reports where
//! on itself it is touched (a tactile reading) and how far it has turned. From those alone
//! this crate finds where on the object the fingers touched it at the first sample
//! (equations 11 and 12 of Jia, "Grasping Curved Objects through Rolling"), and how sure that
//! answer is. It knows the shapes (the geometry layer) and nothing of motion, files or
//! control.
//!
//! The main types:
//!
//! * [`Localizer`], built from [`LocalizeOptions`]: [`Localizer::localize`] takes a
//!   [`Hand`](rollgrasp_geometry::Hand) and the [`Sample`]s and returns a [`Localization`]
//!   (the best placement, every distinct local minimum, the answers that fit equally well,
//!   the 1-sigma uncertainty, [`LocalizationWarning`]s); [`Localizer::localize_near`] is the
//!   warm-started variant.
//! * [`Strategy`], part of the options, with its own settings: [`SingleStartOptions`] and
//!   [`MultiStartOptions`] (the paper's Levenberg-Marquardt from random guesses),
//!   [`GridOptions`] (the global search that cannot miss the answer's basin) and
//!   [`FusedOptions`] (the same search with the finger offsets that the hand measures, taken
//!   from [`Sample::offset`]). The [`NoiseModel`] says how noisy the readings are.
//! * [`OnlineLocalizer`]: samples one at a time, with a verdict "certain" after each.
//! * [`LevenbergMarquardt`], the solver underneath, for any [`LeastSquaresProblem`] (cost
//!   `sum r_i^2`, no factor one half): Moré's trust region by default, Nielsen's damping
//!   update as the alternative ([`StepControl`]), convergence reported only at a stationary
//!   point ([`Termination`]); [`LocalizationProblem`] is equation (12) as one.
//!
//! Errors are [`LocalizationError`] and [`LmError`], each variant with its own message.
//!
//! ## Example
//!
//! ```
//! use rollgrasp_estimation::{
//!     GridOptions, LocalizeOptions, Localizer, Sample, Strategy, LeastSquaresProblem,
//!     LevenbergMarquardt,
//! };
//! use rollgrasp_geometry::{Curve, Hand, ShapeSpec, periodic_distance};
//!
//! let finger = ShapeSpec::Disk { radius: 0.5 }.build()?;
//! let hand = Hand {
//!     object: ShapeSpec::Ellipse { a: 2.0, b: 1.0 }.build()?,
//!     finger: finger.clone(),
//!     finger_bar: finger.clone(),
//! };
//! let object = &hand.object;
//! // Fabricated data that fit s0 = 1, s0_bar = 4 exactly: the second finger does not turn,
//! // so by equation (10) the object turned by Phi_alpha(0, u_bar) - Phi_beta(4, 4 - u_bar), and
//! // the first finger turned by that minus its own curvature terms.
//! let (s0, s0_bar) = (1.0, 4.0);
//! let samples: Vec<Sample> = (0..10)
//!     .map(|k| {
//!         let (u, u_bar) = (0.15 * k as f64, 0.1 * k as f64);
//!         let object_turn = finger.total_curvature(0.0, u_bar)
//!             - object.total_curvature(s0_bar, s0_bar - u_bar);
//!         let theta = object_turn - finger.total_curvature(0.0, u)
//!             + object.total_curvature(s0, s0 - u);
//!         Sample { t: k as f64, u, u_bar, theta, theta_bar: 0.0, offset: None }
//!     })
//!     .collect();
//! let options = LocalizeOptions::new(Strategy::Global(GridOptions::default()));
//! let mut localizer = Localizer::new(options)?;
//! let found = localizer.localize(&hand, &samples)?;
//! // An ellipse has four equally good answers; the truth is one of them.
//! assert_eq!(found.equivalent, 4);
//! let l = found.perimeter;
//! assert!(found.equivalents().iter().any(|p| {
//!     periodic_distance(p.s0, s0, l) < 1e-9 * l
//!         && periodic_distance(p.s0_bar, s0_bar, l) < 1e-9 * l
//! }));
//!
//! // The solver alone, on Rosenbrock's function as residuals r = (10 (y - x^2), 1 - x).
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
//! let solution = LevenbergMarquardt::new().minimize(&mut Rosenbrock, &[-1.2, 1.0])?;
//! assert!(solution.report.termination.is_converged());
//! assert!((solution.x[0] - 1.0).abs() < 1e-10 && (solution.x[1] - 1.0).abs() < 1e-10);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]

mod lm;
mod localization;
mod online;

// The crate's unit tests include files of the integration tests (the scene generators), which
// name the crate as a dependent would.
#[cfg(test)]
extern crate self as rollgrasp_estimation;

pub use lm::{
    DEFAULT_EVALUATIONS_PER_PARAM, DEFAULT_FTOL, DEFAULT_GTOL, DEFAULT_INITIAL_DAMPING,
    DEFAULT_INITIAL_STEP_BOUND, DEFAULT_XTOL, JacobianCheck, LeastSquaresProblem,
    LevenbergMarquardt, LmError, Loss, NormalSolver, Report, SMALL_MAX_PARAMS, Solution,
    StepControl, Termination, Workspace, check_jacobian, covariance, covariance_at,
    finite_difference_jacobian, residual_variance,
};
pub use localization::{
    Certificate, FusedOptions, GridOptions, Localization, LocalizationError, LocalizationProblem,
    LocalizationWarning, LocalizeOptions, Localizer, MAX_READING_TURNS, MultiStartOptions,
    NOISE_LEVELS, NOISE_LEVELS_ALLOWED, NoiseModel, Placement, Sample, SingleStartOptions,
    Strategy, physically_possible,
};
pub use online::{
    DEFAULT_MIN_SAMPLES, Estimate, OnlineLocalizer, OnlineOptions, Update, symmetry_order,
};
