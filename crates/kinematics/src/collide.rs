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
//! convex finger more tightly than the finger curves there, the finger can pass into it right
//! beside the contact (a disk rolling into a tightening dent does, before its contact
//! condition fails). The basin points that no comparison argument protects are watched: their
//! distances enter the clearance, which then shrinks continuously as such a dip forms, instead
//! of jumping when the basin splits, so the checks between which the motion is budgeted
//! cannot step over it.

use crate::per_finger::PerFinger;
use nalgebra::{Isometry2, Point2, Vector2};
use rollgrasp_geometry::{
    Curve, CurvePoint, Finger, GeometryError, Hand, Shape, ShapeQuery, polygonize, wrap,
};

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
    /// Lower bounds of a convex finger's curvature over bins of its boundary (`None` for a
    /// non-convex finger, whose basin is not watched).
    pub curvature_bins: Option<CurvatureBins>,
}

/// Lower bounds of a curve's curvature over equal bins of arc length.
#[derive(Debug, Clone)]
pub(crate) struct CurvatureBins {
    width: f64,
    mins: Vec<f64>,
}

/// Bins of a non-disk finger's curvature table.
const CURVATURE_BINS: usize = 128;
/// Curvature samples per bin (ends included).
const BIN_SAMPLES: usize = 5;

impl CurvatureBins {
    fn new(shape: &Shape) -> CurvatureBins {
        let l = shape.perimeter();
        if let Shape::Disk(d) = shape {
            return CurvatureBins {
                width: l,
                mins: vec![1.0 / d.radius()],
            };
        }
        let width = l / CURVATURE_BINS as f64;
        let mins = (0..CURVATURE_BINS)
            .map(|b| {
                let k: Vec<f64> = (0..BIN_SAMPLES)
                    .map(|m| {
                        let x = width * (b as f64 + m as f64 / (BIN_SAMPLES - 1) as f64);
                        shape.curvature(x)
                    })
                    .collect();
                // Between samples the curvature can dip below them by about their spread.
                let spread = k
                    .windows(2)
                    .map(|w| (w[1] - w[0]).abs())
                    .fold(0.0, f64::max);
                k.iter().copied().fold(f64::INFINITY, f64::min) - spread
            })
            .collect();
        CurvatureBins { width, mins }
    }

    #[inline]
    fn bin(&self, b: i64) -> f64 {
        self.mins[b.rem_euclid(self.mins.len() as i64) as usize]
    }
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
        let convex = disk.is_some() || shape.curvature_range().0 > 0.0;
        Ok(FingerSolid {
            disk,
            query,
            circumradius,
            curvature_bins: convex.then(|| CurvatureBins::new(shape)),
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
    min_curvature: Vec<f64>,
    pub fingers: PerFinger<FingerSolid>,
}

/// The largest absolute curvature of a shape.
fn curvature_bound(shape: &Shape) -> f64 {
    let (lo, hi) = shape.curvature_range();
    lo.abs().max(hi.abs())
}

impl Collider {
    /// The measures for `hand`; `tolerance` bounds their discretization error (absolute
    /// length).
    pub fn new(hand: &Hand, tolerance: f64) -> Result<Collider, GeometryError> {
        let object = &hand.object;
        let object_curvature = curvature_bound(object);
        let finger_curvature = Finger::BOTH
            .iter()
            .map(|&f| curvature_bound(hand.finger_shape(f)))
            .fold(0.0, f64::max);
        // Vertex spacing must also resolve the fingers' curvature: a chord between two vertices
        // outside a finger can come closer to it than either vertex by spacing^2 k_f / 8.
        let polygon_tolerance =
            0.25 * tolerance * (object_curvature / finger_curvature.max(object_curvature)).min(1.0);
        let polygon = polygonize(object, polygon_tolerance)?;
        let both_disks = Finger::BOTH
            .iter()
            .all(|&f| matches!(hand.finger_shape(f), Shape::Disk(_)));
        let solid =
            |f: Finger| FingerSolid::new(hand.finger_shape(f), 0.25 * tolerance, !both_disks);
        let first = solid(Finger::First)?;
        let second = solid(Finger::Second)?;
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
        let min_curvature = (0..n)
            .map(|j| at_vertex[j].min(half_way[j]).min(half_way[(j + n - 1) % n]))
            .collect();
        Ok(Collider {
            vertices: polygon.vertices,
            positions: polygon.positions,
            groups,
            perimeter: l,
            tangents,
            min_curvature,
            fingers: PerFinger { first, second },
        })
    }

    /// The largest distance between two points of `finger`: how far a point of it can be
    /// from its contact.
    pub fn reach(&self, finger: Finger) -> f64 {
        2.0 * self.fingers[finger].circumradius
    }

    /// The clearance between `finger` (posed by `pose` in the object frame) and the object's
    /// boundary away from the contact at object position `s`: the smallest signed distance of
    /// an object boundary point outside the contact's basin to the finger's solid (negative:
    /// penetration depth).
    ///
    /// The basin is the run of boundary points around the contact along which the distance
    /// to the finger keeps growing: the contact's own neighbourhood, which touches the finger
    /// by construction. A second approach of the boundary to the finger, however close to the
    /// contact, starts where that growth stops. Basin points are still watched (their
    /// distances count) unless the finger is convex and either the arc from the contact to
    /// them turns by less than a right angle and bends towards the finger less than the finger
    /// curves on the part facing it (then the arc stays outside the finger), or they lie beyond
    /// the contact's tangent line; `contact` is the object's point at `s`, `u` the contact's
    /// position on the finger.
    pub fn object_clearance(
        &self,
        finger: Finger,
        pose: &Isometry2<f64>,
        contact: &CurvePoint,
        s: f64,
        u: f64,
    ) -> f64 {
        let solid = &self.fingers[finger];
        let guard = Guard {
            bins: solid.curvature_bins.as_ref(),
            point: contact.point,
            tangent: contact.tangent,
            normal: contact.normal(),
            u,
        };
        // The smallest distance of a watched basin point.
        let mut near = f64::INFINITY;
        let n = self.vertices.len();
        let cap = self.reach(finger);
        let distance = |j: usize| {
            let q = pose.inverse_transform_point(&self.vertices[j % n]);
            solid.signed_distance(&q, cap)
        };
        let s_wrapped = wrap(s, self.perimeter);
        let j1 = self.positions.partition_point(|&p| p <= s_wrapped) % n;
        let j0 = (j1 + n - 1) % n;
        // Arc length from the contact to vertex j, walking forward or backward.
        let l = self.perimeter;
        let ahead = |j: usize| (self.positions[j] - s_wrapped).rem_euclid(l);
        let behind = |j: usize| (s_wrapped - self.positions[j]).rem_euclid(l);
        // Walk forward from j1 and backward from j0 while the distance grows. The object's
        // points ahead meet the finger's points behind its contact (rolling: s - d meets u + d).
        let mut ahead_in_basin = 0; // basin vertices after j1
        let mut prev = distance(j1);
        let mut walk = guard.start(-1);
        if self.watched(&guard, j1, ahead(j1), &mut walk) {
            near = near.min(prev);
        }
        while ahead_in_basin + 2 < n {
            let v = distance(j1 + ahead_in_basin + 1);
            if v < prev || prev > cap {
                break;
            }
            prev = v;
            ahead_in_basin += 1;
            let j = (j1 + ahead_in_basin) % n;
            if self.watched(&guard, j, ahead(j), &mut walk) {
                near = near.min(v);
            }
        }
        let mut behind_in_basin = 0;
        let mut prev = distance(j0);
        let mut walk = guard.start(1);
        if self.watched(&guard, j0, behind(j0), &mut walk) {
            near = near.min(prev);
        }
        while behind_in_basin + ahead_in_basin + 2 < n {
            let v = distance(j0 + n - behind_in_basin - 1);
            if v < prev || prev > cap {
                break;
            }
            prev = v;
            behind_in_basin += 1;
            let j = (j0 + n - behind_in_basin) % n;
            if self.watched(&guard, j, behind(j), &mut walk) {
                near = near.min(v);
            }
        }
        let basin = ahead_in_basin + behind_in_basin + 2;
        if basin >= n {
            return near;
        }
        // Non-basin vertices: from j1 + ahead_in_basin + 1 forward, count n - basin.
        let start = (j1 + ahead_in_basin + 1) % n;
        let count = n - basin;
        let in_range = |j: usize| (j + n - start) % n < count;
        let center_of_finger = Point2::from(pose.translation.vector);
        // The vertices just outside the basin are usually the nearest: they seed the bound that
        // lets whole runs be skipped.
        let mut best = distance(start).min(distance(start + count - 1)).min(near);
        for (g, group) in self.groups.iter().enumerate() {
            let lo = g * GROUP;
            let hi = (lo + GROUP).min(n);
            let bound =
                (group.center - center_of_finger).norm() - group.radius - solid.circumradius;
            if bound >= best {
                continue;
            }
            for j in lo..hi {
                if in_range(j) {
                    best = best.min(distance(j));
                }
            }
        }
        best
    }

    /// Whether basin vertex `j`, at arc length `sigma` from the contact, met walking away
    /// from it, is watched. `walk.safe` says whether the arc walked so far is protected by the
    /// comparison below, and is cleared for good at the first vertex that breaks it.
    ///
    /// Comparison: seen from the contact's tangent line, object and finger arcs that turn by
    /// less than a right angle are graphs whose slopes grow by `d(sin theta)/dx = k`, so the
    /// object stays below the finger while its curvature stays above minus the finger's over
    /// the same abscissas. Those finger points lie within arc length `2 sigma` of the finger's
    /// contact on the matching side while the finger turns by up to 60 degrees there (an arc
    /// is then at most twice its abscissa; exact for disks, whose curvature is constant, and
    /// an approximation for other fingers), whose curvature bound `walk.finger_curvature` is
    /// widened as the walk goes on.
    #[inline]
    fn watched(&self, guard: &Guard, j: usize, sigma: f64, walk: &mut Walk) -> bool {
        let Some(bins) = guard.bins else {
            return false;
        };
        if walk.safe {
            let reach = guard.u + walk.dir as f64 * 2.0 * sigma;
            // Clamped so that absurd sizes (fuzzed scenes) cannot overflow the index arithmetic
            // below; the walk takes at most one lap of bins anyway.
            let last = (reach / bins.width).floor().clamp(-1e15, 1e15) as i64;
            while (last - walk.next) * walk.dir >= 0 && walk.taken < bins.mins.len() {
                walk.finger_curvature = walk.finger_curvature.min(bins.bin(walk.next));
                walk.next += walk.dir;
                walk.taken += 1;
            }
            if self.min_curvature[j] + walk.finger_curvature <= 0.0
                || self.tangents[j].dot(&guard.tangent) <= 0.0
            {
                walk.safe = false;
            }
        }
        // A convex finger lies on its side of the common tangent line.
        !walk.safe && (self.vertices[j] - guard.point).dot(&guard.normal) <= 0.0
    }

    /// The gap between the two fingers (posed in the object frame by `first` and `second`):
    /// negative for disks that overlap, 0 for other shapes that overlap.
    pub fn finger_gap(&self, first: &Isometry2<f64>, second: &Isometry2<f64>) -> f64 {
        let PerFinger {
            first: solid1,
            second: solid2,
        } = &self.fingers;
        let between = || (first.translation.vector - second.translation.vector).norm();
        match (solid1.disk, solid2.disk, &solid1.query, &solid2.query) {
            (Some(r1), Some(r2), _, _) => between() - r1 - r2,
            (_, _, Some(q1), Some(q2)) => q1.distance(first, q2, second),
            // Unreachable by construction (queries exist unless both are disks); a lower bound.
            _ => between() - solid1.circumradius - solid2.circumradius,
        }
    }
}

/// What decides which basin points of one contact are watched (see `Collider::watched`).
struct Guard<'a> {
    bins: Option<&'a CurvatureBins>,
    point: Point2<f64>,
    tangent: Vector2<f64>,
    /// The object's inward normal at the contact, pointing away from the finger.
    normal: Vector2<f64>,
    /// The contact's position on the finger.
    u: f64,
}

impl Guard<'_> {
    /// A walk whose finger window grows in direction `dir` (+1 or -1) from the contact.
    fn start(&self, dir: i64) -> Walk {
        let (finger_curvature, next) = match self.bins {
            Some(b) => {
                // Wrapped in f64 before the cast: an absurd `u` (1e68 from a fuzzed scene)
                // would saturate the cast and overflow the walk's next index.
                let first = (self.u / b.width).floor().rem_euclid(b.mins.len() as f64) as i64;
                (b.bin(first), first + dir)
            }
            None => (f64::INFINITY, 0),
        };
        Walk {
            safe: true,
            finger_curvature,
            next,
            dir,
            taken: 1,
        }
    }
}

/// One direction of the basin walk (see `Collider::watched`).
struct Walk {
    safe: bool,
    /// Lower bound of the finger's curvature over the window so far.
    finger_curvature: f64,
    /// The next finger bin to take into the window.
    next: i64,
    dir: i64,
    /// Bins taken so far.
    taken: usize,
}

#[cfg(test)]
mod tests {
    use super::*;
    use rollgrasp_geometry::{Disk, Ellipse};

    #[test]
    fn curvature_bins_bound_the_curvature_from_below() {
        for shape in [
            Shape::Ellipse(Ellipse::new(0.6, 0.15).expect("ellipse")),
            Shape::Ellipse(Ellipse::new(0.2, 0.5).expect("ellipse")),
            Shape::Disk(Disk::new(0.4).expect("disk")),
        ] {
            let bins = CurvatureBins::new(&shape);
            let (kmin, _) = shape.curvature_range();
            let l = shape.perimeter();
            let n = 20_000;
            for m in 0..n {
                let x = l * (m as f64 + 0.5) / n as f64;
                let b = (x / bins.width).floor() as i64;
                let k = shape.curvature(x);
                assert!(
                    bins.bin(b) <= k,
                    "{shape:?} at {x}: bin {} above {k}",
                    bins.bin(b)
                );
                // Tight enough to be useful: within a few percent of the curvature's range.
                assert!(bins.bin(b) >= kmin - 0.1 * kmin.abs().max(1.0));
            }
        }
    }
}
