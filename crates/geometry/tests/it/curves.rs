//! The curves against independent references: arc-length inversion, tangent angle and total
//! curvature, derivatives, the ellipse perimeter. The references are computed here: the
//! periodic cubic spline through the points with knots `t_i = i` from its own equations, arc
//! length and total curvature by Gauss-Legendre quadrature in the curve parameter, the ellipse
//! perimeter by the AGM.

use crate::common;
use nalgebra::Vector2;
use proptest::prelude::*;
use rollgrasp_geometry::{ClosedSpline, Curve, Ellipse, FIGURE6_POINTS, cross};
use rollgrasp_test_support::tolerance::{ARC_LENGTH_RELATIVE, ROUNDING};
use std::f64::consts::{PI, TAU};

/// A parametric reference curve: `c'(t)`, `c''(t)` and the point.
trait Reference {
    fn period(&self) -> f64;
    /// Breakpoints where the curve is only C2 (quadrature panels must not straddle them).
    fn breaks(&self) -> Vec<f64>;
    fn d(&self, t: f64) -> (Vector2<f64>, Vector2<f64>, Vector2<f64>);
}

struct RefEllipse(f64, f64);

impl Reference for RefEllipse {
    fn period(&self) -> f64 {
        TAU
    }
    fn breaks(&self) -> Vec<f64> {
        (0..=16).map(|i| TAU * i as f64 / 16.0).collect()
    }
    fn d(&self, t: f64) -> (Vector2<f64>, Vector2<f64>, Vector2<f64>) {
        let (a, b) = (self.0, self.1);
        (
            Vector2::new(a * t.cos(), b * t.sin()),
            Vector2::new(-a * t.sin(), b * t.cos()),
            Vector2::new(-a * t.cos(), -b * t.sin()),
        )
    }
}

/// The periodic cubic spline through the points with knots `t_i = i`, from the
/// second-derivative form, solved by dense Gaussian elimination (independent of the crate's
/// Sherman-Morrison solve).
struct RefSpline {
    y: Vec<Vector2<f64>>,
    m: Vec<Vector2<f64>>,
}

impl RefSpline {
    fn new(points: &[(f64, f64)]) -> RefSpline {
        let y: Vec<Vector2<f64>> = points.iter().map(|&(x, y)| Vector2::new(x, y)).collect();
        let n = y.len();
        let mut a = vec![vec![0.0f64; n]; n];
        let mut rhs: Vec<Vector2<f64>> = vec![Vector2::zeros(); n];
        for i in 0..n {
            a[i][(i + n - 1) % n] += 1.0;
            a[i][i] += 4.0;
            a[i][(i + 1) % n] += 1.0;
            rhs[i] = (y[(i + 1) % n] - y[i] * 2.0 + y[(i + n - 1) % n]) * 6.0;
        }
        for col in 0..n {
            let piv = (col..n)
                .max_by(|&p, &q| a[p][col].abs().total_cmp(&a[q][col].abs()))
                .expect("non-empty");
            a.swap(col, piv);
            rhs.swap(col, piv);
            for r in col + 1..n {
                let f = a[r][col] / a[col][col];
                let pivot_row = a[col].clone();
                for (x, p) in a[r].iter_mut().zip(&pivot_row).skip(col) {
                    *x -= f * p;
                }
                let v = rhs[col] * f;
                rhs[r] -= v;
            }
        }
        let mut m = vec![Vector2::zeros(); n];
        for r in (0..n).rev() {
            let mut v = rhs[r];
            for (mk, ark) in m.iter().zip(&a[r]).skip(r + 1) {
                v -= mk * *ark;
            }
            m[r] = v / a[r][r];
        }
        RefSpline { y, m }
    }
}

impl Reference for RefSpline {
    fn period(&self) -> f64 {
        self.y.len() as f64
    }
    fn breaks(&self) -> Vec<f64> {
        (0..=self.y.len()).map(|i| i as f64).collect()
    }
    fn d(&self, t: f64) -> (Vector2<f64>, Vector2<f64>, Vector2<f64>) {
        let n = self.y.len();
        let t = t.rem_euclid(n as f64);
        let i = (t.floor() as usize).min(n - 1);
        let j = (i + 1) % n;
        let u = t - i as f64;
        let v = 1.0 - u;
        let (m0, m1, y0, y1) = (self.m[i], self.m[j], self.y[i], self.y[j]);
        let p = m0 * (v * v * v / 6.0)
            + m1 * (u * u * u / 6.0)
            + (y0 - m0 / 6.0) * v
            + (y1 - m1 / 6.0) * u;
        let d1 = -m0 * (v * v / 2.0) + m1 * (u * u / 2.0) - (y0 - m0 / 6.0) + (y1 - m1 / 6.0);
        let d2 = m0 * v + m1 * u;
        (p, d1, d2)
    }
}

/// Gauss-Legendre nodes and weights of order n on [-1, 1], by Newton on P_n.
fn gauss(n: usize) -> Vec<(f64, f64)> {
    (0..n)
        .map(|i| {
            let mut x = (PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
            let mut dp = 0.0;
            for _ in 0..100 {
                let (mut p0, mut p1) = (1.0, x);
                for k in 2..=n {
                    let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                    p0 = p1;
                    p1 = p2;
                }
                dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
                let dx = p1 / dp;
                x -= dx;
                if dx.abs() < 1e-16 {
                    break;
                }
            }
            (x, 2.0 / ((1.0 - x * x) * dp * dp))
        })
        .collect()
}

/// Integral of `f` over `[a, b]` in the reference parameter: panels at the breaks, each split
/// in 4, 20-point Gauss-Legendre on each.
fn integrate<R: Reference>(r: &R, a: f64, b: f64, f: impl Fn(f64) -> f64) -> f64 {
    let g = gauss(20);
    let mut cuts = vec![a];
    let period = r.period();
    let laps = (a / period).floor();
    for lap in 0..=((b - a) / period).ceil() as i64 + 1 {
        for &k in &r.breaks() {
            let x = k + (laps + lap as f64) * period;
            if x > a && x < b {
                cuts.push(x);
            }
        }
    }
    cuts.push(b);
    cuts.sort_by(f64::total_cmp);
    let mut sum = 0.0;
    for w in cuts.windows(2) {
        for q in 0..4 {
            let lo = w[0] + (w[1] - w[0]) * q as f64 / 4.0;
            let hi = w[0] + (w[1] - w[0]) * (q + 1) as f64 / 4.0;
            let (m, h) = (0.5 * (lo + hi), 0.5 * (hi - lo));
            sum += g.iter().map(|(x, wt)| wt * f(m + h * x)).sum::<f64>() * h;
        }
    }
    sum
}

fn arc_length<R: Reference>(r: &R, a: f64, b: f64) -> f64 {
    integrate(r, a, b, |t| r.d(t).1.norm())
}

fn turning<R: Reference>(r: &R, a: f64, b: f64) -> f64 {
    integrate(r, a, b, |t| {
        let (_, d1, d2) = r.d(t);
        cross(d1, d2) / d1.norm_squared()
    })
}

/// Every check of the curve against its independent reference. `param_at` is the crate's
/// arc-length inverse.
fn check_curve<C: Curve, R: Reference>(c: &C, r: &R, param_at: impl Fn(f64) -> f64) {
    let l = c.perimeter();
    let l_ref = arc_length(r, 0.0, r.period());
    assert!(
        (l - l_ref).abs() <= ARC_LENGTH_RELATIVE * l_ref,
        "perimeter {l} vs {l_ref}"
    );
    for i in 0..37 {
        let s = l * (i as f64 + 0.123) / 37.0;
        let t = param_at(s);
        // Arc-length inversion: the exact length up to t(s) is s.
        let s_ref = arc_length(r, 0.0, t);
        assert!(
            (s_ref - s).abs() <= ARC_LENGTH_RELATIVE * l,
            "s {s}: S(t(s)) = {s_ref}"
        );
        let (p, d1, d2) = r.d(t);
        let e = c.eval(s);
        assert!((e.point.coords - p).norm() <= 1e-12 * l, "point at {s}");
        assert!(
            (e.tangent - d1.normalize()).norm() <= 1e-12,
            "tangent at {s}"
        );
        let k = cross(d1, d2) / d1.norm().powi(3);
        assert!(
            (e.curvature - k).abs() <= 1e-9 * (1.0 + k.abs()),
            "curvature at {s}"
        );
        // Total curvature against quadrature of the curvature, also across laps.
        for (a, b, laps) in [
            (0.0, s, 0.0),
            (s, l, 0.0),
            (s, s + 2.0 * l, 2.0),
            (s, 0.0, 0.0),
        ] {
            let (ta, tb) = (param_at(a), if b >= l { r.period() } else { param_at(b) });
            let quad = if b >= a {
                turning(r, ta, tb)
            } else {
                -turning(r, tb, ta)
            };
            let expected = if laps > 0.0 { laps * TAU } else { quad };
            let phi = c.total_curvature(a, b);
            assert!(
                (phi - expected).abs() <= 1e-10,
                "Phi({a}, {b}) = {phi} vs {expected}"
            );
        }
    }
    // Finite differences of the curve itself, with steps scaled to the sharpest bend so that
    // truncation (~ (k h)^2) and rounding (~ eps / h, eps / h^2) both stay small.
    let (kmin, kmax) = c.curvature_range();
    let bend = kmin.abs().max(kmax.abs()).max(1.0 / l);
    let h = 1e-4 / bend;
    let h2 = 1e-3 / bend;
    for i in 0..23 {
        let s = l * (i as f64 + 0.37) / 23.0;
        let e = c.eval(s);
        let fd_t = (c.point(s + h) - c.point(s - h)) / (2.0 * h);
        assert!((fd_t - e.tangent).norm() <= 1e-7, "tangent vs FD at {s}");
        let (pm, pp) = (c.point(s - h2), c.point(s + h2));
        let fd_kn = (pp - e.point * 2.0 + pm.coords) / (h2 * h2);
        let kn = e.normal() * e.curvature;
        assert!((fd_kn - kn).norm() <= 1e-5 * bend, "k N vs FD at {s}");
        let fd_k = (c.tangent_angle(s + h) - c.tangent_angle(s - h)) / (2.0 * h);
        assert!(
            (fd_k - e.curvature).abs() <= 1e-6 * bend,
            "phi' vs k at {s}"
        );
        assert!((e.tangent.norm() - 1.0).abs() <= 1e-14);
        assert!((e.normal().dot(&e.tangent)).abs() <= 1e-15);
    }
}

fn check_phi_laws<C: Curve>(c: &C, a: f64, b: f64, d: f64) {
    let l = c.perimeter();
    let lap = c.total_curvature(a, a + l);
    assert!((lap - TAU).abs() <= ROUNDING, "one lap from {a}: {lap}");
    let back = c.total_curvature(a + l, a);
    assert!(
        (back + TAU).abs() <= ROUNDING,
        "one lap backwards from {a}: {back}"
    );
    let sum = c.total_curvature(a, b) + c.total_curvature(b, d);
    let whole = c.total_curvature(a, d);
    assert!(
        (sum - whole).abs() <= 1e-12 * (1.0 + whole.abs()),
        "additivity {sum} vs {whole}"
    );
    // Periodicity of the point with the perimeter.
    assert!((c.point(a) - c.point(a + 3.0 * l)).norm() <= 1e-12 * l);
}

#[test]
fn figure6_spline_against_reference() {
    let c = ClosedSpline::new(&FIGURE6_POINTS).expect("valid");
    check_curve(&c, &RefSpline::new(&FIGURE6_POINTS), |s| c.param_at(s));
    // The origin point is the first point; every point is interpolated.
    assert!((c.point(0.0) - nalgebra::Point2::new(2.01, 0.0)).norm() < 1e-13);
    check_phi_laws(&c, -3.3, 17.2, 4.4);
}

#[test]
fn ellipse_against_reference() {
    for (a, b) in [(2.0, 1.0), (1.0, 3.0), (5.0, 0.2)] {
        let e = Ellipse::new(a, b).expect("valid");
        check_curve(&e, &RefEllipse(a, b), |s| e.param_at(s));
        check_phi_laws(&e, 0.7, -12.0, 31.0);
    }
}

/// Complete elliptic integral of the second kind `E(m)` by the arithmetic-geometric mean:
/// `E = K (1 - sum 2^(n-1) c_n^2)`, `K = pi / (2 AGM(1, sqrt(1 - m)))`.
fn elliptic_e(m: f64) -> f64 {
    let (mut a, mut b) = (1.0f64, (1.0 - m).sqrt());
    let mut sum = 0.5 * m;
    let mut pow = 0.5;
    for _ in 0..40 {
        let c = 0.5 * (a - b);
        let (an, bn) = (0.5 * (a + b), (a * b).sqrt());
        pow *= 2.0;
        sum += pow * c * c;
        a = an;
        b = bn;
        if c.abs() < 1e-17 {
            break;
        }
    }
    PI / (2.0 * a) * (1.0 - sum)
}

#[test]
fn ellipse_perimeter_matches_elliptic_integral() {
    // The AGM itself against a known value: E(1/2) = 1.3506438810476755...
    assert!((elliptic_e(0.5) - 1.350_643_881_047_675_5).abs() < 1e-15);
    for (a, b) in [(2.0, 1.0), (1.0, 2.0), (3.0, 2.9), (10.0, 0.1), (1.0, 1.0)] {
        let e = Ellipse::new(a, b).expect("valid");
        let (big, small) = (f64::max(a, b), f64::min(a, b));
        let exact = 4.0 * big * elliptic_e(1.0 - (small / big).powi(2));
        let rel = (e.perimeter() - exact).abs() / exact;
        assert!(
            rel <= 1e-12,
            "a {a}, b {b}: {} vs {exact} ({rel:e})",
            e.perimeter()
        );
    }
}

proptest! {
    #![proptest_config(common::config(16))]

    #[test]
    fn random_ellipses(a in 0.1f64..10.0, ratio in 0.05f64..1.0, x in -20.0f64..20.0, y in -20.0f64..20.0, z in -20.0f64..20.0) {
        let e = Ellipse::new(a, a * ratio).expect("valid");
        check_curve(&e, &RefEllipse(a, a * ratio), |s| e.param_at(s));
        check_phi_laws(&e, x, y, z);
    }

    #[test]
    fn random_star_splines(h in common::harmonics(0.3), n in 6usize..20, rot in 0.0..TAU, x in -20.0f64..20.0, y in -20.0f64..20.0, z in -20.0f64..20.0) {
        let pts = common::star_points(&h, n, rot);
        let c = ClosedSpline::new(&pts);
        prop_assume!(c.is_ok());
        let c = c.expect("checked");
        check_curve(&c, &RefSpline::new(&pts), |s| c.param_at(s));
        check_phi_laws(&c, x, y, z);
    }
}
