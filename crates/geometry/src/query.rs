//! Shape queries on parry2d: polygon approximation, point queries refined on the exact curve,
//! distance, intersection and penetration between posed shapes.
//!
//! # Method
//!
//! [`polygonize`] inscribes a counter-clockwise polygon in the curve, with vertices at known
//! arc-length positions. A chord of length `h` over an arc of curvature at most `k` deviates
//! from it by the sagitta `k h^2 / 8`; an edge is split in two (by arc length) until both that
//! estimate, with the largest curvature sampled on the arc, and the measured distance of the
//! arc's quarter points from the chord are within the tolerance. The polygon of a convex curve
//! is convex (its vertices lie on the curve in order).
//!
//! [`ShapeQuery`] keeps the polygon as a closed parry [`Polyline`] (its BVH gives the nearest
//! edge in `O(log n)`), and also as a parry [`ConvexPolygon`] when the curve is convex. Point
//! queries start from the nearest edge, read off the arc-length position there, and then take
//! Newton steps on the exact curve for the foot point `T(s) . (p(s) - q) = 0`, so their result
//! is the exact curve's to rounding, not the polygon's. Pairwise distances start from parry's
//! closest points between the polygons and are then refined by Newton steps on the pair of
//! exact curves.

use crate::curve::{Curve, periodic_distance, wrap};
use crate::error::GeometryError;
use crate::shape::Shape;
use nalgebra::{Isometry2, Point2};
use parry2d_f64::query::{
    ClosestPoints, DefaultQueryDispatcher, PointQueryWithLocation, QueryDispatcher,
};
use parry2d_f64::shape::{ConvexPolygon, Polyline, SegmentPointLocation, Shape as ParryShape};

/// A polygon inscribed in a curve: vertices on the curve at increasing arc-length positions,
/// counter-clockwise, each edge within `tolerance` of the arc it replaces.
#[derive(Debug, Clone, PartialEq)]
pub struct Polygon {
    /// The vertices, counter-clockwise; the last connects back to the first.
    pub vertices: Vec<Point2<f64>>,
    /// The arc-length position of each vertex, increasing, in `[0, L)`.
    pub positions: Vec<f64>,
    /// The largest allowed distance between an edge and its arc.
    pub tolerance: f64,
}

/// How many of a polygon's tolerances a vertex's depth in the polygon may be short of the
/// deepest and still be refined in [`ShapeQuery::penetration`]: a polygon's depth differs from
/// the exact curve's by at most about one tolerance (its edges are checked at their quarter
/// points), so two would do; four leave room.
const ROUGH_DEPTH_MARGIN: f64 = 4.0;

/// Fewest vertices of any polygon, so that even a coarse tolerance gives a sensible shape.
const MIN_VERTICES: usize = 16;
/// Most vertices of any polygon: guards against a tolerance far too fine for the curve.
const MAX_VERTICES: usize = 1 << 20;

/// Inscribes a polygon in `curve` whose edges deviate from the curve by at most `tolerance`.
///
/// Errors: a tolerance that is not finite and positive, or so small relative to the curve that
/// more than about a million vertices would be needed.
pub fn polygonize<C: Curve + ?Sized>(curve: &C, tolerance: f64) -> Result<Polygon, GeometryError> {
    if !(tolerance.is_finite() && tolerance > 0.0) {
        return Err(GeometryError::NonPositive {
            what: "polygon tolerance",
            value: tolerance,
        });
    }
    let l = curve.perimeter();
    let (kmin, kmax) = curve.curvature_range();
    let curvature_bound = kmin.abs().max(kmax.abs());
    // Rough count from the sagitta with the worst curvature, to refuse absurd requests early.
    let estimate = l * (curvature_bound / (8.0 * tolerance)).sqrt();
    if estimate > MAX_VERTICES as f64 {
        return Err(GeometryError::ToleranceTooSmall {
            tolerance,
            vertices: estimate,
        });
    }
    let mut positions = Vec::new();
    for i in 0..MIN_VERTICES {
        let a = l * i as f64 / MIN_VERTICES as f64;
        let b = l * (i + 1) as f64 / MIN_VERTICES as f64;
        split_arc(curve, a, b, tolerance, &mut positions, 0);
        if positions.len() > MAX_VERTICES {
            return Err(GeometryError::ToleranceTooSmall {
                tolerance,
                vertices: positions.len() as f64,
            });
        }
    }
    let vertices = positions.iter().map(|&s| curve.point(s)).collect();
    Ok(Polygon {
        vertices,
        positions,
        tolerance,
    })
}

/// Pushes the start of `[a, b]` and of every sub-arc it has to be split into.
fn split_arc<C: Curve + ?Sized>(
    curve: &C,
    a: f64,
    b: f64,
    tol: f64,
    out: &mut Vec<f64>,
    depth: usize,
) {
    let start = curve.eval(a);
    let end = curve.point(b);
    let chord = end - start.point;
    let h = chord.norm();
    let mut kmax = start.curvature.abs();
    let mut measured: f64 = 0.0;
    for f in [0.25, 0.5, 0.75] {
        let c = curve.eval(a + f * (b - a));
        kmax = kmax.max(c.curvature.abs());
        let off = c.point - start.point;
        let dev = if h > 0.0 {
            crate::curve::cross(chord, off).abs() / h
        } else {
            off.norm()
        };
        measured = measured.max(dev);
    }
    kmax = kmax.max(curve.curvature(b).abs());
    // The arc is longer than the chord, so bound the sagitta with the arc length.
    let arc = b - a;
    let sagitta = 1.1 * kmax * arc * arc / 8.0;
    if (sagitta > tol || measured > tol) && depth < 40 {
        let m = 0.5 * (a + b);
        split_arc(curve, a, m, tol, out, depth + 1);
        split_arc(curve, m, b, tol, out, depth + 1);
    } else {
        out.push(a);
    }
}

/// A curve prepared for repeated queries: the exact [`Shape`] plus its polygon in parry form.
#[derive(Debug, Clone)]
pub struct ShapeQuery {
    shape: Shape,
    polygon: Polygon,
    polyline: Polyline,
    convex: Option<ConvexPolygon>,
    perimeter: f64,
}

impl ShapeQuery {
    /// Builds the polygon of `shape` within `tolerance` and its parry shapes.
    ///
    /// If the inscribed polygon of a non-convex curve crosses itself (two parts of the curve
    /// closer than about the tolerance), the tolerance is tightened until it does not.
    pub fn new(shape: &Shape, tolerance: f64) -> Result<ShapeQuery, GeometryError> {
        let mut tol = tolerance;
        let mut polygon = polygonize(shape, tol)?;
        let convex_curve = shape.is_convex();
        if !convex_curve {
            let mut tries = 0;
            while !polygon_is_simple(&polygon.vertices) {
                tries += 1;
                if tries > 12 {
                    return Err(GeometryError::ToleranceTooSmall {
                        tolerance,
                        vertices: polygon.vertices.len() as f64,
                    });
                }
                tol *= 0.25;
                polygon = polygonize(shape, tol)?;
            }
            polygon.tolerance = tolerance;
        }
        let n = polygon.vertices.len() as u32;
        let indices: Vec<[u32; 2]> = (0..n).map(|i| [i, (i + 1) % n]).collect();
        let polyline = Polyline::new(polygon.vertices.clone(), Some(indices));
        let convex = if convex_curve {
            ConvexPolygon::from_convex_polyline_unmodified(polygon.vertices.clone())
        } else {
            None
        };
        Ok(ShapeQuery {
            perimeter: shape.perimeter(),
            shape: shape.clone(),
            polygon,
            polyline,
            convex,
        })
    }

    /// The exact shape.
    pub fn shape(&self) -> &Shape {
        &self.shape
    }

    /// The inscribed polygon.
    pub fn polygon(&self) -> &Polygon {
        &self.polygon
    }

    fn parry(&self) -> &dyn ParryShape {
        match &self.convex {
            Some(c) => c,
            None => &self.polyline,
        }
    }

    /// The signed distance of `p` (body frame) to this query's polygon, not refined on the
    /// exact curve: negative inside. It differs from the curve's by at most about the
    /// polygon's [`tolerance`](Polygon::tolerance), and costs one projection. NaN for a
    /// non-finite point.
    pub fn polygon_signed_distance(&self, p: &Point2<f64>) -> f64 {
        if !(p.x.is_finite() && p.y.is_finite()) {
            return f64::NAN;
        }
        -self.polygon_depth(p).2
    }

    /// Arc-length position of the nearest polygon point, and the length of its edge.
    #[inline]
    fn polygon_position(&self, p: &Point2<f64>) -> (f64, f64) {
        let (_, (segment, location)) = self.polyline.project_local_point_and_get_location(p, false);
        self.position_on(segment, location)
    }

    /// The arc-length position of a projection's foot (on `segment`, at `location`), and the
    /// length of that edge.
    #[inline]
    fn position_on(&self, segment: u32, location: SegmentPointLocation) -> (f64, f64) {
        let n = self.polygon.positions.len();
        let i = segment as usize % n;
        let s0 = self.polygon.positions[i];
        let s1 = if i + 1 == n {
            self.perimeter
        } else {
            self.polygon.positions[i + 1]
        };
        let fraction = match location {
            SegmentPointLocation::OnVertex(0) => 0.0,
            SegmentPointLocation::OnVertex(_) => 1.0,
            SegmentPointLocation::OnEdge(w) => w[1],
        };
        (s0 + fraction * (s1 - s0), s1 - s0)
    }

    /// The polygon's position of the point closest to `p` (body frame), the length of its edge
    /// (as [`polygon_position`](Self::polygon_position) gives them), and `p`'s depth in the
    /// polygon: minus its signed distance, positive inside. One projection does all three.
    fn polygon_depth(&self, p: &Point2<f64>) -> (f64, f64, f64) {
        let (projection, (segment, location)) = self
            .polyline
            .project_local_point_assuming_solid_interior_ccw(*p);
        let (s, h) = self.position_on(segment, location);
        let distance = (projection.point - p).norm();
        let depth = if projection.is_inside {
            distance
        } else {
            -distance
        };
        (s, h, depth)
    }

    /// Newton on the foot-point condition `T(s) . (p(s) - q) = 0`, from `s`, with steps limited
    /// to `h` and kept only while the distance does not grow. Returns the position, the signed
    /// distance (negative inside) and the distance.
    #[inline]
    fn refine(&self, q: &Point2<f64>, mut s: f64, h: f64) -> (f64, f64) {
        let mut c = self.shape.eval(s);
        let mut d = c.point - q;
        let mut dist2 = d.norm_squared();
        for _ in 0..8 {
            let f = c.tangent.dot(&d);
            let slope = 1.0 + c.curvature * c.normal().dot(&d);
            // Beyond the center of curvature the distance has a maximum here, not a minimum:
            // walk downhill instead of taking the Newton step.
            let mut step = if slope > 1e-9 {
                -f / slope
            } else {
                -f.signum() * h
            };
            step = step.clamp(-h, h);
            if step.abs() <= 1e-15 * self.perimeter {
                break;
            }
            let mut accepted = false;
            for _ in 0..3 {
                let next = self.shape.eval(s + step);
                let next_d = next.point - q;
                let next_dist2 = next_d.norm_squared();
                // Near the foot the distance is flat to rounding; allow that much slack.
                if next_dist2 <= dist2 * (1.0 + 1e-14) {
                    s += step;
                    c = next;
                    d = next_d;
                    dist2 = next_dist2;
                    accepted = true;
                    break;
                }
                step *= 0.5;
            }
            if !accepted || step.abs() <= 1e-12 * self.perimeter {
                break;
            }
        }
        let dist = dist2.sqrt();
        let inside = c.normal().dot(&d) < 0.0;
        (wrap(s, self.perimeter), if inside { -dist } else { dist })
    }

    /// Signed distance from `p` (in the curve's body frame) to the exact boundary: negative
    /// inside, positive outside. NaN for a non-finite point.
    ///
    /// Cost: one BVH projection onto the polygon and a few Newton steps on the curve.
    pub fn signed_distance(&self, p: &Point2<f64>) -> f64 {
        if !(p.x.is_finite() && p.y.is_finite()) {
            return f64::NAN;
        }
        let (s0, h) = self.polygon_position(p);
        self.refine(p, s0, h).1
    }

    /// The arc-length position in `[0, L)` of the boundary point closest to `p` (body frame),
    /// and the distance to it. NaN for a non-finite point.
    pub fn closest_position(&self, p: &Point2<f64>) -> (f64, f64) {
        if !(p.x.is_finite() && p.y.is_finite()) {
            return (f64::NAN, f64::NAN);
        }
        let (s0, h) = self.polygon_position(p);
        let (s, signed_distance) = self.refine(p, s0, h);
        (s, signed_distance.abs())
    }

    /// True when the polygon of `self` contains the point (body frame).
    fn polygon_contains(&self, p: &Point2<f64>) -> bool {
        self.polyline
            .project_local_point_assuming_solid_interior_ccw(*p)
            .0
            .is_inside
    }

    /// Distance between `self` at `pose` and `other` at `other_pose`, 0 when they overlap.
    ///
    /// parry's closest points between the polygons seed Newton steps on the two exact curves;
    /// the result is the exact curves' distance at that local minimum (the polygons' distance
    /// if the refinement cannot improve it, which overestimates by at most the two tolerances).
    /// NaN for a non-finite pose.
    pub fn distance(
        &self,
        pose: &Isometry2<f64>,
        other: &ShapeQuery,
        other_pose: &Isometry2<f64>,
    ) -> f64 {
        let relative = pose.inv_mul(other_pose);
        if !(relative.translation.vector.x.is_finite()
            && relative.translation.vector.y.is_finite()
            && relative.rotation.re.is_finite()
            && relative.rotation.im.is_finite())
        {
            return f64::NAN;
        }
        // Whole containment is an overlap that boundary-only shapes do not see.
        let other_vertex = relative * other.polygon.vertices[0];
        let self_vertex = relative.inverse() * self.polygon.vertices[0];
        if self.polygon_contains(&other_vertex) || other.polygon_contains(&self_vertex) {
            return 0.0;
        }
        let closest =
            DefaultQueryDispatcher.closest_points(&relative, self.parry(), other.parry(), f64::MAX);
        match closest {
            Ok(ClosestPoints::WithinMargin(witness, witness_other)) => {
                let polygon_distance = (relative * witness_other - witness).norm();
                refine_pair(self, other, &relative, &witness_other, polygon_distance)
            }
            Ok(_) => 0.0,
            // Every pair of our shapes is supported; keep a correct, if slower, answer anyway.
            Err(_) => self.min_vertex_distance(&relative, other),
        }
    }

    fn min_vertex_distance(&self, relative: &Isometry2<f64>, other: &ShapeQuery) -> f64 {
        let mut best = f64::INFINITY;
        for v in &other.polygon.vertices {
            let signed_distance = self.signed_distance(&(relative * v));
            if signed_distance <= 0.0 {
                return 0.0;
            }
            best = best.min(signed_distance);
        }
        best
    }

    /// True when `self` at `pose` and `other` at `other_pose` overlap or touch.
    pub fn intersects(
        &self,
        pose: &Isometry2<f64>,
        other: &ShapeQuery,
        other_pose: &Isometry2<f64>,
    ) -> bool {
        self.distance(pose, other, other_pose) <= 0.0
    }

    /// How deep the boundary of `other` reaches into the solid `self`: the largest
    /// `-signed_distance` over `other`'s boundary, so a value `>= 0` is a penetration depth and a
    /// negative value is minus the clearance of `other`'s boundary from `self`.
    ///
    /// `exclude = Some((center, half_width))` ignores the points of `other` within arc length
    /// `half_width` of position `center` on `other` (a rolling contact, where the depth is 0 by
    /// construction and not of interest). The maximum is taken over `other`'s polygon vertices
    /// and then refined on the exact curve around the deepest one. Returns `-inf` when the
    /// window excludes everything, NaN for a non-finite pose.
    pub fn penetration(
        &self,
        pose: &Isometry2<f64>,
        other: &ShapeQuery,
        other_pose: &Isometry2<f64>,
        exclude: Option<(f64, f64)>,
    ) -> f64 {
        let relative = pose.inv_mul(other_pose);
        let other_perimeter = other.perimeter;
        let excluded = |t: f64| match exclude {
            Some((c, w)) => periodic_distance(t, c, other_perimeter) < w,
            None => false,
        };
        // The depths below this polygon's first: each differs from the exact curve's by at
        // most about the polygon's tolerance, so only the vertices within a few tolerances of
        // the deepest can be the deepest on the exact curve, and only they are refined.
        let mut rough: Vec<(usize, Point2<f64>, f64, f64, f64)> =
            Vec::with_capacity(other.polygon.vertices.len());
        let mut deepest_rough = f64::NEG_INFINITY;
        let margin = ROUGH_DEPTH_MARGIN * self.polygon.tolerance;
        // Around `other` from the end of the excluded window, where the deepest points
        // usually are. The polygon's depth changes by at most the distance moved, so a vertex
        // that close to the last one projected cannot come within the margin of the deepest,
        // and needs no projection.
        let vertices = &other.polygon.vertices;
        let positions = &other.polygon.positions;
        let n_other = vertices.len();
        let first = match exclude {
            Some((c, w)) => positions.partition_point(|&t| t < (c + w).rem_euclid(other_perimeter)),
            None => 0,
        };
        let mut last: Option<(Point2<f64>, f64)> = None;
        for i in (first..n_other).chain(0..first) {
            if excluded(positions[i]) {
                continue;
            }
            let q = relative * vertices[i];
            if !(q.x.is_finite() && q.y.is_finite()) {
                return f64::NAN;
            }
            if let Some((p, depth)) = last
                && depth + (q - p).norm() < deepest_rough - margin
            {
                continue;
            }
            let (s0, h, depth) = self.polygon_depth(&q);
            deepest_rough = deepest_rough.max(depth);
            last = Some((q, depth));
            rough.push((i, q, s0, h, depth));
        }
        let mut best = f64::NEG_INFINITY;
        let mut best_i = usize::MAX;
        for &(i, q, s0, h, depth) in &rough {
            if depth < deepest_rough - margin {
                continue;
            }
            let h = -self.refine(&q, s0, h).1;
            if h.is_nan() {
                return f64::NAN;
            }
            if h > best {
                best = h;
                best_i = i;
            }
        }
        if best_i == usize::MAX {
            return best;
        }
        // Refine on the exact curves between the neighbouring vertices.
        let n = other.polygon.positions.len();
        let t_mid = other.polygon.positions[best_i];
        let t_lo = if best_i == 0 {
            other.polygon.positions[n - 1] - other_perimeter
        } else {
            other.polygon.positions[best_i - 1]
        };
        let t_hi = if best_i + 1 == n {
            other_perimeter + other.polygon.positions[0]
        } else {
            other.polygon.positions[best_i + 1]
        };
        let refined = self.deepest_between(&relative, other, t_lo, t_mid, t_hi, &excluded);
        best.max(refined)
    }

    /// `h(t) = -signed_distance(q(t))` for the point at position `t` of `other` (posed by
    /// `relative` in this frame), and its derivative `h'(t) = N(s*) . T_other(t)` (envelope
    /// theorem: the gradient of the signed distance is minus the normal at the foot point `s*`).
    #[inline]
    fn depth_and_slope(&self, relative: &Isometry2<f64>, other: &ShapeQuery, t: f64) -> (f64, f64) {
        let c = other.shape.eval(t);
        let q = relative * c.point;
        let (s0, h) = self.polygon_position(&q);
        let (s, signed_distance) = self.refine(&q, s0, h);
        let tangent = relative.rotation * c.tangent;
        (-signed_distance, self.shape.normal(s).dot(&tangent))
    }

    /// The largest `h(t)` on `[t_lo, t_hi]` near `t_mid` (see [`Self::depth_and_slope`]), by
    /// Illinois regula falsi on `h'` when the ends bracket a maximum (superlinear where `h` is
    /// smooth, still converging where it has a kink, e.g. over a medial-axis point); otherwise
    /// `h(t_mid)`. Points for which `excluded` holds are not counted.
    fn deepest_between(
        &self,
        relative: &Isometry2<f64>,
        other: &ShapeQuery,
        t_lo: f64,
        t_mid: f64,
        t_hi: f64,
        excluded: &dyn Fn(f64) -> bool,
    ) -> f64 {
        let other_perimeter = other.perimeter;
        let (mut a, mut b) = (t_lo, t_hi);
        let (ha, mut ga) = self.depth_and_slope(relative, other, a);
        let (hb, mut gb) = self.depth_and_slope(relative, other, b);
        let mut best = f64::NEG_INFINITY;
        for (t, h) in [(a, ha), (b, hb)] {
            if !excluded(t) && h > best {
                best = h;
            }
        }
        if ga > 0.0 && gb < 0.0 {
            let mut side = 0i8;
            for _ in 0..60 {
                let mut t = b - gb * (b - a) / (gb - ga);
                if !(t > a && t < b) {
                    t = 0.5 * (a + b);
                }
                let (h, g) = self.depth_and_slope(relative, other, t);
                if !excluded(t) && h > best {
                    best = h;
                }
                if g > 0.0 {
                    a = t;
                    ga = g;
                    if side == 1 {
                        gb *= 0.5;
                    }
                    side = 1;
                } else {
                    b = t;
                    gb = g;
                    if side == -1 {
                        ga *= 0.5;
                    }
                    side = -1;
                }
                if (b - a).abs() < 1e-12 * other_perimeter {
                    break;
                }
            }
        } else if !excluded(t_mid) {
            best = best.max(self.depth_and_slope(relative, other, t_mid).0);
        }
        best
    }
}

/// Distance between A and B (B posed by `relative` in A's frame) from B's point `witness` of
/// parry's closest polygon points, `polygon_distance` apart: the smallest signed distance from A
/// of B's boundary near `witness`, found by maximizing `-signed_distance` along B on a bracket
/// around it. Zero
/// when that point lies inside A (the curves overlap).
fn refine_pair(
    a: &ShapeQuery,
    b: &ShapeQuery,
    relative: &Isometry2<f64>,
    witness: &Point2<f64>,
    polygon_distance: f64,
) -> f64 {
    let (t0, h) = b.polygon_position(witness);
    let never = |_: f64| false;
    let mut width = 2.0 * h;
    for _ in 0..4 {
        let (_, ga) = a.depth_and_slope(relative, b, t0 - width);
        let (_, gb) = a.depth_and_slope(relative, b, t0 + width);
        if ga > 0.0 && gb < 0.0 {
            let depth = a.deepest_between(relative, b, t0 - width, t0, t0 + width, &never);
            return (-depth).max(0.0);
        }
        width *= 2.0;
        if width > 0.25 * b.perimeter {
            break;
        }
    }
    // No bracket (e.g. A's side of the gap is concave and B's flat): use the witness itself.
    let depth = a.depth_and_slope(relative, b, t0).0;
    (-depth).max(0.0).min(polygon_distance)
}

/// True when no two non-adjacent edges of the closed polygon cross.
fn polygon_is_simple(v: &[Point2<f64>]) -> bool {
    let n = v.len();
    for i in 0..n {
        let a0 = v[i];
        let a1 = v[(i + 1) % n];
        for j in (i + 2)..n {
            if i == 0 && j == n - 1 {
                continue;
            }
            let b0 = v[j];
            let b1 = v[(j + 1) % n];
            if a0.x.max(a1.x) < b0.x.min(b1.x)
                || b0.x.max(b1.x) < a0.x.min(a1.x)
                || a0.y.max(a1.y) < b0.y.min(b1.y)
                || b0.y.max(b1.y) < a0.y.min(a1.y)
            {
                continue;
            }
            let r = a1 - a0;
            let s = b1 - b0;
            let den = crate::curve::cross(r, s);
            if den == 0.0 {
                continue;
            }
            let q = b0 - a0;
            let t = crate::curve::cross(q, s) / den;
            let u = crate::curve::cross(q, r) / den;
            if (0.0..=1.0).contains(&t) && (0.0..=1.0).contains(&u) {
                return false;
            }
        }
    }
    true
}
