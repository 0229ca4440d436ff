//! The ellipse, through an arc-length table.

use crate::arclen::{ArcLengthMap, Parametric};
use crate::cheb::sin_cos;
use crate::curve::{Curve, CurvePoint};
use crate::error::{GeometryError, check_size};
use nalgebra::{Point2, Vector2};
use std::f64::consts::{PI, TAU};

use crate::bounds::{Enclose, Interval, ellipse_enclosure};

#[derive(Debug, Clone, PartialEq)]
pub(crate) struct EllipseParam {
    a: f64,
    b: f64,
}

impl Parametric for EllipseParam {
    #[inline(always)]
    fn derivs(&self, t: f64) -> (Point2<f64>, Vector2<f64>, Vector2<f64>) {
        // Not `t.sin_cos()`: see `sin_cos` for the C library's hidden cost after faer.
        let (sin, cos) = sin_cos(t);
        (
            Point2::new(self.a * cos, self.b * sin),
            Vector2::new(-self.a * sin, self.b * cos),
            Vector2::new(-self.a * cos, -self.b * sin),
        )
    }

    #[inline]
    fn third(&self, t: f64) -> Vector2<f64> {
        let (sin, cos) = sin_cos(t);
        Vector2::new(self.a * sin, -self.b * cos)
    }
}

impl Enclose for EllipseParam {
    fn period(&self) -> f64 {
        TAU
    }

    fn enclose(&self, t0: f64, t1: f64) -> Interval {
        ellipse_enclosure(self.a, self.b, t0, t1)
    }
}

/// An ellipse with semi-axes `a` (along x) and `b` (along y): `c(t) = (a cos t, b sin t)`,
/// origin point `(a, 0)`.
///
/// Arc length has no closed form; it comes from an arc-length table built once (see the crate
/// docs for the method and its error bound).
#[derive(Debug, Clone)]
pub struct Ellipse {
    pub(crate) map: ArcLengthMap<EllipseParam>,
}

/// The most elongated ellipse supported: beyond it the tip's curvature, `a / b^2`, outgrows
/// what the arc-length table can resolve to its tolerance.
const MAX_AXIS_RATIO: f64 = 1000.0;

impl Ellipse {
    /// An ellipse with the given semi-axes, both finite and positive.
    pub fn new(a: f64, b: f64) -> Result<Ellipse, GeometryError> {
        for (what, value) in [("Ellipse semi-axis a", a), ("Ellipse semi-axis b", b)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(GeometryError::NonPositive { what, value });
            }
        }
        for (what, value) in [("Ellipse semi-axis a", a), ("Ellipse semi-axis b", b)] {
            check_size(what, value)?;
        }
        let ratio = a.max(b) / a.min(b);
        if ratio > MAX_AXIS_RATIO {
            return Err(GeometryError::OutOfRange {
                what: "Ellipse axis ratio max(a, b) / min(a, b)",
                value: ratio,
                allowed: "at most 1000 is supported",
            });
        }
        let breaks: Vec<f64> = (0..=8).map(|i| i as f64 * PI / 4.0).collect();
        let map = ArcLengthMap::build(EllipseParam { a, b }, &breaks, 1e-13)?;
        Ok(Ellipse { map })
    }

    /// Semi-axis along x.
    pub fn a(&self) -> f64 {
        self.map.param.a
    }

    /// Semi-axis along y.
    pub fn b(&self) -> f64 {
        self.map.param.b
    }

    /// The curve parameter `t` at arc-length position `s`.
    pub fn param_at(&self, s: f64) -> f64 {
        self.map.param_at(s)
    }
}

impl Curve for Ellipse {
    fn perimeter(&self) -> f64 {
        self.map.perimeter()
    }

    #[inline]
    fn eval(&self, s: f64) -> CurvePoint {
        self.map.eval(s)
    }

    #[inline]
    fn tangent_angle(&self, s: f64) -> f64 {
        self.map.tangent_angle(s)
    }

    #[inline(always)]
    fn angle_curvature(&self, s: f64) -> (f64, f64) {
        self.map.angle_curvature(s)
    }

    #[inline]
    fn angle_curvature_slope(&self, s: f64) -> (f64, f64, f64) {
        self.map.angle_curvature_slope(s)
    }

    /// The two axes, `(0, L/2)` and `(L/4, 3L/4)`. Points with opposite normals on an
    /// ellipse are symmetric about its centre, `c(t)` and `-c(t)`, and the chord `2 c(t)`
    /// lies along the normal `(b cos t, a sin t)` only where `(a^2 - b^2) sin t cos t = 0`:
    /// at the axes' ends, since `a != b`. The search would find the same pairs, but on a
    /// nearly round ellipse its chord function is too flat to place them precisely.
    fn known_antipodal_pairs(&self) -> Option<Vec<(f64, f64)>> {
        if self.a() == self.b() {
            return None;
        }
        let l = self.perimeter();
        Some(vec![(0.0, 0.5 * l), (0.25 * l, 0.75 * l)])
    }

    fn curvature_range(&self) -> (f64, f64) {
        let (a, b) = (self.a(), self.b());
        let k_at_x_end = a / (b * b);
        let k_at_y_end = b / (a * a);
        (k_at_x_end.min(k_at_y_end), k_at_x_end.max(k_at_y_end))
    }
}
