//! Shapes by name, as scene files write them.

use crate::curve::{Curve, CurvePoint};
use crate::disk::Disk;
use crate::ellipse::Ellipse;
use crate::error::GeometryError;
use crate::spline::ClosedSpline;
use serde::{Deserialize, Serialize};

/// A shape as written in a scene file (CONTRACT section 1), e.g. `Disk(radius: 0.4)`,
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

    /// The arc-length shift `P` of a rotational symmetry that this crate builds exactly: the
    /// rotation by `2 pi P / L` about the centre maps the point at `s` to the point at `s + P`,
    /// so the curvature repeats with period `P` and `phi(s + P) = phi(s) + 2 pi P / L` (up to
    /// the tables' rounding). `Some(L / 2)` for an ellipse (the half turn about
    /// its centre; its table is built from pieces that mirror each other); `None` for a disk
    /// (every shift is one, there is no smallest) and for a spline, even one through
    /// symmetric points (its table does not promise the symmetry).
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
    fn curvature(&self, s: f64) -> f64 {
        each!(self, c => c.curvature(s))
    }

    fn curvature_range(&self) -> (f64, f64) {
        each!(self, c => c.curvature_range())
    }
}
