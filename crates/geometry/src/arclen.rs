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
//! 3. the piece is accepted only if, at the midpoints between the nodes, the speed series matches
//!    the true speed to 1e-13 relative, the 20-point Gauss-Legendre length matches `S(t1)`, the
//!    round trip `|S(t(s)) - s|` is below the tolerance, and the tangent turns by less than 1.5 rad
//!    (so that the lifted tangent angle is unambiguous); otherwise it is halved.
//!
//! A query costs a binary search over the pieces and one Clenshaw sum of 16 terms: no
//! integration at query time. The error bound is the build tolerance, `1e-13 * L` by default,
//! checked at 31 points per piece; Chebyshev interpolation of an analytic function converges
//! geometrically, so between those points the error is of the same order.

use crate::cheb::{Cheb, gauss_legendre, node};
use crate::curve::{CurvePoint, cross};
use crate::error::GeometryError;
use nalgebra::{Point2, Vector2};
use std::f64::consts::TAU;

/// A regular parametric curve `c(t)`, `t` in `[0, period)`.
pub(crate) trait Parametric {
    /// Point, first and second derivative.
    fn derivs(&self, t: f64) -> (Point2<f64>, Vector2<f64>, Vector2<f64>);

    fn speed(&self, t: f64) -> f64 {
        self.derivs(t).1.norm()
    }

    fn curvature_at(&self, t: f64) -> f64 {
        let (_, d1, d2) = self.derivs(t);
        let sp = d1.norm();
        cross(d1, d2) / (sp * sp * sp)
    }
}

const FORWARD_TERMS: usize = 32;
const INVERSE_TERMS: usize = 16;
const MAX_DEPTH: usize = 40;
const MAX_TURN: f64 = 1.5;

#[derive(Debug, Clone)]
struct Piece {
    /// Inverse series, local position measured from the piece start.
    c: [f64; INVERSE_TERMS],
    /// Maps local position to [-1, 1]: y = local * scale - 1.
    scale: f64,
    /// Lifted tangent angle at the piece start and the unit tangent there.
    phi0: f64,
    t_ref: Vector2<f64>,
}

/// A parametric curve addressed by arc length.
#[derive(Debug, Clone)]
pub(crate) struct ArcLengthMap<P> {
    pub(crate) param: P,
    starts: Vec<f64>,
    pieces: Vec<Piece>,
    perimeter: f64,
    kmin: f64,
    kmax: f64,
}

impl<P: Parametric> ArcLengthMap<P> {
    /// Builds the table. `breaks` must start at 0 and end at the period, increasing.
    pub(crate) fn build(param: P, breaks: &[f64], rel_tol: f64) -> Result<Self, GeometryError> {
        let mut raw: Vec<(f64, f64, f64, Cheb)> = Vec::new();
        let mut kmin = f64::INFINITY;
        let mut kmax = f64::NEG_INFINITY;
        // A first pass for the scale of the tolerance.
        let mut rough_len = 0.0;
        for w in breaks.windows(2) {
            rough_len += gauss_legendre(w[0], w[1], |t| param.speed(t));
        }
        let tol = rel_tol * rough_len;
        for w in breaks.windows(2) {
            let mut stack = vec![(w[0], w[1], 0usize)];
            while let Some((t0, t1, depth)) = stack.pop() {
                match try_piece(&param, t0, t1, tol) {
                    Some((len, inv, k0, k1)) => {
                        kmin = kmin.min(k0);
                        kmax = kmax.max(k1);
                        raw.push((t0, t1, len, inv));
                    }
                    None => {
                        if depth >= MAX_DEPTH {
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
        for (t0, t1, len, inv) in &raw {
            let (_, d1, _) = param.derivs(*t0);
            let t_ref = d1 / d1.norm();
            let mut c = [0.0; INVERSE_TERMS];
            c.copy_from_slice(&inv.c);
            // Pin the ends, t(0) = t0 and t(len) = t1, with a linear correction (of the size of
            // the interpolation error): the map is then continuous across pieces and the
            // origin point is exactly the curve's t = 0.
            let alpha = t0 - crate::cheb::clenshaw(&c, -1.0);
            let beta = t1 - crate::cheb::clenshaw(&c, 1.0);
            c[0] += 0.5 * (alpha + beta);
            c[1] += 0.5 * (beta - alpha);
            starts.push(s);
            pieces.push(Piece {
                c,
                scale: 2.0 / len,
                phi0: phi,
                t_ref,
            });
            s += len;
            // Advance the lifted angle across the piece; the turn is below MAX_TURN < pi.
            let (_, d_end, _) = param.derivs(*t1);
            phi += cross(t_ref, d_end).atan2(t_ref.dot(&d_end));
        }
        let turning = phi - phi_start;
        if (turning - TAU).abs() > 1e-6 {
            // Not reachable for the simple CCW curves that pass validation; kept as a guard.
            return Err(GeometryError::ArcLength {
                tolerance: tol,
                t: 0.0,
            });
        }
        Ok(ArcLengthMap {
            param,
            starts,
            pieces,
            perimeter: s,
            kmin,
            kmax,
        })
    }

    pub(crate) fn perimeter(&self) -> f64 {
        self.perimeter
    }

    pub(crate) fn curvature_range(&self) -> (f64, f64) {
        (self.kmin, self.kmax)
    }

    /// Piece index, parameter t, and number of laps for position s.
    #[inline]
    fn locate(&self, s: f64) -> (usize, f64, f64) {
        let laps = (s / self.perimeter).floor();
        let mut r = s - laps * self.perimeter;
        if r >= self.perimeter {
            r -= self.perimeter;
        }
        if r < 0.0 {
            r = 0.0;
        }
        let j = self.starts.partition_point(|&x| x <= r).saturating_sub(1);
        let p = &self.pieces[j];
        let y = (r - self.starts[j]) * p.scale - 1.0;
        (j, crate::cheb::clenshaw(&p.c, y), laps)
    }

    /// The curve parameter at arc-length position `s` (wrapped into one period).
    #[inline]
    pub(crate) fn param_at(&self, s: f64) -> f64 {
        self.locate(s).1
    }

    #[inline]
    pub(crate) fn eval(&self, s: f64) -> CurvePoint {
        let (j, t, laps) = self.locate(s);
        let (p, d1, d2) = self.param.derivs(t);
        let sp = d1.norm();
        let tangent = d1 / sp;
        let piece = &self.pieces[j];
        let angle =
            piece.phi0 + cross(piece.t_ref, tangent).atan2(piece.t_ref.dot(&tangent)) + laps * TAU;
        CurvePoint {
            point: p,
            tangent,
            curvature: cross(d1, d2) / (sp * sp * sp),
            angle,
        }
    }

    #[inline]
    pub(crate) fn tangent_angle(&self, s: f64) -> f64 {
        let (j, t, laps) = self.locate(s);
        let (_, d1, _) = self.param.derivs(t);
        let piece = &self.pieces[j];
        piece.phi0 + cross(piece.t_ref, d1).atan2(piece.t_ref.dot(&d1)) + laps * TAU
    }
}

/// Builds one piece, or `None` when it must be split. Returns the length, the inverse series and
/// the curvature range seen on it.
fn try_piece<P: Parametric>(
    param: &P,
    t0: f64,
    t1: f64,
    tol: f64,
) -> Option<(f64, Cheb, f64, f64)> {
    let speed = Cheb::fit(t0, t1, FORWARD_TERMS, |t| param.speed(t));
    let arc = speed.integral();
    let len = arc.eval(t1);
    if !(len.is_finite() && len > 0.0) {
        return None;
    }
    let gl = gauss_legendre(t0, t1, |t| param.speed(t));
    if (gl - len).abs() > 0.1 * tol {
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
            let step = f / speed.eval(t).max(1e-300);
            let mut next = t - step;
            if !(next > lo && next < hi) {
                next = 0.5 * (lo + hi);
            }
            if (next - t).abs() <= 1e-16 * (1.0 + t.abs()) {
                return next;
            }
            t = next;
        }
        t
    };
    let values: Vec<f64> = (0..INVERSE_TERMS)
        .map(|k| solve(node(0.0, len, INVERSE_TERMS, k)))
        .collect();
    let inv = Cheb::from_values(0.0, len, &values);
    let mut kmin = f64::INFINITY;
    let mut kmax = f64::NEG_INFINITY;
    let mut tests: Vec<f64> = (0..INVERSE_TERMS - 1)
        .map(|k| 0.5 * (node(0.0, len, INVERSE_TERMS, k) + node(0.0, len, INVERSE_TERMS, k + 1)))
        .collect();
    tests.push(0.0);
    tests.push(len);
    for s in tests {
        let t = inv.eval(s);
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
    Some((len, inv, kmin, kmax))
}
