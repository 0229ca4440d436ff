//! TEMPORARY: antipodal pairs until the geometry layer's `antipodal_pairs` lands.

use crate::plan::PairTarget;
use rollgrasp_geometry::{Curve, Shape, cross, wrap};

pub(crate) fn antipodal_pairs(object: &Shape) -> Vec<PairTarget> {
    let l = object.perimeter();
    let n = 400;
    let f = |s: f64, t: f64| {
        let a = object.eval(s);
        let b = object.eval(t);
        let d = b.point - a.point;
        (
            cross(a.normal(), d),
            cross(b.normal(), d),
            a.normal().dot(&d),
            b.normal().dot(&d),
        )
    };
    let mut out: Vec<PairTarget> = Vec::new();
    let h = l / n as f64;
    for i in 0..n {
        for j in 0..n {
            let (s0, t0) = (i as f64 * h, j as f64 * h);
            if wrap(t0 - s0, l) < 0.05 * l || wrap(s0 - t0, l) < 0.05 * l {
                continue;
            }
            let c = [f(s0, t0), f(s0 + h, t0), f(s0, t0 + h), f(s0 + h, t0 + h)];
            let ch = |k: usize| {
                let v: Vec<f64> = c.iter().map(|x| if k == 0 { x.0 } else { x.1 }).collect();
                v.iter().any(|x| *x <= 0.0) && v.iter().any(|x| *x >= 0.0)
            };
            if !(ch(0) && ch(1)) {
                continue;
            }
            let (mut s, mut t) = (s0 + 0.5 * h, t0 + 0.5 * h);
            let mut ok = false;
            for _ in 0..30 {
                let (a, b, _, _) = f(s, t);
                let e = 1e-7;
                let (as_, bs, _, _) = f(s + e, t);
                let (at, bt, _, _) = f(s, t + e);
                let (j11, j12, j21, j22) =
                    ((as_ - a) / e, (at - a) / e, (bs - b) / e, (bt - b) / e);
                let det = j11 * j22 - j12 * j21;
                if det.abs() < 1e-14 {
                    break;
                }
                let ds = -(j22 * a - j12 * b) / det;
                let dt = -(-j21 * a + j11 * b) / det;
                s += ds.clamp(-h, h);
                t += dt.clamp(-h, h);
                if ds.abs() + dt.abs() < 1e-13 {
                    ok = true;
                    break;
                }
            }
            let (_, _, na, nb) = f(s, t);
            if !ok || na <= 0.0 || nb >= 0.0 {
                continue;
            }
            let (s, t) = (wrap(s, l), wrap(t, l));
            let (s, t) = if s < t { (s, t) } else { (t, s) };
            if out
                .iter()
                .any(|p| (p.s - s).abs() < 1e-6 * l && (p.s_bar - t).abs() < 1e-6 * l)
            {
                continue;
            }
            let width = (object.point(t) - object.point(s)).norm();
            out.push(PairTarget { s, s_bar: t, width });
        }
    }
    out
}
