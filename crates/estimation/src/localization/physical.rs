//! Whether an answer is physically possible: a placement whose fingers overlap each other, or
//! reach into the object away from their contacts, at some sample cannot be where the hand was,
//! however well it fits the readings.
//!
//! Equation (12) sees only curvatures along the contact paths, so on an object with symmetric
//! parts each finger's contact is often ambiguous on its own: on an ellipse, `(s0, s0_bar)`,
//! `(s0 + L/2, s0_bar)`, `(s0, s0_bar + L/2)` and `(s0 + L/2, s0_bar + L/2)` fit equally well,
//! and in two of the four both fingers sit on the same side of the object, through each other.
//! [`Localizer::localize`](crate::Localizer::localize) discards such answers from the equally
//! good ones and says how many.

use super::problem::unwrap_readings;
use super::{Placement, Sample};
use rollgrasp_geometry::{
    Curve, GeometryError, Hand, Shape, ShapeQuery, contact_pose, periodic_distance,
};
use std::sync::OnceLock;

/// Polygon tolerance of the queries, relative to each shape's perimeter (distances and depths
/// are refined on the exact curves).
const QUERY_TOLERANCE: f64 = 1e-3;
/// The part of a finger's perimeter on either side of its contact left out of the depth check
/// (the depth is zero there by construction).
const CONTACT_WINDOW: f64 = 0.05;
/// A depth or an overlap smaller than this fraction of the object's perimeter is rounding, not
/// a collision.
const DEPTH_TOLERANCE: f64 = 1e-4;
/// The samples checked, at most: the first, the last and evenly spread ones between.
const CHECKED_SAMPLES: usize = 16;
/// Polygon tolerance of the object's query for the quick test of a convex finger, relative to
/// [`DEPTH_TOLERANCE`]: fine enough that a free disk passes with room to spare.
const QUICK_TOLERANCE: f64 = 0.25;

/// Whether `placement` is physically possible for `hand` and `samples`: at the first, the
/// last and up to 14 samples between, the fingers posed at their contacts are apart and
/// neither reaches into the object away from its contact (beyond 1e-4 of the perimeter).
///
/// ```
/// use rollgrasp_estimation::{Placement, Sample, physically_possible};
/// use rollgrasp_geometry::{Curve, Hand, ShapeSpec};
///
/// let hand = Hand {
///     object: ShapeSpec::Ellipse { a: 2.0, b: 1.2 }.build()?,
///     finger: ShapeSpec::Disk { radius: 0.4 }.build()?,
///     finger_bar: ShapeSpec::Disk { radius: 0.4 }.build()?,
/// };
/// let at = |t: f64| Sample { t, u: 0.0, u_bar: 0.0, theta: 0.0, theta_bar: 0.0, offset: None };
/// let samples = [at(0.0), at(1.0)];
/// let l = hand.object.perimeter();
/// let opposite = Placement { s0: 0.0, s0_bar: 0.5 * l, cost: 0.0 };
/// let together = Placement { s0: 0.0, s0_bar: 0.01 * l, cost: 0.0 };
/// assert!(physically_possible(&hand, &samples, &opposite)?);
/// assert!(!physically_possible(&hand, &samples, &together)?);
/// # Ok::<(), rollgrasp_geometry::GeometryError>(())
/// ```
///
/// # Errors
/// A shape whose polygon cannot be built for the queries.
pub fn physically_possible(
    hand: &Hand,
    samples: &[Sample],
    placement: &Placement,
) -> Result<bool, GeometryError> {
    let queries = HandQueries::new(hand)?;
    Ok(Checker::new(hand, &queries, samples).possible(placement))
}

/// The queries of a hand's shapes that the check needs, built once and kept by the
/// [`Localizer`](crate::Localizer) while it localizes on the same hand.
#[derive(Debug)]
pub(super) struct HandQueries {
    /// The object's query, when a finger may reach into it.
    object: Option<ShapeQuery>,
    fingers: [ShapeQuery; 2],
    /// Each finger's largest distance from its frame origin: fingers whose origins are farther
    /// apart than the sum need no query.
    reach: [f64; 2],
    /// Whether a finger can reach into the object away from its contact at all: not when both
    /// are convex, since two convex bodies tangent at a point touch only there.
    may_penetrate: [bool; 2],
    /// For a finger whose curvature is at least `k > 0` everywhere, `1 / k`: by Blaschke's
    /// rolling theorem the finger lies inside the disk of that radius tangent to it (on its
    /// side) at any of its points, so where that disk is clear of the object, so is the
    /// finger.
    blaschke: [Option<f64>; 2],
    /// The object's query at a tolerance of [`QUICK_TOLERANCE`] times the depth tolerance,
    /// for the quick test of the disks of `blaschke`: built on first use once the queries
    /// serve a second localization (its fine polygon costs more than one check saves), and
    /// `None` inside when a shape is too fine to outline at that tolerance.
    quick: OnceLock<Option<ShapeQuery>>,
    /// Whether the quick test applies: some finger has a Blaschke radius and may reach into
    /// the object.
    quick_wanted: bool,
    /// Whether these queries serve more than one localization, so that the quick test's
    /// query is worth building.
    reused: bool,
    /// The object the queries are of (the fingers' queries hold their own shapes).
    object_shape: Shape,
}

impl HandQueries {
    pub(super) fn new(hand: &Hand) -> Result<HandQueries, GeometryError> {
        let query = |shape: &Shape| ShapeQuery::new(shape, QUERY_TOLERANCE * shape.perimeter());
        let fingers = [query(&hand.finger)?, query(&hand.finger_bar)?];
        let reach = [0, 1].map(|k| {
            let shape = [&hand.finger, &hand.finger_bar][k];
            fingers[k]
                .polygon()
                .vertices
                .iter()
                .map(|v| v.coords.norm())
                .fold(0.0, f64::max)
                + QUERY_TOLERANCE * shape.perimeter()
        });
        let convex = |shape: &Shape| shape.curvature_range().0 >= 0.0;
        let object_convex = convex(&hand.object);
        let may_penetrate = [&hand.finger, &hand.finger_bar].map(|f| !(object_convex && convex(f)));
        // Proven, not sampled: the curvature enclosure over the whole finger.
        let blaschke = [&hand.finger, &hand.finger_bar].map(|f| {
            let (lo, _) = f.curvature_enclosure(0.0, f.perimeter());
            (lo > 0.0 && lo.is_finite()).then(|| 1.0 / lo)
        });
        let quick_wanted = (0..2).any(|k| may_penetrate[k] && blaschke[k].is_some());
        Ok(HandQueries {
            object: if may_penetrate.contains(&true) {
                Some(query(&hand.object)?)
            } else {
                None
            },
            quick: OnceLock::new(),
            quick_wanted,
            reused: false,
            blaschke,
            fingers,
            reach,
            may_penetrate,
            object_shape: hand.object.clone(),
        })
    }

    /// Marks the queries as serving another localization on the same hand.
    pub(super) fn reuse(&mut self) {
        self.reused = true;
    }

    /// The quick test's query of `object`, when it is worth building.
    fn quick(&self, object: &Shape) -> Option<&ShapeQuery> {
        if !(self.quick_wanted && self.reused) {
            return None;
        }
        self.quick
            .get_or_init(|| {
                let tolerance = QUICK_TOLERANCE * DEPTH_TOLERANCE * object.perimeter();
                // A shape too fine to outline at this tolerance goes without the quick test.
                ShapeQuery::new(object, tolerance).ok()
            })
            .as_ref()
    }

    /// Whether these are the queries of `hand`'s shapes.
    pub(super) fn of(&self, hand: &Hand) -> bool {
        self.object_shape == hand.object
            && *self.fingers[0].shape() == hand.finger
            && *self.fingers[1].shape() == hand.finger_bar
    }
}

/// The check of answers on one hand and one set of samples.
pub(super) struct Checker<'a> {
    hand: &'a Hand,
    queries: &'a HandQueries,
    /// The unwrapped readings of both fingers, and the samples checked.
    u: [Vec<f64>; 2],
    checked: Vec<usize>,
}

impl<'a> Checker<'a> {
    pub(super) fn new(hand: &'a Hand, queries: &'a HandQueries, samples: &[Sample]) -> Checker<'a> {
        let n = samples.len();
        let mut checked: Vec<usize> = if n <= CHECKED_SAMPLES {
            (0..n).collect()
        } else {
            (0..CHECKED_SAMPLES)
                .map(|i| i * (n - 1) / (CHECKED_SAMPLES - 1))
                .collect()
        };
        checked.dedup();
        Checker {
            hand,
            queries,
            u: [
                unwrap_readings(samples.iter().map(|s| s.u), hand.finger.perimeter()),
                unwrap_readings(samples.iter().map(|s| s.u_bar), hand.finger_bar.perimeter()),
            ],
            checked,
        }
    }

    /// Whether `p` is possible: at every checked sample the fingers are apart and neither
    /// reaches into the object away from its contact.
    pub(super) fn possible(&self, p: &Placement) -> bool {
        let l = self.hand.object.perimeter();
        let tolerance = DEPTH_TOLERANCE * l;
        let shapes = [&self.hand.finger, &self.hand.finger_bar];
        let starts = [p.s0, p.s0_bar];
        let identity = nalgebra::Isometry2::identity();
        // Pure rolling: each contact moves on the object as far as on its finger.
        let contact = |k: usize, i: usize| {
            let u = self.u[k][i];
            (u, starts[k] - (u - self.u[k][0]))
        };
        let pose = |k: usize, i: usize| {
            let (u, s) = contact(k, i);
            contact_pose(&shapes[k].eval(u), &self.hand.object.eval(s))
        };
        // The fingers against each other first (cheap), then against the object.
        for &i in &self.checked {
            // Two fingers on one contact point are through each other, whatever a query says.
            if periodic_distance(contact(0, i).1, contact(1, i).1, l) < tolerance {
                return false;
            }
            let poses = [pose(0, i), pose(1, i)];
            let apart = (poses[0].translation.vector - poses[1].translation.vector).norm();
            let q = self.queries;
            if apart > q.reach[0] + q.reach[1] {
                continue;
            }
            if q.fingers[0].distance(&poses[0], &q.fingers[1], &poses[1]) <= 0.0 {
                return false;
            }
        }
        let Some(object) = &self.queries.object else {
            return true;
        };
        for k in (0..2).filter(|&k| self.queries.may_penetrate[k]) {
            let finger_perimeter = shapes[k].perimeter();
            for &i in &self.checked {
                let (u, s) = contact(k, i);
                if self.clear_by_disk(k, s, tolerance) {
                    continue;
                }
                let depth = object.penetration(
                    &identity,
                    &self.queries.fingers[k],
                    &pose(k, i),
                    Some((
                        u.rem_euclid(finger_perimeter),
                        CONTACT_WINDOW * finger_perimeter,
                    )),
                );
                if depth > tolerance {
                    return false;
                }
            }
        }
        true
    }

    /// The quick test of finger `k` touching the object at `s`: whether the disk of the
    /// finger's [`blaschke`](HandQueries::blaschke) radius `R` tangent to the object at `s`,
    /// outside it, reaches at most `tolerance` into the object, so that the finger inside it
    /// does too. It does when the disk's centre `c` is at least `R - tolerance` from the
    /// object (any point of the disk deeper than that would put the boundary nearer `c`): the
    /// polygon's distance, less twice its tolerance for the exact curve, must show it.
    /// `false` when it cannot tell; the full query decides then.
    fn clear_by_disk(&self, k: usize, s: f64, tolerance: f64) -> bool {
        let Some(radius) = self.queries.blaschke[k] else {
            return false;
        };
        let Some(quick) = self.queries.quick(&self.hand.object) else {
            return false;
        };
        let at = self.hand.object.eval(s);
        let centre = at.point - radius * at.normal();
        let distance = quick.polygon_signed_distance(&centre);
        distance - 2.0 * quick.polygon().tolerance >= radius - tolerance
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Isometry2;
    use rollgrasp_geometry::ShapeSpec;
    use rollgrasp_test_support::hands::{disk, figure6_object, shape};

    /// A star-shaped spline with deep dents.
    fn dented() -> Shape {
        let points = (0..16)
            .map(|i| {
                let a = std::f64::consts::TAU * f64::from(i) / 16.0;
                let r = 1.0 + 0.35 * (3.0 * a).cos();
                (r * a.cos(), r * a.sin())
            })
            .collect();
        shape(ShapeSpec::ClosedSpline { points })
    }

    #[test]
    fn a_finger_cleared_by_its_disk_reaches_no_deeper_than_the_tolerance() {
        let fingers = [
            disk(0.4),
            disk(0.9),
            shape(ShapeSpec::Ellipse { a: 0.5, b: 0.3 }),
        ];
        for object in [figure6_object(), dented()] {
            for finger in &fingers {
                let hand = Hand {
                    object: object.clone(),
                    finger: finger.clone(),
                    finger_bar: finger.clone(),
                };
                let mut queries = HandQueries::new(&hand).expect("queries");
                // Before the queries serve a second localization the quick test stays off:
                // its fine polygon costs more than one check saves.
                let fresh = Checker::new(&hand, &queries, &[]);
                assert!(!fresh.clear_by_disk(0, 0.0, DEPTH_TOLERANCE * object.perimeter()));
                queries.reuse();
                let samples = [Sample {
                    t: 0.0,
                    u: 0.0,
                    u_bar: 0.0,
                    theta: 0.0,
                    theta_bar: 0.0,
                    offset: None,
                }];
                let checker = Checker::new(&hand, &queries, &samples);
                let object_query = queries.object.as_ref().expect("a concave object");
                let finger_query =
                    ShapeQuery::new(finger, 1e-4 * finger.perimeter()).expect("query");
                let (l, lf) = (object.perimeter(), finger.perimeter());
                let tolerance = DEPTH_TOLERANCE * l;
                let mut cleared = 0;
                let n = 400;
                for j in 0..n {
                    let s = l * f64::from(j) / f64::from(n);
                    let u = lf * f64::from((7 * j) % n) / f64::from(n);
                    if !checker.clear_by_disk(0, s, tolerance) {
                        continue;
                    }
                    cleared += 1;
                    let pose = contact_pose(&finger.eval(u), &object.eval(s));
                    let depth = object_query.penetration(
                        &Isometry2::identity(),
                        &finger_query,
                        &pose,
                        None,
                    );
                    assert!(depth <= tolerance, "s = {s}, u = {u}: depth {depth}");
                }
                // The test decides most places on Figure 6 for the small disk, and not every
                // place in the dents for the large one.
                if finger.perimeter() < 3.0 && object.perimeter() > 9.0 {
                    assert!(cleared > n / 2, "cleared {cleared} of {n}");
                }
                if finger.perimeter() > 5.0 && object.perimeter() < 9.0 {
                    assert!(cleared < n, "cleared {cleared} of {n}");
                }
            }
        }
    }
}
