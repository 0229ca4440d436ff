//! The disk, in closed form.

use crate::cheb::sin_cos;
use crate::curve::{Curve, CurvePoint};
use crate::error::{GeometryError, check_size};
use nalgebra::{Point2, Vector2};
use std::f64::consts::FRAC_PI_2;

/// A disk of radius `r`: `c(t) = (r cos t, r sin t)`, origin point `(r, 0)`.
///
/// Everything is closed form: position `s` is the angle `s / r`.
#[derive(Debug, Clone, PartialEq)]
pub struct Disk {
    radius: f64,
}

impl Disk {
    /// A disk of the given radius; the radius must be finite and positive.
    pub fn new(radius: f64) -> Result<Disk, GeometryError> {
        if !(radius.is_finite() && radius > 0.0) {
            return Err(GeometryError::NonPositive {
                what: "Disk radius",
                value: radius,
            });
        }
        check_size("Disk radius", radius)?;
        Ok(Disk { radius })
    }

    /// The radius.
    pub fn radius(&self) -> f64 {
        self.radius
    }
}

impl Curve for Disk {
    fn perimeter(&self) -> f64 {
        std::f64::consts::TAU * self.radius
    }

    #[inline]
    fn eval(&self, s: f64) -> CurvePoint {
        let t = s / self.radius;
        // Not `t.sin_cos()`: see `sin_cos` for the C library's hidden cost after faer.
        let (sin, cos) = sin_cos(t);
        CurvePoint {
            point: Point2::new(self.radius * cos, self.radius * sin),
            tangent: Vector2::new(-sin, cos),
            curvature: 1.0 / self.radius,
            angle: t + FRAC_PI_2,
        }
    }

    #[inline]
    fn tangent_angle(&self, s: f64) -> f64 {
        s / self.radius + FRAC_PI_2
    }

    #[inline]
    fn curvature(&self, _s: f64) -> f64 {
        1.0 / self.radius
    }

    #[inline]
    fn angle_curvature_slope(&self, s: f64) -> (f64, f64, f64) {
        let p = self.eval(s);
        (p.angle, p.curvature, 0.0)
    }

    fn curvature_range(&self) -> (f64, f64) {
        (1.0 / self.radius, 1.0 / self.radius)
    }
}
