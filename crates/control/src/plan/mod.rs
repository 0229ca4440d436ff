//! Choosing the grasp ([`GraspPlanner`]): which antipodal pair, which finger goes to which
//! end, and which way each contact travels. The feasibility checks are in `feasibility`; why a
//! candidate fails them is a [`Rejection`].

mod feasibility;
mod options;
mod rejection;
#[cfg(test)]
mod tests;

pub use options::PlanOptions;
pub use rejection::{Rejection, RejectionCounts, RejectionKind};

use crate::contact::ContactEstimate;
use crate::error::ControlError;
use feasibility::{FeasibilityChecks, contact_condition};
use rollgrasp_geometry::{AntipodalPair, Curve, Finger, Hand, wrap};
use serde::{Deserialize, Serialize};

/// One antipodal pair of the object, as the planner uses it (the geometry layer's
/// [`AntipodalPair`], serializable for the report).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PairTarget {
    /// One end, in `[0, L)`.
    pub s: f64,
    /// The other end, in `[0, L)`.
    pub s_bar: f64,
    /// The chord length.
    pub width: f64,
}

impl From<AntipodalPair> for PairTarget {
    fn from(p: AntipodalPair) -> PairTarget {
        PairTarget {
            s: p.s,
            s_bar: p.s_bar,
            width: p.width,
        }
    }
}

/// One way of reaching one antipodal pair, examined by the planner.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Candidate {
    /// Index of the pair in the planner's pair list.
    pub pair_index: usize,
    /// The targets of finger 1 and finger 2 on the object, in `[0, L)`.
    pub target: (f64, f64),
    /// The contact displacements, target minus start, each in `(-L, L)`.
    pub delta: (f64, f64),
    /// Time needed under the angular-speed limit, seconds.
    pub tau: f64,
    /// Smallest relative curvature along each finger's path.
    pub min_relative_curvature: (f64, f64),
    /// True when every check passed.
    pub feasible: bool,
    /// Why it was rejected (`None` when feasible).
    pub rejection: Option<Rejection>,
}

/// The chosen grasp target and how to get there.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GraspPlan {
    /// The targets `(a, a_bar)` of finger 1 and finger 2 on the object, in `[0, L)`.
    pub target: (f64, f64),
    /// The (estimated) contacts `(b, b_bar)` the plan starts from, as given.
    pub start: (f64, f64),
    /// The displacements `(a - b, a_bar - b_bar)` along the chosen directions, in `(-L, L)`.
    pub delta: (f64, f64),
    /// Time to arrive under the angular-speed limit, seconds.
    pub tau: f64,
    /// The angular-speed limit the plan was made for, rad/s.
    pub omega_max: f64,
    /// Index of the chosen pair in [`GraspPlan::pairs`].
    pub pair_index: usize,
    /// The chosen pair's chord length.
    pub width: f64,
    /// Why this candidate, in words.
    pub reason: String,
    /// Every antipodal pair considered.
    pub pairs: Vec<PairTarget>,
    /// Every candidate examined, sorted by `tau`.
    pub candidates: Vec<Candidate>,
}

impl GraspPlan {
    /// The targets as unwrapped positions continuing from the start: `start + delta`.
    pub fn goal(&self) -> (f64, f64) {
        (self.start.0 + self.delta.0, self.start.1 + self.delta.1)
    }
}

/// Prepared planner: the shape queries and antipodal pairs are computed once, so that several
/// plans (e.g. from several localization answers) are cheap.
///
/// # Candidates
///
/// Every antipodal pair `(p, p_bar)` of the object gives two assignments (finger 1 to `p` or
/// to `p_bar`), and each contact may travel either way round the boundary to its end: the
/// displacement `Delta = target - current` wrapped into `(0, L)` or into `(-L, 0)`. That is
/// eight candidates per pair.
///
/// # Feasibility
///
/// Both contacts are planned to move at constant speeds and to arrive together, so at the
/// fraction `f` of the way the contacts are `b + f Delta`, `b_bar + f Delta_bar` and, rolling
/// without slipping, the finger positions `u - f Delta`, `u_bar - f Delta_bar`. A candidate is
/// kept only if, in the order checked (the first failure is its [`Rejection`]),
///
/// * the chord of the pair stays inside the object (on a non-convex object it may leave it, and
///   then squeezing the two contacts together does not hold the object; tested at 63 points);
/// * the contact condition `k_alpha(u) + k_beta(s) > margin` holds at every sample along each
///   path (`samples` per perimeter, at least 16 per path), finger 1's first, where the margin
///   is `curvature_margin` times the object's mean curvature `2 pi / L`;
/// * at every one of `collision_samples` fractions `f` in `(0, 1]` the two fingers, posed
///   relative to the object, are at least `min_gap * L` apart, and neither finger's boundary
///   reaches into the object away from its contact (points within 5 % of the finger's perimeter
///   of the contact are left out: there the depth is zero by construction).
///
/// # Preference
///
/// Under a limit `omega_max` on each finger's angular speed relative to the object: rolling
/// without slipping moves a contact at `ds/dt = (omega - omega_object) / K` (the paper's
/// equations (7) and (8), `K = k_alpha(u) + k_beta(s)` the relative curvature), so a contact
/// moving at the constant speed `|Delta| / tau` needs `|omega - omega_object| = K |Delta| / tau`
/// and the soonest arrival is `tau = max over both fingers of |Delta| max_path(K) / omega_max`
/// (at least `min_tau`). The feasible candidate with the smallest `tau` wins; the plan keeps
/// every candidate with its `tau` and why it was rejected, and says in words why the winner was
/// chosen.
#[derive(Debug, Clone)]
pub struct GraspPlanner {
    hand: Hand,
    checks: FeasibilityChecks,
    pairs: Vec<PairTarget>,
    /// Per pair: why its chord is unusable, if it is.
    chord_rejections: Vec<Option<Rejection>>,
    options: PlanOptions,
}

impl GraspPlanner {
    /// Builds the planner from the object's antipodal pairs (computed by the geometry layer).
    ///
    /// Errors: a disk object (a continuum of pairs), an object with no pair, bad options.
    pub fn new(hand: &Hand, options: PlanOptions) -> Result<GraspPlanner, ControlError> {
        let pairs = rollgrasp_geometry::antipodal_pairs(&hand.object)?
            .into_iter()
            .map(PairTarget::from)
            .collect();
        GraspPlanner::with_pairs(hand, pairs, options)
    }

    /// Builds the planner from a given list of antipodal pairs.
    pub fn with_pairs(
        hand: &Hand,
        pairs: Vec<PairTarget>,
        options: PlanOptions,
    ) -> Result<GraspPlanner, ControlError> {
        options.validate()?;
        if pairs.is_empty() {
            return Err(ControlError::NoAntipodalPairs);
        }
        let checks = FeasibilityChecks::new(hand)?;
        let chord_rejections = pairs.iter().map(|p| checks.chord(p)).collect();
        Ok(GraspPlanner {
            hand: hand.clone(),
            checks,
            pairs,
            chord_rejections,
            options,
        })
    }

    /// The antipodal pairs considered.
    pub fn pairs(&self) -> &[PairTarget] {
        &self.pairs
    }

    /// The options.
    pub fn options(&self) -> &PlanOptions {
        &self.options
    }

    /// Plans from the current contact estimate (all four positions unwrapped and consistent).
    ///
    /// Errors: a non-finite estimate, or no feasible candidate (the error counts the
    /// rejection reasons).
    pub fn plan(&self, contacts: &ContactEstimate) -> Result<GraspPlan, ControlError> {
        contacts.validate(0.0)?;
        let l = self.hand.object.perimeter();
        let mut candidates = Vec::with_capacity(self.pairs.len() * 8);
        for (i, pair) in self.pairs.iter().enumerate() {
            for (a, a_bar) in [(pair.s, pair.s_bar), (pair.s_bar, pair.s)] {
                let forward = wrap(a - contacts.s, l);
                let forward_bar = wrap(a_bar - contacts.s_bar, l);
                for d in [forward, forward - l] {
                    for d_bar in [forward_bar, forward_bar - l] {
                        candidates.push(self.examine(i, (a, a_bar), (d, d_bar), contacts));
                    }
                }
            }
        }
        candidates.sort_by(|x, y| x.tau.total_cmp(&y.tau));
        let rejected = RejectionCounts::of(&candidates);
        let Some(best) = candidates.iter().find(|c| c.feasible).cloned() else {
            return Err(ControlError::NoFeasibleGrasp {
                candidates: candidates.len(),
                rejections: rejected,
            });
        };
        let feasible = candidates.iter().filter(|c| c.feasible).count();
        let runner_up = candidates
            .iter()
            .filter(|c| c.feasible && (c.pair_index, c.target) != (best.pair_index, best.target))
            .map(|c| c.tau)
            .next();
        let pair = self.pairs[best.pair_index];
        let mut reason = format!(
            "antipodal pair {} (width {:.4}): finger 1 to s = {:.4} ({:+.4} along the boundary), \
             finger 2 to s_bar = {:.4} ({:+.4}); both contacts arrive together in tau = {:.3} s \
             with |omega - omega_object| <= {} rad/s, the soonest of {} feasible candidates out of {}",
            best.pair_index,
            pair.width,
            best.target.0,
            best.delta.0,
            best.target.1,
            best.delta.1,
            best.tau,
            self.options.omega_max,
            feasible,
            candidates.len(),
        );
        if let Some(t) = runner_up {
            reason.push_str(&format!(" (next best other target: {t:.3} s)"));
        }
        if !rejected.is_empty() {
            reason.push_str(&format!("; rejected: {rejected}"));
        }
        Ok(GraspPlan {
            target: best.target,
            start: (contacts.s, contacts.s_bar),
            delta: best.delta,
            tau: best.tau,
            omega_max: self.options.omega_max,
            pair_index: best.pair_index,
            width: pair.width,
            reason,
            pairs: self.pairs.clone(),
            candidates,
        })
    }

    /// One candidate: its time under the speed limit, and the first check it fails.
    fn examine(
        &self,
        pair_index: usize,
        target: (f64, f64),
        delta: (f64, f64),
        contacts: &ContactEstimate,
    ) -> Candidate {
        let options = &self.options;
        let [path, path_bar] = Finger::BOTH.map(|which| {
            self.checks
                .path_curvature(which, contacts, which.pick(delta), options.samples)
        });
        let tau = ((delta.0.abs() * path.max.max(0.0)).max(delta.1.abs() * path_bar.max.max(0.0))
            / options.omega_max)
            .max(options.min_tau);
        let margin = options.curvature_margin_for(self.hand.object.perimeter());
        let rejection = self.chord_rejections[pair_index]
            .or_else(|| contact_condition(Finger::First, path, margin))
            .or_else(|| contact_condition(Finger::Second, path_bar, margin))
            .or_else(|| self.checks.collision(contacts, delta, options));
        Candidate {
            pair_index,
            target,
            delta,
            tau,
            min_relative_curvature: (path.min, path_bar.min),
            feasible: rejection.is_none(),
            rejection,
        }
    }
}

/// Plans a grasp in one call: [`GraspPlanner::new`] then [`GraspPlanner::plan`].
pub fn plan_grasp(
    hand: &Hand,
    contacts: &ContactEstimate,
    options: &PlanOptions,
) -> Result<GraspPlan, ControlError> {
    GraspPlanner::new(hand, options.clone())?.plan(contacts)
}
