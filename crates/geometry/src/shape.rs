//! Shapes by name, as scene files write them.

use crate::curve::{Curve, CurvePoint};
use crate::disk::Disk;
use crate::ellipse::Ellipse;
use crate::error::GeometryError;
use crate::spline::ClosedSpline;
use serde::{Deserialize, Serialize};

/// A shape as written in a scene file, e.g. `Disk(radius: 0.4)`,
/// `Ellipse(a: 2.0, b: 1.0)` or `ClosedSpline(points: [(1.0, 0.0), ...])`.
///
/// This is plain data; [`ShapeSpec::build`] validates it and makes a [`Shape`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum ShapeSpec {
    /// A disk of radius `radius`.
    Disk {
        /// The radius.
        radius: f64,
    },
    /// An ellipse with semi-axes `a` (x) and `b` (y).
    Ellipse {
        /// Semi-axis along x.
        a: f64,
        /// Semi-axis along y.
        b: f64,
    },
    /// A periodic cubic spline through `points`, counter-clockwise.
    ClosedSpline {
        /// The interpolated points.
        points: Vec<(f64, f64)>,
    },
}

impl ShapeSpec {
    /// Validates the description and builds the curve.
    pub fn build(&self) -> Result<Shape, GeometryError> {
        Ok(match self {
            ShapeSpec::Disk { radius } => Shape::Disk(Disk::new(*radius)?),
            ShapeSpec::Ellipse { a, b } => Shape::Ellipse(Ellipse::new(*a, *b)?),
            ShapeSpec::ClosedSpline { points } => Shape::ClosedSpline(ClosedSpline::new(points)?),
        })
    }
}

/// Any curve of this crate, built and validated; the type the other layers pass around.
#[derive(Debug, Clone)]
pub enum Shape {
    /// A disk.
    Disk(Disk),
    /// An ellipse.
    Ellipse(Ellipse),
    /// A closed cubic spline.
    ClosedSpline(ClosedSpline),
}

/// Two shapes are equal when they are the same curve: built from the same description (the
/// same radius, semi-axes or points), so that a cache built for one serves the other.
impl PartialEq for Shape {
    fn eq(&self, other: &Self) -> bool {
        match (self, other) {
            (Shape::Disk(a), Shape::Disk(b)) => a.radius() == b.radius(),
            (Shape::Ellipse(a), Shape::Ellipse(b)) => a.a() == b.a() && a.b() == b.b(),
            (Shape::ClosedSpline(a), Shape::ClosedSpline(b)) => a.points() == b.points(),
            _ => false,
        }
    }
}

impl Shape {
    /// The description this shape was built from.
    pub fn spec(&self) -> ShapeSpec {
        match self {
            Shape::Disk(d) => ShapeSpec::Disk { radius: d.radius() },
            Shape::Ellipse(e) => ShapeSpec::Ellipse { a: e.a(), b: e.b() },
            Shape::ClosedSpline(c) => ShapeSpec::ClosedSpline {
                points: c.points().iter().map(|p| (p.x, p.y)).collect(),
            },
        }
    }

    /// True when the curvature is constant (a disk): such an object cannot be localized by
    /// rolling and has a continuum of antipodal pairs.
    pub fn is_constant_curvature(&self) -> bool {
        let (lo, hi) = self.curvature_range();
        matches!(self, Shape::Disk(_)) || (hi - lo) <= 1e-12 * hi.abs().max(lo.abs())
    }

    /// The arc-length shift `P` of a rotational symmetry of the curve that its table
    /// reproduces to its rounding (about `1e-12` rad in angle, plus the curvature times a few
    /// ulps of `L` for positions near `L`): the rotation by `2 pi P / L` about
    /// the centre maps the point at `s` to the point at `s + P`, so the curvature repeats with
    /// period `P` and `phi(s + P) = phi(s) + 2 pi P / L`. It is a symmetry, not necessarily
    /// the smallest one.
    ///
    /// `Some(L / 2)` for an ellipse: the half turn about its centre, which its table
    /// reproduces because it is built from pieces that mirror each other; also when `a == b`,
    /// where every shift is a symmetry and the half turn is just one of them. `None` for a
    /// disk, where every shift is a symmetry, so no one shift describes them (callers treat
    /// constant curvature apart, see [`is_constant_curvature`](Shape::is_constant_curvature)),
    /// and for a spline, even one through symmetric points (its table does not promise the
    /// symmetry).
    ///
    /// A caller may search `[0, P)` for what repeats with period `P`; the localization
    /// refines one copy of each symmetric answer and shifts it to the others.
    ///
    /// ```
    /// use rollgrasp_geometry::{Curve, ShapeSpec};
    /// let e = ShapeSpec::Ellipse { a: 2.0, b: 1.0 }.build()?;
    /// let p = e.symmetry_shift().expect("an ellipse has the half turn");
    /// assert!((e.curvature(0.3 + p) - e.curvature(0.3)).abs() < 1e-12);
    /// # Ok::<(), rollgrasp_geometry::GeometryError>(())
    /// ```
    #[must_use]
    pub fn symmetry_shift(&self) -> Option<f64> {
        match self {
            Shape::Ellipse(e) => Some(0.5 * e.perimeter()),
            Shape::Disk(_) | Shape::ClosedSpline(_) => None,
        }
    }

    /// An interval that holds the curvature at every position of the arc from `s0` to `s1`
    /// (`s0 <= s1`, any lap; an arc of a whole perimeter or more gets the whole curve's),
    /// proven rather than sampled: the curvature formula of an ellipse, or interval
    /// arithmetic on a spline piece's derivatives, over the parameter range of each of 512
    /// bins of the perimeter, widened a hundred times beyond the arc-length table's error
    /// bound (which the table checks when it is built) and for rounding; an arc narrower than
    /// a bin is enclosed on its own, as tightly as the curve varies over it. The bins are built on the first call
    /// (a few tens of microseconds) and kept with the shape.
    ///
    /// ```
    /// use rollgrasp_geometry::{Curve, ShapeSpec};
    /// let e = ShapeSpec::Ellipse { a: 2.0, b: 1.0 }.build()?;
    /// let (lo, hi) = e.curvature_enclosure(0.1, 0.4);
    /// for s in [0.1, 0.25, 0.4] {
    ///     assert!(lo <= e.curvature(s) && e.curvature(s) <= hi);
    /// }
    /// # Ok::<(), rollgrasp_geometry::GeometryError>(())
    /// ```
    #[must_use]
    pub fn curvature_enclosure(&self, s0: f64, s1: f64) -> (f64, f64) {
        match self {
            Shape::Disk(d) => (1.0 / d.radius(), 1.0 / d.radius()),
            Shape::Ellipse(e) => e.map.curvature_enclosure(s0, s1),
            Shape::ClosedSpline(c) => c.map.curvature_enclosure(s0, s1),
        }
    }

    /// True when the curvature is nowhere negative.
    pub fn is_convex(&self) -> bool {
        self.curvature_range().0 >= 0.0
    }
}

macro_rules! each {
    ($self:ident, $c:ident => $e:expr) => {
        match $self {
            Shape::Disk($c) => $e,
            Shape::Ellipse($c) => $e,
            Shape::ClosedSpline($c) => $e,
        }
    };
}

impl Curve for Shape {
    #[inline]
    fn perimeter(&self) -> f64 {
        each!(self, c => c.perimeter())
    }

    #[inline]
    fn eval(&self, s: f64) -> CurvePoint {
        each!(self, c => c.eval(s))
    }

    #[inline]
    fn tangent_angle(&self, s: f64) -> f64 {
        each!(self, c => c.tangent_angle(s))
    }

    #[inline]
    fn angle_curvature(&self, s: f64) -> (f64, f64) {
        each!(self, c => c.angle_curvature(s))
    }

    #[inline]
    fn angle_curvature_slope(&self, s: f64) -> (f64, f64, f64) {
        each!(self, c => c.angle_curvature_slope(s))
    }

    #[inline]
    fn curvature(&self, s: f64) -> f64 {
        each!(self, c => c.curvature(s))
    }

    fn curvature_range(&self) -> (f64, f64) {
        each!(self, c => c.curvature_range())
    }

    fn known_antipodal_pairs(&self) -> Option<Vec<(f64, f64)>> {
        each!(self, c => c.known_antipodal_pairs())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{PI, TAU};

    /// The half turn that `symmetry_shift` promises holds on the ellipse's table at every
    /// position, including the first and last ulps of the lap and the shift itself, for round
    /// and eccentric ellipses in both orientations.
    #[test]
    fn ellipse_symmetry_shift_is_the_half_turn_of_the_table() {
        for (a, b) in [
            (2.0, 1.0),
            (1.0, 1.0),
            (2.0, 1.2),
            (5.0, 0.5),
            (0.3, 3.0),
            (10.0, 0.2),
        ] {
            let shape = ShapeSpec::Ellipse { a, b }.build().expect("valid ellipse");
            let big_l = shape.perimeter();
            let p = shape
                .symmetry_shift()
                .expect("an ellipse has the half turn");
            assert_eq!(p, 0.5 * big_l);
            let (kmin, kmax) = shape.curvature_range();
            assert!(kmin > 0.0);
            // Positions near `L` (the half lap's start, `s + P`) are only known to a few ulps
            // of `L`, which the curvature (250 at the ends of the 10 x 0.2 ellipse) turns into
            // angle: 1e-12 plus that.
            let angle_tol = 1e-12 + 4.0 * f64::EPSILON * big_l * kmax;
            let below = |v: f64| f64::from_bits(v.to_bits() - 1);
            let mut positions: Vec<f64> = (0..=2000).map(|i| big_l * i as f64 / 2000.0).collect();
            positions.extend([
                1e-300,
                1e-15,
                1e-9 * big_l,
                below(big_l),
                big_l - 1e-9 * big_l,
                below(p),
                p,
                -1e-15,
                -1e-9 * big_l,
            ]);
            for s in positions {
                let here = shape.eval(s);
                let there = shape.eval(s + p);
                let turn = there.angle - here.angle - PI;
                let turn = turn - TAU * (turn / TAU).round();
                assert!(
                    turn.abs() < angle_tol,
                    "({a}, {b}) s = {s:e}: angle off by {turn:e} (allowed {angle_tol:e})"
                );
                let dk = there.curvature - here.curvature;
                assert!(
                    dk.abs() < 1e-12 * kmax,
                    "({a}, {b}) s = {s:e}: curvature off by {dk:e} (max {kmax})"
                );
                // The centre is the origin, so the half turn is the point's negation.
                let dp = (there.point.coords + here.point.coords).norm();
                assert!(
                    dp < 1e-12 * a.max(b),
                    "({a}, {b}) s = {s:e}: point off by {dp:e}"
                );
                assert_eq!(shape.tangent_angle(s + p), there.angle);
                assert_eq!(shape.curvature(s + p), there.curvature);
            }
        }
    }
}
