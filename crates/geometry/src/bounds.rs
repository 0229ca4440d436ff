//! Rigorous enclosures of the curvature over arcs, for searches that must prove where a
//! minimum cannot be (the certified localization).
//!
//! # Method
//!
//! The perimeter is cut into [`BINS`] equal bins. For each bin the arc, widened by a
//! sixty-fourth of a bin on either side, is mapped to the curve parameter through the
//! arc-length table (whose error, `1e-13 L`, is far below the widening), and the curvature
//! is enclosed over that parameter interval by a formula that holds for every point of it:
//!
//! - on an ellipse `k(t) = a b / (b^2 + (a^2 - b^2) sin^2 t)^(3/2)`, with the exact range of
//!   `sin^2 t` over the interval (its ends, and 0 or 1 where a multiple of `pi / 2` lies
//!   inside);
//! - on a cubic spline piece `k = (x' y'' - y' x'') / (x'^2 + y'^2)^(3/2)` by interval
//!   arithmetic, with the exact ranges of the quadratic `x'`, `y'` and the linear `x''`, `y''`
//!   over the interval.
//!
//! Each enclosure is widened by `1e-12` of the curve's largest curvature for rounding. A
//! query over an arc of a bin or more takes the bins it touches from a sparse table (the
//! minimum and maximum over `2^j` consecutive bins), in constant time. An arc narrower than a
//! bin is enclosed on its own, as tightly as the curve varies over it.

use std::f64::consts::{FRAC_PI_2, PI};

use crate::arclen::{ArcLengthMap, Parametric};

/// Bins per perimeter.
pub(crate) const BINS: usize = 512;
/// Relative widening of every enclosure for rounding.
const ROUNDING: f64 = 1e-12;

/// A closed interval `[lo, hi]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Interval {
    pub(crate) lo: f64,
    pub(crate) hi: f64,
}

impl Interval {
    pub(crate) fn new(lo: f64, hi: f64) -> Interval {
        Interval { lo, hi }
    }

    fn hull(self, other: Interval) -> Interval {
        Interval::new(self.lo.min(other.lo), self.hi.max(other.hi))
    }

    fn mul(self, o: Interval) -> Interval {
        let p = [
            self.lo * o.lo,
            self.lo * o.hi,
            self.hi * o.lo,
            self.hi * o.hi,
        ];
        Interval::new(
            p.iter().copied().fold(f64::INFINITY, f64::min),
            p.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        )
    }

    fn sub(self, o: Interval) -> Interval {
        Interval::new(self.lo - o.hi, self.hi - o.lo)
    }

    fn square(self) -> Interval {
        let (a, b) = (self.lo * self.lo, self.hi * self.hi);
        if self.lo <= 0.0 && self.hi >= 0.0 {
            Interval::new(0.0, a.max(b))
        } else {
            Interval::new(a.min(b), a.max(b))
        }
    }
}

/// The range of `c0 + c1 x + c2 x^2` over `[x0, x1]`.
fn quadratic_range(c0: f64, c1: f64, c2: f64, x0: f64, x1: f64) -> Interval {
    let f = |x: f64| c0 + (c1 + c2 * x) * x;
    let mut r = Interval::new(f(x0).min(f(x1)), f(x0).max(f(x1)));
    if c2 != 0.0 {
        let v = -c1 / (2.0 * c2);
        if v > x0 && v < x1 {
            let fv = f(v);
            r = r.hull(Interval::new(fv, fv));
        }
    }
    r
}

/// A parametric curve whose curvature can be enclosed over a parameter interval.
pub(crate) trait Enclose: Parametric {
    /// The parameter's period.
    fn period(&self) -> f64;

    /// An interval holding the curvature at every `t` in `[t0, t1]`, `0 <= t0 <= t1 <=
    /// period`.
    fn enclose(&self, t0: f64, t1: f64) -> Interval;
}

/// The ellipse `(a cos t, b sin t)`.
pub(crate) fn ellipse_enclosure(a: f64, b: f64, t0: f64, t1: f64) -> Interval {
    let s2 = |t: f64| {
        let s = t.sin();
        s * s
    };
    let mut lo = s2(t0).min(s2(t1));
    let mut hi = s2(t0).max(s2(t1));
    // A multiple of pi inside: sin^2 = 0; an odd multiple of pi / 2: sin^2 = 1.
    if (t0 / PI).ceil() <= (t1 / PI).floor() {
        lo = 0.0;
    }
    if ((t0 - FRAC_PI_2) / PI).ceil() <= ((t1 - FRAC_PI_2) / PI).floor() {
        hi = 1.0;
    }
    let (lo, hi) = ((lo - 1e-15).max(0.0), (hi + 1e-15).min(1.0));
    let d = |s: f64| b * b + (a * a - b * b) * s;
    let (d0, d1) = (d(lo), d(hi));
    let (dmin, dmax) = (d0.min(d1), d0.max(d1));
    let k = |d: f64| a * b / (d * d.sqrt());
    Interval::new(k(dmax), k(dmin))
}

/// A cubic piece `p(tau) = c0 + c1 tau + c2 tau^2 + c3 tau^3` over `tau` in `[x0, x1]`.
pub(crate) fn cubic_enclosure(c: &[[f64; 2]; 4], x0: f64, x1: f64) -> Interval {
    // p' = c1 + 2 c2 tau + 3 c3 tau^2, p'' = 2 c2 + 6 c3 tau.
    let d1 = |k: usize| quadratic_range(c[1][k], 2.0 * c[2][k], 3.0 * c[3][k], x0, x1);
    let d2 = |k: usize| {
        let (u, v) = (
            2.0 * c[2][k] + 6.0 * c[3][k] * x0,
            2.0 * c[2][k] + 6.0 * c[3][k] * x1,
        );
        Interval::new(u.min(v), u.max(v))
    };
    let (x1r, y1r, x2r, y2r) = (d1(0), d1(1), d2(0), d2(1));
    let cross = x1r.mul(y2r).sub(y1r.mul(x2r));
    let speed2 = Interval::new(
        x1r.square().lo + y1r.square().lo,
        x1r.square().hi + y1r.square().hi,
    );
    let cube = |s2: f64| s2 * s2.sqrt();
    let (p, q) = (cube(speed2.lo), cube(speed2.hi));
    if p <= 0.0 || !p.is_finite() {
        return Interval::new(f64::NEG_INFINITY, f64::INFINITY);
    }
    let v = [cross.lo / p, cross.lo / q, cross.hi / p, cross.hi / q];
    Interval::new(
        v.iter().copied().fold(f64::INFINITY, f64::min),
        v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    )
}

/// The enclosure over the arc `[s0, s1]` (`s1 - s0` below the perimeter, `s0` within a lap
/// of `[0, L)`), mapped to the parameter through the table.
fn enclose_arc<P: Enclose>(
    map: &ArcLengthMap<P>,
    period: f64,
    kmax: f64,
    s0: f64,
    s1: f64,
) -> Interval {
    let l = map.perimeter();
    let t0 = map.param_at(s0);
    let t1 = map.param_at(s1);
    let e = if s0 < 0.0 || s1 > l || t0 > t1 {
        // The arc crosses the origin point: two parameter intervals.
        map.param
            .enclose(t0.min(period), period)
            .hull(map.param.enclose(0.0, t1.max(0.0)))
    } else {
        map.param.enclose(t0, t1)
    };
    let pad = ROUNDING * kmax.abs().max(e.lo.abs()).max(e.hi.abs());
    Interval::new(e.lo - pad, e.hi + pad)
}

/// The bins' curvature enclosures and their sparse table.
#[derive(Debug, Clone)]
pub(crate) struct CurvatureBounds {
    perimeter: f64,
    bin_width: f64,
    /// `levels[j][i]`: the hull of bins `i .. i + 2^j` (indices past `BINS` wrap), for
    /// `i` in `[0, 2 BINS)`.
    levels: Vec<Vec<Interval>>,
}

impl CurvatureBounds {
    /// The bins of the curve behind `map`.
    pub(crate) fn build<P: Enclose>(map: &ArcLengthMap<P>) -> CurvatureBounds {
        let l = map.perimeter();
        let w = l / BINS as f64;
        let period = map.param.period();
        let (_, kmax) = map.curvature_range();
        let mut bins = Vec::with_capacity(2 * BINS);
        for j in 0..BINS {
            let s0 = j as f64 * w - w / 64.0;
            let s1 = (j + 1) as f64 * w + w / 64.0;
            bins.push(enclose_arc(map, period, kmax, s0, s1));
        }
        Self::from_bins(l, bins)
    }

    fn from_bins(perimeter: f64, mut bins: Vec<Interval>) -> CurvatureBounds {
        bins.extend_from_within(..);
        let mut levels = vec![bins];
        let mut span = 1;
        while 2 * span <= BINS {
            let prev = &levels[levels.len() - 1];
            let next: Vec<Interval> = (0..2 * BINS)
                .map(|i| {
                    let j = (i + span) % (2 * BINS);
                    prev[i].hull(prev[j])
                })
                .collect();
            levels.push(next);
            span *= 2;
        }
        CurvatureBounds {
            perimeter,
            bin_width: perimeter / BINS as f64,
            levels,
        }
    }

    /// An interval holding the curvature at every position of the arc `[s0, s1]`
    /// (`s0 <= s1`, any lap) of the curve behind `map`: from the bins, or for an arc
    /// narrower than a bin from the arc itself (widened by `1e-11 L`, a hundred times the
    /// table's error), as tight as the curve's variation over it.
    pub(crate) fn over<P: Enclose>(&self, map: &ArcLengthMap<P>, s0: f64, s1: f64) -> (f64, f64) {
        let span = s1 - s0;
        let all = &self.levels[self.levels.len() - 1];
        let whole = all[0].hull(all[BINS]);
        let short = span < self.perimeter - 2.0 * self.bin_width;
        if !short || !s0.is_finite() {
            return (whole.lo, whole.hi);
        }
        let r = s0 - (s0 / self.perimeter).floor() * self.perimeter;
        if span < self.bin_width {
            let pad = 1e-11 * self.perimeter;
            let (_, kmax) = map.curvature_range();
            let e = enclose_arc(map, map.param.period(), kmax, r - pad, r + span + pad);
            return (e.lo, e.hi);
        }
        let first = ((r / self.bin_width) as usize).min(BINS - 1);
        // The bins widen by a 64th of their width on either side, which covers the rounding
        // of `first` and `count`.
        let count = ((r + span) / self.bin_width) as usize + 1 - first;
        let count = count.clamp(1, BINS);
        let level = (usize::BITS - 1 - count.leading_zeros()) as usize;
        let table = &self.levels[level];
        let e = table[first].hull(table[first + count - (1 << level)]);
        (e.lo, e.hi)
    }
}

#[cfg(test)]
mod tests {
    use crate::{Curve, Shape, ShapeSpec};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use std::f64::consts::TAU;

    /// Star-shaped splines, convex and not, and ellipses from round to 1:20.
    fn shapes(rng: &mut ChaCha8Rng) -> Vec<Shape> {
        let mut out = Vec::new();
        for (a, b) in [
            (2.0, 1.0),
            (1.0, 1.0 + 1e-6),
            (0.3, 6.0),
            (1e-3, 2e-3),
            (50.0, 2.5),
        ] {
            out.push(ShapeSpec::Ellipse { a, b }.build().expect("ellipse"));
        }
        while out.len() < 17 {
            let n = rng.random_range(5..40);
            let wobble = rng.random_range(0.0..0.35);
            let points: Vec<(f64, f64)> = (0..n)
                .map(|i| {
                    let t = TAU * i as f64 / n as f64;
                    let r = 1.0 + wobble * (rng.random::<f64>() - 0.5);
                    (r * t.cos(), r * t.sin())
                })
                .collect();
            if let Ok(spline) = (ShapeSpec::ClosedSpline { points }).build() {
                out.push(spline);
            }
        }
        out
    }

    /// On random arcs of every length, every curvature sampled densely lies in the
    /// enclosure, and short arcs get enclosures not much wider than what the curvature does
    /// over a bin.
    #[test]
    fn every_sampled_curvature_lies_in_the_enclosure() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut concave = 0;
        for shape in shapes(&mut rng) {
            let l = shape.perimeter();
            let (kmin, kmax) = shape.curvature_range();
            concave += usize::from(kmin < 0.0);
            for trial in 0..400 {
                let s0 = (rng.random::<f64>() - 0.5) * 6.0 * l;
                let span = match trial % 4 {
                    0 => rng.random::<f64>() * l * 1e-6,
                    1 => rng.random::<f64>() * l * 1e-2,
                    2 => rng.random::<f64>() * l * 0.3,
                    _ => rng.random::<f64>() * l * 1.5,
                };
                let (lo, hi) = shape.curvature_enclosure(s0, s0 + span);
                assert!(lo <= hi && lo.is_finite() && hi.is_finite());
                for j in 0..=64 {
                    let s = s0 + span * j as f64 / 64.0;
                    let k = shape.curvature(s);
                    assert!(
                        lo <= k && k <= hi,
                        "{:?}: k({s}) = {k} outside [{lo}, {hi}] of [{s0}, {}]",
                        shape.spec(),
                        s0 + span
                    );
                }
                if trial % 4 == 0 {
                    // Tight to a few bins' worth of the curvature's variation.
                    let width = hi - lo;
                    assert!(
                        width <= 0.1 * (kmax - kmin) + 1e-9 * kmax.abs(),
                        "{:?}: a short arc's enclosure is {width} wide",
                        shape.spec()
                    );
                }
            }
            // The whole curve's enclosure holds the sampled range.
            let (lo, hi) = shape.curvature_enclosure(0.0, l);
            assert!(lo <= kmin && kmax <= hi);
        }
        assert!(concave >= 2, "only {concave} concave splines were drawn");
    }

    /// A disk's enclosure is its curvature.
    #[test]
    fn a_disk_has_its_curvature() {
        let d = ShapeSpec::Disk { radius: 0.5 }.build().expect("disk");
        assert_eq!(d.curvature_enclosure(0.3, 1.0), (2.0, 2.0));
    }
}
