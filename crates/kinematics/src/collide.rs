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
    /// them turns by less than a right angle and bends towards the finger less than the finger
    /// curves on the part facing it (then the arc stays outside the finger), or they lie beyond
    /// the contact's tangent line; `contact` is the object's point at `s`, `u` the contact's
    /// position on the finger.
    pub fn object_clearance(
        &self,
        i: usize,
        pose: &Isometry2<f64>,
        contact: &CurvePoint,
        s: f64,
        u: f64,
    ) -> f64 {
        let finger = &self.fingers[i];
        let guard = Guard {
            bins: finger.curvature_bins.as_ref(),
            point: contact.point,
            tangent: contact.tangent,
            normal: contact.normal(),
            u,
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
        // Arc length from the contact to vertex j, walking forward or backward.
        let l = self.perimeter;
        let ahead = |j: usize| (self.positions[j] - sw).rem_euclid(l);
        let behind = |j: usize| (sw - self.positions[j]).rem_euclid(l);
        // Walk forward from j1 and backward from j0 while the distance grows. The object's
        // points ahead meet the finger's points behind its contact (rolling: s - d meets u + d).
        let mut fwd = 0; // vertices after j1 in the basin
        let mut prev = sd(j1);
        let mut walk = guard.start(-1);
        if self.watched(&guard, j1, ahead(j1), &mut walk) {
            near = near.min(prev);
        }
        while fwd + 2 < n {
            let v = sd(j1 + fwd + 1);
            if v < prev || prev > cap {
                break;
            }
            prev = v;
            fwd += 1;
            let j = (j1 + fwd) % n;
            if self.watched(&guard, j, ahead(j), &mut walk) {
                near = near.min(v);
            }
        }
        let mut bwd = 0;
        let mut prev = sd(j0);
        let mut walk = guard.start(1);
        if self.watched(&guard, j0, behind(j0), &mut walk) {
            near = near.min(prev);
        }
        while bwd + fwd + 2 < n {
            let v = sd(j0 + n - bwd - 1);
            if v < prev || prev > cap {
                break;
            }
            prev = v;
            bwd += 1;
            let j = (j0 + n - bwd) % n;
            if self.watched(&guard, j, behind(j), &mut walk) {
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
    /// an approximation for other fingers), whose curvature bound `walk.kf` is widened as the
    /// walk goes on.
    #[inline]
    fn watched(&self, g: &Guard, j: usize, sigma: f64, walk: &mut Walk) -> bool {
        let Some(bins) = g.bins else {
            return false;
        };
        if walk.safe {
            let reach = g.u + walk.dir as f64 * 2.0 * sigma;
            // Clamped so that absurd sizes (fuzzed scenes) cannot overflow the index arithmetic
            // below; the walk takes at most one lap of bins anyway.
            let last = (reach / bins.width).floor().clamp(-1e15, 1e15) as i64;
            while (last - walk.next) * walk.dir >= 0 && walk.taken < bins.mins.len() {
                walk.kf = walk.kf.min(bins.bin(walk.next));
                walk.next += walk.dir;
                walk.taken += 1;
            }
            if self.kmin[j] + walk.kf <= 0.0 || self.tangents[j].dot(&g.tangent) <= 0.0 {
                walk.safe = false;
            }
        }
        // A convex finger lies on its side of the common tangent line.
        !walk.safe && (self.vertices[j] - g.point).dot(&g.normal) <= 0.0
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
        let (kf, next) = match self.bins {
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
            kf,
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
    kf: f64,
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
