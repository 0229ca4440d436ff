//! The entry point: a [`Localizer`] built from its options, which dispatches to the strategy's
//! search and runs the local strategies (one or several random starts) itself.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rollgrasp_geometry::{Hand, periodic_distance, wrap};

use super::finish::SCREENED_SAME;

/// A random start's answer whose cost exceeds this many times the cost the noise explains is
/// reported as probably a local minimum.
const LOCAL_MINIMUM_FACTOR: f64 = 10.0;
use super::fused::{FusedGrid, FusedProblem};
use super::grid::GridScratch;
use super::options::finite;
use super::physical::{Checker, HandQueries};
use super::{
    Localization, LocalizationError, LocalizationProblem, LocalizationWarning, LocalizeOptions,
    MultiStartOptions, Placement, Sample, SingleStartOptions, Strategy,
};
use crate::lm::{LeastSquaresProblem, LevenbergMarquardt, Report, Workspace};

/// Locates the fingers' contacts on the object at the first sample (equations 11 and 12), with
/// the strategy and settings of its [`LocalizeOptions`].
///
/// A localizer keeps its buffers between calls, so repeated localizations do not allocate the
/// grid again after the first call of a given size.
///
/// ```
/// use rollgrasp_estimation::{LocalizeOptions, Localizer, MultiStartOptions, Strategy};
///
/// let mut localizer = Localizer::new(LocalizeOptions::default())?;
/// assert_eq!(localizer.options().strategy, Strategy::default());
/// localizer.set_strategy(Strategy::MultiStart(MultiStartOptions::new(20, 7)))?;
/// assert!(localizer.set_strategy(Strategy::MultiStart(MultiStartOptions::new(0, 7))).is_err());
/// # Ok::<(), rollgrasp_estimation::LocalizationError>(())
/// ```
#[derive(Debug)]
pub struct Localizer {
    pub(super) options: LocalizeOptions,
    pub(super) grid: GridScratch,
    pub(super) fused_grid: FusedGrid,
    pub(super) ws: Workspace,
    /// Reports of the solves of the current localization.
    pub(super) log: Vec<Report>,
    /// Whether the global search uses the rotational symmetry of the object (always, outside
    /// the tests that compare it with a search blind to the symmetry).
    pub(super) symmetry: bool,
    /// Whether physically impossible answers are discarded (always, outside the tests of the
    /// search itself).
    pub(super) physical: bool,
    /// After a [`Strategy::Global`] search: a lower bound of the cost of every basin it did
    /// not refine, the larger of the grid's band bound and, with a complete certificate, its
    /// smallest pruned bound (infinite when it refined them all).
    /// Every minimum cheaper than it is among the solutions, unless it was discarded as
    /// physically impossible.
    pub(crate) unrefined_bound: f64,
    /// The shape queries of the physical check, kept while the hand stays the same.
    queries: Option<Box<HandQueries>>,
}

impl Localizer {
    /// A localizer with the given options.
    ///
    /// # Errors
    /// [`LocalizationError::InvalidOption`] for a negative or non-finite noise level (also of
    /// the offsets) or grid resolution, a grid size outside `[4, 8192]`, `max_refine == 0`,
    /// zero random starts or a non-finite guess.
    pub fn new(options: LocalizeOptions) -> Result<Self, LocalizationError> {
        options.validate()?;
        Ok(Self {
            options,
            grid: GridScratch::default(),
            fused_grid: FusedGrid::default(),
            ws: Workspace::new(),
            log: Vec::new(),
            symmetry: true,
            physical: true,
            unrefined_bound: f64::INFINITY,
            queries: None,
        })
    }

    /// The options.
    #[must_use]
    pub fn options(&self) -> &LocalizeOptions {
        &self.options
    }

    /// Changes the strategy and keeps the buffers (a study that runs every strategy on every
    /// scene, each with its own seed, needs no new localizer).
    ///
    /// # Errors
    /// As [`new`](Self::new) for the strategy's settings; the localizer is then unchanged.
    pub fn set_strategy(&mut self, strategy: Strategy) -> Result<(), LocalizationError> {
        let options = self.options.with_strategy(strategy);
        options.validate()?;
        self.options = options;
        Ok(())
    }

    /// A search blind to the object's rotational symmetry, for the tests that check the
    /// shortcut against it.
    #[cfg(test)]
    pub(crate) fn without_symmetry(mut self) -> Self {
        self.symmetry = false;
        self
    }

    /// A localizer that keeps physically impossible answers, for the tests of the search
    /// itself (which count every answer the data fit).
    #[cfg(test)]
    pub(crate) fn keeping_impossible(mut self) -> Self {
        self.physical = false;
        self
    }

    /// Locates the contacts of `hand`'s fingers on its object at the first sample:
    /// `hand.finger` is the first finger (readings `u`, rotations `theta`), `hand.finger_bar`
    /// the second. See [`Strategy`] for the strategies and [`Localization`] for the output.
    ///
    /// # Errors
    /// [`LocalizationError::TooFewSamples`], [`LocalizationError::NonFinite`] and
    /// [`LocalizationError::TimeNotIncreasing`] name the sample at fault;
    /// [`LocalizationError::ConstantCurvature`] for an object of constant curvature,
    /// [`LocalizationError::NoRolling`] when neither finger rolled; with
    /// [`Strategy::Fused`], [`LocalizationError::MissingOffset`] names the first sample
    /// without an offset.
    pub fn localize(
        &mut self,
        hand: &Hand,
        samples: &[Sample],
    ) -> Result<Localization, LocalizationError> {
        self.log.clear();
        let found = match self.options.strategy {
            Strategy::Fused(fused) => {
                let mut problem =
                    FusedProblem::new(hand, samples, self.options.noise, fused.offset_noise, None)?;
                self.fused_global(&mut problem, &fused.grid)
            }
            Strategy::Global(grid) => {
                let mut problem = LocalizationProblem::new(hand, samples)?;
                self.global(&mut problem, &grid)
            }
            Strategy::SingleStart(single) => {
                let mut problem = LocalizationProblem::new(hand, samples)?;
                self.single_start(&mut problem, &single)
            }
            Strategy::MultiStart(multi) => {
                let mut problem = LocalizationProblem::new(hand, samples)?;
                self.multi_start(&mut problem, &multi)
            }
        }?;
        let mut found = self.discard_impossible(hand, samples, found)?;
        let with = samples.iter().filter(|s| s.offset.is_some()).count();
        if let Some(first_without) = samples.iter().position(|s| s.offset.is_none())
            && with > 0
        {
            found.warnings.push(LocalizationWarning::OffsetsUnused {
                with,
                total: samples.len(),
                first_without,
            });
        }
        self.checked(found, samples)
    }

    /// `found` without the equally good answers that are physically impossible
    /// ([`physical`](super::physical)), with a warning that says how many; when the best one
    /// was impossible, the best possible one is refined again for its uncertainty. When every
    /// equally good answer is impossible, `found` as it is with a warning that says so; when
    /// the shapes cannot be queried, `found` as it is.
    fn discard_impossible(
        &mut self,
        hand: &Hand,
        samples: &[Sample],
        mut found: Localization,
    ) -> Result<Localization, LocalizationError> {
        let k = found.equivalent.min(found.solutions.len());
        if k < 1 || !self.physical {
            return Ok(found);
        }
        match self.queries.as_mut() {
            Some(q) if q.of(hand) => q.reuse(),
            _ => self.queries = HandQueries::new(hand).ok().map(Box::new),
        }
        let Some(queries) = self.queries.take() else {
            return Ok(found);
        };
        let checker = Checker::new(hand, &queries, samples);
        let possible: Vec<bool> = found.solutions[..k]
            .iter()
            .map(|p| checker.possible(p))
            .collect();
        // Kept for the next localization on this hand (the refinement below needs `self`).
        self.queries = Some(queries);
        let discarded = possible.iter().filter(|&&ok| !ok).count();
        if discarded == k {
            // Nothing possible to fall back on: the answer stands, and says what it is.
            found.warnings.push(LocalizationWarning::Impossible);
            return Ok(found);
        }
        if discarded == 0 {
            return Ok(found);
        }
        let mut index = 0;
        found.solutions.retain(|_| {
            let keep = index >= k || possible[index];
            index += 1;
            keep
        });
        found.equivalent = k - discarded;
        let mut symmetry = 1;
        found.warnings.retain(|w| match w {
            LocalizationWarning::Indistinguishable { symmetry: k, .. } => {
                symmetry = *k;
                false
            }
            _ => true,
        });
        if found.equivalent > 1 {
            found.warnings.insert(
                0,
                LocalizationWarning::Indistinguishable {
                    count: found.equivalent,
                    symmetry,
                },
            );
        }
        found
            .warnings
            .push(LocalizationWarning::ImpossibleDiscarded { count: discarded });
        if !possible[0] {
            let best = found.solutions[0];
            let reports = std::mem::take(&mut found.reports);
            let near = self.localize_near(hand, samples, (best.s0, best.s0_bar))?;
            found.s0 = near.s0;
            found.s0_bar = near.s0_bar;
            found.cost = near.cost;
            found.std = near.std;
            found.covariance = near.covariance;
            found.residual_variance = near.residual_variance;
            found.solutions[0] = Placement {
                s0: near.s0,
                s0_bar: near.s0_bar,
                cost: near.cost,
            };
            found.reports = reports;
            found.reports.extend(near.reports);
        }
        Ok(found)
    }

    /// `found` if every number of it is finite, else [`LocalizationError::NonFiniteResult`]
    /// naming the number and its likely cause: an answer with an infinite cost or 1-sigma is
    /// not an answer.
    fn checked(
        &self,
        found: Localization,
        samples: &[Sample],
    ) -> Result<Localization, LocalizationError> {
        let mut numbers = vec![
            ("cost", found.cost),
            ("s0", found.s0),
            ("s0_bar", found.s0_bar),
        ];
        if let Some((a, b)) = found.std {
            numbers.extend([("1-sigma", a), ("1-sigma", b)]);
        }
        let Some((what, value)) = numbers.into_iter().find(|(_, v)| !v.is_finite()) else {
            return Ok(found);
        };
        let noise = self.options.noise;
        let offset_noise = match self.options.strategy {
            Strategy::Fused(fused) => fused.offset_noise,
            _ => 0.0,
        };
        let cause = if noise.u.max(noise.theta).max(offset_noise) > 1e100 {
            format!(
                "the noise levels (u = {:.3e}, theta = {:.3e}, offset = {:.3e}) are too large to compute with",
                noise.u, noise.theta, offset_noise
            )
        } else {
            largest_reading(samples).map_or_else(
                || "the readings are too large to compute with".to_string(),
                |(index, field, v)| {
                    format!(
                        "the readings are too large to compute with; the largest is sample {index}'s {field} = {v:.3e}"
                    )
                },
            )
        };
        Err(LocalizationError::NonFiniteResult { what, value, cause })
    }

    /// Levenberg-Marquardt from `near` alone, without a global search: the cheap update of an
    /// online localizer whose previous answer is `near`. With [`Strategy::Fused`] it solves the
    /// fused problem (the offset weight set at `near`), with every other strategy equation
    /// (12), as [`Strategy::SingleStart`] from `near` does.
    ///
    /// # Errors
    /// As [`localize`](Self::localize), and [`LocalizationError::InvalidOption`] for a
    /// non-finite `near`.
    pub fn localize_near(
        &mut self,
        hand: &Hand,
        samples: &[Sample],
        near: (f64, f64),
    ) -> Result<Localization, LocalizationError> {
        finite("guess.s0", near.0)?;
        finite("guess.s0_bar", near.1)?;
        self.log.clear();
        let solver = self.options.solver;
        if let Strategy::Fused(fused) = self.options.strategy {
            let mut problem = FusedProblem::new(
                hand,
                samples,
                self.options.noise,
                fused.offset_noise,
                Some(near),
            )?;
            let found = vec![self.refine_fused(solver, &mut problem, near)?];
            let found = self.finish_fused(&mut problem, found, Vec::new(), None);
            return self.checked(found, samples);
        }
        let mut problem = LocalizationProblem::new(hand, samples)?;
        let found = vec![self.refine(solver, &mut problem, near)?];
        let found = self.finish(&mut problem, found, Vec::new(), None)?;
        self.checked(found, samples)
    }

    /// [`Strategy::SingleStart`]: Levenberg-Marquardt from the guess, or from a seeded random
    /// one.
    fn single_start(
        &mut self,
        problem: &mut LocalizationProblem<'_>,
        single: &SingleStartOptions,
    ) -> Result<Localization, LocalizationError> {
        let l = problem.perimeter();
        let start = single
            .guess
            .unwrap_or_else(|| random_start(&mut ChaCha8Rng::seed_from_u64(single.seed), l));
        let solver = self.options.solver;
        let found = vec![self.refine(solver, problem, start)?];
        let found = self.finish(problem, found, Vec::new(), None)?;
        Ok(self.flag_local_minimum(problem, found))
    }

    /// [`Strategy::MultiStart`]: every seeded random guess screened, the best ones polished.
    fn multi_start(
        &mut self,
        problem: &mut LocalizationProblem<'_>,
        multi: &MultiStartOptions,
    ) -> Result<Localization, LocalizationError> {
        let l = problem.perimeter();
        let mut rng = ChaCha8Rng::seed_from_u64(multi.seed);
        let screening = self.options.screening;
        let mut found = Vec::with_capacity(multi.starts);
        for _ in 0..multi.starts {
            let start = random_start(&mut rng, l);
            found.push(self.refine(screening, problem, start)?);
        }
        self.polish(problem, None, &mut found)?;
        let found = self.finish(problem, found, Vec::new(), None)?;
        Ok(self.flag_local_minimum(problem, found))
    }

    /// With a known noise model, warns when the random starts' best answer costs more than
    /// [`LOCAL_MINIMUM_FACTOR`] times what the noise explains (the number of equations times
    /// their mean variance, the expected cost at the truth): the starts ended in a local
    /// minimum, and the 1-sigma around it does not describe the error. Without a noise model
    /// nothing says what cost the truth would have, so nothing is said.
    fn flag_local_minimum(
        &self,
        problem: &LocalizationProblem<'_>,
        mut found: Localization,
    ) -> Localization {
        if self.options.noise.is_zero() || !found.cost.is_finite() {
            return found;
        }
        let best = Placement {
            s0: found.s0,
            s0_bar: found.s0_bar,
            cost: found.cost,
        };
        let (_, variance) = self.equivalence_tolerance(problem, &best);
        let expected = problem.num_equations() as f64 * variance;
        if found.cost > LOCAL_MINIMUM_FACTOR * expected {
            found
                .warnings
                .push(LocalizationWarning::ProbablyLocalMinimum {
                    cost: found.cost,
                    expected,
                });
        }
        found
    }

    /// Refines again, with the full-precision solver, the screened candidates that may be as
    /// good as the best, replacing them; a screened candidate that lands next to an answer
    /// already polished, or (with a symmetry `shift`) next to a shifted copy of one, is the
    /// same minimum or its copy and is dropped.
    pub(super) fn polish(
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
    pub(super) fn polish_periodic<P: LeastSquaresProblem + ?Sized>(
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
                // Not polished: a candidate within the screening's precision of one already
                // kept is the same minimum reached again, and is reported once.
                let again = kept.iter().any(|(q, _)| {
                    periodic_distance(p.s0, q.s0, period) <= SCREENED_SAME * l
                        && periodic_distance(p.s0_bar, q.s0_bar, period) <= SCREENED_SAME * l
                });
                if !again {
                    kept.push((p, r));
                }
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

    /// Levenberg-Marquardt on equation (12) from `start`.
    pub(super) fn refine(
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
    pub(super) fn refine_periodic<P: LeastSquaresProblem + ?Sized>(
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
}

fn random_start(rng: &mut ChaCha8Rng, l: f64) -> (f64, f64) {
    (rng.random::<f64>() * l, rng.random::<f64>() * l)
}

/// The reading of largest magnitude among `samples` (the rotations counted from the first
/// sample's), as `(sample index, field, value)`: the likely culprit of a non-finite answer.
fn largest_reading(samples: &[Sample]) -> Option<(usize, &'static str, f64)> {
    let first = samples.first()?;
    let mut best: Option<(usize, &'static str, f64, f64)> = None;
    for (index, s) in samples.iter().enumerate() {
        let (x, y) = s.offset.unwrap_or((0.0, 0.0));
        for (field, v, size) in [
            ("u", s.u, s.u.abs()),
            ("u_bar", s.u_bar, s.u_bar.abs()),
            ("theta", s.theta, (s.theta - first.theta).abs()),
            (
                "theta_bar",
                s.theta_bar,
                (s.theta_bar - first.theta_bar).abs(),
            ),
            ("offset.x", x, x.abs()),
            ("offset.y", y, y.abs()),
        ] {
            if best.is_none_or(|(_, _, _, b)| size > b) {
                best = Some((index, field, v, size));
            }
        }
    }
    best.map(|(index, field, v, _)| (index, field, v))
}
