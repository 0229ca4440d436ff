//! The linear algebra of Moré's trust region (MINPACK's `qrfac`, `lmpar` and `qrsolv`): a
//! Householder QR of `J` with column pivoting, once per Jacobian, and for each damping `lambda`
//! the solution of
//!
//! ```text
//! min |J p + r|^2 + lambda |D p|^2
//! ```
//!
//! by Givens rotations that fold `sqrt(lambda) D` into `R`, so that a trial costs `O(n^2)`
//! after the `O(m n^2)` factorization. [`damping_for_region`] finds the damping whose step is as
//! long as the trust region (Moré, *The Levenberg-Marquardt algorithm: implementation and
//! theory*, 1978, section 5), usually in one to three such solves.
//!
//! Storage is column-major. `D` is given as the scaled norms `d_j` (the square roots of the
//! Marquardt scaling `diag(J^T J)`), as in MINPACK.

use super::dense::dot;

/// Iterations of the search for the damping whose step fits the trust region (MINPACK's limit).
const MAX_DAMPING_ITERATIONS: usize = 10;

/// The QR factorization `J P = Q R` of one Jacobian, and `Q^T r`.
///
/// `a` (`rows x n`, column-major) holds `R` in its upper triangle, diagonal included; its strict
/// lower triangle is scratch for the damped solves.
pub(crate) struct Factored<'a> {
    pub(crate) a: &'a mut [f64],
    pub(crate) rows: usize,
    pub(crate) n: usize,
    pub(crate) ipvt: &'a mut [usize],
    /// First `n` components of `Q^T r`.
    pub(crate) qtr: &'a mut [f64],
}

/// Householder QR with column pivoting of `a` (`rows x n`, `rows >= n`) in place, and `Q^T r`
/// of the residuals `r` (length `rows`, overwritten): on return `a`'s upper triangle is `R`,
/// `ipvt` the permutation `P` (column `j` of `R` is column `ipvt[j]` of `J`) and `qtr` the first
/// `n` components of `Q^T r`, and `acnorm` the norms of `J`'s columns (in `J`'s order).
/// `rdiag` and `norms` are scratch of length `n`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn qr_factor(
    a: &mut [f64],
    rows: usize,
    n: usize,
    r: &mut [f64],
    rdiag: &mut [f64],
    norms: &mut [f64],
    ipvt: &mut [usize],
    qtr: &mut [f64],
    acnorm: &mut [f64],
) {
    for j in 0..n {
        let c = &a[j * rows..(j + 1) * rows];
        rdiag[j] = dot(c, c).sqrt();
        norms[j] = rdiag[j];
        acnorm[j] = rdiag[j];
        ipvt[j] = j;
    }
    for j in 0..n {
        // Bring the column of largest remaining norm to position j.
        let mut kmax = j;
        for k in j + 1..n {
            if rdiag[k] > rdiag[kmax] {
                kmax = k;
            }
        }
        if kmax != j {
            for i in 0..rows {
                a.swap(i + j * rows, i + kmax * rows);
            }
            rdiag[kmax] = rdiag[j];
            norms[kmax] = norms[j];
            ipvt.swap(j, kmax);
        }
        let (head, tail) = a.split_at_mut((j + 1) * rows);
        let v = &mut head[j * rows + j..(j + 1) * rows];
        let mut ajnorm = dot(v, v).sqrt();
        if ajnorm != 0.0 {
            if v[0] < 0.0 {
                ajnorm = -ajnorm;
            }
            for vi in v.iter_mut() {
                *vi /= ajnorm;
            }
            v[0] += 1.0;
            let v: &[f64] = v;
            for k in j + 1..n {
                let c = &mut tail[(k - j - 1) * rows + j..(k - j) * rows];
                let s = dot(v, c) / v[0];
                for (ci, vi) in c.iter_mut().zip(v) {
                    *ci -= s * vi;
                }
                if rdiag[k] != 0.0 {
                    // Downdate the remaining norm, recomputing it when cancellation looms.
                    let t = c[0] / rdiag[k];
                    rdiag[k] *= (1.0 - t * t).max(0.0).sqrt();
                    let q = rdiag[k] / norms[k];
                    if 0.05 * q * q <= f64::EPSILON {
                        rdiag[k] = dot(&c[1..], &c[1..]).sqrt();
                        norms[k] = rdiag[k];
                    }
                }
            }
            let b = &mut r[j..rows];
            let s = dot(v, b) / v[0];
            for (bi, vi) in b.iter_mut().zip(v) {
                *bi -= s * vi;
            }
        }
        rdiag[j] = -ajnorm;
        qtr[j] = r[j];
    }
    for j in 0..n {
        a[j + j * rows] = rdiag[j];
    }
}

impl Factored<'_> {
    /// `R[i, j]`, `i <= j`.
    #[inline]
    fn r(&self, i: usize, j: usize) -> f64 {
        self.a[i + j * self.rows]
    }

    /// Number of leading non-zero diagonal entries of `R` (the rank MINPACK uses).
    fn rank(&self) -> usize {
        (0..self.n)
            .position(|j| self.r(j, j) == 0.0)
            .unwrap_or(self.n)
    }

    /// `|Q_1^T r|^2` over the first `rank` components: the reduction of `|r|^2` by the
    /// Gauss-Newton step.
    pub(crate) fn gauss_newton_reduction(&self) -> f64 {
        let k = self.rank();
        dot(&self.qtr[..k], &self.qtr[..k])
    }

    /// `|R P^T p|`, with `p` in the original order.
    pub(crate) fn model_norm(&self, p: &[f64], work: &mut [f64]) -> f64 {
        let n = self.n;
        work[..n].fill(0.0);
        for j in 0..n {
            let t = p[self.ipvt[j]];
            for (i, w) in work.iter_mut().enumerate().take(j + 1) {
                *w += self.r(i, j) * t;
            }
        }
        dot(&work[..n], &work[..n]).sqrt()
    }

    /// The Gauss-Newton step `x` of `min |J x - r|` (the sign of MINPACK: the solver steps by
    /// `-x`), with the components beyond the rank of `R` set to zero.
    fn gauss_newton(&self, x: &mut [f64], work: &mut [f64]) {
        let n = self.n;
        let k = self.rank();
        work[..n].copy_from_slice(&self.qtr[..n]);
        work[k..n].fill(0.0);
        for j in (0..k).rev() {
            work[j] /= self.r(j, j);
            let t = work[j];
            for (i, w) in work.iter_mut().enumerate().take(j) {
                *w -= self.a[i + j * self.rows] * t;
            }
        }
        for j in 0..n {
            x[self.ipvt[j]] = work[j];
        }
    }

    /// `|D p_GN|` of the Gauss-Newton step (see [`Factored::gauss_newton`]); `x` and `work`
    /// are scratch of length `n`.
    pub(crate) fn gauss_newton_norm(&self, d: &[f64], x: &mut [f64], work: &mut [f64]) -> f64 {
        self.gauss_newton(x, work);
        scaled_norm(x, d)
    }

    /// MINPACK's `qrsolv`: `x` minimizing `|J x - r|^2 + |diag(dl) x|^2` given the factorization.
    /// On return the strict lower triangle of `a` and `sdiag` hold the triangular factor `S` of
    /// `R^T R + P^T diag(dl)^2 P` (transposed), which the damping search needs; `R` is intact.
    /// `keep` and `work` are scratch.
    fn solve_damped(
        &mut self,
        dl: &[f64],
        x: &mut [f64],
        sdiag: &mut [f64],
        keep: &mut [f64],
        work: &mut [f64],
    ) {
        let (n, rows) = (self.n, self.rows);
        let a = &mut *self.a;
        // Copy R into the lower triangle (transposed), keep its diagonal, and Q^T r in work.
        for j in 0..n {
            for i in j + 1..n {
                a[i + j * rows] = a[j + i * rows];
            }
            keep[j] = a[j + j * rows];
            work[j] = self.qtr[j];
        }
        for j in 0..n {
            // Eliminate row j of the diagonal matrix, whose entry sits at the pivoted column.
            let l = self.ipvt[j];
            if dl[l] != 0.0 {
                sdiag[j..n].fill(0.0);
                sdiag[j] = dl[l];
                let mut qtbpj = 0.0;
                for k in j..n {
                    if sdiag[k] == 0.0 {
                        continue;
                    }
                    let rkk = a[k + k * rows];
                    let (c, s) = if rkk.abs() < sdiag[k].abs() {
                        let cot = rkk / sdiag[k];
                        let s = 0.5 / (0.25 + 0.25 * cot * cot).sqrt();
                        (s * cot, s)
                    } else {
                        let t = sdiag[k] / rkk;
                        let c = 0.5 / (0.25 + 0.25 * t * t).sqrt();
                        (c, c * t)
                    };
                    a[k + k * rows] = c * rkk + s * sdiag[k];
                    let t = c * work[k] + s * qtbpj;
                    qtbpj = -s * work[k] + c * qtbpj;
                    work[k] = t;
                    for i in k + 1..n {
                        let t = c * a[i + k * rows] + s * sdiag[i];
                        sdiag[i] = -s * a[i + k * rows] + c * sdiag[i];
                        a[i + k * rows] = t;
                    }
                }
            }
            // The diagonal of S goes to sdiag; R's diagonal is restored.
            sdiag[j] = a[j + j * rows];
            a[j + j * rows] = keep[j];
        }
        // Back substitution with S (its upper triangle stored transposed in the lower one).
        let k = sdiag[..n].iter().position(|&d| d == 0.0).unwrap_or(n);
        work[k..n].fill(0.0);
        for j in (0..k).rev() {
            let mut s = 0.0;
            for i in j + 1..k {
                s += a[i + j * rows] * work[i];
            }
            work[j] = (work[j] - s) / sdiag[j];
        }
        for j in 0..n {
            x[self.ipvt[j]] = work[j];
        }
    }
}

/// Scaled norm `|D v|`.
pub(crate) fn scaled_norm(v: &[f64], d: &[f64]) -> f64 {
    v.iter()
        .zip(d)
        .map(|(v, d)| (d * v) * (d * v))
        .sum::<f64>()
        .sqrt()
}

/// Scratch of [`damping_for_region`], `n` each.
pub(crate) struct DampingScratch<'a> {
    pub(crate) sdiag: &'a mut [f64],
    pub(crate) dl: &'a mut [f64],
    pub(crate) w1: &'a mut [f64],
    pub(crate) w2: &'a mut [f64],
    pub(crate) keep: &'a mut [f64],
}

/// The outcome of [`damping_for_region`].
pub(crate) struct RegionStep {
    /// The damping `lambda` (MINPACK's `par`); zero for the Gauss-Newton step.
    pub(crate) lambda: f64,
    /// `|D p_GN|`, the scaled length of the Gauss-Newton step (of its least-squares solution
    /// on the range of `R` when `J` is rank-deficient).
    pub(crate) gauss_newton_norm: f64,
}

/// MINPACK's `lmpar`: the damping `lambda >= 0` and step `x` (solver steps by `-x`) of
/// `min |J x - r|^2 + lambda |D x|^2` such that either `lambda = 0` and `|D x| <= 1.1 delta`,
/// or `|D x|` is within 10 % of `delta`. `lambda` on entry is the previous damping (a start
/// for the search). `d` is the scaling (positive).
// Indexed loops over the triangles of R and S, as in MINPACK, read more plainly than iterators.
#[allow(clippy::needless_range_loop)]
pub(crate) fn damping_for_region(
    f: &mut Factored<'_>,
    d: &[f64],
    delta: f64,
    lambda: f64,
    x: &mut [f64],
    s: DampingScratch<'_>,
) -> RegionStep {
    let n = f.n;
    let DampingScratch {
        sdiag,
        dl,
        w1,
        w2,
        keep,
    } = s;
    let dwarf = f64::MIN_POSITIVE;

    f.gauss_newton(x, w1);
    for j in 0..n {
        w2[j] = d[j] * x[j];
    }
    let mut dxnorm = dot(&w2[..n], &w2[..n]).sqrt();
    let gauss_newton_norm = dxnorm;
    let mut fp = dxnorm - delta;
    if fp <= 0.1 * delta {
        return RegionStep {
            lambda: 0.0,
            gauss_newton_norm,
        };
    }

    // A lower bound of the damping from the Newton step on phi(lambda) = |D x| - delta at 0
    // (only when R has full rank).
    let rank = f.rank();
    let mut parl = 0.0;
    if rank == n {
        for j in 0..n {
            let l = f.ipvt[j];
            w1[j] = d[l] * (w2[l] / dxnorm);
        }
        for j in 0..n {
            let mut sum = 0.0;
            for i in 0..j {
                sum += f.r(i, j) * w1[i];
            }
            w1[j] = (w1[j] - sum) / f.r(j, j);
        }
        let t = dot(&w1[..n], &w1[..n]).sqrt();
        parl = ((fp / delta) / t) / t;
    }
    // An upper bound: |(J D^-1)^T r| / delta.
    for j in 0..n {
        let mut sum = 0.0;
        for i in 0..=j {
            sum += f.r(i, j) * f.qtr[i];
        }
        w1[j] = sum / d[f.ipvt[j]];
    }
    let gnorm = dot(&w1[..n], &w1[..n]).sqrt();
    let mut paru = gnorm / delta;
    if paru == 0.0 {
        paru = dwarf / delta.min(0.1);
    }
    let mut par = lambda.max(parl).min(paru);
    if par == 0.0 {
        par = gnorm / dxnorm;
    }

    for _ in 0..MAX_DAMPING_ITERATIONS {
        if par == 0.0 {
            par = dwarf.max(0.001 * paru);
        }
        let sp = par.sqrt();
        for j in 0..n {
            dl[j] = sp * d[j];
        }
        f.solve_damped(dl, x, sdiag, keep, w1);
        for j in 0..n {
            w2[j] = d[j] * x[j];
        }
        dxnorm = dot(&w2[..n], &w2[..n]).sqrt();
        let previous = fp;
        fp = dxnorm - delta;
        if fp.abs() <= 0.1 * delta || (parl == 0.0 && fp <= previous && previous < 0.0) {
            break;
        }
        // Newton correction of the damping.
        for j in 0..n {
            let l = f.ipvt[j];
            w1[j] = d[l] * (w2[l] / dxnorm);
        }
        for j in 0..n {
            w1[j] /= sdiag[j];
            let t = w1[j];
            for i in j + 1..n {
                w1[i] -= f.a[i + j * f.rows] * t;
            }
        }
        let t = dot(&w1[..n], &w1[..n]).sqrt();
        let parc = ((fp / delta) / t) / t;
        if fp > 0.0 {
            parl = parl.max(par);
        } else if fp < 0.0 {
            paru = paru.min(par);
        }
        par = parl.max(par + parc);
    }
    RegionStep {
        lambda: par,
        gauss_newton_norm,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fixed full `m x n` matrix and vector.
    fn fixture(m: usize, n: usize) -> (Vec<f64>, Vec<f64>) {
        let jac = (0..m * n)
            .map(|k| ((k * 7 + 3) % 11) as f64 - 5.0 + 0.1 * k as f64)
            .collect();
        let r = (0..m).map(|i| (i as f64 * 0.37).sin()).collect();
        (jac, r)
    }

    /// `J^T J x + lambda D^2 x - J^T r`, the residual of the damped normal equations.
    fn normal_residual(jac: &[f64], r: &[f64], d: &[f64], lambda: f64, x: &[f64]) -> Vec<f64> {
        let (m, n) = (r.len(), x.len());
        let jx: Vec<f64> = (0..m)
            .map(|i| (0..n).map(|j| jac[i + j * m] * x[j]).sum())
            .collect();
        (0..n)
            .map(|j| {
                let c = &jac[j * m..(j + 1) * m];
                dot(c, &jx) + lambda * d[j] * d[j] * x[j] - dot(c, r)
            })
            .collect()
    }

    /// Factors `jac` and runs the damping search for the region `delta`.
    fn solve(jac: &[f64], r: &[f64], d: &[f64], delta: f64) -> (Vec<f64>, RegionStep, f64) {
        let (m, n) = (r.len(), d.len());
        let mut a = jac.to_vec();
        let mut rr = r.to_vec();
        let mut v = vec![vec![0.0; n]; 10];
        let mut ipvt = vec![0; n];
        let [rdiag, norms, qtr, sdiag, dl, w1, w2, keep, x, acnorm] = &mut v[..] else {
            unreachable!()
        };
        qr_factor(&mut a, m, n, &mut rr, rdiag, norms, &mut ipvt, qtr, acnorm);
        let mut f = Factored {
            a: &mut a,
            rows: m,
            n,
            ipvt: &mut ipvt,
            qtr,
        };
        let gn_reduction = f.gauss_newton_reduction();
        let step = damping_for_region(
            &mut f,
            d,
            delta,
            0.0,
            x,
            DampingScratch {
                sdiag,
                dl,
                w1,
                w2,
                keep,
            },
        );
        (x.clone(), step, gn_reduction)
    }

    #[test]
    fn the_gauss_newton_step_is_taken_when_it_fits() {
        let (m, n) = (9, 4);
        let (jac, r) = fixture(m, n);
        let d = [1.0, 2.0, 0.5, 3.0];
        let (x, step, gn_reduction) = solve(&jac, &r, &d, 1e6);
        assert_eq!(step.lambda, 0.0);
        assert!((scaled_norm(&x, &d) - step.gauss_newton_norm).abs() < 1e-12);
        for e in normal_residual(&jac, &r, &d, 0.0, &x) {
            assert!(e.abs() < 1e-10, "{e}");
        }
        // The Gauss-Newton reduction is |r|^2 - |r - J x|^2.
        let rest: f64 = (0..m)
            .map(|i| r[i] - (0..n).map(|j| jac[i + j * m] * x[j]).sum::<f64>())
            .map(|v| v * v)
            .sum();
        assert!((dot(&r, &r) - rest - gn_reduction).abs() < 1e-10);
    }

    #[test]
    fn a_long_gauss_newton_step_is_damped_to_the_region() {
        let (m, n) = (9, 4);
        let (jac, r) = fixture(m, n);
        let d = [1.0, 2.0, 0.5, 3.0];
        let (_, gn, _) = solve(&jac, &r, &d, 1e6);
        for shrink in [0.5, 0.1, 1e-3] {
            let delta = shrink * gn.gauss_newton_norm;
            let (x, step, _) = solve(&jac, &r, &d, delta);
            assert!(step.lambda > 0.0);
            let len = scaled_norm(&x, &d);
            assert!((len - delta).abs() <= 0.1 * delta, "{len} vs {delta}");
            // The step solves the damped normal equations of its own lambda.
            for e in normal_residual(&jac, &r, &d, step.lambda, &x) {
                assert!(e.abs() < 1e-9 * (1.0 + step.lambda), "{e}");
            }
        }
    }

    #[test]
    fn a_zero_column_gives_a_finite_step() {
        let (m, n) = (6, 3);
        let (mut jac, r) = fixture(m, n);
        jac[m..2 * m].fill(0.0);
        let d = [1.0, 1e-15, 1.0];
        for delta in [1e6, 1e-2] {
            let (x, step, _) = solve(&jac, &r, &d, delta);
            assert!(x.iter().all(|v| v.is_finite()), "{x:?}");
            assert!(step.gauss_newton_norm.is_finite());
            assert!(scaled_norm(&x, &d) <= 1.1 * delta.min(step.gauss_newton_norm) + 1e-12);
        }
    }
}
