//! Online localization: samples arrive one at a time while the fingers roll, and after each
//! the localizer says where the fingers started and whether it is already sure. The
//! [`OnlineLocalizer`] documents what "certain" means and what an update costs.

use std::borrow::Cow;
use std::time::{Duration, Instant};

use rollgrasp_geometry::{Curve, Hand, Shape, periodic_distance};

use crate::localization::problem::check_readings;
use crate::localization::{
    FusedOptions, GridOptions, Localization, LocalizationError, LocalizeOptions, Localizer, Sample,
    Strategy,
};

mod linear;

pub(crate) use linear::generalized_minimum;
use linear::{Answer, Stream, Track};

/// Default [`OnlineOptions::min_samples`].
pub const DEFAULT_MIN_SAMPLES: usize = 5;
/// A warm-started cost per equation this many times the previous one (plus the noise level)
/// means the data may have left the basin: search globally again.
const COST_JUMP: f64 = 4.0;
/// While the bound on the basins not followed cannot exclude them, the global search runs
/// again once the samples have grown by this factor since the last one.
const RECHECK_GROWTH: usize = 2;
/// At most this many minima of a global search, the cheapest, are followed between searches.
const MAX_TRACKS: usize = 4;
/// A followed minimum whose cost exceeds the best one's by more than this many times the
/// margin of "equally good" is let go (its cost then bounds its basin, see
/// [`OnlineLocalizer`]).
const LET_GO_MARGINS: f64 = 25.0;

/// Settings of the [`OnlineLocalizer`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct OnlineOptions {
    /// The 1-sigma uncertainty, in arc length, below which both contacts count as known.
    pub tolerance: f64,
    /// When set, the global search is also repeated every this many updates (at least 1).
    /// Without it (the default) it is repeated only when the data may call for it (see
    /// [`OnlineLocalizer`]), at most once each time the samples double.
    pub recheck_every: Option<usize>,
    /// No verdict "certain" before this many samples (at least 3).
    pub min_samples: usize,
    /// The localization settings: the noise model, the solver, and the global search that
    /// certifies the answers, [`Strategy::Global`] (equation (12) alone, offsets ignored) or
    /// [`Strategy::Fused`] (with the offsets once every sample so far has one, equation (12)
    /// on the same grid before). The default is `Fused` with its default settings.
    pub localize: LocalizeOptions,
}

impl Default for OnlineOptions {
    fn default() -> Self {
        Self {
            tolerance: 0.01,
            recheck_every: None,
            min_samples: DEFAULT_MIN_SAMPLES,
            localize: LocalizeOptions::new(Strategy::Fused(FusedOptions::default())),
        }
    }
}

impl OnlineOptions {
    /// With the tolerance `tolerance` (arc length, finite and positive).
    #[must_use]
    pub fn with_tolerance(mut self, tolerance: f64) -> Self {
        self.tolerance = tolerance;
        self
    }

    /// Repeating the global search every `recheck_every` updates as well.
    #[must_use]
    pub fn with_recheck_every(mut self, recheck_every: usize) -> Self {
        self.recheck_every = Some(recheck_every);
        self
    }

    /// No verdict "certain" before `min_samples` samples.
    #[must_use]
    pub fn with_min_samples(mut self, min_samples: usize) -> Self {
        self.min_samples = min_samples;
        self
    }

    /// With the localization settings `localize` (strategy [`Strategy::Global`] or
    /// [`Strategy::Fused`]).
    #[must_use]
    pub fn with_localize(mut self, localize: LocalizeOptions) -> Self {
        self.localize = localize;
        self
    }
}

/// The current answer after an update.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// First-finger contact at the first sample, in `[0, L)`.
    pub s0: f64,
    /// Second-finger contact at the first sample, in `[0, L)`.
    pub s0_bar: f64,
    /// 1-sigma standard deviations of `s0` and `s0_bar`; `None` when not determined.
    pub std: Option<(f64, f64)>,
    /// The cost at the answer (fused cost when [`fused`](Self::fused)).
    pub cost: f64,
    /// The object's perimeter.
    pub perimeter: f64,
    /// Distinct grasps that fit as well as this one, by the last global search (1 = unique).
    pub alternatives: usize,
    /// Whether the offsets were used.
    pub fused: bool,
}

/// What one [`OnlineLocalizer::push`] found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Update {
    /// Samples received so far.
    pub samples: usize,
    /// The answer; `None` before three samples or while neither finger has rolled.
    pub estimate: Option<Estimate>,
    /// Unique and precise to the tolerance (see [`OnlineLocalizer`]).
    pub certain: bool,
    /// Whether this update ran the global search.
    pub global: bool,
    /// Wall time of the update.
    pub elapsed: Duration,
}

/// The online localizer: feed it samples with [`push`](Self::push); after each it says where
/// the fingers started and whether it is already sure.
///
/// # What "certain" means
///
/// After an update the answer is *certain to `tolerance`* when
///
/// * **it is unique**: the global search ([`Strategy::Global`], or the fused search when every
///   sample so far has an offset) finds no other placement that fits the data as well within
///   the noise, counting the images of the answer under the object's own rotational symmetry
///   (both contacts moved by the same `j L / k`, which is the same physical grasp) as one;
/// * **it is precise**: both 1-sigma standard deviations are below `tolerance`;
/// * at least [`OnlineOptions::min_samples`] samples have arrived.
///
/// # Cost per update
///
/// With equation (12) alone, an update costs the same whatever the length of the stream. The
/// localizer follows every equally good answer of its last global search as a *track*: the
/// sums over the equations that give, at a placement near the answer, the cost, the
/// Gauss-Newton step to the minimum and the covariance (with a noise model, of the generalized
/// least-squares cost). One sample adds one term to each sum, and a second set of sums is
/// taken at the newer answer a fixed number of equations per update, replacing the first once
/// it is complete, so that the sums in use follow the answer. Up to 64 equations every update
/// but the one right after a global search takes the sums of the best answer afresh and
/// iterates to convergence by Newton steps (the residuals' second derivatives from the
/// curve's `dk/ds`), stopping once the step is below 1e-3 of the 1-sigma; a solve has a
/// budget of passes over the equations, and one that spends it goes on at the next update
/// (until then the answer is not precise). The other minima follow from their sums alone, and one whose model
/// breaks down is let go (its cost bounds its basin). The answer agrees with a batch
/// localization on the same samples to a small fraction of its 1-sigma.
///
/// The global search, which certifies uniqueness, runs when it can change the verdict: at the
/// first update that has rolling in it; once when the uncertainty first drops below the
/// tolerance (so that "certain" rests on a search over data that include that sample);
/// whenever the cost of the best track jumps (the data left its basin) or its model and a
/// fresh solve from it both fail; every [`OnlineOptions::recheck_every`] updates when that is
/// set; and when a basin it does not follow might fit as well as the best answer. That last
/// test needs no search: each term of equation (12) is a square, so the cost of every
/// placement only grows as samples arrive, and a lower bound of a basin's cost stays a bound.
/// The search leaves one for every basin it does not follow (the cost of each minimum found
/// beyond the four cheapest, which are followed, and the grid's band bound on the minima it
/// did not refine), and so does every track let go (its last cost); the search runs again
/// once the best cost plus the margin of "equally good" reaches the smallest of them and the
/// samples have doubled since the last search. The band bound is often too loose to exclude
/// anything, so in practice the search reruns at each doubling: its cost, linear in the
/// samples, spread over the updates between searches stays constant.
///
/// With [`Strategy::Fused`] and offsets in every sample, each update runs Levenberg-Marquardt
/// on the fused problem from the previous answer ([`Localizer::localize_near`]): time linear in
/// the samples so far.
///
/// ```
/// use rollgrasp_estimation::{OnlineLocalizer, OnlineOptions, Sample};
/// use rollgrasp_geometry::{Curve, Hand, ShapeSpec};
///
/// let finger = ShapeSpec::Disk { radius: 0.5 }.build()?;
/// let hand = Hand {
///     object: ShapeSpec::Ellipse { a: 2.0, b: 1.0 }.build()?,
///     finger: finger.clone(),
///     finger_bar: finger.clone(),
/// };
/// let object = &hand.object;
/// let (s0, s0_bar) = (1.0, 4.0);
/// let mut online = OnlineLocalizer::new(&hand, OnlineOptions::default())?;
/// for k in 0..12 {
///     // Data that fit s0 = 1, s0_bar = 4 exactly (see the crate's example).
///     let (u, u_bar) = (0.15 * k as f64, 0.1 * k as f64);
///     let object_turn = finger.total_curvature(0.0, u_bar)
///         - object.total_curvature(s0_bar, s0_bar - u_bar);
///     let theta = object_turn - finger.total_curvature(0.0, u)
///         + object.total_curvature(s0, s0 - u);
///     let sample = Sample { t: k as f64, u, u_bar, theta, theta_bar: 0.0, offset: None };
///     let update = online.push(sample)?;
///     assert_eq!(update.samples, k + 1);
///     assert_eq!(update.estimate.is_some(), k >= 2);
///     // Without offsets an ellipse keeps four indistinguishable answers, only two of which
///     // are the same grasp: never certain.
///     assert!(!update.certain);
/// }
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```

#[derive(Debug)]
pub struct OnlineLocalizer<'a> {
    /// Borrowed ([`new`](Self::new)) or owned ([`new_owned`](Self::new_owned)).
    hand: Cow<'a, Hand>,
    options: OnlineOptions,
    /// Equation (12) alone: the global search while the samples lack offsets (always with
    /// [`Strategy::Global`]), and its warm starts.
    plain: Localizer,
    /// With [`Strategy::Fused`], the fused search and its warm starts.
    fused: Option<Localizer>,
    samples: Vec<Sample>,
    /// The equations of equation (12) so far, and the minima followed through them.
    stream: Stream,
    tracks: Vec<Track>,
    /// A lower bound of the cost of every basin not followed: the costs only grow as samples
    /// arrive, so none of them can fit as well as the best answer while this bound exceeds
    /// the best cost plus its margin.
    unfollowed_bound: f64,
    /// Samples at the last global search.
    searched_at: usize,
    /// The next global search certifies a precise answer.
    certifying: bool,
    symmetry: usize,
    last: Option<Estimate>,
    /// The last global search found a unique answer.
    unique: bool,
    /// A global search ran since the uncertainty fell below the tolerance.
    certified: bool,
    since_global: usize,
}

impl<'a> OnlineLocalizer<'a> {
    /// A localizer for `hand`'s fingers on its object.
    ///
    /// # Errors
    /// [`LocalizationError::ConstantCurvature`] for a disk-like object;
    /// [`LocalizationError::InvalidOption`] for a non-positive tolerance, `recheck_every == 0`,
    /// `min_samples < 3`, or invalid localization options;
    /// [`LocalizationError::OnlineStrategy`] for a strategy other than [`Strategy::Global`]
    /// and [`Strategy::Fused`].
    pub fn new(hand: &'a Hand, options: OnlineOptions) -> Result<Self, LocalizationError> {
        Self::with_hand(Cow::Borrowed(hand), options)
    }

    /// [`new`](Self::new) on a hand it keeps: a localizer that borrows nothing, for a caller
    /// that cannot hold the hand beside it (a handle in another language's runtime). It
    /// answers as one that borrows the same hand:
    ///
    /// ```
    /// use rollgrasp_estimation::{OnlineLocalizer, OnlineOptions, Sample};
    /// use rollgrasp_geometry::{Curve, Hand, ShapeSpec};
    ///
    /// let finger = ShapeSpec::Disk { radius: 0.5 }.build()?;
    /// let object = ShapeSpec::Ellipse { a: 2.0, b: 1.0 }.build()?;
    /// let hand = Hand { object: object.clone(), finger: finger.clone(), finger_bar: finger.clone() };
    /// let mut borrowed = OnlineLocalizer::new(&hand, OnlineOptions::default())?;
    /// let mut owned = OnlineLocalizer::new_owned(hand.clone(), OnlineOptions::default())?;
    /// for k in 0..6 {
    ///     // Data that fit s0 = 1, s0_bar = 4 exactly (see the crate's example).
    ///     let (u, u_bar) = (0.15 * k as f64, 0.1 * k as f64);
    ///     let turn = finger.total_curvature(0.0, u_bar) - object.total_curvature(4.0, 4.0 - u_bar);
    ///     let theta = turn - finger.total_curvature(0.0, u) + object.total_curvature(1.0, 1.0 - u);
    ///     let sample = Sample { t: k as f64, u, u_bar, theta, theta_bar: 0.0, offset: None };
    ///     let (a, b) = (borrowed.push(sample)?, owned.push(sample)?);
    ///     assert_eq!(a.estimate, b.estimate);
    ///     assert_eq!((a.certain, a.global), (b.certain, b.global));
    /// }
    /// assert!(owned.estimate().is_some());
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    ///
    /// # Errors
    /// As [`new`](Self::new).
    pub fn new_owned(
        hand: Hand,
        options: OnlineOptions,
    ) -> Result<OnlineLocalizer<'static>, LocalizationError> {
        OnlineLocalizer::with_hand(Cow::Owned(hand), options)
    }

    fn with_hand(hand: Cow<'a, Hand>, options: OnlineOptions) -> Result<Self, LocalizationError> {
        let object = &hand.object;
        if object.is_constant_curvature() {
            return Err(LocalizationError::ConstantCurvature {
                curvature: object.curvature_range().1,
            });
        }
        if !(options.tolerance.is_finite() && options.tolerance > 0.0) {
            return Err(LocalizationError::InvalidOption {
                option: "tolerance",
                value: options.tolerance,
                reason: "must be finite and positive",
            });
        }
        if options.recheck_every == Some(0) {
            return Err(LocalizationError::InvalidOption {
                option: "recheck_every",
                value: 0.0,
                reason: "must be at least 1",
            });
        }
        if options.min_samples < 3 {
            return Err(LocalizationError::InvalidOption {
                option: "min_samples",
                value: options.min_samples as f64,
                reason: "must be at least 3",
            });
        }
        // The searches within a stream run without the branch-and-bound certificate: it costs
        // time proportional to the samples at every search, which a stream repeats as it
        // grows, and the tracks between searches decide what a certificate would.
        let uncertified = |grid: GridOptions| Strategy::Global(grid.with_certify(false));
        let (plain, fused) = match options.localize.strategy {
            Strategy::Global(grid) => (
                Localizer::new(options.localize.with_strategy(uncertified(grid)))?,
                None,
            ),
            Strategy::Fused(fused) => (
                Localizer::new(options.localize.with_strategy(uncertified(fused.grid)))?,
                Some(Localizer::new(options.localize)?),
            ),
            other => {
                return Err(LocalizationError::OnlineStrategy {
                    strategy: other.name(),
                });
            }
        };
        let symmetry = symmetry_order(&hand.object);
        Ok(Self {
            hand,
            plain,
            fused,
            options,
            samples: Vec::new(),
            stream: Stream::default(),
            tracks: Vec::new(),
            unfollowed_bound: f64::INFINITY,
            searched_at: 0,
            certifying: false,
            symmetry,
            last: None,
            unique: false,
            certified: false,
            since_global: 0,
        })
    }

    /// The samples received so far.
    #[must_use]
    pub fn samples(&self) -> &[Sample] {
        &self.samples
    }

    /// The last answer, if any.
    #[must_use]
    pub fn estimate(&self) -> Option<Estimate> {
        self.last
    }

    /// The `k` of the object's `k`-fold rotational symmetry (1 for none).
    #[must_use]
    pub fn symmetry(&self) -> usize {
        self.symmetry
    }

    /// Adds one sample (with its measured [`offset`](Sample::offset), if the hand reports
    /// one) and updates the answer. With [`Strategy::Fused`] the offsets are used once every
    /// sample so far has one.
    ///
    /// # Errors
    /// [`LocalizationError::NonFinite`] or [`LocalizationError::TimeNotIncreasing`] for a bad
    /// sample, which is then *not* kept (the stream can go on); solver failures.
    pub fn push(&mut self, sample: Sample) -> Result<Update, LocalizationError> {
        let start = Instant::now();
        let index = self.samples.len();
        check_sample(index, &sample, self.samples.last())?;
        check_readings(&self.hand, index, &sample)?;
        check_hand_scale(&self.hand, index, &sample)?;
        self.samples.push(sample);
        self.stream.push(&self.hand, &sample);
        let mut global = false;
        let estimate = if self.samples.len() < 3 {
            None
        } else {
            match self.update(&mut global) {
                Ok(e) => Some(e),
                // Before the fingers roll the data say nothing yet; wait for more.
                Err(LocalizationError::NoRolling) => None,
                Err(e) => {
                    self.samples.pop();
                    self.stream.pop(&self.hand, &self.samples);
                    self.tracks.clear();
                    return Err(e);
                }
            }
        };
        self.last = estimate.or(self.last);
        let precise = estimate
            .and_then(|e| e.std)
            .is_some_and(|(a, b)| a.max(b) < self.options.tolerance);
        let certain = estimate.is_some()
            && self.unique
            && self.certified
            && precise
            && self.samples.len() >= self.options.min_samples;
        Ok(Update {
            samples: self.samples.len(),
            estimate,
            certain,
            global,
            elapsed: start.elapsed(),
        })
    }

    /// The offsets are used now.
    fn fused_now(&self) -> bool {
        self.fused.is_some() && matches!(Strategy::for_samples(&self.samples), Strategy::Fused(_))
    }

    /// The warm start from `warm`, or the global search; and whether it used the offsets.
    fn run(&mut self, warm: Option<(f64, f64)>) -> Result<(Localization, bool), LocalizationError> {
        let fused = self.fused_now();
        let localizer = match (fused, self.fused.as_mut()) {
            (true, Some(localizer)) => localizer,
            _ => &mut self.plain,
        };
        let found = match warm {
            Some(near) => localizer.localize_near(&self.hand, &self.samples, near)?,
            None => localizer.localize(&self.hand, &self.samples)?,
        };
        Ok((found, fused))
    }

    /// Whether the schedule asked for calls for a global search: every `recheck_every` updates.
    fn recheck_due(&self) -> bool {
        self.options
            .recheck_every
            .is_some_and(|k| self.since_global >= k)
    }

    fn update(&mut self, global: &mut bool) -> Result<Estimate, LocalizationError> {
        if self.fused_now() {
            return self.update_fused(global);
        }
        if !self.stream.rolled() {
            return Err(LocalizationError::NoRolling);
        }
        let previous = self.last.filter(|e| !e.fused);
        let mut followed = None;
        if let Some(prev) = previous
            && !self.tracks.is_empty()
        {
            followed = self.follow(prev);
        }
        if let Some((best, alternatives)) = followed {
            return Ok(Estimate {
                s0: best.s0,
                s0_bar: best.s0_bar,
                std: best.std,
                cost: best.cost,
                perimeter: self.hand.object.perimeter(),
                alternatives,
                fused: false,
            });
        }
        *global = true;
        self.since_global = 0;
        self.searched_at = self.samples.len();
        let (g, fused) = self.run(None)?;
        let alternatives = self.distinct_grasps(&g);
        self.unique = alternatives == 1;
        self.certified = std::mem::take(&mut self.certifying)
            || g.std
                .is_some_and(|(a, b)| a.max(b) < self.options.tolerance);
        let noise = self.options.localize.noise;
        // Every distinct minimum is followed, not only the equally good ones: one that fits
        // worse now may fit better after more samples.
        self.tracks = g
            .solutions
            .iter()
            .take(MAX_TRACKS)
            .filter_map(|p| Track::new(&self.hand.object, &self.stream, (p.s0, p.s0_bar), &noise))
            .collect();
        // Every other basin: the minima found but not followed, and those the grid did not
        // refine.
        self.unfollowed_bound = g
            .solutions
            .iter()
            .skip(MAX_TRACKS)
            .map(|p| p.cost)
            .fold(self.plain.unrefined_bound, f64::min);
        self.let_go_the_worse();
        Ok(estimate_of(&g, fused, alternatives))
    }

    /// The tracks in the order of their cost, the best first, without those that fit far
    /// worse than the best: their costs bound their basins (a basin's least cost only grows
    /// with the samples). Right after a global search too, so that the next update does not
    /// solve again for minima it would let go.
    fn let_go_the_worse(&mut self) {
        self.tracks
            .sort_by(|a, b| a.answer().cost.total_cmp(&b.answer().cost));
        let Some(best) = self.tracks.first().map(Track::answer) else {
            return;
        };
        let limit = best.cost + LET_GO_MARGINS * best.tolerance;
        while self.tracks.len() > 1 && self.tracks.last().is_some_and(|t| t.answer().cost > limit) {
            if let Some(t) = self.tracks.pop() {
                self.unfollowed_bound = self.unfollowed_bound.min(t.answer().cost);
            }
        }
    }

    /// Every track one sample on; the best answer and the number of distinct grasps among the
    /// equally good ones, or `None` when a global search is needed.
    fn follow(&mut self, prev: Estimate) -> Option<(Answer, usize)> {
        let noise = self.options.localize.noise;
        let object = &self.hand.object;
        let mut kept = Vec::with_capacity(self.tracks.len());
        for (k, mut track) in std::mem::take(&mut self.tracks).into_iter().enumerate() {
            // The best minimum, while the equations are few: the whole problem solved again
            // from the track's last answer (Newton steps on sums taken afresh). The others,
            // and every minimum once the equations are many: the sums one sample on, or taken
            // afresh when their model breaks down (the answer moved far from where they were
            // taken, which happens while it is still uncertain). The other minima count only
            // through their costs, against the best one's, which a step of the model gives
            // to second order in its length. Where following fails on the best minimum, the
            // batch solver (Levenberg-Marquardt) from its last answer; another minimum is let
            // go.
            // Right after a global search the sums are the search answer's over every
            // equation: one sample on, they give the answer without a solve.
            let mut followed =
                if k == 0 && self.stream.len() <= linear::FULL_REBUILD && !track.fresh() {
                    track
                        .converge(
                            object,
                            &self.stream,
                            &noise,
                            Some(linear::pass_budget(self.stream.len())),
                        )
                        .is_some()
                } else {
                    let per_update = if k == 0 {
                        linear::EQUATIONS_PER_UPDATE
                    } else {
                        linear::EQUATIONS_PER_UPDATE_OTHERS
                    };
                    track
                        .update(object, &self.stream, &noise, per_update)
                        .is_some()
                        || (k == 0
                            && track
                                .converge(
                                    object,
                                    &self.stream,
                                    &noise,
                                    Some(linear::pass_budget(self.stream.len())),
                                )
                                .is_some())
                };
            if !followed && k == 0 {
                let near = track.answer();
                if let Ok(found) =
                    self.plain
                        .localize_near(&self.hand, &self.samples, (near.s0, near.s0_bar))
                {
                    let solved = Answer::of(&found, self.stream.len(), &near);
                    track = Track::solved(object, &self.stream, solved, &noise);
                    followed = true;
                }
            }
            match (followed, k) {
                (true, _) => kept.push(track),
                // The best minimum lost: search again. Another one lost is let go: the next
                // search finds it again if it matters.
                (false, 0) => return None,
                (false, _) => {
                    self.unfollowed_bound = self.unfollowed_bound.min(track.answer().cost);
                }
            }
        }
        self.tracks = kept;
        self.let_go_the_worse();
        if self.tracks.is_empty() {
            return None;
        }
        let answers: Vec<Answer> = self.tracks.iter().map(Track::answer).collect();
        let best = *answers.first()?;
        let n_eq = self.stream.len() as f64;
        let per_eq = best.cost / n_eq;
        let prev_per_eq = prev.cost / (n_eq - 1.0).max(1.0);
        // The noise level enters the jump test only when it is known: without a noise model
        // the residual variance is estimated from this very cost, which would hide any jump.
        let noise_level = if noise.is_zero() {
            0.0
        } else {
            best.tolerance / crate::localization::INDISTINGUISHABLE_VARIANCES
        };
        let jumped = per_eq > COST_JUMP * (prev_per_eq + noise_level) + 1e-14;
        // An answer whose solve spent its budget before it settled is not the minimum yet:
        // not precise, whatever its 1-sigma.
        let settled = self.tracks.first().is_some_and(Track::settled);
        let precise = settled
            && best
                .std
                .is_some_and(|(a, b)| a.max(b) < self.options.tolerance);
        self.since_global += 1;
        if !precise {
            self.certified = false;
        }
        let certify = precise && !self.certified;
        // Another basin may now fit as well as the best: the bound no longer excludes it.
        // The bound is a band bound of the grid, often too loose to exclude anything: the
        // search then waits until the samples have doubled.
        let unexcluded = best.cost + best.tolerance >= self.unfollowed_bound
            && self.samples.len() >= RECHECK_GROWTH * self.searched_at;
        if jumped || certify || unexcluded || self.recheck_due() {
            // The search that certifies a precise answer counts even where its own 1-sigma
            // is a little above the tolerance; the verdict takes the 1-sigma of each update.
            self.certifying = certify;
            return None;
        }
        let equally_good: Vec<(f64, f64)> = answers
            .iter()
            .take_while(|a| a.cost <= best.cost + best.tolerance)
            .map(|a| (a.s0, a.s0_bar))
            .collect();
        let l = self.hand.object.perimeter();
        let alternatives = self.classes(&equally_good, best.std.unwrap_or((0.0, 0.0)), l);
        self.unique = alternatives == 1;
        Some((best, alternatives))
    }

    /// The fused update: Levenberg-Marquardt from the previous answer, or the global search.
    fn update_fused(&mut self, global: &mut bool) -> Result<Estimate, LocalizationError> {
        let previous = self.last.filter(|e| e.fused);
        let n_eq = (self.samples.len() - 1) as f64;
        let mut found = None;
        if let Some(prev) = previous {
            let (warm, fused) = self.run(Some((prev.s0, prev.s0_bar)))?;
            let per_eq = warm.cost / n_eq;
            let prev_per_eq = prev.cost / (n_eq - 1.0).max(1.0);
            let noise_level = if self.options.localize.noise.is_zero() {
                0.0
            } else {
                warm.residual_variance
            };
            let jumped = per_eq > COST_JUMP * (prev_per_eq + noise_level) + 1e-14;
            let precise = warm
                .std
                .is_some_and(|(a, b)| a.max(b) < self.options.tolerance);
            self.since_global += 1;
            let need_global =
                !self.unique || jumped || (precise && !self.certified) || self.recheck_due();
            if !precise {
                self.certified = false;
            }
            if !need_global {
                found = Some((warm, fused, prev.alternatives));
            }
        }
        let (found, fused, alternatives) = match found {
            Some(f) => f,
            None => {
                *global = true;
                self.since_global = 0;
                self.searched_at = self.samples.len();
                let (g, fused) = self.run(None)?;
                let alternatives = self.distinct_grasps(&g);
                self.unique = alternatives == 1;
                self.certified = g
                    .std
                    .is_some_and(|(a, b)| a.max(b) < self.options.tolerance);
                (g, fused, alternatives)
            }
        };
        Ok(estimate_of(&found, fused, alternatives))
    }

    /// The equally good answers of a global search, counting images under the object's
    /// symmetry (both contacts moved by the same `j L / k`) once.
    fn distinct_grasps(&self, found: &Localization) -> usize {
        let placements: Vec<(f64, f64)> = found
            .equivalents()
            .iter()
            .map(|p| (p.s0, p.s0_bar))
            .collect();
        self.classes(&placements, std_of(found), found.perimeter)
    }

    /// The number of distinct grasps among `placements` with 1-sigma `std`: placements within
    /// three sigma of each other, or of each other's symmetric image, count once.
    fn classes(&self, placements: &[(f64, f64)], std: (f64, f64), l: f64) -> usize {
        let k = self.symmetry.max(1);
        let step = l / k as f64;
        let tol = 1e-6 * l;
        let mut classes: Vec<(f64, f64)> = Vec::new();
        for &(s0, s0_bar) in placements {
            let same = classes.iter().any(|&(a, b)| {
                (0..k).any(|j| {
                    let shift = j as f64 * step;
                    periodic_distance(s0, a + shift, l) <= tol.max(3.0 * std.0)
                        && periodic_distance(s0_bar, b + shift, l) <= tol.max(3.0 * std.1)
                })
            });
            if !same {
                classes.push((s0, s0_bar));
            }
        }
        classes.len().max(1)
    }
}

/// The estimate that a localization gives.
fn estimate_of(found: &Localization, fused: bool, alternatives: usize) -> Estimate {
    Estimate {
        s0: found.s0,
        s0_bar: found.s0_bar,
        std: found.std,
        cost: found.cost,
        perimeter: found.perimeter,
        alternatives,
        fused,
    }
}

fn std_of(found: &Localization) -> (f64, f64) {
    found.std.unwrap_or((0.0, 0.0))
}

/// The largest finger rotation a streamed sample may report, radians: hours of turning at
/// hundreds of radians a second.
const MAX_ROTATION: f64 = 1e9;

/// A streamed sample's rotations and offset within what a hand can report: rotations below
/// [`MAX_ROTATION`], the offset below [`MAX_READING_TURNS`] times the hand's perimeters.
///
/// [`MAX_READING_TURNS`]: crate::MAX_READING_TURNS
fn check_hand_scale(hand: &Hand, index: usize, s: &Sample) -> Result<(), LocalizationError> {
    let size = crate::MAX_READING_TURNS
        * (hand.object.perimeter() + hand.finger.perimeter() + hand.finger_bar.perimeter());
    let mut fields = vec![
        ("theta", "rotation", s.theta, MAX_ROTATION),
        ("theta_bar", "rotation", s.theta_bar, MAX_ROTATION),
    ];
    if let Some((x, y)) = s.offset {
        fields.push(("offset.x", "offset", x, size));
        fields.push(("offset.y", "offset", y, size));
    }
    for (field, what, value, limit) in fields {
        if value.abs() > limit {
            return Err(LocalizationError::BeyondHand {
                index,
                field,
                what,
                value,
                limit,
            });
        }
    }
    Ok(())
}

fn check_sample(
    index: usize,
    s: &Sample,
    previous: Option<&Sample>,
) -> Result<(), LocalizationError> {
    let mut fields = vec![
        ("t", s.t),
        ("u", s.u),
        ("u_bar", s.u_bar),
        ("theta", s.theta),
        ("theta_bar", s.theta_bar),
    ];
    if let Some((x, y)) = s.offset {
        fields.push(("offset.x", x));
        fields.push(("offset.y", y));
    }
    for (field, value) in fields {
        if !value.is_finite() {
            return Err(LocalizationError::NonFinite {
                index,
                field,
                value,
            });
        }
    }
    if let Some(p) = previous {
        // Both times are finite (checked above).
        if s.t <= p.t {
            return Err(LocalizationError::TimeNotIncreasing {
                index,
                previous: p.t,
                time: s.t,
            });
        }
    }
    Ok(())
}

/// The largest `k <= 12` with `k_beta(s + L/k) = k_beta(s)` at 256 points (to `1e-7` of the
/// largest curvature, or `1e-4` of the curvature's spread when that is less); 1 when there is
/// none.
#[must_use]
pub fn symmetry_order(object: &Shape) -> usize {
    let l = object.perimeter();
    let (lo, hi) = object.curvature_range();
    // Relative to the curvature's own variation as well as its size, so that a nearly round
    // ellipse (a spread of 1e-8 of its curvature) is told from a shape with twelve lobes, and
    // no absolute term makes a large object look symmetric.
    let k = lo.abs().max(hi.abs());
    let tol = (1e-7 * k).min(1e-4 * (hi - lo)) + 1e-14 * k;
    let n = 256;
    let ks: Vec<f64> = (0..n)
        .map(|i| object.curvature(l * i as f64 / n as f64))
        .collect();
    (2..=12)
        .rev()
        .find(|&k| {
            (0..n).all(|i| {
                let s = l * i as f64 / n as f64;
                (object.curvature(s + l / k as f64) - ks[i]).abs() <= tol
            })
        })
        .unwrap_or(1)
}

#[cfg(test)]
mod tests {
    use super::symmetry_order;
    use rollgrasp_geometry::ShapeSpec;

    /// An ellipse has order 2 however round or large it is, and a shape with three equal
    /// lobes order 3.
    #[test]
    fn symmetry_order_of_round_large_and_lobed_shapes() {
        for (a, b) in [
            (2.0, 1.2),
            (1.0 + 1e-4, 1.0),
            (1.0 + 1e-8, 1.0),
            (1.0 + 1e-11, 1.0),
            (2e12, 1.2e12),
            (2e-12, 1.2e-12),
        ] {
            let e = ShapeSpec::Ellipse { a, b }.build().expect("ellipse");
            assert_eq!(symmetry_order(&e), 2, "Ellipse({a}, {b})");
        }
        let lobed: Vec<(f64, f64)> = (0..30)
            .map(|i| {
                let t = std::f64::consts::TAU * i as f64 / 30.0;
                let r = 1.0 + 0.1 * (3.0 * t).cos();
                (r * t.cos(), r * t.sin())
            })
            .collect();
        let s = ShapeSpec::ClosedSpline { points: lobed }
            .build()
            .expect("spline");
        assert_eq!(symmetry_order(&s), 3);
    }
}
