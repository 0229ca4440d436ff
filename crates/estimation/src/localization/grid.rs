//! The grid stage of the global strategy: the cost of equation (12) on an `M x M` grid over
//! `[0, L)^2`, as one matrix product, and the grid's local minima. See [`GridOptions`] for why
//! the grid is fine enough.
//!
//! [`GridOptions`]: super::GridOptions

use std::f64::consts::TAU;

use faer::linalg::matmul::matmul;
use faer::{Accum, MatMut, MatRef, Par};
use rollgrasp_geometry::{Curve, Shape};

use super::LocalizationProblem;

/// The object's curvature spread `k_max - k_min`, which sets the grid side.
pub(crate) fn curvature_spread(object: &Shape) -> f64 {
    let (lo, hi) = object.curvature_range();
    hi - lo
}

/// Smallest grid side: below this even a featureless object is sampled too coarsely for the
/// refinement to start near a minimum.
pub(crate) const MIN_GRID: usize = 32;
/// Largest grid side chosen automatically (memory `8 M^2` bytes, 8 MiB).
pub(crate) const MAX_GRID: usize = 1024;

/// The grid side `M` for which the node nearest to any point `x` has every residual within
/// `resolution` of `r_i(x)`: `M = ceil(L (k_max - k_min) / resolution)`, clamped to
/// `[MIN_GRID, MAX_GRID]` and rounded up to a multiple of 8 (whole SIMD lanes).
pub(crate) fn grid_side(perimeter: f64, curvature_spread: f64, resolution: f64) -> usize {
    let raw = (perimeter * curvature_spread / resolution).ceil();
    let m = if raw.is_finite() {
        (raw as usize).clamp(MIN_GRID, MAX_GRID)
    } else {
        MAX_GRID
    };
    m.div_ceil(8) * 8
}

/// A local minimum of the grid cost.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct GridMinimum {
    pub(crate) s0: f64,
    pub(crate) s0_bar: f64,
    pub(crate) cost: f64,
}

/// Buffers of the grid stage, kept so that repeated searches of the same size do not allocate.
#[derive(Debug, Default, Clone)]
pub(crate) struct GridScratch {
    /// Extended node tables, `2M + 1` entries: the tangent angle (laps added past `M`) and
    /// `h` times the curvature, for Hermite interpolation at any shift.
    ext_phi: Vec<f64>,
    ext_hk: Vec<f64>,
    /// `[F~ | |F~_j|^2 | 1]` and `[-2 G | 1 | |G_l|^2]`, column-major `M x (n + 2)`, with
    /// `F~[j, i] = F_i(a_j) - d_i` and `G[l, i] = G_i(b_l)`.
    f: Vec<f64>,
    g: Vec<f64>,
    /// The cost, column-major `M x M`: `cost[j + l M] = C(a_j, b_l)`.
    cost: Vec<f64>,
    /// The smallest cost of each column.
    column_min: Vec<f64>,
}

/// Where `a_j + delta` falls for the nodes `a_j = j h` of a periodic grid of `m` nodes: between
/// entries `start + j` and `start + j + 1` of the extended node tables, a fraction `tau` of the
/// way, after `laps` whole turns of the tangent angle. Shared with the fused grid.
#[derive(Debug, Clone, Copy)]
pub(crate) struct NodeShift {
    /// First table entry, in `[0, M)`.
    pub(crate) start: usize,
    /// Fraction of a cell, in `[0, 1)`.
    pub(crate) tau: f64,
    /// `2 pi` times the whole laps of the shift.
    pub(crate) laps: f64,
}

/// The [`NodeShift`] of a shift by `delta` on a grid of `m` nodes of spacing `h`.
pub(crate) fn node_shift(m: usize, h: f64, delta: f64) -> NodeShift {
    let q = delta / h;
    let whole = q.floor();
    let tau = q - whole;
    let whole = whole as i64;
    let m_i = m as i64;
    NodeShift {
        start: whole.rem_euclid(m_i) as usize,
        tau,
        laps: whole.div_euclid(m_i) as f64 * TAU,
    }
}

/// The cubic Hermite basis `[h00, h10, h01, h11]` at `tau`.
pub(crate) fn hermite(tau: f64) -> [f64; 4] {
    let t2 = tau * tau;
    let t3 = t2 * tau;
    [
        2.0 * t3 - 3.0 * t2 + 1.0,
        t3 - 2.0 * t2 + tau,
        -2.0 * t3 + 3.0 * t2,
        t3 - t2,
    ]
}

/// Writes `out[j] = phi(a_j + delta) - phi(a_j)` for every node `a_j = j h` by cubic Hermite
/// interpolation between nodes (slopes `phi' = k`), exact at the nodes and accurate to
/// `h^4 max|k'''| / 384` between them.
fn shifted_angles(ext_phi: &[f64], ext_hk: &[f64], m: usize, h: f64, delta: f64, out: &mut [f64]) {
    let NodeShift { start, tau, laps } = node_shift(m, h, delta);
    let [h00, h10, h01, h11] = hermite(tau);
    let p0 = &ext_phi[start..start + m];
    let p1 = &ext_phi[start + 1..start + 1 + m];
    let k0 = &ext_hk[start..start + m];
    let k1 = &ext_hk[start + 1..start + 1 + m];
    let base = &ext_phi[..m];
    for j in 0..m {
        out[j] = h00 * p0[j] + h10 * k0[j] + h01 * p1[j] + h11 * k1[j] + laps - base[j];
    }
}

/// The largest `|k(a_j + delta) - k(a_j)|` over the nodes, `k` interpolated linearly between
/// nodes (`ext_hk` holds `h k`, so the result is divided by `h`).
fn curvature_change(ext_hk: &[f64], m: usize, h: f64, delta: f64) -> f64 {
    let NodeShift { start, tau, .. } = node_shift(m, h, delta);
    let k0 = &ext_hk[start..start + m];
    let k1 = &ext_hk[start + 1..start + 1 + m];
    let base = &ext_hk[..m];
    let mut worst = 0.0f64;
    for j in 0..m {
        let shifted = (1.0 - tau) * k0[j] + tau * k1[j];
        worst = worst.max((shifted - base[j]).abs());
    }
    worst / h
}

/// Per residual `i` of equation (12), the most it changes from a node to any point of the
/// node's cell, `(h/2) (A_i + B_i)`, in the order of `du`/`du_bar` (the residuals' rolled
/// distances on either finger). `ext_hk` is the extended table of `h` times the curvature
/// (`2M + 1` entries).
///
/// `|dr_i/da| = |k(a - du_i) - k(a)|` is at most the curvature spread and is measured over the
/// nodes; `step` (the largest change of `k` from one node to the next) covers what happens
/// between nodes. Shared by this grid and the fused one, whose band is the same.
pub(crate) fn cell_margins<'a>(
    ext_hk: &'a [f64],
    m: usize,
    h: f64,
    spread: f64,
    du: &'a [f64],
    du_bar: &'a [f64],
) -> impl Iterator<Item = f64> + 'a {
    let step = ext_hk[..=m]
        .windows(2)
        .fold(0.0f64, |w, p| w.max((p[1] - p[0]).abs()))
        / h;
    du.iter().zip(du_bar).map(move |(&du, &du_bar)| {
        let a = (curvature_change(ext_hk, m, h, -du) + step).min(spread);
        let b = (curvature_change(ext_hk, m, h, -du_bar) + step).min(spread);
        0.5 * h * (a + b)
    })
}

/// Equation (12)'s cost on the `m x m` grid as one matrix product, into `cost` (column-major,
/// `cost[j + l M] = C(a_j, b_l)`, unclamped).
///
/// `columns(i, f_col, g_col)` writes residual `i`'s columns, `M` entries each:
/// `F~[j, i] = F_i(a_j) - d_i` and `G[l, i] = G_i(b_l)`. With them `f` and `g` become
/// `F' = [F~ | |F~_j|^2 | 1]` and `G' = [-2 G | 1 | |G_l|^2]`, column-major `M x (n + 2)`, so
/// that the single product `F' G'^T` is the whole cost `|F~_j|^2 + |G_l|^2 - 2 F~_j . G_l`,
/// with no pass to add norms. Shared by this grid and the fused one, which reads `f` and `g`
/// afterwards.
pub(crate) fn cost_product(
    m: usize,
    n: usize,
    f: &mut Vec<f64>,
    g: &mut Vec<f64>,
    cost: &mut Vec<f64>,
    mut columns: impl FnMut(usize, &mut [f64], &mut [f64]),
) {
    let k = n + 2;
    f.resize(m * k, 0.0);
    g.resize(m * k, 0.0);
    let (f_main, f_norm) = f.split_at_mut(m * n);
    let (g_main, g_norm) = g.split_at_mut(m * n);
    let (nf, f_one) = f_norm.split_at_mut(m);
    let (g_one, ng) = g_norm.split_at_mut(m);
    nf.fill(0.0);
    ng.fill(0.0);
    f_one.fill(1.0);
    g_one.fill(1.0);
    for i in 0..n {
        let f_col = &mut f_main[i * m..(i + 1) * m];
        let g_col = &mut g_main[i * m..(i + 1) * m];
        columns(i, f_col, g_col);
        for (v, acc) in f_col.iter().zip(nf.iter_mut()) {
            *acc += *v * *v;
        }
        for (v, acc) in g_col.iter_mut().zip(ng.iter_mut()) {
            *acc += *v * *v;
            *v *= -2.0;
        }
    }

    // The only O(M^2 n) work: one matrix product.
    cost.resize(m * m, 0.0);
    matmul(
        MatMut::from_column_major_slice_mut(cost, m, m),
        Accum::Replace,
        MatRef::from_column_major_slice(f, m, k),
        MatRef::from_column_major_slice(g, m, k).transpose(),
        1.0,
        Par::Seq,
    );
}

/// The grid's local minima and the band half-width of [`GridOptions`](super::GridOptions).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct GridSearch {
    /// Local minima (each node below its 8 neighbours, periodically), cheapest first.
    pub(crate) minima: Vec<GridMinimum>,
    /// Bound on `|r(x) - r(node)|` for the node nearest to any `x`.
    pub(crate) band: f64,
    /// Every local minimum of the grid not in [`minima`](Self::minima) costs more than this.
    pub(crate) threshold: f64,
}

/// Evaluates the cost on the `m x m` grid and returns the band and its local minima: with
/// `keep = Some(k)`, those that can lie in the band and at least the `k` cheapest; with
/// `None`, all of them.
pub(crate) fn grid_search(
    problem: &LocalizationProblem<'_>,
    m: usize,
    keep: Option<usize>,
    scratch: &mut GridScratch,
) -> GridSearch {
    let (k_min, k_max) = problem.object().curvature_range();
    let spread = k_max - k_min;
    let object = problem.object();
    let l = problem.perimeter();
    let h = l / m as f64;
    let n = problem.num_equations();
    let (du, du_bar) = problem.rolled();
    let d = problem.measured();

    let s = scratch;
    s.ext_phi.resize(2 * m + 1, 0.0);
    s.ext_hk.resize(2 * m + 1, 0.0);
    for j in 0..m {
        let p = object.eval(j as f64 * h);
        s.ext_phi[j] = p.angle;
        s.ext_phi[j + m] = p.angle + TAU;
        s.ext_hk[j] = h * p.curvature;
        s.ext_hk[j + m] = h * p.curvature;
    }
    s.ext_phi[2 * m] = s.ext_phi[0] + 2.0 * TAU;
    s.ext_hk[2 * m] = s.ext_hk[0];

    let mut band2 = 0.0;
    for e in cell_margins(&s.ext_hk, m, h, spread, du, du_bar) {
        band2 += e * e;
    }

    let (ext_phi, ext_hk) = (&s.ext_phi, &s.ext_hk);
    cost_product(m, n, &mut s.f, &mut s.g, &mut s.cost, |i, f_col, g_col| {
        shifted_angles(ext_phi, ext_hk, m, h, -du[i], f_col);
        for v in f_col {
            *v -= d[i];
        }
        shifted_angles(ext_phi, ext_hk, m, h, -du_bar[i], g_col);
    });
    s.column_min.clear();
    s.column_min.extend(s.cost.chunks_exact(m).map(minimum));
    let c = &s.cost;
    let column_min = &s.column_min;
    let lowest = minimum(column_min);
    let band = band2.sqrt();

    // Only minima with a cost below `(sqrt(lowest) + band)^2` can be in the band (the best
    // refined cost is at most `lowest`); `keep` cheapest ones are wanted whatever their cost,
    // so the threshold is raised until that many are found (or everything is scanned).
    let mut threshold = match keep {
        None => f64::INFINITY,
        Some(_) => {
            let t = lowest.max(0.0).sqrt() + band;
            t * t
        }
    };
    let mut minima = Vec::new();
    loop {
        minima.clear();
        local_minima(c, m, column_min, threshold, |j, lc, v| {
            minima.push(GridMinimum {
                s0: j as f64 * h,
                s0_bar: lc as f64 * h,
                // Rounding in the expansion can dip just below zero at an exact fit.
                cost: v.max(0.0),
            });
        });
        let enough = keep.is_none_or(|want| minima.len() >= want);
        if enough || threshold == f64::INFINITY {
            break;
        }
        threshold = if threshold > 0.0 {
            4.0 * threshold
        } else {
            f64::INFINITY
        };
        if !threshold.is_finite() || threshold > 1e300 {
            threshold = f64::INFINITY;
        }
    }
    if minima.is_empty() {
        // A perfectly flat grid (no strict minimum anywhere): its first cheapest node stands in.
        let (idx, &v) = c
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.total_cmp(b.1))
            .unwrap_or((0, &f64::INFINITY));
        minima.push(GridMinimum {
            s0: (idx % m) as f64 * h,
            s0_bar: (idx / m) as f64 * h,
            cost: v.max(0.0),
        });
    }
    minima.sort_by(|a, b| a.cost.total_cmp(&b.cost));
    GridSearch {
        minima,
        band,
        threshold,
    }
}

/// The smallest value, four lanes at a time (a plain fold would not vectorize).
fn minimum(c: &[f64]) -> f64 {
    let mut lanes = [f64::INFINITY; 4];
    let mut chunks = c.chunks_exact(4);
    for chunk in &mut chunks {
        for (lane, &v) in lanes.iter_mut().zip(chunk) {
            *lane = if v < *lane { v } else { *lane };
        }
    }
    let tail = chunks
        .remainder()
        .iter()
        .fold(f64::INFINITY, |a, &b| a.min(b));
    lanes.iter().fold(tail, |a, &b| a.min(b))
}

/// Calls `found(j, l, cost)` for every node of the periodic `m x m` grid `c` (column-major)
/// with a cost at most `threshold` that is below its 8 neighbours (ties go to the first node
/// in scan order, so a flat pair yields one minimum).
///
/// Whole columns above the threshold are skipped by their minimum `column_min`; within a
/// column, the test against the threshold is a branch that is almost never taken.
fn local_minima(
    c: &[f64],
    m: usize,
    column_min: &[f64],
    threshold: f64,
    mut found: impl FnMut(usize, usize, f64),
) {
    for lc in 0..m {
        let col = &c[lc * m..][..m];
        if column_min[lc] > threshold {
            continue;
        }
        let lp = if lc == 0 { m - 1 } else { lc - 1 };
        let ln = if lc + 1 == m { 0 } else { lc + 1 };
        let (prev, next) = (&c[lp * m..][..m], &c[ln * m..][..m]);
        for (j, &v) in col.iter().enumerate() {
            if v > threshold {
                continue;
            }
            let jp = if j == 0 { m - 1 } else { j - 1 };
            let jn = if j + 1 == m { 0 } else { j + 1 };
            if v < col[jp]
                && v <= col[jn]
                && v < prev[j]
                && v <= next[j]
                && v < prev[jp]
                && v < prev[jn]
                && v <= next[jp]
                && v <= next[jn]
            {
                found(j, lc, v);
            }
        }
    }
}
