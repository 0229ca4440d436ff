//! Finger localization: where on the object two rolling fingers touched it at `t_0`, from their
//! tactile readings and rotations alone (paper section 3.2, equations 11 and 12).
//!
//! # The problem
//!
//! Two fingers with boundaries `alpha`, `alpha_bar` roll on an object with boundary `beta`
//! (CONTRACT section 2). At `t_0` they touch it at the unknown positions `s0` and `s0_bar`.
//! Each [`Sample`] holds the readings `u_k`, `u_bar_k` (positions on the fingers, wrapped into
//! `[0, L_finger)` as a sensor gives them) and the finger rotations `theta_k`, `theta_bar_k`
//! since `t_0`. Readings are unwrapped by the shortest step between consecutive samples;
//! rolling without slipping moves the object contacts to `s_i = s0 - (u_i - u_0)`.
//! Equation (10) for each finger, with the object's rotation eliminated, gives one equation
//! per sample `i = 1..n`; [`LocalizationProblem`] has their residuals `r_i = f_i - d_i` and
//! the analytic Jacobian, and the cost is `sum r_i^2` (equation 12).
//!
//! # Strategies
//!
//! * [`Strategy::SingleStart`]: Levenberg-Marquardt from one guess (the paper). The cost has
//!   many local minima; the basin of the truth is often only a tenth of the perimeter wide, so
//!   a random guess usually fails.
//! * [`Strategy::MultiStart`]: the paper's remedy, the best of several seeded random guesses.
//! * [`Strategy::Global`] (the default): a grid search that cannot miss the basin of the
//!   answer, refined by Levenberg-Marquardt. The rest of this section explains it.
//! * [`Strategy::Fused`]: the same search on equation (12) plus the measured finger offsets
//!   ([`Sample::offset`]), two more equations per sample that tell apart placements
//!   equation (12) cannot ([below](#fused-localization)).
//!   [`Strategy::for_samples`] picks it when every sample has an offset, as the command line
//!   and the simulator do.
//!
//! # The global search, and why no basin can hide between grid points
//!
//! `f_i` separates: `f_i(a, b) = F_i(a) - G_i(b)` with `F_i(a) = Phi_beta(a, a - du_i)` and
//! `G_i(b) = Phi_beta(b, b - du_bar_i)`. On the grid `a_j = j h`, `b_l = l h`, `h = L / M`,
//!
//! ```text
//! C(a_j, b_l) = sum_i (F~_ji - G_li)^2 = |F~_j|^2 + |G_l|^2 - 2 (F~ G^T)_jl,   F~_ji = F_i(a_j) - d_i
//! ```
//!
//! so the whole `M x M` grid costs one `M x n` by `n x M` matrix product (faer) and the row
//! norms. `F~` and `G` need the tangent angle at every `a_j - du_i`; rather than `2 M n` curve
//! evaluations, the angle and the curvature (its derivative) are evaluated once at the `M`
//! nodes and `phi(a_j - du_i)` is interpolated by cubic Hermite, which is exact at the nodes and
//! good to `h^4 max|k'''| / 384`; the shift `du_i` is the same for every `j`, so this is a
//! vectorized stencil. The grid only has to find the basins: Levenberg-Marquardt on the exact
//! residuals then gives the answer to full precision.
//!
//! **Resolution.** `dr_i / da = k_beta(a - du_i) - k_beta(a)` and likewise in `b`, so every
//! residual changes at a rate of at most `Dk = k_max - k_min`, the curvature spread of the
//! object, in either coordinate, however the fingers rolled. Every point `x` has a node within
//! `h / 2` in each coordinate, where each residual differs from `r_i(x)` by at most
//! `eps = Dk h`. The grid side is chosen as `M = ceil(L Dk / eps)` for a target `eps`
//! ([`LocalizeOptions::grid_resolution`], default [`DEFAULT_GRID_RESOLUTION`] rad), clamped to
//! `[32, 1024]`. Once the grid is built, the band below uses the rate of each residual as
//! measured on it, `A_i = max_j |k(a_j - du_i) - k(a_j)|` plus the largest change of `k` from
//! one node to the next (for what happens between nodes), capped at `Dk`: a finger that rolled
//! little moves its residuals slowly. With `B_i` the same for the second finger, the residual
//! vector at the nearest node is within `band = (h / 2) sqrt(sum_i (A_i + B_i)^2)` of `r(x)`.
//!
//! **No hiding.** Let `C*` be the lowest cost after refinement. Any point with cost at most
//! `C*`, in particular the global minimum and each of its symmetric copies, has a node with
//! `sqrt(C) <= sqrt(C*) + band` next to it. Descending on the grid from that node never leaves
//! this band, and ends at a grid local minimum inside the band. Every grid local minimum of
//! the band is refined, or is a symmetric copy of one that is (on a symmetric object, below),
//! in order of grid cost (the band shrinks as `C*` drops), as are the
//! [`LocalizeOptions::refine`] cheapest ones regardless of the band, so that other local
//! minima are reported too. So an answer as good as the best cannot sit unrefined between grid
//! points. It can still be missed by a refinement from inside its band that wanders off, and
//! that does happen: when a finger rolled little, one direction is weakly determined, the
//! basin of the answer is a thin valley narrower than a grid cell, and another local minimum
//! can lie on the valley floor a fraction of a cell to a few cells away (4 in 1,000 of the
//! study's noise-free scenes). The node next to the answer then descends into that neighbour,
//! and so does its refinement; a finer uniform grid only moves the problem to other scenes.
//! So the answers that may be as good as the best are searched once more on a fine window
//! (spacing `h / 8`, 3 cells either side, exact cost, separated as above) and every local
//! minimum of the window is refined; a narrow basin beside an answer that is not among the
//! best can still be missed.
//!
//! If the band holds more than [`LocalizeOptions::max_refine`] grid minima (the grid
//! is too coarse for the data), a warning says so. In practice the refinements cost more than
//! the grid, which is why `eps` is as small as the default: on the Figure 6 scene `M = 160`,
//! the band admits 4 of the grid's 16 local minima, and 4 refinements (3 of which end at the
//! truth) plus one polish take about two thirds of the time.
//!
//! Each refinement first runs with [`LocalizeOptions::screening`] (loose tolerances: in a
//! basin whose minimum has a non-zero cost Levenberg-Marquardt converges only linearly), and
//! the candidates that may be as good as the best are then polished with
//! [`LocalizeOptions::solver`].
//!
//! **Symmetric objects.** When the object has a rotational symmetry that the geometry builds
//! exactly ([`Shape::symmetry_shift`]: an ellipse's half turn, `P = L / 2`), every answer has
//! copies shifted by `P` in either coordinate with the same residuals (equation (11) sees only
//! differences of tangent angle along each contact's path, which the rotation keeps), and so
//! does the whole landscape. When `P` is a whole number of grid cells (the default grid side
//! is a multiple of 8; a [`LocalizeOptions::grid_size`] may not be) so is the grid's, and a
//! grid minimum next to a shifted copy of a refined grid minimum is not refined again. Only
//! one answer of each symmetric family is polished, each answer is shifted to its copies
//! (cost evaluated there), and the fine window below is searched around one copy of each
//! answer. The same minima are reported, at about a quarter of the refinements (on the
//! ellipse of `tests/fused.rs`, 24 runs instead of 92; `tests/localization_symmetry.rs`
//! checks the answers against the same search blind to the symmetry and against random
//! starts).
//!
//! On the Figure 6 scene (18 equations) the whole search takes about 160 us of CPU time on
//! the shared 2-core development machine (`benches/localization.rs`), against 2 ms for 20
//! random starts; most of the rest of a refinement is the curve evaluations (38 per residual
//! evaluation).
//!
//! # Fused localization
//!
//! With the offsets, the residuals are equation (12)'s followed by the weighted differences
//! between the predicted and the measured offsets ([`FusedProblem`]). Its search runs on
//! equation (12)'s grid and prunes with it: the fused cost is equation (12)'s plus a
//! non-negative term, so every placement as good as the best fused answer found so far lies
//! where equation (12)'s grid cost is within its band of that answer's cost, and only there
//! is the offset term evaluated and its minima refined. The argument, and the costs, are in
//! the documentation of [`localize_fused`].
//!
//! # Output
//!
//! A [`Localization`]: the best placement in `[0, L)`, its cost, and every distinct local
//! minimum found (`solutions`, sorted by cost, duplicates mod `L` removed). The first
//! [`Localization::equivalent`] of them fit the data equally well within the noise: an object
//! with `k`-fold rotational symmetry gives `k^2` of them (an ellipse 4, since `s0` and `s0_bar`
//! may each move by `L / 2`), and the data cannot tell them apart. The 1-sigma uncertainty
//! comes from the Jacobian and the [`NoiseModel`] (or from the residuals when the noise model
//! is zero), and [`LocalizationWarning`]s flag nearly unobservable problems.
//!
//! # Noise
//!
//! Every equation compares sample `i` with sample 0, so the noise of the first readings `u_0`,
//! `u_bar_0` enters all of them: the residuals are correlated, with the covariance
//! [`LocalizationProblem::residual_covariance`]. When the noise model is given, the equally
//! good answers are therefore moved to the generalized least-squares estimate (residuals
//! whitened by that covariance), whose spread is the Cramer-Rao bound `(J^T S^-1 J)^-1`; the
//! plain minimum of equation (12) spreads 1.5 to 1.9 times wider on the Figure 6 scene
//! (`tests/localization_noise.rs`). The reported `cost` is always equation (12) at the
//! reported placement. Without a noise model the estimate is the minimum of equation (12) and
//! the uncertainty `sigma^2 (J^T J)^-1`, with `sigma^2 = cost / (n - 2)`.
//!
//! ```
//! use rollgrasp_estimation::{LocalizeOptions, Sample, Strategy, localize};
//! use rollgrasp_geometry::{Curve, ShapeSpec};
//!
//! let object = ShapeSpec::Ellipse { a: 2.0, b: 1.0 }.build()?;
//! let finger = ShapeSpec::Disk { radius: 0.5 }.build()?;
//! // Fabricated data that fits s0 = 1, s0_bar = 4 exactly: the second finger does not turn,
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
//! let found = localize(&object, &finger, &finger, &samples, &Strategy::Global,
//!                      &LocalizeOptions::default())?;
//! // An ellipse has four equally good answers; the truth is one of them.
//! assert_eq!(found.equivalent, 4);
//! let l = found.perimeter;
//! assert!(found.solutions[..4].iter().any(|p| {
//!     rollgrasp_geometry::periodic_distance(p.s0, s0, l) < 1e-9 * l
//!         && rollgrasp_geometry::periodic_distance(p.s0_bar, s0_bar, l) < 1e-9 * l
//! }));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod error;
mod fused;
mod grid;
mod problem;

use std::fmt;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rollgrasp_geometry::{Curve, Shape, periodic_distance, wrap};
use serde::{Deserialize, Serialize};

pub use error::LocalizationError;
pub use fused::{FusedOptions, FusedProblem, localize_fused, localize_fused_from};

pub use problem::LocalizationProblem;

use crate::lm::{LevenbergMarquardt, Report, Workspace};
use fused::FusedGrid;
use grid::{GridScratch, GridSearch, grid_search, grid_side};

/// Default [`LocalizeOptions::grid_resolution`]: the largest change of any residual between a
/// point and its nearest grid node, in radians.
pub const DEFAULT_GRID_RESOLUTION: f64 = 0.15;
/// Default [`LocalizeOptions::refine`].
pub const DEFAULT_REFINE: usize = 2;
/// Default [`LocalizeOptions::max_refine`].
pub const DEFAULT_MAX_REFINE: usize = 48;

/// The fine window of [`Localizer::narrow_basins`]: spacing `h / NARROW_SUBDIVISION`, half-width
/// `NARROW_HALF_WIDTH` grid cells (the study's narrow basins lay 0.3 to 2.5 cells from their
/// neighbour).
const NARROW_SUBDIVISION: usize = 8;
const NARROW_HALF_WIDTH: usize = 3;

/// Two placements closer than this fraction of the perimeter (in both coordinates, the short
/// way round) are the same minimum found twice.
const SAME_MINIMUM: f64 = 1e-6;
/// The same for a screened candidate (looser tolerances) against a polished answer.
const SCREENED_SAME: f64 = 1e-3;
/// Per-equation cost below which two answers count as equally good even without noise: the
/// residuals are then at the level of the arc-length tables' rounding.
const COST_FLOOR_PER_EQUATION: f64 = 1e-16;
/// Answers whose cost exceeds the best by less than this many residual variances cannot be told
/// apart by the data (a likelihood-ratio test with one degree of freedom at about 95 %).
const INDISTINGUISHABLE_VARIANCES: f64 = 4.0;
/// Below this relative curvature spread the object is nearly a disk.
const NEARLY_CONSTANT: f64 = 0.05;
/// A finger whose object contact saw less than this fraction of the object's curvature spread
/// barely informs its own position.
const LITTLE_VARIATION: f64 = 0.05;
/// A 1-sigma uncertainty above this fraction of the perimeter means the answer is barely
/// determined.
const LARGE_UNCERTAINTY: f64 = 0.02;
/// Smallest over largest eigenvalue of `J^T J` below which the problem is unobservable.
const ILL_CONDITIONED: f64 = 1e-12;

/// One tactile sample (CONTRACT section 3): the same fields as a sample of the measurements
/// file, so that file's samples deserialize into it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    /// Time in seconds; strictly increasing along the samples.
    pub t: f64,
    /// Reading on the first finger, an arc-length position (wrapped into `[0, L_finger)`, or
    /// any real: only the shortest step between consecutive readings matters).
    pub u: f64,
    /// Reading on the second finger.
    pub u_bar: f64,
    /// Rotation of the first finger since the first sample, radians, cumulative.
    pub theta: f64,
    /// Rotation of the second finger since the first sample, radians, cumulative.
    pub theta_bar: f64,
    /// Finger 2's frame origin in finger 1's frame, from the hand's joint encoders, when the
    /// hand measures it; [`Strategy::Fused`] uses it (absent in files = `None`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub offset: Option<(f64, f64)>,
}

/// Standard deviations of the measurement noise (CONTRACT section 3): `u` on every reading,
/// `theta` on every rotation after the first sample. Zero means unknown: the uncertainty is
/// then estimated from the residuals.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct NoiseModel {
    /// Standard deviation of the readings `u_k`, `u_bar_k` (arc length).
    pub u: f64,
    /// Standard deviation of the rotations `theta_k`, `theta_bar_k` (radians).
    pub theta: f64,
}

impl NoiseModel {
    pub(crate) fn is_zero(&self) -> bool {
        self.u == 0.0 && self.theta == 0.0
    }
}

/// How the minimum of equation (12) is searched for.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[non_exhaustive]
pub enum Strategy {
    /// Levenberg-Marquardt from one initial guess `(s0, s0_bar)`, as in the paper; a seeded
    /// uniformly random guess when `guess` is `None`. Finds only the minimum of its basin.
    SingleStart {
        /// The initial guess.
        guess: Option<(f64, f64)>,
        /// Seed of the random guess.
        seed: u64,
    },
    /// The best of `starts` seeded random guesses, each refined by Levenberg-Marquardt (the
    /// paper's remedy). Likely, not certain, to find the global minimum.
    MultiStart {
        /// Number of random guesses, at least 1.
        starts: usize,
        /// Seed of the guesses.
        seed: u64,
    },
    /// Grid search over `[0, L)^2` fine enough that no basin can hide, then Levenberg-Marquardt
    /// from the grid's best local minima (see the [module documentation](self)).
    #[default]
    Global,
    /// A global search on equation (12) plus the measured finger offsets ([`Sample::offset`],
    /// needed in every sample), two more equations per sample: see [`localize_fused`] for the
    /// residuals and the search. The default of [`Strategy::for_samples`] when every sample
    /// has an offset.
    Fused,
}

impl Strategy {
    /// The default strategy for `samples`: [`Fused`](Self::Fused) when there are samples and
    /// every one has an [`offset`](Sample::offset) (the hand measured where its fingers are),
    /// else [`Global`](Self::Global).
    ///
    /// ```
    /// use rollgrasp_estimation::{Sample, Strategy};
    /// let mut s = Sample { t: 0.0, u: 0.0, u_bar: 0.0, theta: 0.0, theta_bar: 0.0, offset: None };
    /// assert_eq!(Strategy::for_samples(&[s]), Strategy::Global);
    /// s.offset = Some((1.0, 2.0));
    /// assert_eq!(Strategy::for_samples(&[s, s]), Strategy::Fused);
    /// ```
    #[must_use]
    pub fn for_samples(samples: &[Sample]) -> Strategy {
        if !samples.is_empty() && samples.iter().all(|s| s.offset.is_some()) {
            Strategy::Fused
        } else {
            Strategy::Global
        }
    }
}

/// Settings of [`localize`]; `LocalizeOptions::default()` suits noise-free and noisy data.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalizeOptions {
    /// The measurement noise, for the uncertainty and for what counts as "equally good".
    pub noise: NoiseModel,
    /// [`Strategy::Fused`]: the standard deviation of each coordinate of the measured offsets
    /// (length); zero means unknown (unit weight, variance estimated from the residuals).
    pub offset_noise: f64,
    /// [`Strategy::Global`]: the largest change of any residual between a point and its
    /// nearest grid node, radians; sets the grid side `M = ceil(L (k_max - k_min) / this)`.
    pub grid_resolution: f64,
    /// [`Strategy::Global`]: a grid side `M` that overrides `grid_resolution` (at least 4).
    pub grid_size: Option<usize>,
    /// [`Strategy::Global`]: the cheapest grid minima refined whatever their cost, so that other
    /// local minima are reported besides the best ones.
    pub refine: usize,
    /// [`Strategy::Global`]: the most grid minima refined; a warning says when more were in the
    /// band that may hold an answer as good as the best.
    pub max_refine: usize,
    /// The Levenberg-Marquardt settings of the final refinement of the best answers (and of
    /// [`Strategy::SingleStart`]).
    pub solver: LevenbergMarquardt,
    /// The Levenberg-Marquardt settings of the first refinement of every candidate
    /// ([`Strategy::Global`], [`Strategy::MultiStart`]): looser, so that candidates in
    /// basins with non-zero cost, whose convergence is only linear, stop early. The best ones
    /// are then polished with [`solver`](Self::solver).
    pub screening: LevenbergMarquardt,
}

impl Default for LocalizeOptions {
    fn default() -> Self {
        Self {
            noise: NoiseModel::default(),
            offset_noise: 0.0,
            grid_resolution: DEFAULT_GRID_RESOLUTION,
            grid_size: None,
            refine: DEFAULT_REFINE,
            max_refine: DEFAULT_MAX_REFINE,
            solver: LevenbergMarquardt::new(),
            screening: LevenbergMarquardt::new()
                .with_ftol(1e-6)
                .with_xtol(1e-9)
                .with_gtol(1e-6),
        }
    }
}

impl LocalizeOptions {
    fn validate(&self) -> Result<(), LocalizationError> {
        let nonneg = |option: &'static str, value: f64| {
            if value.is_finite() && value >= 0.0 {
                Ok(())
            } else {
                Err(LocalizationError::InvalidOption {
                    option,
                    value,
                    reason: "must be finite and non-negative",
                })
            }
        };
        nonneg("noise.u", self.noise.u)?;
        nonneg("noise.theta", self.noise.theta)?;
        nonneg("noise.offset", self.offset_noise)?;
        if !(self.grid_resolution.is_finite() && self.grid_resolution > 0.0) {
            return Err(LocalizationError::InvalidOption {
                option: "grid_resolution",
                value: self.grid_resolution,
                reason: "must be finite and positive",
            });
        }
        if let Some(m) = self.grid_size {
            if !(4..=8192).contains(&m) {
                return Err(LocalizationError::InvalidOption {
                    option: "grid_size",
                    value: m as f64,
                    reason: "must be between 4 and 8192",
                });
            }
        }
        if self.max_refine == 0 {
            return Err(LocalizationError::InvalidOption {
                option: "max_refine",
                value: 0.0,
                reason: "must be at least 1",
            });
        }
        Ok(())
    }
}

/// One placement of the two fingers: the object contacts at `t_0`, in `[0, L)`, and the cost
/// `sum r_i^2` of equation (12) there.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Placement {
    /// First finger's contact on the object at `t_0`.
    pub s0: f64,
    /// Second finger's contact on the object at `t_0`.
    pub s0_bar: f64,
    /// Cost of equation (12).
    pub cost: f64,
}

/// Something about the answer worth knowing: it is computed, but may mean less than it seems.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum LocalizationWarning {
    /// Several answers fit the data equally well (within the noise); the data cannot tell them
    /// apart. Expected for an object with rotational symmetry.
    Indistinguishable {
        /// How many answers.
        count: usize,
    },
    /// The object's curvature barely varies: it is nearly a disk, and rolling on it says little
    /// about where the fingers are.
    NearlyConstantCurvature {
        /// `(k_max - k_min) / max |k|`.
        relative_spread: f64,
    },
    /// One finger's contact crossed a part of the object whose curvature hardly changes (the
    /// finger rolled too little), so its position is barely determined.
    LittleRolling {
        /// 1 for the first finger, 2 for the second.
        finger: usize,
        /// Length of object arc its contact swept.
        swept: f64,
        /// Curvature change seen along that arc over the object's whole spread.
        relative_variation: f64,
    },
    /// `J^T J` is (nearly) singular at the answer: some combination of `s0`, `s0_bar` does not
    /// change the residuals. No uncertainty is given.
    IllConditioned {
        /// Smallest over largest eigenvalue of `J^T J`.
        ratio: f64,
    },
    /// The 1-sigma uncertainty is a sizeable part of the perimeter.
    LargeUncertainty {
        /// The larger of the two standard deviations.
        std: f64,
        /// The perimeter, for scale.
        perimeter: f64,
    },
    /// The refinement of the best answer stopped without converging.
    NotConverged {
        /// What the solver reported.
        reason: String,
    },
    /// More grid minima could have held an answer as good as the best than were refined; the
    /// grid is coarse for these data (raise `max_refine`, lower `grid_resolution`).
    RefinementLimit {
        /// The limit that was reached.
        limit: usize,
    },
}

impl fmt::Display for LocalizationWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Indistinguishable { count } => write!(
                f,
                "{count} answers fit the data equally well: the data cannot tell them apart \
                 (an object with rotational symmetry looks the same from each)"
            ),
            Self::NearlyConstantCurvature { relative_spread } => write!(
                f,
                "the object's curvature varies by only {:.1} % (nearly a disk): the placement \
                 is barely observable",
                100.0 * relative_spread
            ),
            Self::LittleRolling {
                finger,
                swept,
                relative_variation,
            } => write!(
                f,
                "finger {finger} rolled over {swept:.4} of the object where the curvature \
                 changes by only {:.1} % of its range: too little rolling to place it well",
                100.0 * relative_variation
            ),
            Self::IllConditioned { ratio } => write!(
                f,
                "the problem is nearly unobservable at the answer (J^T J eigenvalue ratio \
                 {ratio:.1e}); no uncertainty can be given"
            ),
            Self::LargeUncertainty { std, perimeter } => write!(
                f,
                "the 1-sigma uncertainty {std:.4} is {:.1} % of the perimeter",
                100.0 * std / perimeter
            ),
            Self::NotConverged { reason } => {
                write!(
                    f,
                    "the refinement of the best answer did not converge ({reason})"
                )
            }
            Self::RefinementLimit { limit } => write!(
                f,
                "more than {limit} grid minima could hold an answer as good as the best; only \
                 {limit} were refined (lower grid_resolution or raise max_refine)"
            ),
        }
    }
}

/// The result of a localization.
#[derive(Debug, Clone, PartialEq)]
pub struct Localization {
    /// The best first-finger contact at `t_0`, in `[0, L)`.
    pub s0: f64,
    /// The best second-finger contact at `t_0`, in `[0, L)`.
    pub s0_bar: f64,
    /// Cost `sum r_i^2` (equation 12) at the best placement.
    pub cost: f64,
    /// The object's perimeter `L`.
    pub perimeter: f64,
    /// Every distinct minimum found, sorted by cost; the first is the best, the first
    /// [`equivalent`](Self::equivalent) are equally good, the others are other local minima.
    pub solutions: Vec<Placement>,
    /// How many solutions fit as well as the best within the noise (at least 1).
    pub equivalent: usize,
    /// 1-sigma standard deviations of `s0` and `s0_bar` (first order, from the Jacobian and
    /// the noise model); `None` when `J^T J` is singular.
    pub std: Option<(f64, f64)>,
    /// The 2 x 2 covariance of `(s0, s0_bar)` behind [`std`](Self::std).
    pub covariance: Option<[[f64; 2]; 2]>,
    /// The residual variance used: mean of the noise model's, or `cost / (n - 2)`.
    pub residual_variance: f64,
    /// Reasons to distrust the answer.
    pub warnings: Vec<LocalizationWarning>,
    /// [`Strategy::Global`]: the grid side `M` used.
    pub grid_size: Option<usize>,
    /// Reports of every Levenberg-Marquardt run, in the order they ran.
    pub reports: Vec<Report>,
}

impl Localization {
    /// The answers that fit as well as the best (the first [`equivalent`](Self::equivalent)
    /// solutions).
    #[must_use]
    pub fn equivalents(&self) -> &[Placement] {
        &self.solutions[..self.equivalent.min(self.solutions.len())]
    }
}

/// Localizes the fingers with reusable buffers, for repeated localizations (no allocation of
/// the grid after the first call of a given size).
#[derive(Debug)]
pub struct Localizer {
    options: LocalizeOptions,
    grid: GridScratch,
    fused_grid: FusedGrid,
    ws: Workspace,
    /// Reports of the solves of the current localization.
    log: Vec<Report>,
    /// Whether [`Strategy::Global`] searches symmetric objects up to their symmetry.
    symmetry: bool,
}

impl Localizer {
    /// A localizer with the given options.
    ///
    /// # Errors
    /// [`LocalizationError::InvalidOption`] for a negative or non-finite noise level or grid
    /// resolution, a grid size outside `[4, 8192]`, or `max_refine == 0`.
    pub fn new(options: LocalizeOptions) -> Result<Self, LocalizationError> {
        options.validate()?;
        Ok(Self {
            options,
            grid: GridScratch::default(),
            fused_grid: FusedGrid::default(),
            ws: Workspace::new(),
            log: Vec::new(),
            symmetry: true,
        })
    }

    /// For tests only: whether [`Strategy::Global`] uses the rotational symmetry of the
    /// object (default `true`). With `false` it searches as if the object had none, refining
    /// and polishing every copy on its own, so that tests can check that the shortcut reports
    /// the same minima.
    #[doc(hidden)]
    #[must_use]
    pub fn with_symmetry(mut self, symmetry: bool) -> Self {
        self.symmetry = symmetry;
        self
    }

    /// The options.
    #[must_use]
    pub fn options(&self) -> &LocalizeOptions {
        &self.options
    }

    /// Locates the fingers' contacts on `object` at the first sample.
    ///
    /// # Errors
    /// As [`LocalizationProblem::new`], and [`LocalizationError::InvalidOption`] for a
    /// non-finite guess or zero starts; with [`Strategy::Fused`], as [`FusedProblem::new`]
    /// ([`LocalizationError::MissingOffset`] names the first sample without an offset).
    pub fn localize(
        &mut self,
        object: &Shape,
        finger: &Shape,
        finger_bar: &Shape,
        samples: &[Sample],
        strategy: &Strategy,
    ) -> Result<Localization, LocalizationError> {
        if *strategy == Strategy::Fused {
            let mut problem =
                FusedProblem::new(object, finger, finger_bar, samples, &self.options, None)?;
            return self.fused_global(&mut problem);
        }
        let mut problem = LocalizationProblem::new(object, finger, finger_bar, samples)?;
        self.solve(&mut problem, strategy)
    }

    /// As [`localize`](Self::localize), for a problem already built: a
    /// [`LocalizationProblem`] (equation 12 alone) or a [`FusedProblem`]. [`Strategy::Fused`]
    /// needs a [`FusedProblem`]; the other strategies solve equation (12) (of a fused problem,
    /// its [`base`](FusedProblem::base)).
    ///
    /// # Errors
    /// [`LocalizationError::InvalidOption`] for a non-finite guess, zero starts, or
    /// [`Strategy::Fused`] on a problem without offsets.
    pub fn solve<'a, P: Localizable<'a> + ?Sized>(
        &mut self,
        problem: &mut P,
        strategy: &Strategy,
    ) -> Result<Localization, LocalizationError> {
        if *strategy == Strategy::Fused {
            return match problem.fused() {
                Some(fused) => self.fused_global(fused),
                None => Err(LocalizationError::InvalidOption {
                    option: "strategy",
                    value: f64::NAN,
                    reason: "Fused needs the measured offsets: build a FusedProblem, or call \
                             localize with samples that carry them",
                }),
            };
        }
        self.solve_equation12(problem.equation12(), strategy)
    }

    fn solve_equation12(
        &mut self,
        problem: &mut LocalizationProblem<'_>,
        strategy: &Strategy,
    ) -> Result<Localization, LocalizationError> {
        let l = problem.perimeter();
        let mut found = Vec::new();
        self.log.clear();
        let mut warnings = Vec::new();
        let mut grid_size = None;
        match *strategy {
            Strategy::SingleStart { guess, seed } => {
                let start = match guess {
                    Some((a, b)) => {
                        for (option, value) in [("guess.s0", a), ("guess.s0_bar", b)] {
                            if !value.is_finite() {
                                return Err(LocalizationError::InvalidOption {
                                    option,
                                    value,
                                    reason: "must be finite",
                                });
                            }
                        }
                        (a, b)
                    }
                    None => random_start(&mut ChaCha8Rng::seed_from_u64(seed), l),
                };
                let solver = self.options.solver;
                found.push(self.refine(solver, problem, start)?);
            }
            Strategy::MultiStart { starts, seed } => {
                if starts == 0 {
                    return Err(LocalizationError::InvalidOption {
                        option: "starts",
                        value: 0.0,
                        reason: "must be at least 1",
                    });
                }
                let mut rng = ChaCha8Rng::seed_from_u64(seed);
                let screening = self.options.screening;
                for _ in 0..starts {
                    let start = random_start(&mut rng, l);
                    found.push(self.refine(screening, problem, start)?);
                }
                self.polish(problem, None, &mut found)?;
            }
            Strategy::Global | Strategy::Fused => {
                let m = self.global(problem, &mut found, &mut warnings)?;
                grid_size = Some(m);
                // One polish per symmetric family: its copies have the same residuals, so
                // they are shifted from the polished answer rather than polished again.
                let shift = self.symmetry_shift(problem);
                self.polish(problem, shift, &mut found)?;
                for k in 0..found.len() {
                    let (p, r) = found[k];
                    push_symmetric_copies(problem, shift, &p, r, &mut found);
                }
                self.narrow_basins(problem, m, &mut found)?;
            }
        }
        self.finish(problem, found, warnings, grid_size)
    }

    /// The grid stage and the refinements of [`Strategy::Global`]; returns the grid side.
    fn global(
        &mut self,
        problem: &mut LocalizationProblem<'_>,
        found: &mut Vec<(Placement, Report)>,
        warnings: &mut Vec<LocalizationWarning>,
    ) -> Result<usize, LocalizationError> {
        let l = problem.perimeter();
        let spread = curvature_spread(problem.object());
        let m = self
            .options
            .grid_size
            .unwrap_or_else(|| grid_side(l, spread, self.options.grid_resolution));
        let h = l / m as f64;
        // On an object with a rotational symmetry every answer has copies, shifted by the
        // symmetry in either coordinate, with the same residuals: one of each is refined and
        // the others are its shifts. The grid has the symmetry too only when the shift is a
        // whole number of cells; otherwise the node next to a copy is off by a fraction of a
        // cell, maybe in another thin valley, and every grid minimum is refined.
        let period = match self.symmetry_shift(problem) {
            Some(p) if m % ((l / p).round() as usize).max(1) == 0 => p,
            _ => l,
        };
        let GridSearch { minima, band } =
            grid_search(problem, m, Some(self.options.refine), &mut self.grid);
        let mut best = f64::INFINITY;
        let mut refined = Vec::new();
        for (rank, gm) in minima.iter().enumerate() {
            let in_band = gm.cost.sqrt() <= best.sqrt() + band;
            if rank >= self.options.refine && !in_band {
                // Sorted by grid cost: no later minimum is in the band either.
                break;
            }
            if found.len() >= self.options.max_refine {
                if in_band {
                    warnings.push(LocalizationWarning::RefinementLimit {
                        limit: self.options.max_refine,
                    });
                }
                break;
            }
            // A grid minimum right next to a refined answer lies in its basin.
            let near = found.iter().any(|(p, _)| {
                periodic_distance(p.s0, gm.s0, l) < 1.5 * h
                    && periodic_distance(p.s0_bar, gm.s0_bar, l) < 1.5 * h
            });
            // On a symmetric object, one next to a shifted copy of a refined grid minimum is
            // that minimum's copy (the same node shifted, `P` being a whole number of cells),
            // whose refinement is the refined answer's copy.
            let copy = period < l
                && refined.iter().any(|&(a, b): &(f64, f64)| {
                    let da = periodic_distance(a, gm.s0, period);
                    let db = periodic_distance(b, gm.s0_bar, period);
                    da < 1.5 * h
                        && db < 1.5 * h
                        && (periodic_distance(a, gm.s0, l) > da
                            || periodic_distance(b, gm.s0_bar, l) > db)
                });
            if near || copy {
                continue;
            }
            let screening = self.options.screening;
            let (p, r) = self.refine(screening, problem, (gm.s0, gm.s0_bar))?;
            best = best.min(p.cost);
            found.push((p, r));
            refined.push((gm.s0, gm.s0_bar));
        }
        Ok(m)
    }

    /// The shift of the rotational symmetry that [`Strategy::Global`] searches up to: the
    /// object's ([`Shape::symmetry_shift`]), unless turned off by
    /// [`with_symmetry`](Self::with_symmetry).
    fn symmetry_shift(&self, problem: &LocalizationProblem<'_>) -> Option<f64> {
        if self.symmetry {
            problem.object().symmetry_shift()
        } else {
            None
        }
    }

    /// Searches a fine window around each answer that may be as good as the best, and refines
    /// from every fine local minimum there. A basin narrower than a grid cell can sit next to
    /// another minimum (along the valley of a weakly determined direction, when a finger
    /// rolled little): the grid then descends, and the refinement slides, into the neighbour,
    /// and the finer basin is only seen at a finer spacing.
    fn narrow_basins(
        &mut self,
        problem: &mut LocalizationProblem<'_>,
        m: usize,
        found: &mut Vec<(Placement, Report)>,
    ) -> Result<(), LocalizationError> {
        let Some(&(best, _)) = found.first() else {
            return Ok(());
        };
        let l = problem.perimeter();
        let h = l / m as f64;
        let (tolerance, _) = self.equivalence_tolerance(problem, &best);
        let limit = 2.0 * best.cost + 4.0 * tolerance;
        let centers: Vec<Placement> = found
            .iter()
            .map(|(p, _)| *p)
            .filter(|p| p.cost <= limit)
            .collect();
        let step = h / NARROW_SUBDIVISION as f64;
        // The window around a symmetric copy of a centre is the same landscape, shifted: one
        // window per orbit, and the copies of what it finds.
        let shift = self.symmetry_shift(problem);
        let period = shift.unwrap_or(l);
        let mut searched: Vec<Placement> = Vec::new();
        let mut added = false;
        for c in centers {
            if searched.iter().any(|q| {
                periodic_distance(q.s0, c.s0, period) <= SAME_MINIMUM * l
                    && periodic_distance(q.s0_bar, c.s0_bar, period) <= SAME_MINIMUM * l
            }) {
                continue;
            }
            searched.push(c);
            let starts = window_minima(problem, &c, step, NARROW_HALF_WIDTH * NARROW_SUBDIVISION);
            for start in starts {
                let known = found.iter().any(|(q, _)| {
                    periodic_distance(q.s0, start.0, l) < 1.5 * step
                        && periodic_distance(q.s0_bar, start.1, l) < 1.5 * step
                });
                if known {
                    continue;
                }
                let solver = self.options.solver;
                let (p, r) = self.refine(solver, problem, start)?;
                // An answer better than any found at its place (a new place, or a closer
                // approach to a known one) brings its copies, so that they are as good.
                let best_here = found
                    .iter()
                    .filter(|(q, _)| same_place(&p, q, l))
                    .all(|(q, _)| p.cost < q.cost);
                found.push((p, r));
                if best_here {
                    push_symmetric_copies(problem, shift, &p, r, found);
                }
                added = true;
            }
        }
        if added {
            found.sort_by(|a, b| a.0.cost.total_cmp(&b.0.cost));
        }
        Ok(())
    }

    /// Refines again, with the full-precision solver, the screened candidates that may be as
    /// good as the best, replacing them; a screened candidate that lands next to an answer
    /// already polished, or (with a symmetry `shift`) next to a shifted copy of one, is the
    /// same minimum or its copy and is dropped.
    fn polish(
        &mut self,
        problem: &mut LocalizationProblem<'_>,
        shift: Option<f64>,
        found: &mut Vec<(Placement, Report)>,
    ) -> Result<(), LocalizationError> {
        let l = problem.perimeter();
        let tolerance = |this: &Self, problem: &LocalizationProblem<'_>, best: &Placement| {
            this.equivalence_tolerance(problem, best).0
        };
        self.polish_periodic(problem, l, shift.unwrap_or(l), tolerance, found)
    }

    /// [`polish`](Self::polish) on any residuals over positions periodic in `l` (the plain and
    /// the fused problems share it); candidates that agree mod `period` (`l`, or the shift of
    /// a symmetry whose copies are added afterwards) are polished once; `tolerance(self,
    /// problem, best)` is the cost margin within which answers count as equally good.
    fn polish_periodic<P: crate::lm::LeastSquaresProblem + ?Sized>(
        &mut self,
        problem: &mut P,
        l: f64,
        period: f64,
        tolerance: impl FnOnce(&Self, &P, &Placement) -> f64,
        found: &mut Vec<(Placement, Report)>,
    ) -> Result<(), LocalizationError> {
        found.sort_by(|a, b| a.0.cost.total_cmp(&b.0.cost));
        let Some(&(best, _)) = found.first() else {
            return Ok(());
        };
        let tolerance = tolerance(self, problem, &best);
        // Generous: a screened cost is a little above its basin's minimum.
        let limit = 2.0 * best.cost + 4.0 * tolerance;
        let solver = self.options.solver;
        let mut kept: Vec<(Placement, Report)> = Vec::with_capacity(found.len());
        let mut polished = 0;
        for &(p, r) in found.iter() {
            if p.cost > limit {
                kept.push((p, r));
                continue;
            }
            let duplicate = kept[..polished].iter().any(|(q, _)| {
                periodic_distance(p.s0, q.s0, period) <= SCREENED_SAME * l
                    && periodic_distance(p.s0_bar, q.s0_bar, period) <= SCREENED_SAME * l
            });
            if !duplicate {
                // Costs are sorted, so the polished ones come first in `kept`.
                let refined = self.refine_periodic(solver, problem, l, (p.s0, p.s0_bar))?;
                kept.insert(polished, refined);
                polished += 1;
            }
        }
        *found = kept;
        Ok(())
    }

    /// The cost margin within which answers count as equally good, and the residual variance
    /// behind it: from the noise model, or from the best cost when the model is zero.
    fn equivalence_tolerance(
        &self,
        problem: &LocalizationProblem<'_>,
        best: &Placement,
    ) -> (f64, f64) {
        let n = problem.num_equations();
        let noise = &self.options.noise;
        let residual_variance = if noise.is_zero() {
            if n > 2 {
                best.cost / (n - 2) as f64
            } else {
                0.0
            }
        } else {
            let cov = problem.residual_covariance(best.s0, best.s0_bar, noise);
            (0..n).map(|i| cov[(i, i)]).sum::<f64>() / n as f64
        };
        let tolerance =
            n as f64 * COST_FLOOR_PER_EQUATION + INDISTINGUISHABLE_VARIANCES * residual_variance;
        (tolerance, residual_variance)
    }

    /// Levenberg-Marquardt from `start`.
    fn refine(
        &mut self,
        solver: LevenbergMarquardt,
        problem: &mut LocalizationProblem<'_>,
        start: (f64, f64),
    ) -> Result<(Placement, Report), LocalizationError> {
        let l = problem.perimeter();
        self.refine_periodic(solver, problem, l, start)
    }

    /// Levenberg-Marquardt from `start` on any residuals over positions periodic in `l` (the
    /// plain and the fused problems share it); the answer wrapped into `[0, l)`.
    fn refine_periodic<P: crate::lm::LeastSquaresProblem + ?Sized>(
        &mut self,
        solver: LevenbergMarquardt,
        problem: &mut P,
        l: f64,
        start: (f64, f64),
    ) -> Result<(Placement, Report), LocalizationError> {
        // Start one lap up, so that the solver's relative step test sees positions of the
        // order of L even for a start near 0 (positions are periodic).
        let mut x = [wrap(start.0, l) + l, wrap(start.1, l) + l];
        let report = solver.minimize_in_place(problem, &mut x, &mut self.ws)?;
        self.log.push(report);
        let cost = self.ws.residuals().iter().map(|r| r * r).sum();
        Ok((
            Placement {
                s0: wrap(x[0], l),
                s0_bar: wrap(x[1], l),
                cost,
            },
            report,
        ))
    }

    /// Sorting, deduplication, uncertainty and warnings, common to all strategies.
    fn finish(
        &mut self,
        problem: &mut LocalizationProblem<'_>,
        mut found: Vec<(Placement, Report)>,
        mut warnings: Vec<LocalizationWarning>,
        grid_size: Option<usize>,
    ) -> Result<Localization, LocalizationError> {
        let l = problem.perimeter();
        let (mut solutions, best_report) = distinct_solutions(&mut found, l);
        let mut best = best_of(&solutions);

        let (tolerance, residual_variance) = self.equivalence_tolerance(problem, &best);
        let equivalent = equally_good(&solutions, tolerance);
        if !self.options.noise.is_zero() {
            // With a known noise model, the equally good answers move to the generalized
            // least-squares estimate, which discounts the error that the shared readings u_0,
            // u_bar_0 put into every equation.
            for k in 0..equivalent.min(solutions.len()) {
                if let Some(p) = self.generalized(problem, &solutions[k])? {
                    solutions[k] = p;
                }
            }
            solutions.sort_by(|a, b| a.cost.total_cmp(&b.cost));
            best = best_of(&solutions);
        }
        solution_warnings(equivalent, best_report.as_ref(), &mut warnings);

        let covariance = self.uncertainty(problem, &best, residual_variance, &mut warnings);
        let std = standard_deviations(covariance, l, &mut warnings);
        observability_warnings(problem, &best, &mut warnings);

        Ok(Localization {
            s0: best.s0,
            s0_bar: best.s0_bar,
            cost: best.cost,
            perimeter: l,
            solutions,
            equivalent,
            std,
            covariance,
            residual_variance,
            warnings,
            grid_size,
            reports: std::mem::take(&mut self.log),
        })
    }

    /// The generalized least-squares estimate from `p`: residuals whitened by their noise
    /// covariance at `p`. `None` when that covariance is singular.
    fn generalized(
        &mut self,
        problem: &mut LocalizationProblem<'_>,
        p: &Placement,
    ) -> Result<Option<Placement>, LocalizationError> {
        let cov = problem.residual_covariance(p.s0, p.s0_bar, &self.options.noise);
        let Some(factor) = problem::cholesky(&cov) else {
            return Ok(None);
        };
        let l = problem.perimeter();
        let mut x = [wrap(p.s0, l) + l, wrap(p.s0_bar, l) + l];
        let mut whitened = problem::Whitened {
            inner: problem,
            factor,
            column: Vec::new(),
        };
        let report = self
            .options
            .solver
            .minimize_in_place(&mut whitened, &mut x, &mut self.ws)?;
        self.log.push(report);
        let (s0, s0_bar) = (wrap(x[0], l), wrap(x[1], l));
        Ok(Some(Placement {
            s0,
            s0_bar,
            cost: problem.cost(s0, s0_bar),
        }))
    }

    /// First-order covariance of the estimate. With a noise model it is `(J^T S^-1 J)^-1`,
    /// `S` the residual covariance of [`LocalizationProblem::residual_covariance`] (the
    /// residuals share `u_0`, so `S` is not diagonal): the covariance of the generalized
    /// least-squares estimate and the Cramer-Rao bound. Without, `sigma^2 (J^T J)^-1` with
    /// `sigma^2` estimated from the residuals.
    fn uncertainty(
        &self,
        problem: &LocalizationProblem<'_>,
        best: &Placement,
        residual_variance: f64,
        warnings: &mut Vec<LocalizationWarning>,
    ) -> Option<[[f64; 2]; 2]> {
        if !best.s0.is_finite() {
            return None;
        }
        let n = problem.num_equations();
        let mut j = problem.jacobian_at(best.s0, best.s0_bar);
        let noise = &self.options.noise;
        let scale = if noise.is_zero() {
            residual_variance
        } else {
            let cov = problem.residual_covariance(best.s0, best.s0_bar, noise);
            let Some(factor) = problem::cholesky(&cov) else {
                warnings.push(LocalizationWarning::IllConditioned { ratio: 0.0 });
                return None;
            };
            // Whiten J: the information matrix is then J~^T J~.
            let mut column = vec![0.0; n];
            for c in 0..2 {
                for i in 0..n {
                    column[i] = j[(i, c)];
                }
                problem::forward_substitute(&factor, &mut column);
                for i in 0..n {
                    j[(i, c)] = column[i];
                }
            }
            1.0
        };
        let (mut p, mut q, mut r) = (0.0, 0.0, 0.0);
        for i in 0..n {
            p += j[(i, 0)] * j[(i, 0)];
            q += j[(i, 0)] * j[(i, 1)];
            r += j[(i, 1)] * j[(i, 1)];
        }
        let mean = 0.5 * (p + r);
        let root = (0.25 * (p - r) * (p - r) + q * q).sqrt();
        let (lmax, lmin) = (mean + root, mean - root);
        let ratio = if lmax > 0.0 { lmin / lmax } else { 0.0 };
        if ratio.partial_cmp(&ILL_CONDITIONED) != Some(std::cmp::Ordering::Greater) {
            warnings.push(LocalizationWarning::IllConditioned { ratio });
            return None;
        }
        let det = p * r - q * q;
        let inv = [[r / det, -q / det], [-q / det, p / det]];
        Some(inv.map(|row| row.map(|v| v * scale)))
    }
}

/// A problem that [`Localizer::solve`] takes: equation (12) alone ([`LocalizationProblem`]) or
/// with the measured offsets ([`FusedProblem`]).
pub trait Localizable<'a> {
    /// Equation (12)'s problem.
    fn equation12(&mut self) -> &mut LocalizationProblem<'a>;
    /// The fused problem, when this is one.
    fn fused(&mut self) -> Option<&mut FusedProblem<'a>>;
}

impl<'a> Localizable<'a> for LocalizationProblem<'a> {
    fn equation12(&mut self) -> &mut LocalizationProblem<'a> {
        self
    }
    fn fused(&mut self) -> Option<&mut FusedProblem<'a>> {
        None
    }
}

/// Locates the fingers' contacts on `object` at the first sample (equations 11 and 12).
///
/// `finger` is the first finger (readings `u`, rotations `theta`), `finger_bar` the second. See
/// the [module documentation](self) for the strategies and the output.
///
/// # Errors
/// [`LocalizationError`]: too few samples, a non-finite value or a time that does not
/// increase (naming the sample and field), an object of constant curvature, no rolling at all,
/// an invalid option, or (with [`Strategy::Fused`]) a sample without an offset.
pub fn localize(
    object: &Shape,
    finger: &Shape,
    finger_bar: &Shape,
    samples: &[Sample],
    strategy: &Strategy,
    options: &LocalizeOptions,
) -> Result<Localization, LocalizationError> {
    Localizer::new(*options)?.localize(object, finger, finger_bar, samples, strategy)
}

/// Sorts `found` by cost and keeps one placement per distinct minimum (mod `l`), cheapest
/// first, with the report of the run that found the best; shared by every strategy.
fn distinct_solutions(
    found: &mut [(Placement, Report)],
    l: f64,
) -> (Vec<Placement>, Option<Report>) {
    found.sort_by(|a, b| a.0.cost.total_cmp(&b.0.cost));
    let mut solutions: Vec<Placement> = Vec::with_capacity(found.len());
    let mut best_report = None;
    for (p, r) in found.iter() {
        if !solutions.iter().any(|q| same_place(p, q, l)) {
            if solutions.is_empty() {
                best_report = Some(*r);
            }
            solutions.push(*p);
        }
    }
    (solutions, best_report)
}

/// The cheapest of `solutions`. They are never empty (every strategy refines at least once:
/// the grid has at least its global minimum, and the band admits it), but a NaN placement
/// rather than a panic keeps that an invariant of the strategies, not of this function.
fn best_of(solutions: &[Placement]) -> Placement {
    solutions.first().copied().unwrap_or(Placement {
        s0: f64::NAN,
        s0_bar: f64::NAN,
        cost: f64::NAN,
    })
}

/// How many of `solutions` (sorted, cheapest first) fit within `tolerance` of the best; at
/// least 1, so that the best always counts.
fn equally_good(solutions: &[Placement], tolerance: f64) -> usize {
    let best = solutions.first().map_or(f64::NAN, |p| p.cost);
    solutions
        .iter()
        .take_while(|p| p.cost <= best + tolerance)
        .count()
        .max(1)
}

/// The warnings about the answer itself: several equally good ones, or a best one whose
/// solver run did not converge.
fn solution_warnings(
    equivalent: usize,
    best_report: Option<&Report>,
    warnings: &mut Vec<LocalizationWarning>,
) {
    if equivalent > 1 {
        warnings.push(LocalizationWarning::Indistinguishable { count: equivalent });
    }
    if let Some(r) = best_report {
        if !r.termination.is_converged() {
            warnings.push(LocalizationWarning::NotConverged {
                reason: r.termination.to_string(),
            });
        }
    }
}

/// The 1-sigma uncertainties from a covariance, with a warning when either exceeds
/// [`LARGE_UNCERTAINTY`] of the perimeter `l`.
fn standard_deviations(
    covariance: Option<[[f64; 2]; 2]>,
    l: f64,
    warnings: &mut Vec<LocalizationWarning>,
) -> Option<(f64, f64)> {
    let std = covariance.map(|c| (c[0][0].sqrt(), c[1][1].sqrt()));
    if let Some((a, b)) = std {
        if a.max(b) > LARGE_UNCERTAINTY * l {
            warnings.push(LocalizationWarning::LargeUncertainty {
                std: a.max(b),
                perimeter: l,
            });
        }
    }
    std
}

/// Two placements are the same minimum found twice (mod `l`).
fn same_place(p: &Placement, q: &Placement, l: f64) -> bool {
    periodic_distance(p.s0, q.s0, l) <= SAME_MINIMUM * l
        && periodic_distance(p.s0_bar, q.s0_bar, l) <= SAME_MINIMUM * l
}

/// With the shift `P` of a rotational symmetry of the object ([`Shape::symmetry_shift`]), the
/// other placements with the residuals of `p`: `p` shifted by `P` in either coordinate or
/// both (equation (11) only sees differences of tangent angle along each finger's contact,
/// which the symmetry keeps), each with its cost evaluated there and the report of the run
/// that found `p`. Nothing without a shift.
fn push_symmetric_copies(
    problem: &LocalizationProblem<'_>,
    shift: Option<f64>,
    p: &Placement,
    report: Report,
    found: &mut Vec<(Placement, Report)>,
) {
    let Some(shift) = shift else {
        return;
    };
    let l = problem.perimeter();
    let copies = (l / shift).round() as usize;
    for i in 0..copies {
        for j in 0..copies {
            if i == 0 && j == 0 {
                continue;
            }
            let s0 = wrap(p.s0 + i as f64 * shift, l);
            let s0_bar = wrap(p.s0_bar + j as f64 * shift, l);
            let cost = problem.cost(s0, s0_bar);
            found.push((Placement { s0, s0_bar, cost }, report));
        }
    }
}

/// The interior local minima of the exact cost on the `(2 k + 1)^2` window of spacing `step`
/// centred on `c`, except the node at the centre (the basin of `c` itself). The cost
/// separates (`r_i = F_i(a) - G_i(b)`), so the window needs `2 (2 k + 1) (n + 1)` curve
/// evaluations, not `(2 k + 1)^2 (2 n + 2)`.
fn window_minima(
    problem: &LocalizationProblem<'_>,
    c: &Placement,
    step: f64,
    k: usize,
) -> Vec<(f64, f64)> {
    let object = problem.object();
    let (du, du_bar) = problem.rolled();
    let d = problem.measured();
    let n = d.len();
    let p = 2 * k + 1;
    let offset = |j: usize| (j as f64 - k as f64) * step;
    let mut f = vec![0.0; p * n];
    let mut g = vec![0.0; p * n];
    for j in 0..p {
        let a = c.s0 + offset(j);
        let b = c.s0_bar + offset(j);
        let (ta, tb) = (object.tangent_angle(a), object.tangent_angle(b));
        for i in 0..n {
            f[j * n + i] = object.tangent_angle(a - du[i]) - ta - d[i];
            g[j * n + i] = object.tangent_angle(b - du_bar[i]) - tb;
        }
    }
    let mut cost = vec![0.0; p * p];
    for ja in 0..p {
        let fa = &f[ja * n..][..n];
        for jb in 0..p {
            let gb = &g[jb * n..][..n];
            cost[ja * p + jb] = fa.iter().zip(gb).map(|(x, y)| (x - y) * (x - y)).sum();
        }
    }
    let mut out = Vec::new();
    for ja in 1..p - 1 {
        for jb in 1..p - 1 {
            if ja.abs_diff(k) <= 1 && jb.abs_diff(k) <= 1 {
                continue;
            }
            let v = cost[ja * p + jb];
            let lowest = (0..3).all(|x| {
                (0..3).all(|y| (x, y) == (1, 1) || v < cost[(ja + x - 1) * p + (jb + y - 1)])
            });
            if lowest {
                out.push((c.s0 + offset(ja), c.s0_bar + offset(jb)));
            }
        }
    }
    out
}

fn random_start(rng: &mut ChaCha8Rng, l: f64) -> (f64, f64) {
    (rng.random::<f64>() * l, rng.random::<f64>() * l)
}

fn curvature_spread(object: &Shape) -> f64 {
    let (lo, hi) = object.curvature_range();
    hi - lo
}

fn observability_warnings(
    problem: &LocalizationProblem<'_>,
    best: &Placement,
    warnings: &mut Vec<LocalizationWarning>,
) {
    let object = problem.object();
    let (lo, hi) = object.curvature_range();
    let spread = hi - lo;
    let scale = lo.abs().max(hi.abs());
    if scale > 0.0 && spread < NEARLY_CONSTANT * scale {
        warnings.push(LocalizationWarning::NearlyConstantCurvature {
            relative_spread: spread / scale,
        });
        // Every finger then sees little variation; one warning says it.
        return;
    }
    if !best.s0.is_finite() {
        return;
    }
    let (du, du_bar) = problem.rolled();
    for (finger, s0, rolled) in [(1, best.s0, du), (2, best.s0_bar, du_bar)] {
        let (mut dmin, mut dmax) = (0.0f64, 0.0f64);
        let k0 = object.curvature(s0);
        let (mut kmin, mut kmax) = (k0, k0);
        for &d in rolled {
            dmin = dmin.min(d);
            dmax = dmax.max(d);
            let k = object.curvature(s0 - d);
            kmin = kmin.min(k);
            kmax = kmax.max(k);
        }
        let relative_variation = (kmax - kmin) / spread;
        if relative_variation < LITTLE_VARIATION {
            warnings.push(LocalizationWarning::LittleRolling {
                finger,
                swept: dmax - dmin,
                relative_variation,
            });
        }
    }
}
