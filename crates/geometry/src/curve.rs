//! The curve abstraction every layer above relies on.

use nalgebra::{Point2, Vector2};

/// Everything about one boundary point at once, which is cheaper than asking piecemeal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurvePoint {
    /// The point in the curve's body frame.
    pub point: Point2<f64>,
    /// The unit tangent `T` (counter-clockwise direction).
    pub tangent: Vector2<f64>,
    /// The signed curvature, positive where convex.
    pub curvature: f64,
    /// The unwrapped tangent angle `phi(s)`.
    pub angle: f64,
}

impl CurvePoint {
    /// The inward unit normal `N = rot90(T)`.
    #[inline]
    pub fn normal(&self) -> Vector2<f64> {
        rot90(self.tangent)
    }
}

/// A closed, simple, regular, C2 planar curve, oriented counter-clockwise, addressed by
/// arc-length position `s` from the curve's origin point (the point at parameter 0), in the
/// curve's own body frame.
///
/// Positions are periodic with the perimeter: `s` and `s + L` name the same point, but the
/// tangent angle is lifted, `phi(s + L) = phi(s) + 2 pi`, so that
/// [`total_curvature`](Curve::total_curvature) counts whole laps.
pub trait Curve {
    /// The perimeter `L`.
    fn perimeter(&self) -> f64;

    /// Point, tangent, curvature and tangent angle at arc-length position `s` (any real).
    fn eval(&self, s: f64) -> CurvePoint;

    /// The point at position `s`.
    fn point(&self, s: f64) -> Point2<f64> {
        self.eval(s).point
    }

    /// The unit tangent at position `s`.
    fn tangent(&self, s: f64) -> Vector2<f64> {
        self.eval(s).tangent
    }

    /// The inward unit normal at position `s`.
    fn normal(&self, s: f64) -> Vector2<f64> {
        self.eval(s).normal()
    }

    /// The signed curvature at position `s`.
    fn curvature(&self, s: f64) -> f64 {
        self.eval(s).curvature
    }

    /// The tangent angle `phi(s)` and the curvature at `s` together, the same values as
    /// [`eval`](Curve::eval) gives: what a caller that needs neither the point nor the tangent
    /// asks for (the localization residuals and their Jacobian), so that a curve can skip
    /// computing those.
    fn angle_curvature(&self, s: f64) -> (f64, f64) {
        let p = self.eval(s);
        (p.angle, p.curvature)
    }

    /// The tangent angle, the curvature and the curvature's rate of change along the arc,
    /// `dk/ds`, at `s`: the second derivatives of the localization residuals, for a Newton
    /// step. The angle and the curvature are [`angle_curvature`](Curve::angle_curvature)'s.
    /// The default takes `dk/ds` as a central difference over `1e-6 L`; the built-in curves
    /// give it exactly (a spline's jumps at its points, where its third derivative does:
    /// there it is the rate on the side that [`curvature`](Curve::curvature) evaluates).
    fn angle_curvature_slope(&self, s: f64) -> (f64, f64, f64) {
        let (angle, curvature) = self.angle_curvature(s);
        let h = 1e-6 * self.perimeter();
        let slope = (self.curvature(s + h) - self.curvature(s - h)) / (2.0 * h);
        (angle, curvature, slope)
    }

    /// The continuous tangent angle `phi(s)`, with `phi(s + L) = phi(s) + 2 pi`.
    fn tangent_angle(&self, s: f64) -> f64 {
        self.eval(s).angle
    }

    /// The total curvature `Phi(a, b) = phi(b) - phi(a)` of the arc from `a` to `b`: the
    /// integral of curvature over arc length, signed, laps counted (paper section 3.1).
    fn total_curvature(&self, a: f64, b: f64) -> f64 {
        self.tangent_angle(b) - self.tangent_angle(a)
    }

    /// The smallest and largest curvature along the curve (from a dense scan made when the
    /// curve was built; exact for disks and ellipses).
    fn curvature_range(&self) -> (f64, f64);

    /// The antipodal pairs `(s, s_bar)` when the curve's geometry gives them in closed form
    /// (an ellipse that is not a circle: the ends of its two axes), which
    /// [`antipodal_pairs`](crate::antipodal_pairs) then returns instead of searching for them;
    /// `None` for the others (the default).
    fn known_antipodal_pairs(&self) -> Option<Vec<(f64, f64)>> {
        None
    }
}

/// Turns a vector by +90 degrees.
#[inline]
pub fn rot90(v: Vector2<f64>) -> Vector2<f64> {
    Vector2::new(-v.y, v.x)
}

/// The 2-D cross product `a.x b.y - a.y b.x`.
#[inline]
pub fn cross(a: Vector2<f64>, b: Vector2<f64>) -> f64 {
    a.x * b.y - a.y * b.x
}

/// Wraps a position into `[0, period)`.
#[inline]
pub fn wrap(s: f64, period: f64) -> f64 {
    let r = s.rem_euclid(period);
    // rem_euclid can round up to exactly `period` for tiny negative inputs.
    if r >= period { 0.0 } else { r }
}

/// The distance between two positions taken the short way around a closed curve.
#[inline]
pub fn periodic_distance(a: f64, b: f64, period: f64) -> f64 {
    let d = wrap(a - b, period);
    d.min(period - d)
}

/// The signed difference `b - a` taken the short way, in `[-period/2, period/2)`.
#[inline]
pub fn shortest_step(a: f64, b: f64, period: f64) -> f64 {
    let d = wrap(b - a + 0.5 * period, period) - 0.5 * period;
    if d.is_finite() { d } else { b - a }
}
