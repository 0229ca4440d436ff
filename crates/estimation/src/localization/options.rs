//! The strategies and their settings, and the settings of a localization as a whole.

use serde::{Deserialize, Serialize};

use super::{LocalizationError, NoiseModel, Sample};
use crate::lm::LevenbergMarquardt;

/// Default [`GridOptions::resolution`]: the largest change of any residual between a point and
/// its nearest grid node, in radians.
const DEFAULT_GRID_RESOLUTION: f64 = 0.15;
/// Default [`GridOptions::refine`].
const DEFAULT_REFINE: usize = 2;
/// Default [`GridOptions::max_refine`].
const DEFAULT_MAX_REFINE: usize = 48;
/// Default [`MultiStartOptions::starts`]: the paper's number of random guesses.
const DEFAULT_STARTS: usize = 20;
/// The largest grid side that may be asked for (memory `8 M^2` bytes, 512 MiB).
const MAX_GRID_SIZE: usize = 8192;

/// How the minimum of equation (12) is searched for; each strategy carries its own settings.
///
/// * [`SingleStart`](Self::SingleStart): Levenberg-Marquardt from one guess (the paper). The
///   cost has many local minima; the basin of the truth is often only a tenth of the
///   perimeter wide, so a random guess usually fails.
/// * [`MultiStart`](Self::MultiStart): the paper's remedy, the best of several seeded random
///   guesses.
/// * [`Global`](Self::Global) (the default): a grid search that cannot miss the basin of the
///   answer, refined by Levenberg-Marquardt ([`GridOptions`] explains it).
/// * [`Fused`](Self::Fused): the same search on equation (12) plus the measured finger offsets
///   ([`Sample::offset`]), two more equations per sample that tell apart placements
///   equation (12) cannot ([`FusedOptions`] explains it). [`Strategy::for_samples`] picks it
///   when every sample has an offset.
///
/// In files (a scene's `grasp.strategy`) a strategy is written `global`, `fused`,
/// `multi(starts: 20, seed: 1)` or `single(guess: Some((2.4, 6.4)), seed: 1)` (`guess` may be
/// left out: a seeded random guess): the names of the command line's `--strategy`, with the
/// settings of the random starts. `global` and `fused` are read with their default settings,
/// and written without theirs. The names `Global`, `Fused`, `MultiStart` and `SingleStart` are
/// read too.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(from = "StrategyFile", into = "StrategyFile")]
#[non_exhaustive]
pub enum Strategy {
    /// Levenberg-Marquardt from one initial guess, as in the paper. Finds only the minimum of
    /// its basin.
    SingleStart(SingleStartOptions),
    /// The best of several seeded random guesses, each refined by Levenberg-Marquardt (the
    /// paper's remedy). Likely, not certain, to find the global minimum.
    MultiStart(MultiStartOptions),
    /// Grid search over `[0, L)^2` fine enough that no basin can hide, then Levenberg-Marquardt
    /// from the grid's best local minima (see [`GridOptions`]).
    Global(GridOptions),
    /// A global search on equation (12) plus the measured finger offsets ([`Sample::offset`],
    /// needed in every sample), two more equations per sample: see [`FusedOptions`] for the
    /// residuals and the search.
    Fused(FusedOptions),
}

impl Default for Strategy {
    fn default() -> Self {
        Strategy::Global(GridOptions::default())
    }
}

impl Strategy {
    /// The default strategy for `samples`: [`Fused`](Self::Fused) when there are samples and
    /// every one has an [`offset`](Sample::offset) (the hand measured where its fingers are),
    /// else [`Global`](Self::Global), both with their default settings.
    ///
    /// ```
    /// use rollgrasp_estimation::{FusedOptions, GridOptions, Sample, Strategy};
    /// let mut s = Sample { t: 0.0, u: 0.0, u_bar: 0.0, theta: 0.0, theta_bar: 0.0, offset: None };
    /// assert_eq!(Strategy::for_samples(&[s]), Strategy::Global(GridOptions::default()));
    /// s.offset = Some((1.0, 2.0));
    /// assert_eq!(Strategy::for_samples(&[s, s]), Strategy::Fused(FusedOptions::default()));
    /// ```
    #[must_use]
    pub fn for_samples(samples: &[Sample]) -> Strategy {
        if !samples.is_empty() && samples.iter().all(|s| s.offset.is_some()) {
            Strategy::Fused(FusedOptions::default())
        } else {
            Strategy::Global(GridOptions::default())
        }
    }

    /// The variant's name, as errors give it.
    pub(crate) fn name(&self) -> &'static str {
        match self {
            Strategy::SingleStart(_) => "SingleStart",
            Strategy::MultiStart(_) => "MultiStart",
            Strategy::Global(_) => "Global",
            Strategy::Fused(_) => "Fused",
        }
    }

    fn validate(&self) -> Result<(), LocalizationError> {
        match self {
            Strategy::SingleStart(single) => {
                if let Some((a, b)) = single.guess {
                    for (option, value) in [("guess.s0", a), ("guess.s0_bar", b)] {
                        finite(option, value)?;
                    }
                }
                Ok(())
            }
            Strategy::MultiStart(multi) => {
                if multi.starts == 0 {
                    return Err(LocalizationError::InvalidOption {
                        option: "starts",
                        value: 0.0,
                        reason: "must be at least 1",
                    });
                }
                if multi.starts > MultiStartOptions::MAX_STARTS {
                    return Err(LocalizationError::InvalidOption {
                        option: "starts",
                        value: multi.starts as f64,
                        reason: "must be at most 10000",
                    });
                }
                Ok(())
            }
            Strategy::Global(grid) => grid.validate(),
            Strategy::Fused(fused) => {
                noise_level("noise.offset", fused.offset_noise)?;
                fused.grid.validate()
            }
        }
    }
}

/// The form of a [`Strategy`] in files: see there.
#[derive(Serialize, Deserialize)]
#[serde(rename = "Strategy")]
enum StrategyFile {
    #[serde(rename = "single", alias = "SingleStart")]
    SingleStart {
        #[serde(default)]
        guess: Option<(f64, f64)>,
        seed: u64,
    },
    #[serde(rename = "multi", alias = "MultiStart")]
    MultiStart { starts: usize, seed: u64 },
    #[serde(rename = "global", alias = "Global")]
    Global,
    #[serde(rename = "fused", alias = "Fused")]
    Fused,
}

impl From<StrategyFile> for Strategy {
    fn from(file: StrategyFile) -> Self {
        match file {
            StrategyFile::SingleStart { guess, seed } => {
                Strategy::SingleStart(SingleStartOptions::new(guess, seed))
            }
            StrategyFile::MultiStart { starts, seed } => {
                Strategy::MultiStart(MultiStartOptions::new(starts, seed))
            }
            StrategyFile::Global => Strategy::Global(GridOptions::default()),
            StrategyFile::Fused => Strategy::Fused(FusedOptions::default()),
        }
    }
}

impl From<Strategy> for StrategyFile {
    fn from(strategy: Strategy) -> Self {
        match strategy {
            Strategy::SingleStart(single) => StrategyFile::SingleStart {
                guess: single.guess,
                seed: single.seed,
            },
            Strategy::MultiStart(multi) => StrategyFile::MultiStart {
                starts: multi.starts,
                seed: multi.seed,
            },
            Strategy::Global(_) => StrategyFile::Global,
            Strategy::Fused(_) => StrategyFile::Fused,
        }
    }
}

/// Settings of [`Strategy::SingleStart`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[non_exhaustive]
pub struct SingleStartOptions {
    /// The initial guess `(s0, s0_bar)`; a seeded uniformly random one when `None`.
    pub guess: Option<(f64, f64)>,
    /// Seed of the random guess.
    pub seed: u64,
}

impl SingleStartOptions {
    /// From `guess`, or from a random guess drawn with `seed` when `guess` is `None`.
    #[must_use]
    pub fn new(guess: Option<(f64, f64)>, seed: u64) -> Self {
        Self { guess, seed }
    }
}

/// Settings of [`Strategy::MultiStart`]; the default is the paper's 20 random guesses.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct MultiStartOptions {
    /// Number of random guesses, at least 1.
    pub starts: usize,
    /// Seed of the guesses.
    pub seed: u64,
}

impl MultiStartOptions {
    /// The most random guesses allowed: `10^4`, 500 times the paper's 20; each start is a
    /// whole Levenberg-Marquardt run, so the cap bounds the time of a localization.
    pub const MAX_STARTS: usize = 10_000;

    /// `starts` random guesses drawn with `seed`.
    #[must_use]
    pub fn new(starts: usize, seed: u64) -> Self {
        Self { starts, seed }
    }
}

impl Default for MultiStartOptions {
    fn default() -> Self {
        Self::new(DEFAULT_STARTS, 0)
    }
}

/// Settings of the global search ([`Strategy::Global`], and the grid of [`Strategy::Fused`]).
///
/// # The search, and why no basin can hide between grid points
///
/// `f_i` separates: `f_i(a, b) = F_i(a) - G_i(b)` with `F_i(a) = Phi_beta(a, a - du_i)` and
/// `G_i(b) = Phi_beta(b, b - du_bar_i)`. On the grid `a_j = j h`, `b_l = l h`, `h = L / M`,
///
/// ```text
/// C(a_j, b_l) = sum_i (F~_ji - G_li)^2 = |F~_j|^2 + |G_l|^2 - 2 (F~ G^T)_jl,   F~_ji = F_i(a_j) - d_i
/// ```
///
/// so the whole `M x M` grid costs one `M x n` by `n x M` matrix product (faer) and the row
/// norms. `F~` and `G` need the tangent angle at every `a_j - du_i`; rather than `2 M n` curve
/// evaluations, the angle and the curvature (its derivative) are evaluated once at the `M`
/// nodes and `phi(a_j - du_i)` is interpolated by cubic Hermite, which is exact at the nodes and
/// good to `h^4 max|k'''| / 384`; the shift `du_i` is the same for every `j`, so this is a
/// vectorized stencil. The grid only has to find the basins: Levenberg-Marquardt on the exact
/// residuals then gives the answer to full precision.
///
/// **Resolution.** `dr_i / da = k_beta(a - du_i) - k_beta(a)` and likewise in `b`, so every
/// residual changes at a rate of at most `Dk = k_max - k_min`, the curvature spread of the
/// object, in either coordinate, however the fingers rolled. Every point `x` has a node within
/// `h / 2` in each coordinate, where each residual differs from `r_i(x)` by at most
/// `eps = Dk h`. The grid side is chosen as `M = ceil(L Dk / eps)` for a target `eps`
/// ([`resolution`](Self::resolution), default 0.15 rad), clamped to `[32, 1024]`. Once the
/// grid is built, the band below uses the rate of each residual as measured on it,
/// `A_i = max_j |k(a_j - du_i) - k(a_j)|` plus the largest change of `k` from one node to the
/// next (for what happens between nodes), capped at `Dk`: a finger that rolled little moves
/// its residuals slowly. With `B_i` the same for the second finger, the residual vector at the
/// nearest node is within `band = (h / 2) sqrt(sum_i (A_i + B_i)^2)` of `r(x)`.
///
/// **No hiding.** Let `C*` be the lowest cost after refinement. Any point with cost at most
/// `C*`, in particular the global minimum and each of its symmetric copies, has a node with
/// `sqrt(C) <= sqrt(C*) + band` next to it. Descending on the grid from that node never leaves
/// this band, and ends at a grid local minimum inside the band. Every grid local minimum of
/// the band is refined, or is a symmetric copy of one that is (on a symmetric object, below),
/// in order of grid cost (the band shrinks as `C*` drops), as are the
/// [`refine`](Self::refine) cheapest ones regardless of the band, so that other local minima
/// are reported too. So an answer as good as the best cannot sit unrefined between grid
/// points. It can still be missed by a refinement from inside its band that wanders off, and
/// that does happen: when a finger rolled little, one direction is weakly determined, the
/// basin of the answer is a thin valley narrower than a grid cell, and another local minimum
/// can lie on the valley floor a fraction of a cell to a few cells away (4 in 1,000 of the
/// study's noise-free scenes). The node next to the answer then descends into that neighbour,
/// and so does its refinement; a finer uniform grid only moves the problem to other scenes.
/// And the band's curvature changes are sampled at the nodes, not proven. So the answers are
/// then certified by branch and bound ([`certify`](Self::certify), on by default), on a proven
/// lower bound of the cost over cells, which finds such a neighbour as it finds any basin the
/// grid missed. Without the certificate, the answers that may be as good as the best are
/// searched once more on a fine window (spacing `h / 8`, 3 cells either side, exact cost,
/// separated as above) and every local minimum of the window is refined; a narrow basin
/// beside an answer that is not among the best can then still be missed.
///
/// If the band holds more than [`max_refine`](Self::max_refine) grid minima (the grid is too
/// coarse for the data), a warning says so. The refinements cost more than the grid, which is
/// why `eps` is as small as the default: on the Figure 6 scene `M = 160`, and the band admits
/// 4 of the grid's 16 local minima, which take 4 refinements (3 of which end at the truth)
/// and one polish.
///
/// Each refinement first runs with [`LocalizeOptions::screening`] (loose tolerances: in a
/// basin whose minimum has a non-zero cost Levenberg-Marquardt converges only linearly), and
/// the candidates that may be as good as the best are then polished with
/// [`LocalizeOptions::solver`].
///
/// **Symmetric objects.** When the object has a rotational symmetry that the geometry builds
/// exactly ([`Shape::symmetry_shift`](rollgrasp_geometry::Shape::symmetry_shift): an
/// ellipse's half turn, `P = L / 2`), every answer has copies shifted by `P` in either
/// coordinate with the same residuals (equation (11) sees only differences of tangent angle
/// along each contact's path, which the rotation keeps), and so does the whole landscape. When
/// `P` is a whole number of grid cells (the default grid side is a multiple of 8; a
/// [`size`](Self::size) may not be) so is the grid's, and a grid minimum next to a shifted
/// copy of a refined grid minimum is not refined again. Only one answer of each symmetric
/// family is polished, each answer is shifted to its copies (cost evaluated there), and the
/// fine window is searched around one copy of each answer. The same minima are reported, at
/// about a quarter of the refinements; the crate's tests check the answers against the same
/// search blind to the symmetry and against random starts.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct GridOptions {
    /// The largest change of any residual between a point and its nearest grid node,
    /// radians; sets the grid side `M = ceil(L (k_max - k_min) / this)`.
    pub resolution: f64,
    /// A grid side `M` that overrides [`resolution`](Self::resolution) (4 to 8192).
    pub size: Option<usize>,
    /// The cheapest grid minima refined whatever their cost, so that other local minima are
    /// reported besides the best ones.
    pub refine: usize,
    /// The most grid minima refined; a warning says when more were in the band that may hold
    /// an answer as good as the best.
    pub max_refine: usize,
    /// Whether the answers are certified by branch and bound (on by default): the cost's
    /// rigorous lower bound on cells of `[0, L)^2`, from the curvature's enclosures over the
    /// arcs the contacts sweep, prunes every cell that cannot hold a placement as good as the
    /// best within the tolerance of equally good answers, and what cannot be pruned is either
    /// an answer's neighbourhood or searched by a local solve. The result carries its
    /// [`Certificate`](crate::Certificate); the method is in the `certify` module's source
    /// docs and `docs/math.md`. Off, the search rests on the grid's band alone, whose
    /// curvature range is sampled, not proven.
    pub certify: bool,
}

impl Default for GridOptions {
    fn default() -> Self {
        Self {
            resolution: DEFAULT_GRID_RESOLUTION,
            size: None,
            refine: DEFAULT_REFINE,
            max_refine: DEFAULT_MAX_REFINE,
            certify: true,
        }
    }
}

impl GridOptions {
    /// With the grid resolution `resolution` (radians, finite and positive).
    #[must_use]
    pub fn with_resolution(mut self, resolution: f64) -> Self {
        self.resolution = resolution;
        self
    }

    /// With the grid side `size`, which overrides the resolution.
    #[must_use]
    pub fn with_size(mut self, size: usize) -> Self {
        self.size = Some(size);
        self
    }

    /// Refining the `refine` cheapest grid minima whatever their cost.
    #[must_use]
    pub fn with_refine(mut self, refine: usize) -> Self {
        self.refine = refine;
        self
    }

    /// With or without the branch-and-bound certificate ([`certify`](Self::certify)).
    #[must_use]
    pub fn with_certify(mut self, certify: bool) -> Self {
        self.certify = certify;
        self
    }

    /// Refining at most `max_refine` grid minima (at least 1).
    #[must_use]
    pub fn with_max_refine(mut self, max_refine: usize) -> Self {
        self.max_refine = max_refine;
        self
    }

    fn validate(&self) -> Result<(), LocalizationError> {
        if !(self.resolution.is_finite() && self.resolution > 0.0) {
            return Err(LocalizationError::InvalidOption {
                option: "grid_resolution",
                value: self.resolution,
                reason: "must be finite and positive",
            });
        }
        if let Some(m) = self.size
            && !(4..=MAX_GRID_SIZE).contains(&m)
        {
            return Err(LocalizationError::InvalidOption {
                option: "grid_size",
                value: m as f64,
                reason: "must be between 4 and 8192",
            });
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

/// Settings of [`Strategy::Fused`]: equation (12) plus the measured finger offsets.
///
/// # The offsets
///
/// A real hand knows where its fingers are: its joint encoders give finger 2's frame origin in
/// finger 1's frame, the *offset* `o_k`, at every sample ([`Sample::offset`]). The placement
/// `(s0, s0_bar)` predicts it: the contacts at sample `k` are `(u_k, s_k = s0 - du_k)` and
/// `(u_bar_k, s_bar_k = s0_bar - du_bar_k)`, the finger poses in the object frame follow from
/// the contact geometry, and the predicted offset is `R(-psi_1) (p_2 - p_1)`. That is two more
/// equations per sample, and unlike equation (12) they tell apart configurations that only
/// look alike to the rotations: on an ellipse, equation (12) cannot distinguish moving one
/// finger by half the perimeter, but the offset between the fingers changes completely; only
/// moving both (turning the object by a half turn, a true symmetry) leaves everything
/// unchanged. So on an object with `k`-fold symmetry the equally good answers are only the `k`
/// true symmetries.
///
/// # Residuals and weights
///
/// `r = [r_1..r_n (equation 12); w e_k for k = 0..=n]`, with the offset error in finger 1's
/// frame
///
/// ```text
/// e_k = alpha(u_k) - o_k - R(phi_alpha(u_k) - phi_beta(s_k)) (p_2,k - beta(s_k)),
/// p_2,k = beta(s_bar_k) + R(phi_beta(s_bar_k) - phi_alpha_bar(u_bar_k)) alpha_bar(u_bar_k)
/// ```
///
/// (finger 2's origin in the object frame), which is the predicted minus the measured offset.
/// Everything is in the units of equation (12) (radians): with a noise model,
/// `w = sigma_12 / sigma_offset`, `sigma_12^2` the mean variance of the equation-(12)
/// residuals that the noise model gives at a placement (the best node of the grid below, or
/// the guess of [`Localizer::localize_near`](crate::Localizer::localize_near)), so that every
/// residual has about the same variance; when either level is unknown (zero), `w = 1` and the
/// variance is estimated from the residuals. Both fingers' readings are fixed by the data, so
/// a residual evaluation costs the same `2 (n + 1)` object evaluations as equation (12)'s
/// alone, and the Jacobian is analytic from the same points: with `v = p_2 - beta(s_k)` and
/// `R(Delta) v` as above, `de/ds0 = k_beta(s_k) rot90(R(Delta) v) + T_alpha-frame`, where the
/// last term is `(cos phi_alpha(u_k), sin phi_alpha(u_k))`, and
/// `de/ds0_bar = -R(Delta) (T_beta(s_bar_k) + k_beta(s_bar_k) rot90(p_2 - beta(s_bar_k)))`.
/// The uncertainty is the sandwich covariance from the analytic sensitivities of the residuals
/// to every measurement.
///
/// # Search, and why it is as rigorous as equation (12)'s and much cheaper
///
/// Write the fused cost as `C_f = C_12 + W`, `C_12` equation (12)'s cost and `W = w^2 sum_k
/// |e_k|^2 >= 0`. The offset residuals change fast with the placement (a finger's origin
/// moves by up to `1 + |k_beta| |o|` per unit of contact motion), so a grid fine enough to
/// bound `W` between its nodes would have to be far finer than equation (12)'s. Instead the
/// search uses only equation (12)'s proven resolution:
///
/// 1. **Grid.** On equation (12)'s grid (`M x M`, `h = L / M`, the side chosen from
///    [`grid`](Self::grid) as for [`Strategy::Global`]), `C_12` is one matrix product
///    ([`GridOptions`]), and `W` separates too: `|e_k|^2 = |q_k(a) - p_2,k(b)|^2` with
///    `q_k(a) = beta(a - du_k) + R(phi_beta - phi_alpha(u_k)) (alpha(u_k) - o_k)`, a function
///    of the first coordinate alone. The tangent angle, point and tangent at the shifted nodes
///    `a_j - du_k` come from cubic Hermite interpolation of node values, exact at the nodes
///    and good to `O(h^4)` between them. The band `b_12 = (h/2) sqrt(sum_i (A_i + B_i)^2)`
///    bounds `|r_12(x) - r_12(node)|` for the node nearest to any `x`, from the residuals'
///    curvature rates measured on the grid.
/// 2. **Upper bound.** The grid minima of `C_12` within its own band are the candidates of
///    equation (12); the [`GridOptions::refine`] of them with the lowest `C_f` are refined
///    with Levenberg-Marquardt on the fused residuals. Any refined cost is an upper bound `f`
///    on the fused minimum.
/// 3. **Pruning.** Every placement `x` with `C_f(x) <= f`, in particular every fused global
///    minimum and every answer as good as it, has `C_12(x) <= C_f(x) <= f` because `W >= 0`.
///    Its nearest node `n` then has `sqrt(C_12(n)) <= sqrt(f) + b_12 =: tau`. So the set
///    `S` of nodes with `sqrt(C_12) <= tau` holds a node next to each of them, and nothing
///    outside `S` needs to be looked at: `W`, hence `C_f`, is evaluated on `S` alone (a few
///    per cent of the grid once `f` is near the noise level).
/// 4. **Refinement.** Descending on `C_f` within `S` from the node next to such an `x` ends
///    at a local minimum of `C_f` restricted to `S` (a node below its neighbours in `S`);
///    every such minimum is refined on the fused residuals, cheapest first, skipping those
///    next to an answer already found and those whose `C_12` has left the band as `f`
///    drops. Exactly as for equation (12), an answer as good as the best could only be
///    missed by a refinement that starts next to it and wanders off, which needs a basin a
///    few grid cells wide. If more than [`GridOptions::max_refine`] minima qualify, a
///    warning says so.
///
/// The candidates that may be as good as the best are then polished with the full-precision
/// solver ([`LocalizeOptions::solver`]), as in equation (12)'s search.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[non_exhaustive]
pub struct FusedOptions {
    /// Standard deviation of each coordinate of the measured offsets (length); zero means
    /// unknown (unit weight, variance estimated from the residuals).
    pub offset_noise: f64,
    /// The grid of the search.
    pub grid: GridOptions,
}

impl FusedOptions {
    /// With offsets of standard deviation `offset_noise` per coordinate (length, finite and
    /// non-negative; zero means unknown).
    #[must_use]
    pub fn with_offset_noise(mut self, offset_noise: f64) -> Self {
        self.offset_noise = offset_noise;
        self
    }

    /// With the grid settings `grid`.
    #[must_use]
    pub fn with_grid(mut self, grid: GridOptions) -> Self {
        self.grid = grid;
        self
    }
}

/// Settings of a [`Localizer`](crate::Localizer): the strategy, the noise model and the
/// solver settings. `LocalizeOptions::default()` is [`Strategy::Global`] with a noise model of
/// zero (estimated from the residuals), suited to noise-free and noisy data.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct LocalizeOptions {
    /// How the minimum is searched for, with the strategy's own settings.
    pub strategy: Strategy,
    /// The measurement noise, for the uncertainty and for what counts as "equally good".
    pub noise: NoiseModel,
    /// The Levenberg-Marquardt settings of the final refinement of the best answers (and of
    /// [`Strategy::SingleStart`]).
    pub solver: LevenbergMarquardt,
    /// The Levenberg-Marquardt settings of the first refinement of every candidate
    /// ([`Strategy::Global`], [`Strategy::MultiStart`], [`Strategy::Fused`]): looser, so that
    /// candidates in basins with non-zero cost, whose convergence is only linear, stop early.
    /// The best ones are then polished with [`solver`](Self::solver).
    pub screening: LevenbergMarquardt,
}

impl Default for LocalizeOptions {
    fn default() -> Self {
        Self::new(Strategy::default())
    }
}

impl LocalizeOptions {
    /// `strategy` with the default noise model (zero: estimated from the residuals) and solver
    /// settings.
    #[must_use]
    pub fn new(strategy: Strategy) -> Self {
        Self {
            strategy,
            noise: NoiseModel::default(),
            solver: LevenbergMarquardt::new(),
            screening: LevenbergMarquardt::new()
                .with_ftol(1e-6)
                .with_xtol(1e-9)
                .with_gtol(1e-6),
        }
    }

    /// With the strategy `strategy`.
    #[must_use]
    pub fn with_strategy(mut self, strategy: Strategy) -> Self {
        self.strategy = strategy;
        self
    }

    /// With the measurement noise `noise`.
    #[must_use]
    pub fn with_noise(mut self, noise: NoiseModel) -> Self {
        self.noise = noise;
        self
    }

    /// With the full-precision solver settings `solver`.
    #[must_use]
    pub fn with_solver(mut self, solver: LevenbergMarquardt) -> Self {
        self.solver = solver;
        self
    }

    /// With the screening solver settings `screening`.
    #[must_use]
    pub fn with_screening(mut self, screening: LevenbergMarquardt) -> Self {
        self.screening = screening;
        self
    }

    /// Checks every setting, naming the first one out of its range.
    pub(crate) fn validate(&self) -> Result<(), LocalizationError> {
        noise_level("noise.u", self.noise.u)?;
        noise_level("noise.theta", self.noise.theta)?;
        self.strategy.validate()
    }
}

/// The noise levels (standard deviations) a [`NoiseModel`] may hold besides 0 (unknown): the
/// equations are weighted by inverse variances, and the information matrix multiplies them
/// again, so beyond this range its entries overflow or vanish.
pub const NOISE_LEVELS: std::ops::RangeInclusive<f64> = 1e-50..=1e50;

/// What [`NOISE_LEVELS`] allows, in words.
pub const NOISE_LEVELS_ALLOWED: &str = "must be 0 (unknown) or from 1e-50 to 1e50";

/// A noise level is 0 (unknown) or within [`NOISE_LEVELS`].
fn noise_level(option: &'static str, value: f64) -> Result<(), LocalizationError> {
    if value == 0.0 || NOISE_LEVELS.contains(&value) {
        Ok(())
    } else {
        Err(LocalizationError::InvalidOption {
            option,
            value,
            reason: NOISE_LEVELS_ALLOWED,
        })
    }
}

/// `value` is finite, or the error that names `option`.
pub(crate) fn finite(option: &'static str, value: f64) -> Result<(), LocalizationError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(LocalizationError::InvalidOption {
            option,
            value,
            reason: "must be finite",
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn files_name_the_strategy_and_the_settings_of_random_starts() {
        let cases = [
            ("global", "Global", Strategy::Global(GridOptions::default())),
            ("fused", "Fused", Strategy::Fused(FusedOptions::default())),
            (
                "multi(starts:20,seed:1)",
                "MultiStart(starts:20,seed:1)",
                Strategy::MultiStart(MultiStartOptions::new(20, 1)),
            ),
            (
                "single(guess:Some((1.0,2.0)),seed:3)",
                "SingleStart(guess:Some((1.0,2.0)),seed:3)",
                Strategy::SingleStart(SingleStartOptions::new(Some((1.0, 2.0)), 3)),
            ),
        ];
        for (text, older, strategy) in cases {
            let read: Strategy = ron::from_str(text).expect(text);
            assert_eq!(read, strategy, "{text}");
            assert_eq!(ron::to_string(&strategy).expect("writes"), text);
            // Files written with the names of the Rust variants still load.
            let read: Strategy = ron::from_str(older).expect(older);
            assert_eq!(read, strategy, "{older}");
        }
        // Without a guess, a seeded random one.
        let read: Strategy = ron::from_str("single(seed:4)").expect("no guess");
        assert_eq!(
            read,
            Strategy::SingleStart(SingleStartOptions::new(None, 4))
        );
    }
}
