//! Antipodal pairs: positions whose inward normals are opposite and lie along their chord
//! (paper section 4 and footnote 2).

use crate::curve::{Curve, periodic_distance, wrap};
use crate::error::GeometryError;
use std::f64::consts::{PI, TAU};

/// One antipodal pair of a closed curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AntipodalPair {
    /// The first position, in `[0, L)`, below `s_bar`.
    pub s: f64,
    /// The second position, in `[0, L)`.
    pub s_bar: f64,
    /// The distance between the two points.
    pub width: f64,
}

/// Largest turn of the tangent over one grid cell.
const MAX_TURN_PER_CELL: f64 = 0.05;
/// Fewest grid cells around the whole curve.
const MIN_CELLS: usize = 128;
/// Most inflection points: the search's branches are the pairs of monotone pieces between
/// them.
const MAX_INFLECTIONS: usize = 400;
/// Most grid cells: guards against absurd curvature bounds.
const MAX_CELLS: usize = 1 << 16;

/// A monotone piece of the tangent angle, sampled at grid nodes.
struct Piece {
    /// Node positions, increasing (may run past L for the piece that wraps).
    s: Vec<f64>,
    /// Lifted tangent angle at the nodes, strictly monotone.
    phi: Vec<f64>,
    /// +1 where the curvature is positive on the piece, -1 where negative.
    direction: f64,
}

impl Piece {
    fn range(&self) -> (f64, f64) {
        let a = self.phi[0];
        let b = self.phi[self.phi.len() - 1];
        (a.min(b), a.max(b))
    }

    /// The position where the piece's tangent angle is `theta` (within the range), by linear
    /// interpolation between nodes.
    fn invert(&self, theta: f64) -> f64 {
        let n = self.phi.len();
        // Nodes in increasing angle order: index map.
        let key = |k: usize| -> f64 {
            if self.direction > 0.0 {
                self.phi[k]
            } else {
                self.phi[n - 1 - k]
            }
        };
        let mut lo = 0usize;
        let mut hi = n - 1;
        while hi - lo > 1 {
            let mid = (lo + hi) / 2;
            if key(mid) <= theta {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let (a, b) = (key(lo), key(hi));
        let f = if b > a {
            ((theta - a) / (b - a)).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let node = |k: usize| if self.direction > 0.0 { k } else { n - 1 - k };
        let (s_lo, s_hi) = (self.s[node(lo)], self.s[node(hi)]);
        s_lo + f * (s_hi - s_lo)
    }
}

/// Every antipodal pair of `curve`, each unordered pair once with `s < s_bar`, both in
/// `[0, L)`, sorted by `s`: the pairs whose inward normals are opposite and lie along their
/// chord (paper section 4 and footnote 2).
///
/// Errors: [`GeometryError::ContinuumOfAntipodalPairs`] for a curve of constant curvature.
///
/// # Method
///
/// A pair `(s, s_bar)` is antipodal when
///
/// 1. the normals are opposite, `N(s) = -N(s_bar)`, i.e. `phi(s_bar) = phi(s) + pi + 2 pi k`
///    for some integer `k` (lifted tangent angles), and
/// 2. the chord runs along the normals, `T(s) . (p(s_bar) - p(s)) = 0`, with `N(s)` pointing
///    toward `p(s_bar)` (the inward normals face each other).
///
/// Condition 1 alone defines curves in the `(s, s_bar)` torus, the *parallel-tangent partners*.
/// They are found without missing any as follows.
///
/// * **Monotone pieces.** The boundary is cut at its inflection points (sign changes of the
///   curvature, bracketed on a grid and refined; a quadratic through each cell's ends and
///   midpoint also catches a dip of the curvature below zero inside one cell). On each piece
///   `phi` is strictly monotone, hence invertible. A convex curve is one piece.
/// * **Branches.** For pieces `i`, `j` and an integer `k`, the partners with `s` on piece `i`
///   and `s_bar` on piece `j` form exactly one branch, `theta -> (s, s_bar) =
///   (phi_i^-1(theta), phi_j^-1(theta + pi + 2 pi k))`, over the interval of `theta` where both
///   inverses exist. Each unordered pair is looked for on one branch only (swapping `s` and
///   `s_bar` maps `k` to `-k - 1`).
/// * **Roots along a branch.** The chord function `G(theta) = T(s) . (p(s_bar) - p(s))` is
///   sampled at every angle where `s` or `s_bar` crosses a grid node, so that between two
///   samples each of them moves by at most one grid cell. The grid spacing is set from the
///   curvature bound: the tangent turns by at most 0.05 rad per cell. Every sign change of `G`
///   is then polished by Newton's method on both conditions jointly in `(s, s_bar)`, and the
///   result is kept when both conditions hold to rounding and the inward normals face each
///   other.
///
/// A root can be missed only if two antipodal pairs lie within one grid cell of each other
/// along the same branch, that is, when they are about to merge (a degenerate, non-transversal
/// configuration). Pairs whose chord leaves a non-convex object are reported too: the grasp
/// planner, not this list, rejects those.
///
/// A curve that knows its pairs in closed form ([`Curve::known_antipodal_pairs`]: an
/// ellipse's two axes) is not searched.
///
/// A disk (constant curvature) has every diameter as an antipodal pair: that continuum is an
/// error, [`GeometryError::ContinuumOfAntipodalPairs`].
pub fn antipodal_pairs<C: Curve + ?Sized>(curve: &C) -> Result<Vec<AntipodalPair>, GeometryError> {
    let l = curve.perimeter();
    let (kmin, kmax) = curve.curvature_range();
    let curvature_bound = kmin.abs().max(kmax.abs());
    if (kmax - kmin) <= 1e-12 * curvature_bound {
        return Err(GeometryError::ContinuumOfAntipodalPairs);
    }
    if let Some(known) = curve.known_antipodal_pairs() {
        return Ok(known
            .into_iter()
            .map(|(s, s_bar)| AntipodalPair {
                s,
                s_bar,
                width: (curve.point(s_bar) - curve.point(s)).norm(),
            })
            .collect());
    }
    let cells =
        ((l * curvature_bound / MAX_TURN_PER_CELL).ceil() as usize).clamp(MIN_CELLS, MAX_CELLS);
    let h = l / cells as f64;

    // Curvature at the nodes and the cell midpoints, for the inflection points.
    let k_at_nodes: Vec<f64> = (0..=cells).map(|i| curve.curvature(i as f64 * h)).collect();
    let mut inflections = Vec::new();
    for i in 0..cells {
        let a = i as f64 * h;
        let (k0, k1) = (k_at_nodes[i], k_at_nodes[i + 1]);
        if (k0 > 0.0) != (k1 > 0.0) {
            inflections.push(refine_zero(curve, a, a + h, k0, k1));
            continue;
        }
        // Same sign at the ends: a dip through zero inside the cell shows in the parabola
        // through the ends and the midpoint.
        let k_mid = curve.curvature(a + 0.5 * h);
        if (k_mid > 0.0) != (k0 > 0.0) {
            inflections.push(refine_zero(curve, a, a + 0.5 * h, k0, k_mid));
            inflections.push(refine_zero(curve, a + 0.5 * h, a + h, k_mid, k1));
        } else {
            // Parabola k(x) = k0 + b x + c x^2 on x in [0, 1].
            let b = 4.0 * k_mid - 3.0 * k0 - k1;
            let c = 2.0 * (k0 + k1 - 2.0 * k_mid);
            if c != 0.0 {
                // The parabola's vertex, where it comes closest to zero.
                let x_vertex = -b / (2.0 * c);
                if x_vertex > 0.0 && x_vertex < 1.0 {
                    let k_parabola = k0 + b * x_vertex + c * x_vertex * x_vertex;
                    if (k_parabola > 0.0) != (k0 > 0.0) {
                        let s_vertex = a + x_vertex * h;
                        let k_vertex = curve.curvature(s_vertex);
                        if (k_vertex > 0.0) != (k0 > 0.0) {
                            inflections.push(refine_zero(curve, a, s_vertex, k0, k_vertex));
                            inflections.push(refine_zero(curve, s_vertex, a + h, k_vertex, k1));
                        }
                    }
                }
            }
        }
    }
    inflections.sort_by(f64::total_cmp);
    inflections.dedup_by(|a, b| (*a - *b).abs() <= 1e-14 * l);
    // Every pair of monotone pieces is a branch to search: the work grows with their square.
    if inflections.len() > MAX_INFLECTIONS {
        return Err(GeometryError::OutOfRange {
            what: "the number of inflection points of the outline (where its curvature changes sign)",
            value: inflections.len() as f64,
            allowed: "at most 400 are supported for antipodal pairs: smooth the outline (fewer points, or less noise in them)",
        });
    }

    // The monotone pieces, each sampled at about the grid spacing.
    let bounds: Vec<(f64, f64)> = if inflections.is_empty() {
        // One piece, run a quarter lap past the end: a pair with one point at the origin
        // then lies inside a branch instead of on its end, where a sign change can be lost.
        vec![(0.0, 1.25 * l)]
    } else {
        let m = inflections.len();
        (0..m)
            .map(|i| {
                let a = inflections[i];
                let b = if i + 1 < m {
                    inflections[i + 1]
                } else {
                    inflections[0] + l
                };
                (a, b)
            })
            .collect()
    };
    let pieces: Vec<Piece> = bounds
        .iter()
        .filter(|(a, b)| b > a)
        .map(|&(a, b)| {
            let n = ((b - a) / h).ceil().max(1.0) as usize;
            let s: Vec<f64> = (0..=n)
                .map(|i| {
                    if i == n {
                        b
                    } else {
                        a + (b - a) * i as f64 / n as f64
                    }
                })
                .collect();
            let phi: Vec<f64> = s.iter().map(|&x| curve.tangent_angle(x)).collect();
            let mid = curve.curvature(0.5 * (a + b));
            let direction = if phi[n] > phi[0] || (phi[n] == phi[0] && mid > 0.0) {
                1.0
            } else {
                -1.0
            };
            Piece { s, phi, direction }
        })
        .collect();

    let mut found: Vec<(f64, f64)> = Vec::new();
    for (i, piece) in pieces.iter().enumerate() {
        let (phi_lo, phi_hi) = piece.range();
        for (j, piece_bar) in pieces.iter().enumerate().skip(i) {
            let (phi_bar_lo, phi_bar_hi) = piece_bar.range();
            // phi_bar = phi + pi + 2 pi k must be reachable.
            let first_k = ((phi_bar_lo - phi_hi - PI) / TAU).floor() as i64;
            let last_k = ((phi_bar_hi - phi_lo - PI) / TAU).ceil() as i64;
            for k in first_k..=last_k {
                if i == j && k < 0 {
                    continue;
                }
                let shift = PI + TAU * k as f64;
                let lo = phi_lo.max(phi_bar_lo - shift);
                let hi = phi_hi.min(phi_bar_hi - shift);
                if lo > hi {
                    continue;
                }
                branch_roots(curve, piece, piece_bar, shift, lo, hi, &mut found);
            }
        }
    }

    let mut pairs: Vec<AntipodalPair> = found
        .into_iter()
        .map(|(a, b)| {
            // A position a rounding error below L is the origin point.
            let in_first_lap = |x: f64| {
                let w = wrap(x, l);
                if l - w <= 1e-12 * l { 0.0 } else { w }
            };
            let (a, b) = (in_first_lap(a), in_first_lap(b));
            let (s, s_bar) = if a <= b { (a, b) } else { (b, a) };
            AntipodalPair {
                s,
                s_bar,
                width: (curve.point(s_bar) - curve.point(s)).norm(),
            }
        })
        .collect();
    pairs.sort_by(|x, y| x.s.total_cmp(&y.s).then(x.s_bar.total_cmp(&y.s_bar)));
    // The same unordered pair found twice: within a thousandth of a grid cell (pairs closer
    // than a cell are not resolved anyway, see above), either way round, since a point a
    // little below L is the origin. On a nearly round object the chord function is flat and
    // its roots are only known to about the square root of the rounding, which is why a fixed
    // fraction of L is not enough.
    let tol = (1e-8 * l).max(1e-3 * h);
    let near = |a: f64, b: f64| periodic_distance(a, b, l) <= tol;
    let same = |x: &AntipodalPair, y: &AntipodalPair| {
        (near(x.s, y.s) && near(x.s_bar, y.s_bar)) || (near(x.s, y.s_bar) && near(x.s_bar, y.s))
    };
    // The kept pairs by cell of side `tol` in the torus, so that each pair is held only to
    // those in the cells around it, either way round: linear in the pairs, which a wavy
    // outline has by the tens of thousands.
    let cells = ((l / tol).ceil() as i64).max(1);
    let key = |a: f64| ((wrap(a, l) / tol).floor() as i64).rem_euclid(cells);
    let mut grid: std::collections::HashMap<(i64, i64), Vec<usize>> =
        std::collections::HashMap::new();
    let mut unique: Vec<AntipodalPair> = Vec::with_capacity(pairs.len());
    for p in pairs {
        let (ka, kb) = (key(p.s), key(p.s_bar));
        let duplicate = [(ka, kb), (kb, ka)].iter().any(|&(x, y)| {
            (-1..=1).any(|dx| {
                (-1..=1).any(|dy| {
                    let cell = ((x + dx).rem_euclid(cells), (y + dy).rem_euclid(cells));
                    grid.get(&cell)
                        .is_some_and(|list| list.iter().any(|&u| same(&unique[u], &p)))
                })
            })
        });
        if !duplicate {
            grid.entry((ka, kb)).or_default().push(unique.len());
            unique.push(p);
        }
    }
    Ok(unique)
}

/// Root of the curvature between `a` and `b` (values `ka`, `kb` of opposite signs), by the
/// Illinois method.
fn refine_zero<C: Curve + ?Sized>(curve: &C, a: f64, b: f64, ka: f64, kb: f64) -> f64 {
    let (mut a, mut b, mut fa, mut fb) = (a, b, ka, kb);
    let mut side = 0i8;
    for _ in 0..60 {
        let mut x = b - fb * (b - a) / (fb - fa);
        if !(x > a && x < b) {
            x = 0.5 * (a + b);
        }
        let fx = curve.curvature(x);
        if fx == 0.0 {
            return x;
        }
        if (fx > 0.0) == (fa > 0.0) {
            a = x;
            fa = fx;
            if side == 1 {
                fb *= 0.5;
            }
            side = 1;
        } else {
            b = x;
            fb = fx;
            if side == -1 {
                fa *= 0.5;
            }
            side = -1;
        }
        if b - a <= 1e-15 * (1.0 + a.abs()) {
            break;
        }
    }
    0.5 * (a + b)
}

/// Roots of the chord condition along one branch of parallel-tangent partners,
/// `phi(s_bar) = phi(s) + shift` with `s` on `piece`, `s_bar` on `piece_bar`, `theta = phi(s)`
/// in `[lo, hi]`.
fn branch_roots<C: Curve + ?Sized>(
    curve: &C,
    piece: &Piece,
    piece_bar: &Piece,
    shift: f64,
    lo: f64,
    hi: f64,
    out: &mut Vec<(f64, f64)>,
) {
    let mut thetas: Vec<f64> = Vec::with_capacity(piece.phi.len() + piece_bar.phi.len() + 2);
    thetas.push(lo);
    thetas.push(hi);
    thetas.extend(piece.phi.iter().copied().filter(|&t| t > lo && t < hi));
    thetas.extend(
        piece_bar
            .phi
            .iter()
            .map(|&t| t - shift)
            .filter(|&t| t > lo && t < hi),
    );
    thetas.sort_by(f64::total_cmp);
    // The chord condition `T(s) . (p(s_bar) - p(s))` at `theta`, with `s` and `s_bar`.
    let chord_condition = |theta: f64| -> (f64, f64, f64) {
        let s = piece.invert(theta);
        let s_bar = piece_bar.invert(theta + shift);
        let at = curve.eval(s);
        let point_bar = curve.point(s_bar);
        (at.tangent.dot(&(point_bar - at.point)), s, s_bar)
    };
    let mut prev = chord_condition(thetas[0]);
    let mut prev_theta = thetas[0];
    // A root right at a branch end shows no sign change: polish any end sample near zero.
    let near_zero = |v: f64| v.abs() <= 1e-9 * curve.perimeter();
    if near_zero(prev.0) {
        polish(curve, prev.1, prev.2, shift, out);
    }
    if let Some(&last) = thetas.last() {
        let end = chord_condition(last);
        if near_zero(end.0) {
            polish(curve, end.1, end.2, shift, out);
        }
    }
    for &theta in &thetas[1..] {
        if theta <= prev_theta {
            continue;
        }
        let current = chord_condition(theta);
        if current.0 == 0.0 {
            polish(curve, current.1, current.2, shift, out);
        } else if prev.0 != 0.0 && (current.0 > 0.0) != (prev.0 > 0.0) {
            let f = prev.0 / (prev.0 - current.0);
            let s = prev.1 + f * (current.1 - prev.1);
            let s_bar = prev.2 + f * (current.2 - prev.2);
            polish(curve, s, s_bar, shift, out);
        }
        prev = current;
        prev_theta = theta;
    }
}

/// Newton's method on both antipodal conditions in `(s, s_bar)`:
/// `F1 = phi(s_bar) - phi(s) - shift`, `F2 = T(s) . (p(s_bar) - p(s))`. Keeps the pair when
/// both hold to rounding and the inward normal at `s` points toward `p(s_bar)`.
fn polish<C: Curve + ?Sized>(
    curve: &C,
    s_start: f64,
    s_bar_start: f64,
    shift: f64,
    out: &mut Vec<(f64, f64)>,
) {
    let l = curve.perimeter();
    let (mut s, mut s_bar) = (s_start, s_bar_start);
    for _ in 0..20 {
        let at = curve.eval(s);
        let at_bar = curve.eval(s_bar);
        let d = at_bar.point - at.point;
        let f1 = at_bar.angle - at.angle - shift;
        let f2 = at.tangent.dot(&d);
        // Jacobian rows: d/ds, d/ds_bar.
        let j11 = -at.curvature;
        let j12 = at_bar.curvature;
        let j21 = at.curvature * at.normal().dot(&d) - 1.0;
        let j22 = at.tangent.dot(&at_bar.tangent);
        let det = j11 * j22 - j12 * j21;
        if det == 0.0 || !det.is_finite() {
            return;
        }
        let ds = -(j22 * f1 - j12 * f2) / det;
        let ds_bar = -(j11 * f2 - j21 * f1) / det;
        // A step longer than a few cells means Newton left this root's basin.
        let step_cap = 0.05 * l;
        if ds.abs() > step_cap || ds_bar.abs() > step_cap {
            return;
        }
        s += ds;
        s_bar += ds_bar;
        if ds.abs() + ds_bar.abs() <= 1e-15 * l {
            break;
        }
    }
    let at = curve.eval(s);
    let at_bar = curve.eval(s_bar);
    let d = at_bar.point - at.point;
    let f1 = at_bar.angle - at.angle - shift;
    let f2 = at.tangent.dot(&d);
    let width = d.norm();
    if f1.abs() <= 1e-10 && f2.abs() <= 1e-10 * width.max(l * 1e-3) && at.normal().dot(&d) > 0.0 {
        out.push((s, s_bar));
    }
}
