//! The grid of the fused search: equation (12)'s cost on the `M x M` grid as one matrix
//! product, the band that bounds it between nodes, and the offset term on the nodes the band
//! cannot rule out (see [`FusedOptions`](crate::FusedOptions)).
//!
//! Equation (12)'s own grid (`localization::grid`) keeps its cost matrix to itself, and the
//! fused search needs the object's points and tangents at the shifted nodes anyway (for the
//! offsets), so the angles come from the same interpolation here; the band and the matrix
//! product are that grid's own (`cell_margins`, `cost_product`).

use std::f64::consts::TAU;

use rollgrasp_geometry::Curve;

use super::FusedProblem;
use crate::localization::grid::{NodeShift, cell_margins, cost_product, hermite, node_shift};

/// Buffers of the fused grid, kept between searches of the same size.
#[derive(Debug, Default, Clone)]
pub(crate) struct FusedGrid {
    m: usize,
    /// Samples `n + 1`.
    samples: usize,
    /// Node tables, `2M + 1` entries (laps added past `M` to the angle): the point, the unit
    /// tangent, the tangent angle and `h` times the curvature.
    px: Vec<f64>,
    py: Vec<f64>,
    tx: Vec<f64>,
    ty: Vec<f64>,
    phi: Vec<f64>,
    hk: Vec<f64>,
    /// Tangent angles at the shifted nodes, `[k * M + j]`, for each finger.
    angle1: Vec<f64>,
    angle2: Vec<f64>,
    /// `q_k(a_j)` and `p_2,k(b_l)` (object frame), `[j * 2(n + 1) + 2 k + axis]`.
    q1: Vec<f64>,
    p2: Vec<f64>,
    /// `[F~ | |F~_j|^2 | 1]` and `[-2 G | 1 | |G_l|^2]`, column-major `M x (n + 2)`.
    f: Vec<f64>,
    g: Vec<f64>,
    /// Equation (12)'s cost, column-major: `c12[j + l M]`.
    c12: Vec<f64>,
    column_min: Vec<f64>,
    /// Per equation-(12) residual, the most it changes from a node to any point of the
    /// node's cell, `(h/2) (A_i + B_i)`; per sample, the most `|q_k - p_2,k|` does.
    margin12: Vec<f64>,
    margin_offset: Vec<f64>,
    /// The admitted nodes (column-major index, so sorted), with the fused cost and the lower
    /// bound of the fused cost over the node's cell.
    pub(crate) admitted: Vec<(usize, f64, f64)>,
}

/// Added to every margin: the grid values are interpolated, exact at the nodes and good to
/// `O(h^4)` between them, orders of magnitude below the margins themselves.
const INTERPOLATION_SLACK: f64 = 1e-6;

impl FusedGrid {
    /// Fills the tables and equation (12)'s cost for an `m x m` grid; returns the band `b_12`
    /// bounding `|r_12(x) - r_12(node)|` for the node nearest to any `x`.
    pub(crate) fn build(&mut self, problem: &FusedProblem<'_>, m: usize) -> f64 {
        let object = problem.object;
        let l = problem.base.perimeter();
        let h = l / m as f64;
        let samples = problem.du.len();
        let n = samples - 1;
        self.m = m;
        self.samples = samples;

        for v in [
            &mut self.px,
            &mut self.py,
            &mut self.tx,
            &mut self.ty,
            &mut self.phi,
            &mut self.hk,
        ] {
            v.resize(2 * m + 1, 0.0);
        }
        for j in 0..m {
            let p = object.eval(j as f64 * h);
            for (t, v) in [
                (&mut self.px, p.point.x),
                (&mut self.py, p.point.y),
                (&mut self.tx, p.tangent.x),
                (&mut self.ty, p.tangent.y),
                (&mut self.hk, h * p.curvature),
            ] {
                t[j] = v;
                t[j + m] = v;
            }
            self.phi[j] = p.angle;
            self.phi[j + m] = p.angle + TAU;
        }
        for t in [
            &mut self.px,
            &mut self.py,
            &mut self.tx,
            &mut self.ty,
            &mut self.hk,
        ] {
            t[2 * m] = t[0];
        }
        self.phi[2 * m] = self.phi[0] + 2.0 * TAU;

        let width = 2 * samples;
        self.angle1.resize(samples * m, 0.0);
        self.angle2.resize(samples * m, 0.0);
        self.q1.resize(m * width, 0.0);
        self.p2.resize(m * width, 0.0);
        let tables = Tables {
            px: &self.px,
            py: &self.py,
            tx: &self.tx,
            ty: &self.ty,
            phi: &self.phi,
            hk: &self.hk,
        };
        for k in 0..samples {
            let f1 = &problem.first[k];
            let lever = f1.unrotate(f1.point - problem.offsets[k]);
            let lever_bar = problem.lever_bar[k];
            let (angle1, q1) = (&mut self.angle1[k * m..(k + 1) * m], &mut self.q1);
            shifted(&tables, m, h, -problem.du[k], |j, [x, y, tx, ty, a]| {
                angle1[j] = a;
                // q = beta + c.x T + c.y N, N = (-ty, tx).
                q1[j * width + 2 * k] = x + lever.x * tx - lever.y * ty;
                q1[j * width + 2 * k + 1] = y + lever.x * ty + lever.y * tx;
            });
            let (angle2, p2) = (&mut self.angle2[k * m..(k + 1) * m], &mut self.p2);
            shifted(&tables, m, h, -problem.du_bar[k], |j, [x, y, tx, ty, a]| {
                angle2[j] = a;
                p2[j * width + 2 * k] = x + lever_bar.x * tx - lever_bar.y * ty;
                p2[j * width + 2 * k + 1] = y + lever_bar.x * ty + lever_bar.y * tx;
            });
        }

        // The band, from each residual's curvature rate measured on the nodes: equation
        // (12)'s own, since the fused cost is that cost plus the offset term.
        let (k_min, k_max) = object.curvature_range();
        let spread = k_max - k_min;
        let mut band2 = 0.0;
        self.margin12.clear();
        // Sample 0 is the reference of every residual, so residual i rolls du[i + 1].
        for e in cell_margins(
            &self.hk,
            m,
            h,
            spread,
            &problem.du[1..],
            &problem.du_bar[1..],
        ) {
            band2 += e * e;
            self.margin12.push(e + INTERPOLATION_SLACK);
        }
        // `|dq_k/ds| = |T (1 + k c.y) - k c.x N|` with `c` finger 1's lever, and
        // `|dp_2,k/ds| = |T (1 - k c.y) + k c.x N|` with finger 2's: norms of affine functions
        // of the curvature `k`, so largest at an end of the object's curvature range.
        self.margin_offset.clear();
        for k in 0..samples {
            let f1 = &problem.first[k];
            let c1 = f1.unrotate(f1.point - problem.offsets[k]);
            let c2 = problem.lever_bar[k];
            let rate = |c: nalgebra::Vector2<f64>, sign: f64| {
                [k_min, k_max]
                    .iter()
                    .map(|&kk| (1.0 + sign * kk * c.y).hypot(kk * c.x))
                    .fold(0.0f64, f64::max)
            };
            self.margin_offset
                .push(0.5 * h * (rate(c1, 1.0) + rate(c2, -1.0)) + INTERPOLATION_SLACK);
        }

        // Equation (12)'s cost as one product, norms folded in.
        let (angle1, angle2) = (&self.angle1, &self.angle2);
        let (a0, b0) = (&angle1[..m], &angle2[..m]);
        cost_product(
            m,
            n,
            &mut self.f,
            &mut self.g,
            &mut self.c12,
            |i, f_col, g_col| {
                let ai = &angle1[(i + 1) * m..(i + 2) * m];
                for ((v, a), a0) in f_col.iter_mut().zip(ai).zip(a0) {
                    *v = a - a0 - problem.d[i];
                }
                let bi = &angle2[(i + 1) * m..(i + 2) * m];
                for ((v, b), b0) in g_col.iter_mut().zip(bi).zip(b0) {
                    *v = b - b0;
                }
            },
        );
        for v in &mut self.c12 {
            // Rounding in the expansion can dip just below zero at an exact fit.
            *v = v.max(0.0);
        }
        self.column_min.clear();
        self.column_min.extend(
            self.c12
                .chunks_exact(m)
                .map(|c| c.iter().fold(f64::INFINITY, |a, &b| a.min(b))),
        );
        band2.sqrt()
    }

    /// Equation (12)'s grid cost at node `(j, l)`.
    pub(crate) fn c12(&self, j: usize, l: usize) -> f64 {
        self.c12[j + l * self.m]
    }

    /// The node of least equation-(12) cost.
    pub(crate) fn best_c12_node(&self) -> (usize, usize) {
        let m = self.m;
        let column = |l: usize| &self.c12[l * m..(l + 1) * m];
        let l = (0..m)
            .min_by(|&a, &b| self.column_min[a].total_cmp(&self.column_min[b]))
            .unwrap_or(0);
        let j = (0..m)
            .min_by(|&a, &b| column(l)[a].total_cmp(&column(l)[b]))
            .unwrap_or(0);
        (j, l)
    }

    /// `sum_k |q_k(a_j) - p_2,k(b_l)|^2`: the offset term at node `(j, l)`, unweighted.
    pub(crate) fn offset_cost(&self, j: usize, l: usize) -> f64 {
        let width = 2 * self.samples;
        let q = &self.q1[j * width..(j + 1) * width];
        let p = &self.p2[l * width..(l + 1) * width];
        q.iter().zip(p).map(|(a, b)| (a - b) * (a - b)).sum()
    }

    /// Equation (12)'s grid local minima within `(sqrt(lowest) + band)^2`, cheapest first
    /// (the cheapest node when the grid has no strict minimum).
    pub(crate) fn c12_minima(&self, band: f64) -> Vec<(usize, usize, f64)> {
        let m = self.m;
        let lowest = self.column_min.iter().fold(f64::INFINITY, |a, &b| a.min(b));
        let t = lowest.sqrt() + band;
        let threshold = t * t;
        let mut out = Vec::new();
        for l in 0..m {
            if self.column_min[l] > threshold {
                continue;
            }
            for j in 0..m {
                let v = self.c12[j + l * m];
                if v <= threshold && is_local_minimum(v, m, j, l, |a, b| self.c12[a + b * m]) {
                    out.push((j, l, v));
                }
            }
        }
        if out.is_empty() {
            let (j, l) = self.best_c12_node();
            out.push((j, l, self.c12(j, l)));
        }
        out.sort_by(|a, b| a.2.total_cmp(&b.2));
        out
    }

    /// The fused cost `C_12 + w2 W` on the nodes whose cell may hold a placement of fused
    /// cost at most `bound`, and its local minima among them (a node below its admitted
    /// neighbours), cheapest first, each with the lower bound of its cell.
    ///
    /// A cell is ruled out when its lower bound exceeds `bound`: over the cell each residual
    /// of equation (12) stays within its margin of the node's value and each offset distance
    /// `|q_k - p_2,k|` within its own, so the fused cost is at least `sum_i max(0, |r_i| -
    /// margin_i)^2 + w2 sum_k max(0, |q_k - p_2,k| - margin_k)^2`. Only nodes with
    /// `C_12 <= threshold12` are looked at (every other one is ruled out already by equation
    /// (12)'s band).
    pub(crate) fn fused_minima(
        &mut self,
        threshold12: f64,
        bound: f64,
        w2: f64,
    ) -> Vec<(usize, usize, f64, f64)> {
        let m = self.m;
        let n = self.samples - 1;
        let width = 2 * self.samples;
        self.admitted.clear();
        for l in 0..m {
            if self.column_min[l] > threshold12 {
                continue;
            }
            'node: for j in 0..m {
                let c = self.c12[j + l * m];
                if c > threshold12 {
                    continue;
                }
                let mut lower = 0.0;
                for i in 0..n {
                    // f holds F~, g holds -2 G: the residual is F~ - G.
                    let r = self.f[i * m + j] + 0.5 * self.g[i * m + l];
                    let d = r.abs() - self.margin12[i];
                    if d > 0.0 {
                        lower += d * d;
                    }
                }
                if lower > bound {
                    continue;
                }
                let q = &self.q1[j * width..(j + 1) * width];
                let p = &self.p2[l * width..(l + 1) * width];
                let mut w = 0.0;
                for k in 0..self.samples {
                    let (dx, dy) = (q[2 * k] - p[2 * k], q[2 * k + 1] - p[2 * k + 1]);
                    let dist2 = dx * dx + dy * dy;
                    w += dist2;
                    let d = dist2.sqrt() - self.margin_offset[k];
                    if d > 0.0 {
                        lower += w2 * d * d;
                        if lower > bound {
                            continue 'node;
                        }
                    }
                }
                self.admitted.push((j + l * m, c + w2 * w, lower));
            }
        }
        // Nodes that are not admitted count as +inf; the admitted ones are few, and sorted.
        let admitted = &self.admitted;
        let fused = |j: usize, l: usize| {
            admitted
                .binary_search_by_key(&(j + l * m), |a| a.0)
                .map_or(f64::INFINITY, |i| admitted[i].1)
        };
        let mut out: Vec<(usize, usize, f64, f64)> = admitted
            .iter()
            .map(|&(idx, value, lower)| (idx % m, idx / m, value, lower))
            .filter(|&(j, l, value, _)| is_local_minimum(value, m, j, l, fused))
            .collect();
        out.sort_by(|a, b| a.2.total_cmp(&b.2));
        out
    }
}

/// The node tables of one build, borrowed for the interpolation.
struct Tables<'t> {
    px: &'t [f64],
    py: &'t [f64],
    tx: &'t [f64],
    ty: &'t [f64],
    phi: &'t [f64],
    hk: &'t [f64],
}

/// Calls `out(j, [x, y, tx, ty, phi])` with the object at `a_j + delta` for every node
/// `a_j = j h`, by cubic Hermite interpolation between nodes (slopes: the tangent for the
/// point, `k N` for the tangent, `k` for the angle), exact at the nodes.
fn shifted(t: &Tables<'_>, m: usize, h: f64, delta: f64, mut out: impl FnMut(usize, [f64; 5])) {
    let NodeShift { start, tau, laps } = node_shift(m, h, delta);
    let [h00, h10, h01, h11] = hermite(tau);
    for j in 0..m {
        let (a, b) = (start + j, start + j + 1);
        let x = h00 * t.px[a] + h10 * h * t.tx[a] + h01 * t.px[b] + h11 * h * t.tx[b];
        let y = h00 * t.py[a] + h10 * h * t.ty[a] + h01 * t.py[b] + h11 * h * t.ty[b];
        let tx = h00 * t.tx[a] - h10 * t.hk[a] * t.ty[a] + h01 * t.tx[b] - h11 * t.hk[b] * t.ty[b];
        let ty = h00 * t.ty[a] + h10 * t.hk[a] * t.tx[a] + h01 * t.ty[b] + h11 * t.hk[b] * t.tx[b];
        let phi = h00 * t.phi[a] + h10 * t.hk[a] + h01 * t.phi[b] + h11 * t.hk[b] + laps;
        out(j, [x, y, tx, ty, phi]);
    }
}

/// Node `(j, l)`, of value `v`, of the periodic `m x m` grid `at` is below its 8 neighbours
/// (ties go to the first node in column-major scan order, so a flat pair yields one minimum).
fn is_local_minimum(
    v: f64,
    m: usize,
    j: usize,
    l: usize,
    at: impl Fn(usize, usize) -> f64,
) -> bool {
    let jp = if j == 0 { m - 1 } else { j - 1 };
    let jn = if j + 1 == m { 0 } else { j + 1 };
    let lp = if l == 0 { m - 1 } else { l - 1 };
    let ln = if l + 1 == m { 0 } else { l + 1 };
    v < at(jp, l)
        && v <= at(jn, l)
        && v < at(j, lp)
        && v <= at(j, ln)
        && v < at(jp, lp)
        && v < at(jn, lp)
        && v <= at(jp, ln)
        && v <= at(jn, ln)
}
