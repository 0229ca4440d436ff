//! Where a boundary's curvature is not smooth, and when a contact crosses such a point.
//!
//! A `ClosedSpline` is C2: its curvature is continuous but its derivative jumps at the knots
//! (the cubic pieces' third derivatives differ). The ODE path's right-hand side
//! `(omega_object - omega) / (k_alpha + k_beta)` then has a corner wherever a contact passes a
//! knot, and a Runge-Kutta step across a corner is only second-order accurate while its error
//! estimate, built from the same stages, can miss it (a Dop853 step of 0.2 s across a knot
//! leaves an 8.6e-9 error at rtol = atol = 1e-13). So the integrator is stopped at every
//! crossing, as at a `Steps` breakpoint.

use rollgrasp_geometry::{Curve, Shape};

/// A knot is only a crossing when it lies more than this fraction of the perimeter inside a
/// step. Straddling a corner by a distance `d` costs an error of order `jump(k') d^2 / K`:
/// about 1e-16 here, far below the ODE tolerances, and the located restart points sit within
/// this distance of their knot, so a restart never finds the knot it starts from again.
pub(crate) const KNOT_SLACK: f64 = 1e-10;

/// The arc-length positions in `[0, L)` where a shape's curvature has a corner, increasing: the
/// knots of a `ClosedSpline` (0 included, its origin point), none for disks and ellipses.
///
/// Found from the spline's public arc-length inverse: knot `k` is where the spline parameter
/// `param_at(s)` reaches `k`, a bracketed monotone root solved to rounding.
pub(crate) fn knot_positions(shape: &Shape) -> Vec<f64> {
    let Shape::ClosedSpline(c) = shape else {
        return Vec::new();
    };
    let n = c.points().len();
    let l = c.perimeter();
    let mut out = Vec::with_capacity(n);
    out.push(0.0);
    let mut lo = 0.0;
    for k in 1..n {
        let target = k as f64;
        // `param_at` increases from 0 to n over [0, L) (it wraps to 0 at L, so the upper end
        // uses the limit n).
        let (mut a, mut fa) = (lo, c.param_at(lo) - target);
        let (mut b, mut fb) = (l, n as f64 - target);
        let mut side = 0i8;
        let mut x = a;
        for _ in 0..200 {
            if !(fa < 0.0 && fb > 0.0) || (b - a) <= 4.0 * f64::EPSILON * l {
                x = if fa.abs() <= fb.abs() { a } else { b };
                break;
            }
            // Illinois: a secant step, halving the weight of an end kept twice in a row.
            x = (a * fb - b * fa) / (fb - fa);
            if !(x > a && x < b) {
                x = 0.5 * (a + b);
            }
            let fx = c.param_at(x) - target;
            if fx == 0.0 {
                break;
            }
            if fx < 0.0 {
                a = x;
                fa = fx;
                if side == -1 {
                    fb *= 0.5;
                }
                side = -1;
            } else {
                b = x;
                fb = fx;
                if side == 1 {
                    fa *= 0.5;
                }
                side = 1;
            }
        }
        out.push(x);
        lo = x;
    }
    out
}

/// The first knot position (unwrapped: a knot plus whole laps of `period`) met when moving
/// from `a` to `b`, if one lies strictly inside, more than `slack` away from both ends.
pub(crate) fn first_crossing(
    knots: &[f64],
    period: f64,
    a: f64,
    b: f64,
    slack: f64,
) -> Option<f64> {
    if knots.is_empty() || !((b - a).abs() > 2.0 * slack) {
        return None;
    }
    let (lo, hi) = (a.min(b) + slack, a.max(b) - slack);
    if b > a {
        let m0 = (lo / period).floor();
        // Knot 0 is a knot, so the next lap's first knot bounds the search.
        for m in [m0, m0 + 1.0] {
            for &q in knots {
                let v = q + m * period;
                if v >= lo {
                    return (v <= hi).then_some(v);
                }
            }
        }
    } else {
        let m0 = (hi / period).floor();
        for m in [m0, m0 - 1.0] {
            for &q in knots.iter().rev() {
                let v = q + m * period;
                if v <= hi {
                    return (v >= lo).then_some(v);
                }
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use rollgrasp_geometry::{ClosedSpline, Disk, Ellipse, FIGURE6_POINTS};

    #[test]
    fn spline_knots_are_where_the_parameter_is_whole_and_the_curvature_bends() {
        let c = ClosedSpline::new(&FIGURE6_POINTS).expect("figure 6 spline");
        let shape = Shape::ClosedSpline(c.clone());
        let knots = knot_positions(&shape);
        assert_eq!(knots.len(), FIGURE6_POINTS.len());
        let l = c.perimeter();
        for (k, &s) in knots.iter().enumerate() {
            assert!((0.0..l).contains(&s));
            if k > 0 {
                assert!(s > knots[k - 1]);
                assert!((c.param_at(s) - k as f64).abs() < 1e-12, "knot {k}");
            }
            // One-sided slopes of the curvature differ at a knot (the third derivative
            // jumps), and agree half-way between knots.
            let slope_jump = |x: f64| {
                let h = 1e-4;
                let left = (c.curvature(x) - c.curvature(x - h)) / h;
                let right = (c.curvature(x + h) - c.curvature(x)) / h;
                (right - left).abs()
            };
            let next = knots.get(k + 1).copied().unwrap_or(l);
            let mid = 0.5 * (s + next);
            assert!(
                slope_jump(s) > 100.0 * slope_jump(mid),
                "knot {k} at {s}: {} vs {}",
                slope_jump(s),
                slope_jump(mid)
            );
        }
    }

    #[test]
    fn smooth_shapes_have_no_knots() {
        let d = Shape::Disk(Disk::new(0.4).expect("disk"));
        let e = Shape::Ellipse(Ellipse::new(2.0, 1.0).expect("ellipse"));
        assert!(knot_positions(&d).is_empty());
        assert!(knot_positions(&e).is_empty());
    }

    #[test]
    fn crossings_are_found_in_either_direction_and_across_laps() {
        let knots = [0.0, 1.0, 2.5];
        let l = 4.0;
        assert_eq!(first_crossing(&knots, l, 0.5, 2.0, 1e-9), Some(1.0));
        assert_eq!(first_crossing(&knots, l, 2.0, 0.5, 1e-9), Some(1.0));
        assert_eq!(first_crossing(&knots, l, 3.0, 4.5, 1e-9), Some(4.0));
        assert_eq!(first_crossing(&knots, l, -0.5, -3.0, 1e-9), Some(-1.5));
        assert_eq!(first_crossing(&knots, l, 7.0, 9.2, 1e-9), Some(8.0));
        assert_eq!(first_crossing(&knots, l, 1.1, 2.4, 1e-9), None);
        // A knot at (or within the slack of) either end is not a crossing.
        assert_eq!(first_crossing(&knots, l, 1.0, 2.0, 1e-9), None);
        assert_eq!(first_crossing(&knots, l, 0.5, 1.0 + 1e-10, 1e-9), None);
        assert_eq!(first_crossing(&[], l, 0.5, 2.0, 1e-9), None);
    }
}
