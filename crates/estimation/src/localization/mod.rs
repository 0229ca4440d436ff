//! Finger localization: where on the object two rolling fingers touched it at `t_0`, from their
//! tactile readings and rotations (equations 11 and 12), with or without the finger offsets
//! that the hand measures.
//!
//! Two fingers with boundaries `alpha`, `alpha_bar` roll on an object with boundary `beta`.
//! At `t_0` they touch it at the unknown positions `s0` and `s0_bar`. Each [`Sample`] holds the
//! readings `u_k`, `u_bar_k` (positions on the fingers, wrapped into `[0, L_finger)` as a
//! sensor gives them) and the finger rotations `theta_k`, `theta_bar_k` since `t_0`. Readings
//! are unwrapped by the shortest step between consecutive samples; rolling without slipping
//! moves the object contacts to `s_i = s0 - (u_i - u_0)`. Equation (10) for each finger, with
//! the object's rotation eliminated, gives one equation per sample `i = 1..n`;
//! [`LocalizationProblem`] has their residuals `r_i = f_i - d_i` and the analytic Jacobian,
//! and the cost is `sum r_i^2` (equation 12).
//!
//! The modules, each one idea: `types` (samples, noise model, placements, the result and its
//! warnings), `options` (the strategies and their settings), `error`, `problem` (equation
//! (12)'s residuals), `localizer` (the entry point and the strategies from random starts),
//! `global` and `grid` (the global search on equation (12)), `certify` (its branch and bound), `finish` (the distinct minima,
//! the generalized least-squares estimate, the covariance, the warnings), and `fused`
//! (equation (12) plus the offsets: its problem, search and grid). What the search does and
//! why is documented on the public items, where rustdoc shows it: [`Strategy`],
//! [`GridOptions`], [`FusedOptions`], [`Localization`] and [`NoiseModel`].

mod certify;
mod error;
mod finish;
mod fused;
mod global;
mod grid;
mod localizer;
mod noise;
mod options;
mod physical;
pub(crate) mod problem;
mod types;

#[cfg(test)]
mod bound_tests;
#[cfg(test)]
mod symmetry_tests;

pub use error::LocalizationError;
pub(crate) use finish::{COST_FLOOR_PER_EQUATION, INDISTINGUISHABLE_VARIANCES, invert_information};
pub use localizer::Localizer;
pub(crate) use noise::{capacitance, inverse_2x2, minus_woodbury};
pub use options::{
    FusedOptions, GridOptions, LocalizeOptions, MultiStartOptions, NOISE_LEVELS,
    NOISE_LEVELS_ALLOWED, SingleStartOptions, Strategy,
};
pub use physical::physically_possible;
pub use problem::{LocalizationProblem, MAX_READING_TURNS};
pub use types::{Certificate, Localization, LocalizationWarning, NoiseModel, Placement, Sample};
