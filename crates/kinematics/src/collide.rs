//! Collision measures: a finger against the object away from its contact, and finger against
//! finger.
//!
//! Both are measured in the object's frame. The object's boundary is represented by an inscribed
//! polygon whose vertices lie on the exact curve; a finger's solid is exact (closed form for a
//! disk, [`ShapeQuery::signed_distance`] otherwise). Vertices are grouped in runs with a bounding
//! circle, so a check skips every run that cannot beat the clearance found so far: for a disk
//! finger a check costs a few dozen distance evaluations, not one per vertex.
//!
//! The contact's own neighbourhood (its basin) touches the finger by construction and is left
//! out, but a dip next to the contact must not hide in it: where the object bends towards a
//! convex finger more tightly than the finger's smallest curvature, the finger can pass into
//! it right beside the contact (a disk rolling into a tightening dent does, before its contact
//! condition fails). The basin points that no comparison argument protects are watched: their
//! distances enter the clearance, which then shrinks continuously as such a dip forms, instead
//! of jumping when the basin splits, so the checks between which the motion is budgeted
//! cannot step over it.

use nalgebra::{Isometry2, Point2, Vector2};
use rollgrasp_geometry::{Curve, CurvePoint, GeometryError, Shape, ShapeQuery, polygonize, wrap};

/// Vertices per bounding circle.
const GROUP: usize = 16;

#[derive(Debug, Clone)]
struct Group {
    center: Point2<f64>,
    radius: f64,
}

/// One finger's solid, as the checks need it.
#[derive(Debug, Clone)]
pub(crate) struct FingerSolid {
    /// `Some(r)` for a disk centred on its frame origin (closed-form distances).
    pub disk: Option<f64>,
    /// Exact queries for any other shape (and for a disk facing a non-disk finger).
    pub query: Option<ShapeQuery>,
    /// The largest distance of the boundary from the frame origin.
    pub circumradius: f64,
    /// The smallest curvature of a convex finger (`None` for a non-convex one): the finger
    /// then lies inside the disk of radius `1 / kappa` tangent to it at any boundary point
    /// (Blaschke's rolling theorem), and on its side of its tangent line there.
    pub convex_curvature: Option<f64>,
}

impl FingerSolid {
    fn new(shape: &Shape, tolerance: f64, need_query: bool) -> Result<FingerSolid, GeometryError> {
        let disk = match shape {
            Shape::Disk(d) => Some(d.radius()),
            _ => None,
        };
        let query = if disk.is_none() || need_query {
            Some(ShapeQuery::new(shape, tolerance)?)
        } else {
            None
        };
        let circumradius = match (&disk, &query) {
            (Some(r), _) => *r,
            (None, Some(q)) => {
                q.polygon()
                    .vertices
                    .iter()
                    .map(|v| v.coords.norm())
                    .fold(0.0, f64::max)
                    + q.polygon().tolerance
            }
            (None, None) => 0.0,
        };
        let convex_curvature = match disk {
            Some(r) => Some(1.0 / r),
            None => Some(shape.curvature_range().0).filter(|k| *k > 0.0),
        };
        Ok(FingerSolid {
            disk,
            query,
            circumradius,
            convex_curvature,
        })
    }

    /// Signed distance of `q` (finger frame) to the finger's boundary, negative inside; exact
    /// when it is below `cap`, otherwise possibly only a lower bound above `cap`.
    #[inline]
    fn signed_distance(&self, q: &Point2<f64>, cap: f64) -> f64 {
        let rho = q.coords.norm();
        if let Some(r) = self.disk {
            return rho - r;
        }
        let lower = rho - self.circumradius;
        if lower > cap {
            return lower;
        }
        match &self.query {
            Some(query) => query.signed_distance(q),
            None => lower,
        }
    }
}

/// Everything the collision checks need, built once per hand.
#[derive(Debug, Clone)]
pub(crate) struct Collider {
    vertices: Vec<Point2<f64>>,
    positions: Vec<f64>,
    groups: Vec<Group>,
    perimeter: f64,
    /// The object's unit tangent at each vertex.
    tangents: Vec<Vector2<f64>>,
    /// The object's smallest curvature around each vertex (at it and half-way to each
    /// neighbour).
    kmin: Vec<f64>,
    pub fingers: [FingerSolid; 2],
}

impl Collider {
    /// `tolerance` bounds the discretization error of the measures (absolute length).
    pub fn new(
        object: &Shape,
        fingers: [&Shape; 2],
        tolerance: f64,
    ) -> Result<Collider, GeometryError> {
        let kobj = {
            let (lo, hi) = object.curvature_range();
            lo.abs().max(hi.abs())
        };
        let kf = fingers
            .iter()
            .map(|f| {
                let (lo, hi) = f.curvature_range();
                lo.abs().max(hi.abs())
            })
            .fold(0.0, f64::max);
        // Vertex spacing must also resolve the fingers' curvature: a chord between two vertices
        // outside a finger can come closer to it than either vertex by spacing^2 k_f / 8.
        let tol = 0.25 * tolerance * (kobj / kf.max(kobj)).min(1.0);
        let polygon = polygonize(object, tol)?;
        let both_disks = fingers.iter().all(|f| matches!(f, Shape::Disk(_)));
        let f0 = FingerSolid::new(fingers[0], 0.25 * tolerance, !both_disks)?;
        let f1 = FingerSolid::new(fingers[1], 0.25 * tolerance, !both_disks)?;
        let groups = polygon
            .vertices
            .chunks(GROUP)
            .map(|chunk| {
                let n = chunk.len() as f64;
                let c = chunk
                    .iter()
                    .fold(nalgebra::Vector2::zeros(), |acc, p| acc + p.coords)
                    / n;
                let center = Point2::from(c);
                let radius = chunk
                    .iter()
                    .map(|p| (p - center).norm())
                    .fold(0.0, f64::max);
                Group { center, radius }
            })
            .collect();
        let l = object.perimeter();
        let n = polygon.positions.len();
        let mut tangents = Vec::with_capacity(n);
        let mut at_vertex = Vec::with_capacity(n);
        let mut half_way = Vec::with_capacity(n);
        for (j, &p) in polygon.positions.iter().enumerate() {
            let next = if j + 1 < n {
                polygon.positions[j + 1]
            } else {
                polygon.positions[0] + l
            };
            let e = object.eval(p);
            tangents.push(e.tangent);
            at_vertex.push(e.curvature);
            half_way.push(object.curvature(0.5 * (p + next)));
        }
        let kmin = (0..n)
            .map(|j| at_vertex[j].min(half_way[j]).min(half_way[(j + n - 1) % n]))
            .collect();
        Ok(Collider {
            vertices: polygon.vertices,
            positions: polygon.positions,
            groups,
            perimeter: l,
            tangents,
            kmin,
            fingers: [f0, f1],
        })
    }

    /// The largest distance between two points of finger `i`: how far a point of it can be
    /// from its contact.
    pub fn reach(&self, i: usize) -> f64 {
        2.0 * self.fingers[i].circumradius
    }

    /// The clearance between finger `i` (posed by `pose` in the object frame) and the object's
    /// boundary away from the contact at object position `s`: the smallest signed distance of
    /// an object boundary point outside the contact's basin to the finger's solid (negative:
    /// penetration depth).
    ///
    /// The basin is the run of boundary points around the contact along which the distance
    /// to the finger keeps growing: the contact's own neighbourhood, which touches the finger
    /// by construction. A second approach of the boundary to the finger, however close to the
    /// contact, starts where that growth stops. Basin points are still watched (their
    /// distances count) unless the finger is convex and either the arc from the contact to
    /// them bends towards the finger less than the finger's smallest curvature and turns by
    /// less than a right angle (then the arc stays outside the finger's enclosing disk), or
    /// they lie beyond the contact's tangent line; `contact` is the object's point at `s`.
    pub fn object_clearance(
        &self,
        i: usize,
        pose: &Isometry2<f64>,
        contact: &CurvePoint,
        s: f64,
    ) -> f64 {
        let finger = &self.fingers[i];
        let guard = Guard {
            kappa: finger.convex_curvature,
            point: contact.point,
            tangent: contact.tangent,
            normal: contact.normal(),
        };
        // The smallest distance of a watched basin point.
        let mut near = f64::INFINITY;
        let n = self.vertices.len();
        let cap = self.reach(i);
        let sd = |j: usize| {
            let q = pose.inverse_transform_point(&self.vertices[j % n]);
            finger.signed_distance(&q, cap)
        };
        let sw = wrap(s, self.perimeter);
        let j1 = self.positions.partition_point(|&p| p <= sw) % n;
        let j0 = (j1 + n - 1) % n;
        // Walk forward from j1 and backward from j0 while the distance grows.
        let mut fwd = 0; // vertices after j1 in the basin
        let mut prev = sd(j1);
        let mut safe = true;
        if self.watched(&guard, j1, &mut safe) {
            near = near.min(prev);
        }
        while fwd + 2 < n {
            let v = sd(j1 + fwd + 1);
            if v < prev || prev > cap {
                break;
            }
            prev = v;
            fwd += 1;
            if self.watched(&guard, (j1 + fwd) % n, &mut safe) {
                near = near.min(v);
            }
        }
        let mut bwd = 0;
        let mut prev = sd(j0);
        let mut safe = true;
        if self.watched(&guard, j0, &mut safe) {
            near = near.min(prev);
        }
        while bwd + fwd + 2 < n {
            let v = sd(j0 + n - bwd - 1);
            if v < prev || prev > cap {
                break;
            }
            prev = v;
            bwd += 1;
            if self.watched(&guard, (j0 + n - bwd) % n, &mut safe) {
                near = near.min(v);
            }
        }
        let basin = fwd + bwd + 2;
        if basin >= n {
            return near;
        }
        // Non-basin vertices: from j1 + fwd + 1 forward, count n - basin.
        let start = (j1 + fwd + 1) % n;
        let count = n - basin;
        let in_range = |j: usize| (j + n - start) % n < count;
        let center_of_finger = Point2::from(pose.translation.vector);
        // The vertices just outside the basin are usually the nearest: they seed the bound that
        // lets whole runs be skipped.
        let mut best = sd(start).min(sd(start + count - 1)).min(near);
        for (g, group) in self.groups.iter().enumerate() {
            let lo = g * GROUP;
            let hi = (lo + GROUP).min(n);
            let bound =
                (group.center - center_of_finger).norm() - group.radius - finger.circumradius;
            if bound >= best {
                continue;
            }
            for j in lo..hi {
                if in_range(j) {
                    best = best.min(sd(j));
                }
            }
        }
        best
    }

    /// Whether basin vertex `j`, met walking away from the contact, is watched; `safe` says
    /// whether the arc walked so far is protected by the comparison with the finger's
    /// enclosing disk, and is cleared for good at the first vertex that breaks it.
    ///
    /// Comparison: seen from the contact's tangent line, an object arc that turns by less than
    /// a right angle is a graph `y(x)` whose slope grows by `d(sin theta)/dx = k`; while
    /// `k > -kappa` it stays below the disk of curvature `kappa` tangent at the contact, which
    /// holds the finger.
    #[inline]
    fn watched(&self, g: &Guard, j: usize, safe: &mut bool) -> bool {
        let Some(kappa) = g.kappa else {
            return false;
        };
        if *safe && (self.kmin[j] <= -kappa || self.tangents[j].dot(&g.tangent) <= 0.0) {
            *safe = false;
        }
        // A convex finger lies on its side of the common tangent line.
        !*safe && (self.vertices[j] - g.point).dot(&g.normal) <= 0.0
    }

    /// The gap between the two fingers (posed in the object frame): negative for disks that
    /// overlap, 0 for other shapes that overlap.
    pub fn finger_gap(&self, pose0: &Isometry2<f64>, pose1: &Isometry2<f64>) -> f64 {
        let [f0, f1] = &self.fingers;
        match (f0.disk, f1.disk, &f0.query, &f1.query) {
            (Some(r0), Some(r1), _, _) => {
                (pose0.translation.vector - pose1.translation.vector).norm() - r0 - r1
            }
            (_, _, Some(q0), Some(q1)) => q0.distance(pose0, q1, pose1),
            // Unreachable by construction (queries exist unless both are disks); a lower bound.
            _ => {
                (pose0.translation.vector - pose1.translation.vector).norm()
                    - f0.circumradius
                    - f1.circumradius
            }
        }
    }
}

/// What decides which basin points of one contact are watched (see `Collider::watched`).
struct Guard {
    kappa: Option<f64>,
    point: Point2<f64>,
    tangent: Vector2<f64>,
    /// The object's inward normal at the contact, pointing away from the finger.
    normal: Vector2<f64>,
}
