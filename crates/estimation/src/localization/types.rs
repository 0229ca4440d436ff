//! What goes into a localization and what comes out: the samples, the noise model, placements,
//! the result and its warnings.

use std::fmt;

use serde::{Deserialize, Serialize};

use crate::lm::Report;

/// One tactile sample: the same fields as a sample of the measurements file, so that the
/// file's samples deserialize into it.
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
    /// hand measures it; [`Strategy::Fused`](crate::Strategy::Fused) uses it (absent in files
    /// = `None`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub offset: Option<(f64, f64)>,
}

/// Standard deviations of the measurement noise: `u` on every reading, `theta` on every
/// rotation after the first sample. Zero means unknown: the uncertainty is then estimated
/// from the residuals.
///
/// # How the noise enters
///
/// Every equation compares sample `i` with sample 0, so the noise of the first readings `u_0`,
/// `u_bar_0` enters all of them: the residuals are correlated, with the covariance
/// [`LocalizationProblem::residual_covariance`](crate::LocalizationProblem::residual_covariance).
/// When the noise model is given, the equally good answers are therefore moved to the
/// generalized least-squares estimate (residuals whitened by that covariance), whose spread is
/// the Cramer-Rao bound `(J^T S^-1 J)^-1`; the plain minimum of equation (12) spreads 1.5 to
/// 1.9 times wider on the Figure 6 scene (the `localization_noise` tests). The reported
/// `cost` is always equation (12) at the reported placement. Without a noise model the
/// estimate is the minimum of equation (12) and the uncertainty `sigma^2 (J^T J)^-1`, with
/// `sigma^2 = cost / (n - 2)`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[non_exhaustive]
pub struct NoiseModel {
    /// Standard deviation of the readings `u_k`, `u_bar_k` (arc length).
    pub u: f64,
    /// Standard deviation of the rotations `theta_k`, `theta_bar_k` (radians).
    pub theta: f64,
}

impl NoiseModel {
    /// Readings with standard deviation `u` (arc length), rotations with `theta` (radians).
    #[must_use]
    pub fn new(u: f64, theta: f64) -> Self {
        Self { u, theta }
    }

    /// Both levels are zero: the noise is unknown.
    #[must_use]
    pub fn is_zero(&self) -> bool {
        self.u == 0.0 && self.theta == 0.0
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
        /// The object's rotational symmetry order ([`symmetry_order`](crate::symmetry_order)):
        /// 1 when it has none, and the answers are different placements the data do not
        /// reach far enough to separate.
        symmetry: usize,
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
    /// grid is coarse for these data (raise `max_refine`, lower the grid resolution).
    RefinementLimit {
        /// The limit that was reached.
        limit: usize,
    },
    /// The certified global search ran out of its budget of cells or local solves before
    /// every cell was pruned, covered or searched ([`Certificate::complete`] is false): a
    /// placement as good as the best, within the noise, may lie in the cells left, and a
    /// better one too unless `optimal`. Typical of barely determined or noisy data, whose
    /// equally good placements spread along a valley.
    CertificateIncomplete {
        /// Cells bounded.
        cells: usize,
        /// Local solves from searched cells.
        searched: usize,
        /// Whether optimality was proven before the budget ran out ([`Certificate::optimal`]):
        /// then only the list of equally good answers may be incomplete.
        optimal: bool,
    },
    /// A `SingleStart` or `MultiStart` answer costs far more than the noise model explains:
    /// the random starts probably ended in a local minimum, and its 1-sigma uncertainty is not
    /// meaningful (it describes the wrong basin). `Global` or more starts find the answer.
    ProbablyLocalMinimum {
        /// The answer's cost (12).
        cost: f64,
        /// The cost the noise model explains at the truth.
        expected: f64,
    },
    /// Some answers fit the readings as well as the best but are physically impossible (the
    /// fingers overlap each other, or one reaches into the object away from its contact, at a
    /// sample); they were discarded and are not among the solutions.
    ImpossibleDiscarded {
        /// How many were discarded.
        count: usize,
    },
    /// The answer, and every one as good, is physically impossible (the fingers overlap each
    /// other, or one reaches into the object away from its contact, at a sample): probably
    /// the wrong basin (a `SingleStart` from a bad guess), or data from another hand.
    Impossible,
    /// Some samples carry a finger offset and others do not. Offsets are used only when every
    /// sample has one (the fused strategy), so these are not: the placement rests on the
    /// readings and rotations alone.
    OffsetsUnused {
        /// How many samples carry an offset.
        with: usize,
        /// How many samples there are.
        total: usize,
        /// The first sample without an offset.
        first_without: usize,
    },
}

/// A percentage with one decimal, or in short scientific notation below 0.1 % (where one
/// decimal would print a misleading `0.0`) and from 1e6 %.
struct Percent(f64);

impl fmt::Display for Percent {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if (0.1..1e6).contains(&self.0) || self.0 == 0.0 {
            write!(f, "{:.1}", self.0)
        } else {
            write!(f, "{:.1e}", self.0)
        }
    }
}

impl fmt::Display for LocalizationWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Indistinguishable { count, symmetry } if *symmetry > 1 => write!(
                f,
                "{count} answers fit the data equally well: the data cannot tell them apart \
                 (the object has {symmetry}-fold rotational symmetry and looks the same from \
                 each)"
            ),
            Self::Indistinguishable { count, .. } => write!(
                f,
                "{count} answers fit the data equally well (within the noise): the data cannot \
                 tell them apart, although the object has no symmetry; roll farther over parts \
                 of the object that differ, or check the finger shapes"
            ),
            Self::NearlyConstantCurvature { relative_spread } => write!(
                f,
                "the object's curvature varies by only {} % (nearly a disk): the placement \
                 is barely observable",
                Percent(100.0 * relative_spread)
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
                "the readings barely determine the placement at the answer: the fit is flat \
                 along one direction (J^T J eigenvalue ratio {ratio:.1e}), so no uncertainty \
                 can be given; rolling farther over the object, or offsets, pin it down"
            ),
            Self::LargeUncertainty { std, perimeter } => write!(
                f,
                "the 1-sigma uncertainty {:.4} is {} % of the perimeter",
                rollgrasp_geometry::Short(*std),
                Percent(100.0 * std / perimeter)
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
            Self::CertificateIncomplete { cells: 0, .. } => write!(
                f,
                "the global search did not certify its answer: the samples are too many for the \
                 certificate's budget (10 million equation evaluations)"
            ),
            Self::CertificateIncomplete {
                cells,
                searched,
                optimal: true,
            } => write!(
                f,
                "no placement fits better than the answer (proven), but the global search could \
                 not prove that no other fits as well within the noise: its budget ran out after \
                 {cells} cells and {searched} local solves (the data barely determine the \
                 contacts, or the samples are very many)"
            ),
            Self::CertificateIncomplete {
                cells,
                searched,
                optimal: false,
            } => write!(
                f,
                "the global search could not prove that no other placement fits better: its \
                 budget ran out after {cells} cells and {searched} local solves (the data barely \
                 determine the contacts, or the samples are very many)"
            ),
            Self::ProbablyLocalMinimum { cost, expected } => write!(
                f,
                "the answer's cost {cost:.3e} is {:.0} times what the noise explains \
                 ({expected:.3e}): probably a local minimum, and its 1-sigma is not meaningful \
                 (use the global search, or more starts)",
                cost / expected
            ),
            Self::Impossible => write!(
                f,
                "the answer is physically impossible (the fingers would overlap each other or the \
                 object at a sample): probably the wrong basin; use the global search, or check \
                 that the data come from this hand"
            ),
            Self::OffsetsUnused {
                with,
                total,
                first_without,
            } => write!(
                f,
                "{with} of {total} samples carry a finger offset but sample {first_without} \
                 does not: offsets are used only when every sample has one, so these are not \
                 (the answer rests on the readings and rotations alone)"
            ),
            Self::ImpossibleDiscarded { count } => write!(
                f,
                "{count} more answer(s) fit the data as well but are physically impossible (the \
                 fingers would overlap each other or the object) and were discarded"
            ),
        }
    }
}

/// The result of a localization.
///
/// What the certified global search proves about equation (12)'s cost, outside the
/// neighbourhoods of the reported answers (where the cost stays within the tolerance of the
/// answer's to first order) and the [`searched`](Self::searched) cells (from whose centre a
/// local solve ran):
///
/// - every placement there costs at least [`lower_bound`](Self::lower_bound); when that is
///   the best cost, [`optimal`](Self::optimal): no placement fits better than the best
///   answer;
/// - when [`complete`](Self::complete), none there costs at most
///   [`threshold`](Self::threshold), the best cost plus the tolerance of equally good
///   answers: the answers reported as equally good are all there are.
///
/// The search has a budget of cells and local solves; one that runs out of it leaves
/// `complete` false, and `optimal` too if it ran out before proving optimality, and a
/// [`LocalizationWarning::CertificateIncomplete`] says which. The bound and the search are
/// described at [`GridOptions::certify`](crate::GridOptions::certify).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Certificate {
    /// The best cost found, equation (12) (before any generalized least-squares estimate).
    pub best_cost: f64,
    /// A lower bound of the cost everywhere but the answers' neighbourhoods and the searched
    /// cells: the least bound over every cell pruned or left; infinite when there was none.
    pub lower_bound: f64,
    /// Whether [`lower_bound`](Self::lower_bound) reaches the best cost: the best answer is
    /// the global minimum.
    pub optimal: bool,
    /// The best cost plus the tolerance within which answers are equally good.
    pub threshold: f64,
    /// Cells bounded.
    pub cells: usize,
    /// Cells from whose centre a local solve ran: a cell that could not be pruned at the
    /// finest size, or one cheaper at its centre than the best answer so far.
    pub searched: usize,
    /// Whether every cell was pruned above the threshold, covered by an answer or searched
    /// within the budget.
    pub complete: bool,
}

impl Certificate {
    /// The certificate of a search with nothing to certify.
    pub(crate) fn empty() -> Certificate {
        Certificate {
            best_cost: f64::INFINITY,
            lower_bound: f64::NEG_INFINITY,
            optimal: false,
            threshold: f64::INFINITY,
            cells: 0,
            searched: 0,
            complete: false,
        }
    }
}

/// The best placement in `[0, L)`, its cost, and every distinct local minimum found
/// (`solutions`, sorted by cost, duplicates mod `L` removed). The first
/// [`equivalent`](Self::equivalent) of them fit the data equally well within the noise: an
/// object with `k`-fold rotational symmetry gives `k^2` of them under equation (12) (an
/// ellipse 4, since `s0` and `s0_bar` may each move by `L / 2`), and the data cannot tell them
/// apart; with the finger offsets only the `k` true symmetries remain (both contacts moved by
/// the same multiple of `L / k`). The 1-sigma uncertainty comes from the Jacobian and the
/// [`NoiseModel`] (or from the residuals when the noise model is zero), and
/// [`LocalizationWarning`]s flag nearly unobservable problems.
///
/// With [`Strategy::Fused`](crate::Strategy::Fused) the costs are fused costs (equation
/// (12)'s plus the weighted offset terms), in the units of equation (12).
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
    /// [`Strategy::Global`](crate::Strategy::Global) and
    /// [`Strategy::Fused`](crate::Strategy::Fused): the grid side `M` used.
    pub grid_size: Option<usize>,
    /// Reports of every Levenberg-Marquardt run, in the order they ran.
    pub reports: Vec<Report>,
    /// [`Strategy::Global`](crate::Strategy::Global) with
    /// [`GridOptions::certify`](crate::GridOptions::certify): what the branch and bound
    /// proved.
    pub certificate: Option<Certificate>,
}

impl Localization {
    /// The answers that fit as well as the best (the first [`equivalent`](Self::equivalent)
    /// solutions).
    #[must_use]
    pub fn equivalents(&self) -> &[Placement] {
        &self.solutions[..self.equivalent.min(self.solutions.len())]
    }

    /// Whether [`std`](Self::std) describes the error of this answer: false when the answer is
    /// probably a local minimum ([`LocalizationWarning::ProbablyLocalMinimum`]), whose 1-sigma
    /// describes the wrong basin.
    #[must_use]
    pub fn std_is_meaningful(&self) -> bool {
        !self
            .warnings
            .iter()
            .any(|w| matches!(w, LocalizationWarning::ProbablyLocalMinimum { .. }))
    }
}
