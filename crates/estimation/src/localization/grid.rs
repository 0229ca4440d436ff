//! The grid stage of the global strategy: the cost of equation (12) on an `M x M` grid over
//! `[0, L)^2`, as one matrix product, and the grid's local minima. See the
//! [module documentation](super) for why the grid is fine enough.

use std::f64::consts::TAU;

use faer::linalg::matmul::matmul;
use faer::{Accum, MatMut, MatRef, Par};
use rollgrasp_geometry::Curve;

use super::LocalizationProblem;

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
    /// `F~[j, i] = F_i(a_j) - d_i` and `G[l, i] = G_i(b_l)`, column-major `M x n`.
    f: Vec<f64>,
    g: Vec<f64>,
    nf: Vec<f64>,
    ng: Vec<f64>,
    /// The cost, column-major `M x M`: `cost[j + l M] = C(a_j, b_l)`.
    cost: Vec<f64>,
    /// One column's "minimum along the column" flags.
    flags: Vec<u8>,
}

/// Writes `out[j] = phi(a_j + delta) - phi(a_j)` for every node `a_j = j h` by cubic Hermite
/// interpolation between nodes (slopes `phi' = k`), exact at the nodes and accurate to
/// `h^4 max|k'''| / 384` between them.
fn shifted_angles(ext_phi: &[f64], ext_hk: &[f64], m: usize, h: f64, delta: f64, out: &mut [f64]) {
    let q = delta / h;
    let whole = q.floor();
    let tau = q - whole;
    let whole = whole as i64;
    let m_i = m as i64;
    let start = whole.rem_euclid(m_i) as usize;
    let laps = whole.div_euclid(m_i) as f64 * TAU;
    let t2 = tau * tau;
    let t3 = t2 * tau;
    let h00 = 2.0 * t3 - 3.0 * t2 + 1.0;
    let h10 = t3 - 2.0 * t2 + tau;
    let h01 = -2.0 * t3 + 3.0 * t2;
    let h11 = t3 - t2;
    let p0 = &ext_phi[start..start + m];
    let p1 = &ext_phi[start + 1..start + 1 + m];
    let k0 = &ext_hk[start..start + m];
    let k1 = &ext_hk[start + 1..start + 1 + m];
    let base = &ext_phi[..m];
    for j in 0..m {
        out[j] = h00 * p0[j] + h10 * k0[j] + h01 * p1[j] + h11 * k1[j] + laps - base[j];
    }
}

/// Evaluates the cost on the `m x m` grid and returns its local minima (each node compared
/// with its 8 neighbours, periodically), cheapest first.
pub(crate) fn grid_minima(
    problem: &LocalizationProblem<'_>,
    m: usize,
    scratch: &mut GridScratch,
) -> Vec<GridMinimum> {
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

    s.f.resize(m * n, 0.0);
    s.g.resize(m * n, 0.0);
    for i in 0..n {
        let col = &mut s.f[i * m..(i + 1) * m];
        shifted_angles(&s.ext_phi, &s.ext_hk, m, h, -du[i], col);
        for v in col.iter_mut() {
            *v -= d[i];
        }
        let col = &mut s.g[i * m..(i + 1) * m];
        shifted_angles(&s.ext_phi, &s.ext_hk, m, h, -du_bar[i], col);
    }
    s.nf.clear();
    s.nf.resize(m, 0.0);
    s.ng.clear();
    s.ng.resize(m, 0.0);
    for i in 0..n {
        for j in 0..m {
            let a = s.f[i * m + j];
            let b = s.g[i * m + j];
            s.nf[j] += a * a;
            s.ng[j] += b * b;
        }
    }

    // C = |F~_j|^2 + |G_l|^2 - 2 F~ G^T: the only O(M^2 n) work, one matrix product.
    s.cost.resize(m * m, 0.0);
    matmul(
        MatMut::from_column_major_slice_mut(&mut s.cost, m, m),
        Accum::Replace,
        MatRef::from_column_major_slice(&s.f, m, n),
        MatRef::from_column_major_slice(&s.g, m, n).transpose(),
        -2.0,
        Par::Seq,
    );
    for (col, &gl) in s.cost.chunks_exact_mut(m).zip(&s.ng) {
        for (c, &fj) in col.iter_mut().zip(&s.nf) {
            // Rounding in the expansion can dip just below zero at an exact fit.
            *c = (*c + fj + gl).max(0.0);
        }
    }

    let mut minima = Vec::new();
    local_minima(&s.cost, m, &mut s.flags, |j, lc, v| {
        minima.push(GridMinimum {
            s0: j as f64 * h,
            s0_bar: lc as f64 * h,
            cost: v,
        });
    });
    let c = &s.cost;
    if minima.is_empty() {
        // A perfectly flat grid (no strict minimum anywhere): its first cheapest node stands in.
        let (k, &v) = c
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.total_cmp(b.1))
            .unwrap_or((0, &f64::INFINITY));
        minima.push(GridMinimum {
            s0: (k % m) as f64 * h,
            s0_bar: (k / m) as f64 * h,
            cost: v,
        });
    }
    minima.sort_by(|a, b| a.cost.total_cmp(&b.cost));
    minima
}

/// Calls `found(j, l, cost)` for every node of the periodic `m x m` grid `c` (column-major)
/// that is below its 8 neighbours (ties go to the first node in scan order, so a flat pair
/// yields one minimum).
///
/// Most nodes fail already along their column; that test runs branch-free over whole columns
/// (it vectorizes), and only the rare survivors are compared across columns.
fn local_minima(
    c: &[f64],
    m: usize,
    flags: &mut Vec<u8>,
    mut found: impl FnMut(usize, usize, f64),
) {
    flags.clear();
    flags.resize(m, 0);
    for lc in 0..m {
        let col = &c[lc * m..][..m];
        flags[0] = u8::from(col[0] < col[m - 1] && col[0] <= col[1]);
        flags[m - 1] = u8::from(col[m - 1] < col[m - 2] && col[m - 1] <= col[0]);
        for (f, w) in flags[1..m - 1].iter_mut().zip(col.windows(3)) {
            *f = u8::from(w[1] < w[0]) & u8::from(w[1] <= w[2]);
        }
        let lp = if lc == 0 { m - 1 } else { lc - 1 };
        let ln = if lc + 1 == m { 0 } else { lc + 1 };
        let (prev, next) = (&c[lp * m..][..m], &c[ln * m..][..m]);
        for (chunk_index, chunk) in flags.chunks(8).enumerate() {
            if chunk.iter().all(|&f| f == 0) {
                continue;
            }
            for (k, &f) in chunk.iter().enumerate() {
                if f == 0 {
                    continue;
                }
                let j = chunk_index * 8 + k;
                let v = col[j];
                let jp = if j == 0 { m - 1 } else { j - 1 };
                let jn = if j + 1 == m { 0 } else { j + 1 };
                if v < prev[j]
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
}
