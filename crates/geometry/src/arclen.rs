//! Arc-length reparameterization of a parametric curve, built once.
//!
//! # Method
//!
//! The parameter range is cut into pieces (at the caller's breakpoints, e.g. spline knots, and
//! then adaptively). On each piece `[t0, t1]`:
//!
//! 1. the speed `|c'(t)|` is interpolated by a Chebyshev series of 32 terms and integrated
//!    exactly, giving the arc length `S(t)` as a Chebyshev series;
//! 2. the inverse `t(s)` is interpolated by a Chebyshev series of 16 terms whose node values are
//!    solved by Newton's method on `S(t)`;
//! 3. the tangent angle relative to the piece's first tangent is interpolated by a 16-term
//!    Chebyshev series at the same nodes (exact angles from `atan2` at the solved `t`);
//! 4. the piece is accepted only if, at the midpoints between the nodes, the speed series matches
//!    the true speed to 1e-12 relative, the 20-point Gauss-Legendre length matches `S(t1)`, the
//!    round trip `|S(t(s)) - s|` is below the tolerance, the angle series matches the exact angle
//!    to 2e-14 rad (plus the few ulps of `t` times the turning rate), the power-basis form of the
//!    inverse agrees with the Chebyshev form, and the tangent turns by less than 1.5 rad;
//!    otherwise it is halved.
//!
//! Both series are then stored in the power basis and pinned at the piece ends (a linear
//! correction of the size of the interpolation error), so that `t(s)` and `phi(s)` are
//! continuous across pieces and one lap of `phi` is exactly `2 pi`. A query costs a bucket lookup
//! and two independent 16-term polynomial evaluations by Estrin's scheme (short latency; the
//! series' coefficients decay fast enough for the power basis to be well conditioned): no
//! integration, no `atan2` at query time. The error bound is the build tolerance, `1e-13 * L`
//! by default, checked at 17 points per piece; Chebyshev interpolation of an analytic function
//! converges geometrically, so between those points the error is of the same order.

use crate::cheb::{ChebyshevSeries, estrin, gauss_legendre, node, to_monomial};
use crate::curve::{CurvePoint, cross};
use crate::error::GeometryError;
use nalgebra::{Point2, Vector2};
use std::f64::consts::TAU;
use std::sync::OnceLock;

use crate::bounds::{CurvatureBounds, Enclose};

/// A regular parametric curve `c(t)`, `t` in `[0, period)`.
pub(crate) trait Parametric {
    /// Whether the curve is made of segments meeting at the caller's breakpoints, whose
    /// formulas agree there only to rounding (see [`derivs_beside`](Self::derivs_beside)).
    const PIECEWISE: bool = false;

    /// Point, first and second derivative.
    fn derivs(&self, t: f64) -> (Point2<f64>, Vector2<f64>, Vector2<f64>);

    fn speed(&self, t: f64) -> f64 {
        self.derivs(t).1.norm()
    }

    /// The third derivative at `t` (on the segment that [`derivs`](Self::derivs) uses).
    fn third(&self, t: f64) -> Vector2<f64>;

    fn curvature_at(&self, t: f64) -> f64 {
        let (_, d1, d2) = self.derivs(t);
        let speed = d1.norm();
        cross(d1, d2) / (speed * speed * speed)
    }

    /// [`derivs`](Self::derivs) with `t` taken on the side of the caller's breakpoints where
    /// `inside` lies: a piecewise curve (a spline) evaluates a knot with the formula of the
    /// segment holding `inside`. Its segments meet only to rounding, a jump of the size of an
    /// ulp of the coordinates, which is above the table's tolerances once the segments are
    /// short against the coordinates (splines of thousands of points).
    fn derivs_beside(&self, t: f64, inside: f64) -> (Point2<f64>, Vector2<f64>, Vector2<f64>) {
        let _ = inside;
        self.derivs(t)
    }
}

/// A curve evaluated on one segment between breakpoints, the one holding `inside`.
struct Beside<'a, P> {
    param: &'a P,
    inside: f64,
}

impl<P: Parametric> Parametric for Beside<'_, P> {
    fn derivs(&self, t: f64) -> (Point2<f64>, Vector2<f64>, Vector2<f64>) {
        self.param.derivs_beside(t, self.inside)
    }

    fn third(&self, t: f64) -> Vector2<f64> {
        self.param.third(t)
    }
}

const FORWARD_TERMS: usize = 32;
const INVERSE_TERMS: usize = 16;
const ANGLE_TERMS: usize = INVERSE_TERMS;
/// Largest error allowed in the tangent-angle series of a piece (radians).
const ANGLE_TOL: f64 = 2e-14;
const MAX_DEPTH: usize = 40;
/// Bounds the build time of a pathological curve: this many pieces, plus
/// [`PIECES_PER_BREAK`] for each of the caller's pieces (a spline of `n` points starts with
/// `n` pieces, so the bound grows with the curve instead of refusing long splines).
const MAX_PIECES: usize = 4096;
/// See [`MAX_PIECES`].
const PIECES_PER_BREAK: usize = 16;
const MAX_TURN: f64 = 1.5;

#[derive(Debug, Clone)]
struct Piece {
    /// Coefficient `k` of the two power series in `y = local * scale - 1` in [-1, 1], side by
    /// side: `[t_k, phi_k]` for the inverse `t(y)` and the lifted tangent angle `phi(y)`, so
    /// that a query touches one run of memory for both.
    coefficients: [[f64; 2]; INVERSE_TERMS],
    /// Maps local position to [-1, 1].
    scale: f64,
}

impl Piece {
    /// `[t(y), phi(y)]`, each exactly as [`estrin`] would give it: two independent chains that
    /// the CPU overlaps.
    #[inline(always)]
    fn both(&self, y: f64) -> [f64; 2] {
        [
            estrin16_lane(&self.coefficients, 0, y),
            estrin16_lane(&self.coefficients, 1, y),
        ]
    }

    /// `phi(y)` alone, as [`estrin`] would give it.
    #[inline(always)]
    fn phi(&self, y: f64) -> f64 {
        estrin16_lane(&self.coefficients, 1, y)
    }

    /// `t(y)` alone, as [`estrin`] would give it.
    #[inline(always)]
    fn t(&self, y: f64) -> f64 {
        estrin16_lane(&self.coefficients, 0, y)
    }
}

// The unrolled evaluators below spell out the tree of `estrin::<16>`; a compile-time check
// keeps the two in step.
const _: () = assert!(INVERSE_TERMS == 16 && ANGLE_TERMS == 16);

/// Estrin's tree for 16 terms on one lane of the pairs, fully unrolled: the generic [`estrin`]
/// is not unrolled by the compiler (it keeps a loop over a stack copy of the coefficients).
/// Same operations in the same order, so the values are bit-identical to `estrin`.
#[inline(always)]
fn estrin16_lane(c: &[[f64; 2]; 16], lane: usize, y: f64) -> f64 {
    let a = |k: usize| c[k][lane];
    let y2 = y * y;
    let y4 = y2 * y2;
    let y8 = y4 * y4;
    // The tree's levels: the coefficients combined by twos, fours and eights.
    let twos0 = a(0) + a(1) * y;
    let twos1 = a(2) + a(3) * y;
    let twos2 = a(4) + a(5) * y;
    let twos3 = a(6) + a(7) * y;
    let twos4 = a(8) + a(9) * y;
    let twos5 = a(10) + a(11) * y;
    let twos6 = a(12) + a(13) * y;
    let twos7 = a(14) + a(15) * y;
    let fours0 = twos0 + twos1 * y2;
    let fours1 = twos2 + twos3 * y2;
    let fours2 = twos4 + twos5 * y2;
    let fours3 = twos6 + twos7 * y2;
    let eights0 = fours0 + fours1 * y4;
    let eights1 = fours2 + fours3 * y4;
    eights0 + eights1 * y8
}

/// One accepted piece before assembly.
struct RawPiece {
    t0: f64,
    t1: f64,
    len: f64,
    /// Power-basis inverse series.
    inverse: Vec<f64>,
    /// Power-basis series of the tangent angle relative to the tangent at t0.
    angle: Vec<f64>,
    /// The exact turn of the tangent over the piece.
    turn: f64,
}

/// A parametric curve addressed by arc length.
#[derive(Debug, Clone)]
pub(crate) struct ArcLengthMap<P> {
    pub(crate) param: P,
    /// The position where each piece starts, then `+inf` (one more entry than `pieces`).
    starts: Vec<f64>,
    pieces: Vec<Piece>,
    /// `buckets[b]` is the piece holding position `b * L / buckets.len()`: a lookup replaces a
    /// branchy binary search (the buckets are narrower than any piece, so a query then steps
    /// at most one piece forward).
    buckets: Vec<u32>,
    perimeter: f64,
    /// `buckets.len() / perimeter`.
    buckets_per_length: f64,
    kmin: f64,
    kmax: f64,
    /// The curvature enclosures of [`CurvatureBounds`], built on first use.
    bounds: OnceLock<CurvatureBounds>,
}

impl<P: Enclose> ArcLengthMap<P> {
    /// A rigorous enclosure of the curvature over the arc `[s0, s1]`, from the bins built on
    /// first use ([`CurvatureBounds`]).
    pub(crate) fn curvature_enclosure(&self, s0: f64, s1: f64) -> (f64, f64) {
        self.bounds
            .get_or_init(|| CurvatureBounds::build(self))
            .over(self, s0, s1)
    }
}

impl<P: Parametric> ArcLengthMap<P> {
    /// Builds the table. `breaks` must start at 0 and end at the period, increasing.
    pub(crate) fn build(param: P, breaks: &[f64], rel_tol: f64) -> Result<Self, GeometryError> {
        let mut raw: Vec<RawPiece> = Vec::new();
        let mut kmin = f64::INFINITY;
        let mut kmax = f64::NEG_INFINITY;
        // A first pass for the scale of the tolerance.
        let mut rough_len = 0.0;
        for w in breaks.windows(2) {
            rough_len += gauss_legendre(w[0], w[1], |t| param.speed(t));
        }
        let tol = rel_tol * rough_len;
        let max_pieces = MAX_PIECES.saturating_add(PIECES_PER_BREAK.saturating_mul(breaks.len()));
        for w in breaks.windows(2) {
            let mut stack = vec![(w[0], w[1], 0usize)];
            while let Some((t0, t1, depth)) = stack.pop() {
                // A piece that fails is tried once more evaluated on its own segment (see
                // `derivs_beside`), which only a knot's rounding jump can make a difference to.
                let attempt = try_piece(&param, t0, t1, tol).or_else(|| {
                    if !P::PIECEWISE {
                        return None;
                    }
                    let beside = Beside {
                        param: &param,
                        inside: 0.5 * (t0 + t1),
                    };
                    try_piece(&beside, t0, t1, tol)
                });
                match attempt {
                    Some((piece, k0, k1)) => {
                        kmin = kmin.min(k0);
                        kmax = kmax.max(k1);
                        raw.push(piece);
                    }
                    None => {
                        if depth >= MAX_DEPTH || raw.len() + stack.len() > max_pieces {
                            return Err(GeometryError::ArcLength {
                                tolerance: tol,
                                t: t0,
                            });
                        }
                        let tm = 0.5 * (t0 + t1);
                        // Push the right half first so that the left half is processed first.
                        stack.push((tm, t1, depth + 1));
                        stack.push((t0, tm, depth + 1));
                    }
                }
            }
        }
        let mut starts = Vec::with_capacity(raw.len());
        let mut pieces = Vec::with_capacity(raw.len());
        let mut s = 0.0;
        let (_, d0, _) = param.derivs(breaks[0]);
        let mut phi = d0.y.atan2(d0.x);
        let phi_start = phi;
        for raw_piece in &raw {
            let mut t = [0.0; INVERSE_TERMS];
            t.copy_from_slice(&raw_piece.inverse);
            // Pin the ends, t(-1) = t0 and t(1) = t1, with a linear correction (of the size of
            // the interpolation error): the map is then continuous across pieces and the
            // origin point is exactly the curve's t = 0.
            pin_ends(&mut t, raw_piece.t0, raw_piece.t1);
            let mut angle = [0.0; ANGLE_TERMS];
            angle.copy_from_slice(&raw_piece.angle);
            angle[0] += phi;
            // The same for the angle: the pieces join exactly, so a lap is exactly 2 pi.
            pin_ends(&mut angle, phi, phi + raw_piece.turn);
            starts.push(s);
            pieces.push(Piece {
                coefficients: std::array::from_fn(|k| [t[k], angle[k]]),
                scale: 2.0 / raw_piece.len,
            });
            s += raw_piece.len;
            phi += raw_piece.turn;
        }
        let turning = phi - phi_start;
        if (turning - TAU).abs() > 1e-6 {
            // Not reachable for the simple CCW curves that pass validation; kept as a guard.
            return Err(GeometryError::ArcLength {
                tolerance: tol,
                t: 0.0,
            });
        }
        // Buckets narrower than the shortest piece, so that a bucket holds at most one piece
        // start and a query needs at most one (branch-free) step forward from its bucket's
        // piece: a data-dependent scan loop would mispredict on a good share of queries.
        let shortest = starts
            .iter()
            .zip(starts.iter().skip(1).chain([s].iter()))
            .map(|(a, b)| b - a)
            .fold(f64::INFINITY, f64::min);
        let bucket_count =
            ((1.25 * s / shortest).ceil() as usize).clamp(4 * pieces.len(), 64 * pieces.len());
        let buckets = (0..bucket_count)
            .map(|b| {
                let x = s * b as f64 / bucket_count as f64;
                (starts.partition_point(|&v| v <= x).saturating_sub(1)) as u32
            })
            .collect();
        // A sentinel past the last piece: the forward step needs no bounds test.
        starts.push(f64::INFINITY);
        Ok(ArcLengthMap {
            param,
            starts,
            pieces,
            buckets,
            perimeter: s,
            buckets_per_length: bucket_count as f64 / s,
            kmin,
            kmax,
            bounds: OnceLock::new(),
        })
    }

    pub(crate) fn perimeter(&self) -> f64 {
        self.perimeter
    }

    pub(crate) fn curvature_range(&self) -> (f64, f64) {
        (self.kmin, self.kmax)
    }

    /// Piece index, parameter t, and number of laps for position s.
    #[inline(always)]
    fn locate(&self, s: f64) -> (usize, f64, f64) {
        // Most queries are in [0, 2 L) (a solver working one lap up, so that its relative
        // step test sees positions of the order of L): no lap count to find (no division, no
        // floor, which is a library call on baseline x86-64). This is the general path's
        // result bit for bit (tested): for `s` in `[0, L)` the correctly rounded `s / L` is
        // below 1 (even for the float just below `L`: its quotient is at least the spacing of
        // the floats just below 1 away from 1, so it cannot round up to 1), for `s` in
        // `[L, 2 L)` it is in `[1, 2)` by the same argument, and then `s - 1 * L` is exact
        // (Sterbenz).
        let (r, laps) = if s >= 0.0 && s < 2.0 * self.perimeter {
            if s < self.perimeter {
                (s, 0.0)
            } else {
                (s - self.perimeter, 1.0)
            }
        } else {
            self.wrap(s)
        };
        self.locate_in_lap(r, laps)
    }

    /// `s = laps L + r` with `r` in `[0, L)`, for any `s`: the general path of
    /// [`locate`](Self::locate).
    #[inline(always)]
    fn wrap(&self, s: f64) -> (f64, f64) {
        let mut laps = (s / self.perimeter).floor();
        let mut r = s - laps * self.perimeter;
        if r >= self.perimeter {
            // `s` sat within an ulp below a lap boundary: it is the next lap's start.
            r -= self.perimeter;
            laps += 1.0;
        }
        if r < 0.0 {
            r = 0.0;
        }
        (r, laps)
    }

    /// Piece index and parameter for position `r` in `[0, L)`, passing `laps` through.
    #[inline(always)]
    fn locate_in_lap(&self, r: f64, laps: f64) -> (usize, f64, f64) {
        let bucket_count = self.buckets.len();
        let b = ((r * self.buckets_per_length) as usize).min(bucket_count - 1);
        let mut j = self.buckets[b] as usize;
        if self.starts[j + 1] <= r {
            j += 1;
        }
        // Neither loop runs with the buckets built above (narrower than every piece), except
        // the second one when the rounding of `b` lands on the next bucket: kept for safety,
        // and predictable as not taken.
        while self.starts[j + 1] <= r {
            j += 1;
        }
        while j > 0 && self.starts[j] > r {
            j -= 1;
        }
        let y = (r - self.starts[j]) * self.pieces[j].scale - 1.0;
        (j, y, laps)
    }

    /// The curve parameter at arc-length position `s` (wrapped into one period).
    #[inline]
    pub(crate) fn param_at(&self, s: f64) -> f64 {
        let (j, y, _) = self.locate(s);
        self.pieces[j].t(y)
    }

    /// The tangent angle and the curvature at `s`, exactly as [`eval`](Self::eval) gives them,
    /// without the point and the unit tangent.
    #[inline(always)]
    pub(crate) fn angle_curvature(&self, s: f64) -> (f64, f64) {
        let (j, y, laps) = self.locate(s);
        let [t, phi] = self.pieces[j].both(y);
        let (_, d1, d2) = self.param.derivs(t);
        let speed = d1.norm();
        (phi + laps * TAU, cross(d1, d2) / (speed * speed * speed))
    }

    /// The tangent angle, the curvature and `dk/ds` at `s`; the first two exactly as
    /// [`angle_curvature`](Self::angle_curvature) gives them.
    #[inline(always)]
    pub(crate) fn angle_curvature_slope(&self, s: f64) -> (f64, f64, f64) {
        let (j, y, laps) = self.locate(s);
        let [t, phi] = self.pieces[j].both(y);
        let (_, d1, d2) = self.param.derivs(t);
        let d3 = self.param.third(t);
        let speed = d1.norm();
        let cube = speed * speed * speed;
        let curvature = cross(d1, d2) / cube;
        // dk/dt = cross(d1, d3) / |d1|^3 - 3 k (d1 . d2) / |d1|^2, and ds = |d1| dt.
        let dk_dt = cross(d1, d3) / cube - 3.0 * curvature * d1.dot(&d2) / (speed * speed);
        (phi + laps * TAU, curvature, dk_dt / speed)
    }

    #[inline]
    pub(crate) fn eval(&self, s: f64) -> CurvePoint {
        let (j, y, laps) = self.locate(s);
        let [t, phi] = self.pieces[j].both(y);
        let angle = phi + laps * TAU;
        let (p, d1, d2) = self.param.derivs(t);
        let speed = d1.norm();
        CurvePoint {
            point: p,
            tangent: d1 / speed,
            curvature: cross(d1, d2) / (speed * speed * speed),
            angle,
        }
    }

    #[inline]
    pub(crate) fn tangent_angle(&self, s: f64) -> f64 {
        let (j, y, laps) = self.locate(s);
        self.pieces[j].phi(y) + laps * TAU
    }
}

/// Adds `alpha (1 - y)/2 + beta (1 + y)/2` to a power series so that its values at `y = -1`
/// and `y = 1` become `at_minus` and `at_plus`.
fn pin_ends<const N: usize>(a: &mut [f64; N], at_minus: f64, at_plus: f64) {
    let alpha = at_minus - estrin(a, -1.0);
    let beta = at_plus - estrin(a, 1.0);
    a[0] += 0.5 * (alpha + beta);
    a[1] += 0.5 * (beta - alpha);
}

/// Builds one piece, or `None` when it must be split. Returns the length, the inverse series and
/// the curvature range seen on it.
fn try_piece<P: Parametric>(param: &P, t0: f64, t1: f64, tol: f64) -> Option<(RawPiece, f64, f64)> {
    let speed = ChebyshevSeries::fit(t0, t1, FORWARD_TERMS, |t| param.speed(t));
    let arc = speed.integral();
    let len = arc.eval(t1);
    if !(len.is_finite() && len > 0.0) {
        return None;
    }
    let quadrature_len = gauss_legendre(t0, t1, |t| param.speed(t));
    if (quadrature_len - len).abs() > 0.1 * tol {
        return None;
    }
    for k in 0..FORWARD_TERMS - 1 {
        let t = 0.5 * (node(t0, t1, FORWARD_TERMS, k) + node(t0, t1, FORWARD_TERMS, k + 1));
        let truth = param.speed(t);
        if (speed.eval(t) - truth).abs() > 1e-13 * truth.max(1e-300) * 10.0 {
            return None;
        }
    }
    let solve = |s: f64| -> f64 {
        let mut lo = t0;
        let mut hi = t1;
        let mut t = t0 + (t1 - t0) * s / len;
        for _ in 0..60 {
            let f = arc.eval(t) - s;
            if f > 0.0 {
                hi = t;
            } else {
                lo = t;
            }
            // The true speed is the derivative of the arc series to ~1e-13 and cheaper.
            let step = f / param.speed(t).max(1e-300);
            // Converged to a few ulps. (Tested before the bracket guard: a zero step leaves
            // `t` on the bracket's end, which the guard would wrongly turn into a bisection.)
            if step.abs() <= 4.0 * f64::EPSILON * (1.0 + t.abs()) {
                return t - step;
            }
            let mut next = t - step;
            if !(next > lo && next < hi) {
                next = 0.5 * (lo + hi);
            }
            t = next;
        }
        t
    };
    let values: Vec<f64> = (0..INVERSE_TERMS)
        .map(|k| solve(node(0.0, len, INVERSE_TERMS, k)))
        .collect();
    let inverse = ChebyshevSeries::from_values(0.0, len, &values);
    let mut kmin = f64::INFINITY;
    let mut kmax = f64::NEG_INFINITY;
    let mut tests: Vec<f64> = (0..INVERSE_TERMS - 1)
        .map(|k| 0.5 * (node(0.0, len, INVERSE_TERMS, k) + node(0.0, len, INVERSE_TERMS, k + 1)))
        .collect();
    tests.push(0.0);
    tests.push(len);
    for s in tests {
        let t = inverse.eval(s);
        if (arc.eval(t) - s).abs() > tol {
            return None;
        }
    }
    for v in &values {
        let k = param.curvature_at(*v);
        kmin = kmin.min(k);
        kmax = kmax.max(k);
    }
    for k in [param.curvature_at(t0), param.curvature_at(t1)] {
        kmin = kmin.min(k);
        kmax = kmax.max(k);
    }
    if kmin.abs().max(kmax.abs()) * len > MAX_TURN {
        return None;
    }
    // The power form of the inverse must agree with the Chebyshev form.
    let inverse_power = to_monomial(&inverse.c);
    let y_tests: Vec<f64> = (0..=32).map(|i| -1.0 + i as f64 / 16.0).collect();
    for &y in &y_tests {
        let power: f64 = inverse_power.iter().rev().fold(0.0, |acc, a| acc * y + a);
        if (power - crate::cheb::clenshaw(&inverse.c, y)).abs() > 1e-15 * (1.0 + t1.abs()) {
            return None;
        }
    }
    // The tangent angle relative to the tangent at t0, as a series in local position, checked
    // against the exact angle between its nodes.
    let (_, d_start, _) = param.derivs(t0);
    let start_tangent = d_start / d_start.norm();
    let angle_from_start = |t: f64| -> f64 {
        let (_, d, _) = param.derivs(t);
        cross(start_tangent, d).atan2(start_tangent.dot(&d))
    };
    // Same nodes as the inverse series (ANGLE_TERMS == INVERSE_TERMS), so reuse its solves.
    let angle_values: Vec<f64> = values.iter().map(|&t| angle_from_start(t)).collect();
    let angle = ChebyshevSeries::from_values(0.0, len, &angle_values);
    // The reference angle itself is only as good as the parameter: a few ulps of t, times the
    // turning rate dphi/dt = k |c'|.
    let rate = values
        .iter()
        .chain([t0, t1].iter())
        .map(|&t| (param.curvature_at(t) * param.speed(t)).abs())
        .fold(0.0f64, f64::max);
    let angle_tol = ANGLE_TOL + 8.0 * f64::EPSILON * (1.0 + t1.abs()) * rate;
    for k in 0..ANGLE_TERMS - 1 {
        let s = 0.5 * (node(0.0, len, ANGLE_TERMS, k) + node(0.0, len, ANGLE_TERMS, k + 1));
        if (angle.eval(s) - angle_from_start(solve(s))).abs() > angle_tol {
            return None;
        }
    }
    let turn = angle_from_start(t1);
    for (s, exact) in [(0.0, 0.0), (len, turn)] {
        if (angle.eval(s) - exact).abs() > angle_tol {
            return None;
        }
    }
    Some((
        RawPiece {
            t0,
            t1,
            len,
            inverse: inverse_power,
            angle: to_monomial(&angle.c),
            turn,
        },
        kmin,
        kmax,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::curve::Curve;
    use crate::{ClosedSpline, Ellipse, FIGURE6_POINTS};

    /// The next float below `v` (finite `v`; `f64::next_down` is newer than the MSRV).
    fn below(v: f64) -> f64 {
        if v > 0.0 {
            f64::from_bits(v.to_bits() - 1)
        } else if v == 0.0 {
            -f64::from_bits(1)
        } else {
            f64::from_bits(v.to_bits() + 1)
        }
    }

    /// The next float above `v` (finite `v`).
    fn above(v: f64) -> f64 {
        -below(-v)
    }

    /// Positions over `[-2 L, 3 L]`: a grid, and the lap boundaries with their neighbouring
    /// floats (`kL` computed both as a product and as a sum, which may round differently).
    fn positions(big_l: f64) -> Vec<f64> {
        let mut out: Vec<f64> = (0..=5000)
            .map(|i| -2.0 * big_l + 5.0 * big_l * i as f64 / 5000.0)
            .collect();
        for k in -2..=3 {
            let kl = k as f64 * big_l;
            for base in [
                kl,
                big_l * k as f64 + 0.0,
                (0..k).fold(0.0, |a, _| a + big_l),
            ] {
                let mut v = base;
                for _ in 0..4 {
                    v = below(v);
                }
                for _ in 0..9 {
                    out.push(v);
                    v = above(v);
                }
            }
        }
        out.extend([-0.0, 1e-300, -1e-300, 0.5 * big_l, 1.5 * big_l]);
        out
    }

    /// The fast path of `locate` for `[0, 2 L)` gives what the general wrap gives, bit for
    /// bit, on the lap boundaries and the floats next to them too; the wrap's remainder is in
    /// `[0, L)` and rebuilds `s`; and the tangent angle is continuous across every lap
    /// boundary with exactly `2 pi` per lap.
    fn check_lap_handling<P: Parametric>(name: &str, map: &ArcLengthMap<P>) {
        let big_l = map.perimeter();
        let phi0 = map.tangent_angle(0.0);
        for s in positions(big_l) {
            let fast = map.locate(s);
            let (r, laps) = map.wrap(s);
            let rebuilt = s - (laps * big_l + r);
            assert!(
                (0.0..big_l).contains(&r)
                    && rebuilt.abs() <= 4.0 * f64::EPSILON * s.abs().max(big_l),
                "{name}: wrap({s:e}) = ({r:e}, {laps})"
            );
            let general = map.locate_in_lap(r, laps);
            assert!(
                fast.0 == general.0
                    && fast.1.to_bits() == general.1.to_bits()
                    && fast.2 == general.2,
                "{name}: s = {s:e} (L = {big_l:e}): fast {fast:?}, general {general:?}"
            );
            if (0.0..2.0 * big_l).contains(&s) {
                assert_eq!(
                    fast.2,
                    if s < big_l { 0.0 } else { 1.0 },
                    "{name}: s = {s:e}"
                );
            }
        }
        let kmax = map
            .curvature_range()
            .1
            .abs()
            .max(map.curvature_range().0.abs());
        for k in -2..=3 {
            let kl = k as f64 * big_l;
            // The curvature times the few ulps of `kL` the neighbours are away.
            let tol = 1e-12 + 8.0 * f64::EPSILON * kl.abs().max(big_l) * kmax;
            for v in [below(below(kl)), below(kl), kl, above(kl), above(above(kl))] {
                let lap = map.tangent_angle(v) - phi0 - k as f64 * TAU;
                assert!(lap.abs() < tol, "{name}: phi({v:e}) off its lap by {lap:e}");
            }
        }
    }

    #[test]
    fn lap_handling_of_the_fast_path_matches_the_general_wrap() {
        for (a, b) in [(2.0, 1.0), (2.0, 1.2), (10.0, 0.2), (0.7, 0.7)] {
            let e = Ellipse::new(a, b).expect("valid ellipse");
            check_lap_handling(&format!("ellipse {a} x {b}"), &e.map);
        }
        let fig6 = ClosedSpline::new(&FIGURE6_POINTS).expect("valid spline");
        check_lap_handling("Figure 6 spline", &fig6.map);
        let square: Vec<(f64, f64)> = vec![(1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0)];
        let sq = ClosedSpline::new(&square).expect("valid spline");
        check_lap_handling("four-point spline", &sq.map);
    }

    /// `angle_curvature` and `tangent_angle` are `eval`'s values bit for bit, on the lap
    /// boundaries too, for every curve that overrides them and through `Shape`.
    #[test]
    fn angle_curvature_is_eval_bit_for_bit() {
        fn check(name: &str, c: &impl Curve) {
            for s in positions(c.perimeter()) {
                let p = c.eval(s);
                let (phi, k) = c.angle_curvature(s);
                assert_eq!(phi.to_bits(), p.angle.to_bits(), "{name}: phi at {s:e}");
                assert_eq!(
                    k.to_bits(),
                    p.curvature.to_bits(),
                    "{name}: curvature at {s:e}"
                );
                assert_eq!(
                    c.tangent_angle(s).to_bits(),
                    p.angle.to_bits(),
                    "{name}: {s:e}"
                );
                assert_eq!(
                    c.curvature(s).to_bits(),
                    p.curvature.to_bits(),
                    "{name}: {s:e}"
                );
                let (phi, k, _) = c.angle_curvature_slope(s);
                assert_eq!(
                    phi.to_bits(),
                    p.angle.to_bits(),
                    "{name}: slope's phi at {s:e}"
                );
                assert_eq!(
                    k.to_bits(),
                    p.curvature.to_bits(),
                    "{name}: slope's k at {s:e}"
                );
            }
        }
        for (a, b) in [(2.0, 1.0), (10.0, 0.2), (0.3, 3.0)] {
            let e = Ellipse::new(a, b).expect("valid ellipse");
            check(&format!("ellipse {a} x {b}"), &e);
            check("shape", &crate::Shape::Ellipse(e));
        }
        let fig6 = ClosedSpline::new(&FIGURE6_POINTS).expect("valid spline");
        check("Figure 6 spline", &fig6);
        check("shape", &crate::Shape::ClosedSpline(fig6));
        let disk = crate::Disk::new(0.4).expect("valid disk");
        check("disk", &disk);
    }

    /// `dk/ds` is the rate of change of the curvature: against a central difference of
    /// [`Curve::curvature`] on ellipses (and a closed form there) and on a spline away from
    /// its points, where its third derivative jumps.
    #[test]
    fn curvature_slope_is_the_derivative_of_the_curvature() {
        fn check(name: &str, c: &impl Curve, avoid: &dyn Fn(f64) -> bool) {
            let l = c.perimeter();
            let (lo, hi) = c.curvature_range();
            let h = 1e-6 * l;
            let central = |s: f64, h: f64| (c.curvature(s + h) - c.curvature(s - h)) / (2.0 * h);
            let mut checked = 0;
            for i in 0..997 {
                let s = l * (i as f64 + 0.5) / 997.0;
                if avoid(s) {
                    continue;
                }
                let (_, _, slope) = c.angle_curvature_slope(s);
                // Richardson's extrapolation of two central differences: an error of order
                // h^4 (the ends of a slender ellipse change curvature over lengths of b^2 / a).
                let central = (4.0 * central(s, 0.5 * h) - central(s, h)) / 3.0;
                let scale = (hi - lo).abs().max(hi.abs()) / l;
                assert!(
                    (slope - central).abs() <= 1e-6 * (central.abs() + scale),
                    "{name} at {s}: {slope} against {central}"
                );
                checked += 1;
            }
            assert!(checked > 500, "{name}: {checked}");
        }
        for (a, b) in [(2.0, 1.0), (10.0, 0.2), (0.3, 3.0)] {
            let e = Ellipse::new(a, b).expect("valid ellipse");
            check(&format!("ellipse {a} x {b}"), &e, &|_| false);
            // On the ellipse (a cos t, b sin t): k = a b / w^3 with w^2 = a^2 sin^2 + b^2 cos^2,
            // dk/dt = -3 a b (a^2 - b^2) sin t cos t / w^5, and ds = w dt.
            let shape = crate::Shape::Ellipse(e);
            for i in 0..50 {
                let s = shape.perimeter() * f64::from(i) / 50.0;
                let p = shape.point(s);
                let (cos, sin) = (p.x / a, p.y / b);
                let w = (a * a * sin * sin + b * b * cos * cos).sqrt();
                let exact = -3.0 * a * b * (a * a - b * b) * sin * cos / w.powi(6);
                let (_, _, slope) = shape.angle_curvature_slope(s);
                assert!(
                    (slope - exact).abs() <= 1e-9 * (1.0 + exact.abs()),
                    "ellipse {a} x {b} at {s}: {slope} against {exact}"
                );
            }
        }
        let fig6 = ClosedSpline::new(&FIGURE6_POINTS).expect("valid spline");
        let near_knot = |s: f64| {
            let t = fig6.param_at(s);
            (t - t.round()).abs() < 0.01
        };
        check("Figure 6 spline", &fig6, &near_knot);
        let disk = crate::Disk::new(0.4).expect("valid disk");
        assert_eq!(disk.angle_curvature_slope(1.0).2, 0.0);
    }

    /// The unrolled evaluator is the generic Estrin tree, bit for bit, on both lanes (the
    /// builder pins pieces with `estrin`, queries use the unrolled form).
    #[test]
    fn unrolled_estrin_matches_the_generic_tree_exactly() {
        let mut c = [[0.0; 2]; 16];
        for (k, pair) in c.iter_mut().enumerate() {
            let k = k as f64;
            *pair = [
                (0.37 * k + 0.1).sin() / (1.0 + k),
                (1.3 * k - 0.2).cos() * 0.5f64.powf(k),
            ];
        }
        for lane in 0..2 {
            let a: [f64; 16] = std::array::from_fn(|k| c[k][lane]);
            for i in 0..=64 {
                let y = -1.0 + i as f64 / 32.0 + 1e-3 * (i % 3) as f64;
                assert_eq!(
                    estrin16_lane(&c, lane, y).to_bits(),
                    estrin(&a, y).to_bits()
                );
            }
        }
    }
}
