//! The closed periodic cubic spline through a list of points.

use crate::arclen::{ArcLengthMap, Parametric};
use crate::bounds::{Enclose, Interval, cubic_enclosure};
use crate::curve::{Curve, CurvePoint, cross};
use crate::error::GeometryError;
use nalgebra::{Point2, Vector2};

/// Cubic coefficients of one piece, per coordinate: `p(tau) = c0 + c1 tau + c2 tau^2 + c3 tau^3`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Cubic {
    c: [Vector2<f64>; 4],
}

#[derive(Debug, Clone, PartialEq)]
pub(crate) struct SplineParam {
    pieces: Vec<Cubic>,
}

impl Parametric for SplineParam {
    const PIECEWISE: bool = true;

    #[inline]
    fn derivs(&self, t: f64) -> (Point2<f64>, Vector2<f64>, Vector2<f64>) {
        let n = self.pieces.len();
        // Truncation is the floor for t >= 0, without the libm call that `f64::floor` becomes
        // on baseline x86-64; the clamp sends negative t and NaN to piece 0.
        let i = (t as i64).clamp(0, n as i64 - 1) as usize;
        let tau = t - i as f64;
        let [c0, c1, c2, c3] = self.pieces[i].c;
        let p = c0 + (c1 + (c2 + c3 * tau) * tau) * tau;
        let d1 = c1 + (c2 * 2.0 + c3 * (3.0 * tau)) * tau;
        let d2 = c2 * 2.0 + c3 * (6.0 * tau);
        (Point2::from(p), d1, d2)
    }

    #[inline]
    fn third(&self, t: f64) -> Vector2<f64> {
        let n = self.pieces.len();
        let i = (t as i64).clamp(0, n as i64 - 1) as usize;
        self.pieces[i].c[3] * 6.0
    }

    #[inline]
    fn derivs_beside(&self, t: f64, inside: f64) -> (Point2<f64>, Vector2<f64>, Vector2<f64>) {
        let n = self.pieces.len();
        let i = (inside as i64).clamp(0, n as i64 - 1) as usize;
        let tau = t - i as f64;
        let [c0, c1, c2, c3] = self.pieces[i].c;
        let p = c0 + (c1 + (c2 + c3 * tau) * tau) * tau;
        let d1 = c1 + (c2 * 2.0 + c3 * (3.0 * tau)) * tau;
        let d2 = c2 * 2.0 + c3 * (6.0 * tau);
        (Point2::from(p), d1, d2)
    }
}

impl Enclose for SplineParam {
    fn period(&self) -> f64 {
        self.pieces.len() as f64
    }

    fn enclose(&self, t0: f64, t1: f64) -> Interval {
        let n = self.pieces.len();
        let first = (t0.max(0.0) as usize).min(n - 1);
        let last = ((t1.max(0.0).ceil() as usize).max(first + 1) - 1).min(n - 1);
        let mut out = Interval::new(f64::INFINITY, f64::NEG_INFINITY);
        for i in first..=last {
            let c = self.pieces[i].c.map(|v| [v.x, v.y]);
            let x0 = (t0 - i as f64).clamp(0.0, 1.0);
            let x1 = (t1 - i as f64).clamp(0.0, 1.0);
            let e = cubic_enclosure(&c, x0, x1);
            out = Interval::new(out.lo.min(e.lo), out.hi.max(e.hi));
        }
        out
    }
}

/// The periodic C2 cubic spline through `points` with uniform knots `t_i = i`, each coordinate
/// interpolated separately (the same curve as SciPy's periodic `CubicSpline`). Its origin
/// point is `points[0]`; the points must run counter-clockwise.
#[derive(Debug, Clone)]
pub struct ClosedSpline {
    points: Vec<Point2<f64>>,
    pub(crate) map: ArcLengthMap<SplineParam>,
}

impl ClosedSpline {
    /// The most points a spline may have: far more than any drawn outline needs, and few
    /// enough that validation (quadratic in the count) stays within a second; a file with
    /// more is refused before any work.
    pub const MAX_POINTS: usize = 10_000;

    /// Builds and validates the spline.
    ///
    /// A last point equal to the first is dropped. Errors: fewer than 3 or more than
    /// [`MAX_POINTS`](Self::MAX_POINTS) points, a non-finite
    /// coordinate, two consecutive equal points, clockwise order, a cusp or stop (not regular),
    /// or a self-intersection; each names the points involved.
    pub fn new(points: &[(f64, f64)]) -> Result<ClosedSpline, GeometryError> {
        if points.len() > Self::MAX_POINTS {
            return Err(GeometryError::TooManyPoints {
                count: points.len(),
                max: Self::MAX_POINTS,
            });
        }
        for (index, &(x, y)) in points.iter().enumerate() {
            if !(x.is_finite() && y.is_finite()) {
                return Err(GeometryError::NonFinitePoint { index, x, y });
            }
        }
        let mut knots: Vec<Point2<f64>> = points.iter().map(|&(x, y)| Point2::new(x, y)).collect();
        let scale = knots
            .iter()
            .map(|p| p.coords.amax())
            .fold(0.0f64, f64::max)
            .max(f64::MIN_POSITIVE);
        if knots.len() < 3 {
            return Err(GeometryError::TooFewPoints { count: knots.len() });
        }
        // Sizes first: the squares of coordinates below the range vanish, which would make
        // distinct points coincide. (Points all at the origin coincide, and are said to.)
        if scale > f64::MIN_POSITIVE {
            crate::error::check_size("ClosedSpline's largest coordinate", scale)?;
        }
        // The points' extent, not their distance from the origin, sets what "nearly stops"
        // means: an outline far from the origin is as regular as the same one at it, as long
        // as its coordinates keep enough digits to describe it.
        let (lo, hi) = knots.iter().fold(
            (
                Vector2::repeat(f64::INFINITY),
                Vector2::repeat(f64::NEG_INFINITY),
            ),
            |(lo, hi), p| (lo.inf(&p.coords), hi.sup(&p.coords)),
        );
        let extent = (hi - lo).amax();
        if extent < 1e-9 * scale && extent > 0.0 {
            return Err(GeometryError::OutOfRange {
                what: "ClosedSpline's extent over its largest coordinate",
                value: extent / scale,
                allowed: "at least 1e-9 is supported: move the points nearer the origin (a coordinate keeps about 16 significant digits)",
            });
        }
        if knots.len() >= 2 {
            let first = knots[0];
            if let Some(last) = knots.last()
                && (last - first).norm() <= 1e-12 * scale
            {
                knots.pop();
            }
        }
        let n = knots.len();
        if n < 3 {
            return Err(GeometryError::TooFewPoints { count: n });
        }
        for i in 0..n {
            let j = (i + 1) % n;
            if (knots[j] - knots[i]).norm() <= 1e-12 * scale {
                return Err(GeometryError::DuplicatePoint {
                    first: i,
                    second: j,
                    x: knots[i].x,
                    y: knots[i].y,
                });
            }
        }
        // A sliver a millionth as wide as it is long is a line to this check; the most
        // elongated ellipse supported (1000 to 1) encloses about 8e-4 of its extent squared.
        if polygon_area(&knots, lo).abs() <= 1e-6 * extent * extent {
            return Err(GeometryError::Collinear { count: n });
        }
        let param = SplineParam {
            pieces: periodic_cubics(&knots),
        };
        check_regular(&param, extent)?;
        // Crossings first: a figure-eight's signed area says nothing about its orientation
        // (its loops cancel), so only a simple curve is called clockwise.
        check_simple(&param)?;
        let area = signed_area(&param);
        if area <= 0.0 {
            return Err(GeometryError::Clockwise { area });
        }
        let breaks: Vec<f64> = (0..=n).map(|i| i as f64).collect();
        let map = ArcLengthMap::build(param, &breaks, 1e-13).map_err(|e| match e {
            GeometryError::ArcLength { t, .. } => {
                let from = (t.floor().max(0.0) as usize).min(n - 1);
                GeometryError::SharpBend {
                    from,
                    to: (from + 1) % n,
                }
            }
            other => other,
        })?;
        Ok(ClosedSpline { points: knots, map })
    }

    /// The interpolated points (without a repeated closing point).
    pub fn points(&self) -> &[Point2<f64>] {
        &self.points
    }

    /// The spline parameter `t` (in `[0, N)`) at arc-length position `s`.
    pub fn param_at(&self, s: f64) -> f64 {
        self.map.param_at(s)
    }
}

impl Curve for ClosedSpline {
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

    /// `eval`'s angle and curvature bit for bit (tested), without the point and the unit
    /// tangent's division: the localization residuals on a spline (Figure 6) ask for these.
    #[inline(always)]
    fn angle_curvature(&self, s: f64) -> (f64, f64) {
        self.map.angle_curvature(s)
    }

    #[inline]
    fn angle_curvature_slope(&self, s: f64) -> (f64, f64, f64) {
        self.map.angle_curvature_slope(s)
    }

    fn curvature_range(&self) -> (f64, f64) {
        self.map.curvature_range()
    }
}

/// Solves the cyclic tridiagonal system `M[i-1] + 4 M[i] + M[i+1] = 6 (y[i+1] - 2 y[i] + y[i-1])`
/// for the second derivatives at the knots (unit knot spacing), by Sherman-Morrison.
fn periodic_cubics(knots: &[Point2<f64>]) -> Vec<Cubic> {
    let n = knots.len();
    let rhs: Vec<Vector2<f64>> = (0..n)
        .map(|i| {
            let prev = knots[(i + n - 1) % n].coords;
            let next = knots[(i + 1) % n].coords;
            (next - knots[i].coords * 2.0 + prev) * 6.0
        })
        .collect();
    let m = solve_cyclic(n, &rhs);
    (0..n)
        .map(|i| {
            let j = (i + 1) % n;
            let y0 = knots[i].coords;
            let y1 = knots[j].coords;
            Cubic {
                c: [
                    y0,
                    (y1 - y0) - (m[i] * 2.0 + m[j]) / 6.0,
                    m[i] / 2.0,
                    (m[j] - m[i]) / 6.0,
                ],
            }
        })
        .collect()
}

/// Cyclic system with 4 on the diagonal and 1 on the off-diagonals and corners.
fn solve_cyclic(n: usize, rhs: &[Vector2<f64>]) -> Vec<Vector2<f64>> {
    // Sherman-Morrison: A = B + u v^T with u = (gamma, 0.., 1), v = (1, 0.., 1/gamma).
    let gamma = -4.0;
    let mut diag = vec![4.0; n];
    diag[0] -= gamma;
    diag[n - 1] -= 1.0 / gamma;
    // Thomas's algorithm for the tridiagonal part (1 off the diagonal, `d` on it).
    let solve_tridiagonal = |d: &[f64], r: &[Vector2<f64>]| -> Vec<Vector2<f64>> {
        let mut c = vec![0.0; n];
        let mut x = vec![Vector2::zeros(); n];
        c[0] = 1.0 / d[0];
        x[0] = r[0] / d[0];
        for i in 1..n {
            let pivot = d[i] - c[i - 1];
            c[i] = 1.0 / pivot;
            x[i] = (r[i] - x[i - 1]) / pivot;
        }
        for i in (0..n - 1).rev() {
            let next = x[i + 1];
            x[i] -= next * c[i];
        }
        x
    };
    let y = solve_tridiagonal(&diag, rhs);
    let mut u = vec![Vector2::zeros(); n];
    u[0] = Vector2::new(gamma, gamma);
    u[n - 1] = Vector2::new(1.0, 1.0);
    let z = solve_tridiagonal(&diag, &u);
    // Sherman-Morrison: x = y - (v . y) / (1 + v . z) z, per coordinate.
    let v_dot_y = y[0] + y[n - 1] / gamma;
    let v_dot_z = z[0] + z[n - 1] / gamma;
    (0..n)
        .map(|i| {
            Vector2::new(
                y[i].x - v_dot_y.x / (1.0 + v_dot_z.x) * z[i].x,
                y[i].y - v_dot_y.y / (1.0 + v_dot_z.y) * z[i].y,
            )
        })
        .collect()
}

/// Speed samples per spline piece in the regularity check.
const REGULARITY_SAMPLES: usize = 64;

/// Signed area of the polygon through the points (shoelace formula about `origin`, a point
/// near them, so that points far from the coordinates' origin lose no digits).
fn polygon_area(points: &[Point2<f64>], origin: Vector2<f64>) -> f64 {
    let n = points.len();
    0.5 * (0..n)
        .map(|i| {
            cross(
                points[i].coords - origin,
                points[(i + 1) % n].coords - origin,
            )
        })
        .sum::<f64>()
}

/// Refuses a spline whose speed (nearly) vanishes: the smallest of a scan of samples, refined by
/// golden-section search, must exceed `1e-6` times the points' extent.
fn check_regular(param: &SplineParam, scale: f64) -> Result<(), GeometryError> {
    let n = param.pieces.len();
    let mut worst = (f64::INFINITY, 0.0);
    for i in 0..n {
        for k in 0..=REGULARITY_SAMPLES {
            let t = i as f64 + k as f64 / REGULARITY_SAMPLES as f64;
            let t = t.min(n as f64 - 1e-15);
            let speed = param.speed(t);
            if speed < worst.0 {
                worst = (speed, t);
            }
        }
    }
    // Refine the minimum by golden-section search around the best sample.
    let (mut lo, mut hi) = (
        worst.1 - 1.0 / REGULARITY_SAMPLES as f64,
        worst.1 + 1.0 / REGULARITY_SAMPLES as f64,
    );
    let speed = |t: f64| param.speed(t.rem_euclid(n as f64));
    for _ in 0..60 {
        let a = hi - 0.618_033_988_749_895 * (hi - lo);
        let b = lo + 0.618_033_988_749_895 * (hi - lo);
        if speed(a) < speed(b) {
            hi = b;
        } else {
            lo = a;
        }
    }
    let t = 0.5 * (lo + hi);
    let slowest = speed(t).min(worst.0);
    if slowest <= 1e-6 * scale {
        let t = t.rem_euclid(n as f64);
        let from = (t.floor() as usize).min(n - 1);
        return Err(GeometryError::NotRegular {
            t,
            from,
            to: (from + 1) % n,
            speed: slowest,
        });
    }
    Ok(())
}

/// Exact signed area of the spline, `1/2 * integral of (x y' - y x') dt`, by Gauss-Legendre
/// (the integrand is a polynomial of degree 5 per piece, so 20 nodes are exact).
fn signed_area(param: &SplineParam) -> f64 {
    let n = param.pieces.len();
    (0..n)
        .map(|i| {
            crate::cheb::gauss_legendre(i as f64, i as f64 + 1.0, |t| {
                let t = t.min(n as f64 - 1e-15);
                let (p, d1, _) = param.derivs(t);
                0.5 * cross(p.coords, d1)
            })
        })
        .sum()
}

const SIMPLE_SAMPLES: usize = 24;

/// Rejects self-intersections by testing every pair of non-adjacent chords of a dense polyline.
fn check_simple(param: &SplineParam) -> Result<(), GeometryError> {
    let n = param.pieces.len();
    let m = n * SIMPLE_SAMPLES;
    let polyline: Vec<Point2<f64>> = (0..m)
        .map(|k| param.derivs(k as f64 / SIMPLE_SAMPLES as f64).0)
        .collect();
    // Bounding boxes of whole spline pieces first: most pairs of pieces are far apart.
    let boxes: Vec<(Point2<f64>, Point2<f64>)> = (0..n)
        .map(|p| {
            let mut lo = polyline[p * SIMPLE_SAMPLES];
            let mut hi = lo;
            for k in 0..=SIMPLE_SAMPLES {
                let q = polyline[(p * SIMPLE_SAMPLES + k) % m];
                lo = lo.inf(&q);
                hi = hi.sup(&q);
            }
            (lo, hi)
        })
        .collect();
    let apart = |p: usize, q: usize| {
        let (a, b) = (boxes[p], boxes[q]);
        a.1.x < b.0.x || b.1.x < a.0.x || a.1.y < b.0.y || b.1.y < a.0.y
    };
    // Then, for pieces whose boxes meet, bounding boxes of chords for a cheap reject.
    for p in 0..n {
        for q in p..n {
            if apart(p, q) {
                continue;
            }
            for i in p * SIMPLE_SAMPLES..(p + 1) * SIMPLE_SAMPLES {
                let a0 = polyline[i];
                let a1 = polyline[(i + 1) % m];
                // Neighbouring chords share a point; they are not a crossing.
                let j_start = (i + 2).max(q * SIMPLE_SAMPLES);
                for j in j_start..(q + 1) * SIMPLE_SAMPLES {
                    if i == 0 && j == m - 1 {
                        continue;
                    }
                    let b0 = polyline[j];
                    let b1 = polyline[(j + 1) % m];
                    if a0.x.max(a1.x) < b0.x.min(b1.x)
                        || b0.x.max(b1.x) < a0.x.min(a1.x)
                        || a0.y.max(a1.y) < b0.y.min(b1.y)
                        || b0.y.max(b1.y) < a0.y.min(a1.y)
                    {
                        continue;
                    }
                    if let Some(x) = segments_cross(a0, a1, b0, b1) {
                        return Err(GeometryError::SelfIntersecting {
                            piece_a: p,
                            next_a: (p + 1) % n,
                            piece_b: q,
                            next_b: (q + 1) % n,
                            x: x.x,
                            y: x.y,
                        });
                    }
                }
            }
        }
    }
    Ok(())
}

fn segments_cross(
    a0: Point2<f64>,
    a1: Point2<f64>,
    b0: Point2<f64>,
    b1: Point2<f64>,
) -> Option<Point2<f64>> {
    let r = a1 - a0;
    let s = b1 - b0;
    let den = cross(r, s);
    if den == 0.0 {
        return None;
    }
    let q = b0 - a0;
    let t = cross(q, s) / den;
    let u = cross(q, r) / den;
    if (0.0..=1.0).contains(&t) && (0.0..=1.0).contains(&u) {
        Some(a0 + r * t)
    } else {
        None
    }
}
