//! The dense linear algebra of one LM iteration: the normal equations `J^T J`, `J^T r`, and the
//! Cholesky solve of the damped system.
//!
//! Two implementations share one storage layout (column-major `Vec<f64>`, viewed as faer
//! matrices when faer does the work):
//!
//! * [`NormalSolver::Faer`]: faer's `matmul` for `J^T J` and `J^T r`, faer's blocked Cholesky
//!   (`llt::factor::cholesky_in_place`, its scratch memory held in the workspace) and its
//!   triangular solves. Forming `J^T J` is a BLAS-3 product, the path that scales to many
//!   parameters and residuals.
//! * [`NormalSolver::Small`]: a hand-written Householder QR of the stacked matrix
//!   `[J; sqrt(lambda D)]`, as in MINPACK. Two reasons. faer dispatches through generic,
//!   size-agnostic kernels (runtime shape checks, SIMD dispatch, recursion thresholds), which
//!   costs a few hundred nanoseconds per call: for the two-parameter localization problem that
//!   fixed cost is larger than the arithmetic (a 20 x 2 QR is about 200 flops). And QR works
//!   with the condition number of `J` rather than its square, which the normal equations
//!   have: on Powell's singular function the Cholesky path stalls at `|x| ~ 1e-8` where the
//!   curvature `a^2` of the singular direction drops below the rounding of `J^T J`, while the
//!   QR path converges on. For `n` parameters the QR costs about twice the flops of forming
//!   `J^T J`, negligible for small `n`, which is what [`NormalSolver::Auto`] picks.
//!
//! The benchmark `benches/lm.rs` (group `normal_solver`) measures whole solves with both.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::llt;
use faer::linalg::matmul::matmul;
use faer::{Accum, MatMut, MatRef, Par};

/// Which implementation forms and solves the normal equations (see the
/// `lm` module's documentation for the measured trade-off).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum NormalSolver {
    /// [`NormalSolver::Small`] up to [`SMALL_MAX_PARAMS`] parameters, [`NormalSolver::Faer`]
    /// beyond.
    #[default]
    Auto,
    /// faer's matrix product for `J^T J` and its Cholesky factorization.
    Faer,
    /// Hand-written Householder QR of `[J; sqrt(lambda D)]`, no per-call overhead.
    Small,
}

/// Largest number of parameters for which [`NormalSolver::Auto`] uses the hand-written QR.
///
/// Up to this size the QR is a few thousand flops and faer's fixed per-call cost matters; at
/// 7 parameters (Thurber) both paths already take about the same time (benchmark group
/// `normal_solver`), so the limit is set by accuracy preference, not speed.
pub const SMALL_MAX_PARAMS: usize = 16;

impl NormalSolver {
    pub(crate) fn use_small(self, n: usize) -> bool {
        match self {
            NormalSolver::Auto => n <= SMALL_MAX_PARAMS,
            NormalSolver::Faer => false,
            NormalSolver::Small => true,
        }
    }
}

/// Dot product with four accumulators, so that the loop pipelines (a single accumulator
/// serializes on the add latency; floating-point reassociation is not done by the compiler).
#[inline]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0f64; 4];
    let chunks = n / 4;
    for c in 0..chunks {
        let i = 4 * c;
        acc[0] += a[i] * b[i];
        acc[1] += a[i + 1] * b[i + 1];
        acc[2] += a[i + 2] * b[i + 2];
        acc[3] += a[i + 3] * b[i + 3];
    }
    let mut tail = 0.0;
    for i in 4 * chunks..n {
        tail += a[i] * b[i];
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

/// `g = J^T r` and `jtj = J^T J`, `J` column-major `m x n`: in full for the faer path, only its
/// diagonal for the small (QR) path.
pub(crate) fn normal_equations(
    small: bool,
    jac: &[f64],
    m: usize,
    n: usize,
    r: &[f64],
    jtj: &mut [f64],
    g: &mut [f64],
) {
    if small {
        // The QR path needs only the diagonal (column norms) and the gradient.
        for j in 0..n {
            let cj = &jac[j * m..(j + 1) * m];
            g[j] = dot(cj, r);
            jtj[j + j * n] = dot(cj, cj);
        }
    } else {
        let jm = MatRef::from_column_major_slice(jac, m, n);
        matmul(
            MatMut::from_column_major_slice_mut(jtj, n, n),
            Accum::Replace,
            jm.transpose(),
            jm,
            1.0,
            Par::Seq,
        );
        matmul(
            MatMut::from_column_major_slice_mut(g, n, 1),
            Accum::Replace,
            jm.transpose(),
            MatRef::from_column_major_slice(r, m, 1),
            1.0,
            Par::Seq,
        );
    }
}

/// Scratch memory for faer's Cholesky, sized once per problem size.
pub(crate) struct FaerScratch {
    buf: Option<MemBuffer>,
    dim: usize,
}

impl core::fmt::Debug for FaerScratch {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("FaerScratch")
            .field("allocated", &self.buf.is_some())
            .field("dim", &self.dim)
            .finish()
    }
}

impl FaerScratch {
    pub(crate) fn new() -> Self {
        Self { buf: None, dim: 0 }
    }

    fn ensure(&mut self, n: usize) -> &mut MemBuffer {
        if self.buf.is_none() || self.dim < n {
            let req = StackReq::any_of(&[
                llt::factor::cholesky_in_place_scratch::<f64>(n, Par::Seq, Default::default()),
                llt::solve::solve_in_place_scratch::<f64>(n, 1, Par::Seq),
            ]);
            self.buf = Some(MemBuffer::new(req));
            self.dim = n;
        }
        // Just filled above when it was empty.
        self.buf
            .get_or_insert_with(|| MemBuffer::new(StackReq::EMPTY))
    }
}

/// Solves `A x = b` for symmetric positive definite `A` (lower triangle read, overwritten by its
/// Cholesky factor), `b` overwritten by `x`. Returns `false` when `A` is not positive definite
/// to working precision, in which case the caller raises the damping.
pub(crate) fn cholesky_solve(
    a: &mut [f64],
    n: usize,
    b: &mut [f64],
    scratch: &mut FaerScratch,
) -> bool {
    let buf = scratch.ensure(n);
    let stack = MemStack::new(buf);
    let mut am = MatMut::from_column_major_slice_mut(a, n, n);
    if llt::factor::cholesky_in_place(
        am.as_mut(),
        Default::default(),
        Par::Seq,
        stack,
        Default::default(),
    )
    .is_err()
    {
        return false;
    }
    llt::solve::solve_in_place(
        am.as_ref(),
        MatMut::from_column_major_slice_mut(b, n, 1),
        Par::Seq,
        MemStack::new(buf),
    );
    b.iter().all(|v| v.is_finite())
}

/// Solves the damped least-squares problem `min |J dx + r|^2 + lambda |D^1/2 dx|^2` by Householder
/// QR of the stacked matrix `[J; sqrt(lambda D)]` (`(m + n) x n`, built into `aug`), which is
/// what MINPACK does: it works with the condition number of `J`, not its square, so that on a
/// problem with a singular Jacobian at the solution (Powell's) the step stays accurate down to
/// residuals near the rounding level. `rhs` (length `m + n`) is scratch; the step goes to `dx`.
/// Returns `false` if a column of the stacked matrix is zero or a value is not finite.
#[allow(clippy::too_many_arguments)]
pub(crate) fn damped_qr_solve(
    jac: &[f64],
    r: &[f64],
    diag: &[f64],
    lambda: f64,
    floor: f64,
    m: usize,
    n: usize,
    aug: &mut [f64],
    rhs: &mut [f64],
    dx: &mut [f64],
) -> bool {
    let p = m + n;
    for j in 0..n {
        let col = &mut aug[j * p..(j + 1) * p];
        col[..m].copy_from_slice(&jac[j * m..(j + 1) * m]);
        col[m..].fill(0.0);
        col[m + j] = (lambda * diag[j].max(floor)).sqrt();
    }
    for (b, &ri) in rhs[..m].iter_mut().zip(r) {
        *b = -ri;
    }
    rhs[m..p].fill(0.0);
    for k in 0..n {
        let (head, tail) = aug.split_at_mut((k + 1) * p);
        let v = &mut head[k * p + k..(k + 1) * p];
        let norm = dot(v, v).sqrt();
        if !(norm > 0.0 && norm.is_finite()) {
            return false;
        }
        // Reflect onto -sign(v0) |v| e1, avoiding cancellation in v0 - alpha.
        let alpha = if v[0] > 0.0 { -norm } else { norm };
        v[0] -= alpha;
        let vtv = dot(v, v);
        let v: &[f64] = v;
        for j in k + 1..n {
            let c = &mut tail[(j - k - 1) * p + k..(j - k) * p];
            let s = 2.0 * dot(v, c) / vtv;
            for (ci, vi) in c.iter_mut().zip(v) {
                *ci -= s * vi;
            }
        }
        let b = &mut rhs[k..p];
        let s = 2.0 * dot(v, b) / vtv;
        for (bi, vi) in b.iter_mut().zip(v) {
            *bi -= s * vi;
        }
        dx[k] = alpha; // R_kk, until the back substitution overwrites it
    }
    for i in (0..n).rev() {
        let mut s = rhs[i];
        for j in i + 1..n {
            s -= aug[j * p + i] * dx[j];
        }
        dx[i] = s / dx[i];
    }
    dx.iter().all(|v| v.is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fixed full `m x n` matrix and vector.
    fn fixture(m: usize, n: usize) -> (Vec<f64>, Vec<f64>) {
        let jac = (0..m * n)
            .map(|k| ((k * 7 + 3) % 11) as f64 - 5.0)
            .collect();
        let r = (0..m).map(|i| (i as f64 * 0.37).sin()).collect();
        (jac, r)
    }

    /// The QR path and the faer Cholesky path solve the same damped problem, and the solution
    /// satisfies the damped normal equations.
    #[test]
    fn qr_and_cholesky_agree_on_the_damped_step() {
        let (m, n, lambda) = (9, 4, 0.3);
        let (jac, r) = fixture(m, n);
        let mut jtj = vec![0.0; n * n];
        let mut g = vec![0.0; n];
        normal_equations(false, &jac, m, n, &r, &mut jtj, &mut g);
        let diag: Vec<f64> = (0..n).map(|j| jtj[j + j * n]).collect();

        let mut a = jtj.clone();
        let mut chol = g.iter().map(|v| -v).collect::<Vec<_>>();
        for j in 0..n {
            a[j + j * n] += lambda * diag[j];
        }
        assert!(cholesky_solve(
            &mut a,
            n,
            &mut chol,
            &mut FaerScratch::new()
        ));

        let mut aug = vec![0.0; (m + n) * n];
        let mut rhs = vec![0.0; m + n];
        let mut qr = vec![0.0; n];
        assert!(damped_qr_solve(
            &jac, &r, &diag, lambda, 0.0, m, n, &mut aug, &mut rhs, &mut qr
        ));
        for i in 0..n {
            // (J^T J + lambda D) dx + g = 0
            let res: f64 = (0..n).map(|k| jtj[i + k * n] * qr[k]).sum::<f64>()
                + lambda * diag[i] * qr[i]
                + g[i];
            assert!(res.abs() < 1e-10 * diag[i], "row {i}: {res}");
            assert!((qr[i] - chol[i]).abs() < 1e-10 * (1.0 + chol[i].abs()));
        }
    }

    #[test]
    fn singular_matrix_is_rejected() {
        let mut a = vec![1.0, 1.0, 1.0, 1.0];
        let mut b = vec![1.0, 2.0];
        assert!(!cholesky_solve(&mut a, 2, &mut b, &mut FaerScratch::new()));
        // A zero column with zero damping cannot be reduced.
        let jac = vec![1.0, 2.0, 0.0, 0.0];
        let mut aug = vec![0.0; 8];
        let mut rhs = vec![0.0; 4];
        let mut dx = vec![0.0; 2];
        assert!(!damped_qr_solve(
            &jac,
            &[1.0, 1.0],
            &[5.0, 0.0],
            1.0,
            0.0,
            2,
            2,
            &mut aug,
            &mut rhs,
            &mut dx
        ));
    }
}
