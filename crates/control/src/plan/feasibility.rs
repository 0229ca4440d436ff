//! The planner's feasibility checks: the chord of a pair, the contact condition along each
//! finger's path, and collisions along the way (see [`GraspPlanner`](crate::GraspPlanner)).

use super::{PairTarget, PlanOptions, Rejection};
use crate::contact::{ContactEstimate, finger_pose, relative_curvature};
use nalgebra::{Isometry2, Point2};
use rollgrasp_geometry::{Curve, Finger, GeometryError, Hand, Shape, ShapeQuery, wrap};

/// Polygon tolerance of the shape queries, relative to each shape's perimeter: well below any
/// gap that matters; distances and depths are refined on the exact curves anyway, so the
/// polygon only seeds them (and sets how finely a finger's boundary is sampled for depth).
const QUERY_TOLERANCE: f64 = 1e-3;

/// Chord points tested per pair, evenly spaced strictly between its ends.
const CHORD_SAMPLES: usize = 64;

/// Contact-condition samples along a path, at least, however short it is.
const MIN_PATH_SAMPLES: usize = 16;

/// The part of a finger's perimeter, on either side of its contact, left out of the depth
/// check: there the depth is zero by construction.
const CONTACT_WINDOW: f64 = 0.05;

/// One finger as the collision checks see it.
#[derive(Debug, Clone)]
struct FingerQuery {
    query: ShapeQuery,
    /// The largest distance of the finger's boundary from its frame origin (its polygon's
    /// farthest vertex plus the polygon tolerance).
    reach: f64,
}

impl FingerQuery {
    fn new(shape: &Shape) -> Result<FingerQuery, GeometryError> {
        let query = shape_query(shape)?;
        let tolerance = QUERY_TOLERANCE * shape.perimeter();
        let far = query
            .polygon()
            .vertices
            .iter()
            .map(|v| v.coords.norm())
            .fold(0.0, f64::max);
        Ok(FingerQuery {
            query,
            reach: far + tolerance,
        })
    }
}

fn shape_query(shape: &Shape) -> Result<ShapeQuery, GeometryError> {
    ShapeQuery::new(shape, QUERY_TOLERANCE * shape.perimeter())
}

/// The smallest and largest relative curvature `k_alpha(u) + k_beta(s)` along one finger's
/// path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct CurvatureRange {
    /// The smallest: the contact condition is that it stays above the margin.
    pub(super) min: f64,
    /// The largest: it sets the angular speed the path needs.
    pub(super) max: f64,
}

/// The shapes of one hand prepared for the checks, once per planner.
#[derive(Debug, Clone)]
pub(super) struct FeasibilityChecks {
    object: ShapeQuery,
    finger: FingerQuery,
    finger_bar: FingerQuery,
}

impl FeasibilityChecks {
    /// Builds the shape queries of the object and both fingers.
    pub(super) fn new(hand: &Hand) -> Result<FeasibilityChecks, GeometryError> {
        Ok(FeasibilityChecks {
            object: shape_query(&hand.object)?,
            finger: FingerQuery::new(&hand.finger)?,
            finger_bar: FingerQuery::new(&hand.finger_bar)?,
        })
    }

    fn finger(&self, which: Finger) -> &FingerQuery {
        match which {
            Finger::First => &self.finger,
            Finger::Second => &self.finger_bar,
        }
    }

    fn object_shape(&self) -> &Shape {
        self.object.shape()
    }

    /// Why the chord of `pair` cannot carry a grasp, if it cannot: it must run through the
    /// object's interior (it can leave a non-convex object).
    pub(super) fn chord(&self, pair: &PairTarget) -> Option<Rejection> {
        let object = self.object_shape();
        let a = object.point(pair.s);
        let b = object.point(pair.s_bar);
        for i in 1..CHORD_SAMPLES {
            let fraction = i as f64 / CHORD_SAMPLES as f64;
            let point = a + (b - a) * fraction;
            let signed_distance = self.object.signed_distance(&point);
            if signed_distance.is_nan() || signed_distance >= 0.0 {
                return Some(Rejection::ChordLeavesObject {
                    fraction,
                    outside: signed_distance,
                });
            }
        }
        None
    }

    /// The relative curvature along `which` finger's path of displacement `delta` from
    /// `contacts`, sampled `samples` times per object perimeter (at least
    /// [`MIN_PATH_SAMPLES`] times).
    pub(super) fn path_curvature(
        &self,
        which: Finger,
        contacts: &ContactEstimate,
        delta: f64,
        samples: usize,
    ) -> CurvatureRange {
        let object = self.object_shape();
        let finger = self.finger(which).query.shape();
        let (u, s) = contacts.positions(which);
        let l = object.perimeter();
        let n = ((samples as f64 * delta.abs() / l).ceil() as usize).max(MIN_PATH_SAMPLES);
        let mut range = CurvatureRange {
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
        };
        for j in 0..=n {
            let x = delta * j as f64 / n as f64;
            let k = relative_curvature(object, finger, u - x, s + x);
            range.min = range.min.min(k);
            range.max = range.max.max(k);
        }
        range
    }

    /// The first collision along the straight-in-arc-length motion by `delta` from
    /// `contacts`, if any: at each of `collision_samples` fractions of the way, the fingers'
    /// gap, then each finger's depth in the object away from its contact.
    pub(super) fn collision(
        &self,
        contacts: &ContactEstimate,
        delta: (f64, f64),
        options: &PlanOptions,
    ) -> Option<Rejection> {
        let object = self.object_shape();
        let l = object.perimeter();
        let n = options.collision_samples;
        let identity = Isometry2::identity();
        let depth_tolerance = 1e-9 * l;
        for i in 1..=n {
            let fraction = i as f64 / n as f64;
            // Each finger's positions and pose this far along the way.
            let at = |which: Finger| {
                let (u, s) = contacts.positions(which);
                let d = which.pick(delta);
                let (s, u) = (s + fraction * d, u - fraction * d);
                let shape = self.finger(which).query.shape();
                (u, s, finger_pose(object, shape, u, s))
            };
            let [first, second] = Finger::BOTH.map(at);
            let (pose, pose_bar) = (&first.2, &second.2);
            // Each finger lies within `reach` of its origin: far apart origins need no query.
            let apart = (pose.translation.vector - pose_bar.translation.vector).norm()
                - self.finger.reach
                - self.finger_bar.reach;
            if apart <= options.min_gap {
                let gap = self
                    .finger
                    .query
                    .distance(pose, &self.finger_bar.query, pose_bar);
                if gap.is_nan() || gap < options.min_gap {
                    return Some(Rejection::FingersTooClose {
                        gap,
                        min_gap: options.min_gap,
                        fraction,
                    });
                }
            }
            for (which, (u, s, pose)) in Finger::BOTH.into_iter().zip([first, second]) {
                let finger = self.finger(which);
                if !self.may_penetrate(finger, &pose, s) {
                    continue;
                }
                let finger_perimeter = finger.query.shape().perimeter();
                let depth = self.object.penetration(
                    &identity,
                    &finger.query,
                    &pose,
                    Some((wrap(u, finger_perimeter), CONTACT_WINDOW * finger_perimeter)),
                );
                if depth.is_nan() || depth > depth_tolerance {
                    return Some(Rejection::FingerPenetratesObject {
                        finger: which,
                        depth,
                        fraction,
                    });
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
    fn may_penetrate(&self, finger: &FingerQuery, pose: &Isometry2<f64>, s: f64) -> bool {
        if !finger.query.shape().is_convex() {
            return true;
        }
        let object = self.object_shape();
        if object.is_convex() {
            return false;
        }
        let contact = object.eval(s);
        let inward = contact.normal();
        let origin = Point2::from(pose.translation.vector);
        let eps = 1e-12 * object.perimeter();
        self.object
            .polygon()
            .vertices
            .iter()
            .any(|v| (v - contact.point).dot(&inward) < -eps && (v - origin).norm() <= finger.reach)
    }
}

/// Why a finger's path fails the contact condition, if it does: its smallest relative
/// curvature is NaN or not above `margin`.
pub(super) fn contact_condition(
    which: Finger,
    range: CurvatureRange,
    margin: f64,
) -> Option<Rejection> {
    (range.min.is_nan() || range.min <= margin).then_some(Rejection::ContactCondition {
        finger: which,
        relative_curvature: range.min,
        margin,
    })
}
