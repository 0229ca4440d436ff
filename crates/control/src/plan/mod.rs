//! Choosing the grasp: which antipodal pair, which finger goes to which end, and which way each
//! contact travels.
//!
//! # Candidates
//!
//! Every antipodal pair `(p, p_bar)` of the object gives two assignments (finger 1 to `p` or
//! to `p_bar`), and each contact may travel either way round the boundary to its end: the
//! displacement `Delta = target - current` wrapped into `(0, L)` or into `(-L, 0)`. That is
//! eight candidates per pair.
//!
//! # Feasibility
//!
//! Both contacts are planned to move at constant speeds and to arrive together, so at the
//! fraction `f` of the way the contacts are `b + f Delta`, `b_bar + f Delta_bar` and, rolling
//! without slipping, the finger positions `u - f Delta`, `u_bar - f Delta_bar`. A candidate is
//! kept only if
//!
//! * the contact condition `k_alpha(u) + k_beta(s) > margin` holds at every sample along each
//!   path (`samples` per perimeter, at least 16 per path);
//! * at every one of `collision_samples` fractions `f` in `(0, 1]` the two fingers, posed
//!   relative to the object, are at least `min_gap` apart, and neither finger's boundary
//!   reaches into the object away from its contact (points within 5 % of the finger's perimeter
//!   of the contact are left out: there the depth is zero by construction);
//! * the chord of the pair stays inside the object (on a non-convex object it may leave it, and
//!   then squeezing the two contacts together does not hold the object).
//!
//! # Preference
//!
//! Under a limit `omega_max` on each finger's angular speed relative to the object: a contact
//! moving at the constant speed `|Delta| / tau` needs `|omega - omega_object| = K |Delta| / tau`
//! (CONTRACT section 2, `K` the relative curvature), so the soonest arrival is
//! `tau = max over both fingers of |Delta| max_path(K) / omega_max` (at least `min_tau`). The
//! feasible candidate with the smallest `tau` wins; the plan keeps every candidate with its
//! `tau` and why it was rejected, and says in words why the winner was chosen.

use crate::contact::{ContactEstimate, finger_pose, relative_curvature};
use crate::error::{ControlError, positive};
use nalgebra::Isometry2;
use rollgrasp_geometry::Hand;
use rollgrasp_geometry::{AntipodalPair, Curve, Shape, ShapeQuery, wrap};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Options of the grasp planner (all optional in a scene, with these defaults).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlanOptions {
    /// Largest angular speed of a finger relative to the object, `|omega - omega_object|`,
    /// rad/s (default 2).
    pub omega_max: f64,
    /// Contact-condition samples per object perimeter along each path (default 400; at least
    /// 16 per path).
    pub samples: usize,
    /// Fractions of the way at which collisions are checked (default 32).
    pub collision_samples: usize,
    /// Smallest allowed gap between the two fingers, in length units (default 0.02).
    pub min_gap: f64,
    /// The relative curvature must stay above this along each path, 1/length (default 0.1):
    /// near zero the contact speeds up without bound and the contact is about to be lost.
    pub curvature_margin: f64,
    /// Shortest allowed `tau`, seconds (default 0.1), for targets already (nearly) reached.
    pub min_tau: f64,
}

impl Default for PlanOptions {
    fn default() -> PlanOptions {
        PlanOptions {
            omega_max: 2.0,
            samples: 400,
            collision_samples: 32,
            min_gap: 0.02,
            curvature_margin: 0.1,
            min_tau: 0.1,
        }
    }
}

impl PlanOptions {
    /// Checks every option's range.
    pub fn validate(&self) -> Result<(), ControlError> {
        positive("plan.omega_max", self.omega_max)?;
        positive("plan.min_tau", self.min_tau)?;
        if !(self.min_gap.is_finite() && self.min_gap >= 0.0) {
            return Err(ControlError::InvalidOption {
                field: "plan.min_gap",
                value: self.min_gap,
                reason: "must be finite and not negative",
            });
        }
        if !self.curvature_margin.is_finite() {
            return Err(ControlError::InvalidOption {
                field: "plan.curvature_margin",
                value: self.curvature_margin,
                reason: "must be finite",
            });
        }
        if self.samples < 1 || self.collision_samples < 1 {
            return Err(ControlError::InvalidOption {
                field: "plan.samples / plan.collision_samples",
                value: self.samples.min(self.collision_samples) as f64,
                reason: "must be at least 1",
            });
        }
        Ok(())
    }
}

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
    pub rejection: Option<String>,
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
#[derive(Debug, Clone)]
pub struct GraspPlanner {
    hand: Hand,
    object_q: ShapeQuery,
    finger_q: ShapeQuery,
    finger_bar_q: ShapeQuery,
    pairs: Vec<PairTarget>,
    /// Per pair: why its chord is unusable, if it is.
    chord_problem: Vec<Option<String>>,
    /// Per finger: the largest distance of its boundary from its frame origin.
    reach: [f64; 2],
    options: PlanOptions,
}

/// Polygon tolerance of the shape queries, relative to each shape's perimeter: well below any
/// gap that matters; distances and depths are refined on the exact curves anyway, so the
/// polygon only seeds them (and sets how finely a finger's boundary is sampled for depth).
const QUERY_TOLERANCE: f64 = 1e-3;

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
        let query = |shape: &Shape| ShapeQuery::new(shape, QUERY_TOLERANCE * shape.perimeter());
        let object_q = query(&hand.object)?;
        let finger_q = query(&hand.finger)?;
        let finger_bar_q = query(&hand.finger_bar)?;
        let reach = [&finger_q, &finger_bar_q].map(|q| {
            let tol = QUERY_TOLERANCE * q.shape().perimeter();
            let far = q
                .polygon()
                .vertices
                .iter()
                .map(|v| v.coords.norm())
                .fold(0.0, f64::max);
            far + tol
        });
        let chord_problem = pairs
            .iter()
            .map(|p| chord_problem(&hand.object, &object_q, p))
            .collect();
        Ok(GraspPlanner {
            hand: hand.clone(),
            object_q,
            finger_q,
            finger_bar_q,
            pairs,
            chord_problem,
            reach,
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
    /// Errors: a non-finite estimate, or no feasible candidate (the message counts the
    /// rejection reasons).
    pub fn plan(&self, contacts: &ContactEstimate) -> Result<GraspPlan, ControlError> {
        contacts.validate(0.0)?;
        let l = self.hand.object.perimeter();
        let mut candidates = Vec::with_capacity(self.pairs.len() * 8);
        for (i, pair) in self.pairs.iter().enumerate() {
            for (a, a_bar) in [(pair.s, pair.s_bar), (pair.s_bar, pair.s)] {
                let fwd = wrap(a - contacts.s, l);
                let fwd_bar = wrap(a_bar - contacts.s_bar, l);
                for d in [fwd, fwd - l] {
                    for d_bar in [fwd_bar, fwd_bar - l] {
                        candidates.push(self.examine(i, (a, a_bar), (d, d_bar), contacts));
                    }
                }
            }
        }
        candidates.sort_by(|x, y| x.tau.total_cmp(&y.tau));
        let Some(best) = candidates.iter().find(|c| c.feasible).cloned() else {
            return Err(ControlError::NoFeasibleGrasp {
                candidates: candidates.len(),
                summary: summarize(&candidates),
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
        let rejected = summarize(&candidates);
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

    fn examine(
        &self,
        pair_index: usize,
        target: (f64, f64),
        delta: (f64, f64),
        c: &ContactEstimate,
    ) -> Candidate {
        let o = &self.options;
        let object = &self.hand.object;
        let l = object.perimeter();
        let (k1min, k1max) = path_curvature(object, &self.hand.finger, c.u, c.s, delta.0, o, l);
        let (k2min, k2max) = path_curvature(
            object,
            &self.hand.finger_bar,
            c.u_bar,
            c.s_bar,
            delta.1,
            o,
            l,
        );
        let tau = ((delta.0.abs() * k1max.max(0.0)).max(delta.1.abs() * k2max.max(0.0))
            / o.omega_max)
            .max(o.min_tau);
        let mut cand = Candidate {
            pair_index,
            target,
            delta,
            tau,
            min_relative_curvature: (k1min, k2min),
            feasible: false,
            rejection: None,
        };
        let reject = |mut cand: Candidate, why: String| {
            cand.rejection = Some(why);
            cand
        };
        if let Some(why) = &self.chord_problem[pair_index] {
            return reject(cand, why.clone());
        }
        for (finger, k) in [(1, k1min), (2, k2min)] {
            if k.is_nan() || k <= o.curvature_margin {
                return reject(
                    cand,
                    format!(
                        "contact condition: finger {finger}'s relative curvature falls to {k:.3} \
                         (margin {}) along its path",
                        o.curvature_margin
                    ),
                );
            }
        }
        if let Some(why) = self.collision(c, delta) {
            return reject(cand, why);
        }
        cand.feasible = true;
        cand
    }

    /// The first collision along the straight-in-arc-length motion, if any.
    fn collision(&self, c: &ContactEstimate, delta: (f64, f64)) -> Option<String> {
        let object = &self.hand.object;
        let l = object.perimeter();
        let n = self.options.collision_samples;
        let id = Isometry2::identity();
        let tol = 1e-9 * l;
        let [r1, r2] = self.reach;
        for i in 1..=n {
            let f = i as f64 / n as f64;
            let (s1, u1) = (c.s + f * delta.0, c.u - f * delta.0);
            let (s2, u2) = (c.s_bar + f * delta.1, c.u_bar - f * delta.1);
            let p1 = finger_pose(object, &self.hand.finger, u1, s1);
            let p2 = finger_pose(object, &self.hand.finger_bar, u2, s2);
            // Each finger lies within `reach` of its origin: far apart origins need no query.
            let apart = (p1.translation.vector - p2.translation.vector).norm() - r1 - r2;
            if apart <= self.options.min_gap {
                let gap = self.finger_q.distance(&p1, &self.finger_bar_q, &p2);
                if gap.is_nan() || gap < self.options.min_gap {
                    return Some(format!(
                        "the fingers come within {gap:.4} of each other (minimum {}) {:.0} % of the way",
                        self.options.min_gap,
                        100.0 * f
                    ));
                }
            }
            for (finger, q, pose, u, s, reach) in [
                (1, &self.finger_q, &p1, u1, s1, r1),
                (2, &self.finger_bar_q, &p2, u2, s2, r2),
            ] {
                if !self.may_penetrate(q, pose, s, reach) {
                    continue;
                }
                let lf = q.shape().perimeter();
                let depth = self
                    .object_q
                    .penetration(&id, q, pose, Some((wrap(u, lf), 0.05 * lf)));
                if depth.is_nan() || depth > tol {
                    return Some(format!(
                        "finger {finger} passes through the object (depth {depth:.3e}) {:.0} % of the way",
                        100.0 * f
                    ));
                }
            }
        }
        None
    }

    /// Whether a finger touching the object at `s` could reach into it elsewhere. A convex
    /// finger lies on its side of the common tangent at the contact, so it can reach into the
    /// object only where the object crosses that line within the finger's reach; a convex
    /// object never does. (Tested at the object polygon's vertices: a crossing between two of
    /// them is shallower than the polygon's tolerance.) Non-convex fingers are always checked.
    fn may_penetrate(&self, q: &ShapeQuery, pose: &Isometry2<f64>, s: f64, reach: f64) -> bool {
        if !q.shape().is_convex() {
            return true;
        }
        if self.hand.object.is_convex() {
            return false;
        }
        let c = self.hand.object.eval(s);
        let inward = c.normal();
        let origin = nalgebra::Point2::from(pose.translation.vector);
        let eps = 1e-12 * self.hand.object.perimeter();
        self.object_q
            .polygon()
            .vertices
            .iter()
            .any(|v| (v - c.point).dot(&inward) < -eps && (v - origin).norm() <= reach)
    }
}

/// Smallest and largest relative curvature along a path of displacement `delta` from `(u, s)`.
fn path_curvature(
    object: &Shape,
    finger: &Shape,
    u: f64,
    s: f64,
    delta: f64,
    o: &PlanOptions,
    l: f64,
) -> (f64, f64) {
    let n = ((o.samples as f64 * delta.abs() / l).ceil() as usize).max(16);
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for j in 0..=n {
        let x = delta * j as f64 / n as f64;
        let k = relative_curvature(object, finger, u - x, s + x);
        lo = lo.min(k);
        hi = hi.max(k);
    }
    (lo, hi)
}

/// Why the chord of `pair` cannot carry a grasp, if it cannot: it must run through the
/// object's interior (it can leave a non-convex object).
fn chord_problem(object: &Shape, q: &ShapeQuery, pair: &PairTarget) -> Option<String> {
    let a = object.point(pair.s);
    let b = object.point(pair.s_bar);
    let n = 64;
    for i in 1..n {
        let f = i as f64 / n as f64;
        let p = a + (b - a) * f;
        let sd = q.signed_distance(&p);
        if sd.is_nan() || sd >= 0.0 {
            return Some(format!(
                "the chord leaves the object ({:.0} % along it, {sd:.3e} outside)",
                100.0 * f
            ));
        }
    }
    None
}

/// Counts the rejection reasons by kind ("3 contact condition, 2 collision").
fn summarize(candidates: &[Candidate]) -> String {
    let mut counts: BTreeMap<&str, usize> = BTreeMap::new();
    for c in candidates {
        if let Some(r) = &c.rejection {
            let kind = if r.starts_with("contact") {
                "contact condition fails"
            } else if r.starts_with("the chord") {
                "chord leaves the object"
            } else if r.starts_with("the fingers") {
                "fingers too close"
            } else {
                "finger passes through the object"
            };
            *counts.entry(kind).or_default() += 1;
        }
    }
    counts
        .iter()
        .map(|(k, n)| format!("{n} {k}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Plans a grasp in one call: [`GraspPlanner::new`] then [`GraspPlanner::plan`].
pub fn plan_grasp(
    hand: &Hand,
    contacts: &ContactEstimate,
    options: &PlanOptions,
) -> Result<GraspPlan, ControlError> {
    GraspPlanner::new(hand, options.clone())?.plan(contacts)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::{disk_hand, figure6, shape};
    use rollgrasp_geometry::{ShapeSpec, periodic_distance};

    fn ellipse_hand() -> Hand {
        disk_hand(shape(ShapeSpec::Ellipse { a: 2.0, b: 1.0 }))
    }

    /// The planner on [`ellipse_hand`] with the ellipse's four axis pairs, and its plan from
    /// contacts `s`, `s_bar` (the finger positions do not matter on disks).
    fn ellipse_plan(s: f64, s_bar: f64) -> (Hand, GraspPlan) {
        let hand = ellipse_hand();
        let l = hand.object.perimeter();
        let planner = GraspPlanner::with_pairs(&hand, ellipse_pairs(l), PlanOptions::default())
            .unwrap_or_else(|e| panic!("{e}"));
        let c = ContactEstimate {
            u: 0.0,
            u_bar: 0.0,
            s,
            s_bar,
        };
        let plan = planner.plan(&c).unwrap_or_else(|e| panic!("{e}"));
        (hand, plan)
    }

    fn ellipse_pairs(l: f64) -> Vec<PairTarget> {
        vec![
            PairTarget {
                s: 0.0,
                s_bar: 0.5 * l,
                width: 4.0,
            },
            PairTarget {
                s: 0.25 * l,
                s_bar: 0.75 * l,
                width: 2.0,
            },
        ]
    }

    #[test]
    fn nearest_pair_is_chosen_with_the_time_the_speed_limit_allows() {
        let l = ellipse_hand().object.perimeter();
        let (_, plan) = ellipse_plan(0.3, 0.5 * l + 0.2);
        assert!(periodic_distance(plan.target.0, 0.0, l) < 1e-12, "{plan:?}");
        assert!(periodic_distance(plan.target.1, 0.5 * l, l) < 1e-12);
        assert!((plan.delta.0 + 0.3).abs() < 1e-12 && (plan.delta.1 + 0.2).abs() < 1e-12);
        // The largest relative curvature on finger 1's path is at the major axis' end, where
        // the ellipse's curvature is a / b^2 = 2 and the disk's 1 / 0.4.
        let expected = 0.3 * (2.0 + 2.5) / 2.0;
        assert!((plan.tau - expected).abs() < 1e-9, "tau {}", plan.tau);
        assert_eq!(plan.candidates.len(), 16);
        assert!(plan.candidates.windows(2).all(|w| w[0].tau <= w[1].tau));
        assert!(plan.reason.contains("soonest"), "{}", plan.reason);
        let g = plan.goal();
        assert!((g.0 - 0.0).abs() < 1e-12 && (g.1 - 0.5 * l).abs() < 1e-12);
    }

    #[test]
    fn paths_that_make_the_fingers_cross_are_rejected() {
        let (hand, plan) = ellipse_plan(0.3, 1.2);
        let l = hand.object.perimeter();
        let crossing = plan
            .candidates
            .iter()
            .find(|k| {
                periodic_distance(k.target.0, 0.25 * l, l) < 1e-9
                    && k.delta.0 > 0.0
                    && k.delta.1 < 0.0
            })
            .unwrap_or_else(|| panic!("candidate missing"));
        assert!(!crossing.feasible);
        let why = crossing.rejection.as_deref().unwrap_or("");
        assert!(why.starts_with("the fingers"), "{why}");
        // The chosen plan keeps the fingers apart: finger 1 ahead of finger 2 never swaps.
        let chosen = plan
            .candidates
            .iter()
            .find(|k| k.feasible)
            .unwrap_or_else(|| panic!("no feasible"));
        assert_eq!(chosen.tau, plan.tau);
    }

    #[test]
    fn a_pair_whose_chord_leaves_a_non_convex_object_is_never_chosen() {
        // A bean: the dent at (0, 0.4) sits below the chord between the two top bumps.
        let pts = vec![
            (2.0, 0.0),
            (1.5, 1.0),
            (0.0, 0.4),
            (-1.5, 1.0),
            (-2.0, 0.0),
            (-1.5, -1.0),
            (0.0, -1.1),
            (1.5, -1.0),
        ];
        let object = shape(ShapeSpec::ClosedSpline { points: pts });
        let d = shape(ShapeSpec::Disk { radius: 0.3 });
        let hand = Hand {
            object,
            finger: d.clone(),
            finger_bar: d,
        };
        let q = ShapeQuery::new(&hand.object, 1e-4).unwrap_or_else(|e| panic!("{e}"));
        let (a, _) = q.closest_position(&nalgebra::Point2::new(1.5, 1.0));
        let (b, _) = q.closest_position(&nalgebra::Point2::new(-1.5, 1.0));
        let mut pairs: Vec<PairTarget> = rollgrasp_geometry::antipodal_pairs(&hand.object)
            .unwrap_or_else(|e| panic!("{e}"))
            .into_iter()
            .map(PairTarget::from)
            .collect();
        let bridge = pairs.len();
        pairs.push(PairTarget {
            s: a.min(b),
            s_bar: a.max(b),
            width: 3.0,
        });
        let planner = GraspPlanner::with_pairs(&hand, pairs, PlanOptions::default())
            .unwrap_or_else(|e| panic!("{e}"));
        assert!(planner.chord_problem[bridge].is_some());
        // Start right at the bridging pair: it would cost nothing, yet must lose.
        let c = ContactEstimate {
            u: 0.0,
            u_bar: 0.0,
            s: a,
            s_bar: b,
        };
        match planner.plan(&c) {
            Ok(plan) => {
                assert_ne!(plan.pair_index, bridge);
                for k in plan.candidates.iter().filter(|k| k.pair_index == bridge) {
                    let why = k.rejection.as_deref().unwrap_or("");
                    assert!(why.starts_with("the chord leaves"), "{why}");
                }
            }
            Err(ControlError::NoFeasibleGrasp { summary, .. }) => {
                assert!(summary.contains("chord leaves the object"), "{summary}");
            }
            Err(e) => panic!("{e}"),
        }
    }

    #[test]
    fn disk_objects_have_no_finite_target_list() {
        let hand = disk_hand(shape(ShapeSpec::Disk { radius: 1.0 }));
        let c = ContactEstimate {
            u: 0.0,
            u_bar: 0.0,
            s: 0.0,
            s_bar: 3.0,
        };
        let err = plan_grasp(&hand, &c, &PlanOptions::default());
        assert!(matches!(err, Err(ControlError::Geometry(_))), "{err:?}");
    }

    #[test]
    fn figure6_rejects_chords_that_leave_the_object_and_plans_a_holding_grasp() {
        let hand = figure6();
        let planner =
            GraspPlanner::new(&hand, PlanOptions::default()).unwrap_or_else(|e| panic!("{e}"));
        let q = ShapeQuery::new(&hand.object, 1e-4).unwrap_or_else(|e| panic!("{e}"));
        let mut leaving = 0;
        for (i, p) in planner.pairs().iter().enumerate() {
            let a = hand.object.point(p.s);
            let b = hand.object.point(p.s_bar);
            let outside =
                (1..50).any(|j| q.signed_distance(&(a + (b - a) * (j as f64 / 50.0))) > 0.0);
            assert_eq!(planner.chord_problem[i].is_some(), outside, "pair {p:?}");
            leaving += usize::from(outside);
        }
        eprintln!(
            "figure 6: {} pairs, {leaving} with chords leaving",
            planner.pairs().len()
        );
        let c = ContactEstimate {
            u: 0.0,
            u_bar: 0.0,
            s: 2.44,
            s_bar: 6.41,
        };
        let plan = planner.plan(&c).unwrap_or_else(|e| panic!("{e}"));
        eprintln!("{}", plan.reason);
        assert!(planner.chord_problem[plan.pair_index].is_none());
        let check = crate::check_grasp(
            &hand.object,
            plan.target.0,
            plan.target.1,
            &crate::GraspCheckOptions::default(),
        )
        .unwrap_or_else(|e| panic!("{e}"));
        assert!(
            check.holds && check.normal_angle_error < 1e-6,
            "{}",
            check.reason
        );
    }
}
