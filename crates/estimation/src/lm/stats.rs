//! What comes after a solve: the parameter covariance, and a check of an analytic Jacobian.

use faer::{Mat, MatMut, MatRef};

use super::{LeastSquaresProblem, LmError};

/// Parameter covariance `sigma2 (J^T J)^-1` of a least-squares fit with Jacobian `jacobian`
/// (`m x n`, `m >= n`) and residual variance `sigma2`.
///
/// Computed from the thin SVD `J = U S V^T` as `sigma2 V S^-2 V^T`, never by forming and
/// inverting `J^T J`, which would square the condition number (the NIST Thurber problem loses
/// about half its digits that way).
///
/// With independent residual noise of variance `sigma2`, this is the covariance of the
/// parameters to first order, and the Cramer-Rao bound for Gaussian noise. For an unknown noise
/// level use [`residual_variance`].
///
/// # Errors
/// [`LmError::RankDeficient`] when `m < n` or the smallest singular value is below
/// `max(m, n) * eps` times the largest (some parameter combination does not change the
/// residuals); [`LmError::InvalidConfig`] for a negative or non-finite `sigma2`;
/// [`LmError::NonFiniteJacobian`] for a non-finite entry.
pub fn covariance(jacobian: MatRef<'_, f64>, sigma2: f64) -> Result<Mat<f64>, LmError> {
    if !(sigma2.is_finite() && sigma2 >= 0.0) {
        return Err(LmError::InvalidConfig {
            setting: "sigma2",
            value: sigma2,
            reason: "must be finite and non-negative",
        });
    }
    let (m, n) = (jacobian.nrows(), jacobian.ncols());
    if n == 0 || m == 0 {
        return Err(LmError::EmptyProblem {
            num_params: n,
            num_residuals: m,
        });
    }
    for j in 0..n {
        for i in 0..m {
            let value = jacobian[(i, j)];
            if !value.is_finite() {
                return Err(LmError::NonFiniteJacobian {
                    row: i,
                    col: j,
                    value,
                    iteration: 0,
                });
            }
        }
    }
    let threshold = m.max(n) as f64 * f64::EPSILON;
    if m < n {
        return Err(LmError::RankDeficient {
            ratio: 0.0,
            threshold,
        });
    }
    let svd = jacobian
        .thin_svd()
        .map_err(|_| LmError::DecompositionFailed)?;
    let s = svd.S().column_vector();
    let smax = s[0];
    let smin = s[n - 1];
    let ratio = if smax > 0.0 { smin / smax } else { 0.0 };
    if ratio.is_nan() || ratio <= threshold {
        return Err(LmError::RankDeficient { ratio, threshold });
    }
    let v = svd.V();
    let mut cov = Mat::<f64>::zeros(n, n);
    for k in 0..n {
        let w = sigma2 / (s[k] * s[k]);
        for j in 0..n {
            let vjk = v[(j, k)] * w;
            for i in 0..n {
                cov[(i, j)] += v[(i, k)] * vjk;
            }
        }
    }
    Ok(cov)
}

/// [`covariance`] of `problem` at `x`, evaluating the Jacobian there.
///
/// # Errors
/// As [`covariance`], plus [`LmError::DimensionMismatch`] when `x` has the wrong length.
pub fn covariance_at<P: LeastSquaresProblem + ?Sized>(
    problem: &mut P,
    x: &[f64],
    sigma2: f64,
) -> Result<Mat<f64>, LmError> {
    let (m, n) = checked_dims(problem, x)?;
    let mut jac = Mat::<f64>::zeros(m, n);
    problem.jacobian(x, jac.as_mut());
    covariance(jac.as_ref(), sigma2)
}

/// The usual unbiased estimate of the residual variance, `cost / (m - n)` for a least-squares
/// cost `sum r_i^2` over `m` residuals and `n` parameters; `None` when `m <= n`.
#[must_use]
pub fn residual_variance(cost: f64, num_residuals: usize, num_params: usize) -> Option<f64> {
    (num_residuals > num_params).then(|| cost / (num_residuals - num_params) as f64)
}

/// Result of [`check_jacobian`]: how far the analytic Jacobian is from central differences.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JacobianCheck {
    /// Largest `|analytic - numeric|` over all entries.
    pub max_abs_error: f64,
    /// Largest `|analytic - numeric| / max(|analytic|, |numeric|)` (0 where both are 0).
    pub max_rel_error: f64,
    /// Entry `(residual, parameter)` with the largest mixed error
    /// `|analytic - numeric| / (1 + |numeric|)`, the one to look at first.
    pub worst: (usize, usize),
    /// The analytic value at [`worst`](Self::worst).
    pub worst_analytic: f64,
    /// The central-difference value at [`worst`](Self::worst).
    pub worst_numeric: f64,
    /// The mixed error `|analytic - numeric| / (1 + |numeric|)` at [`worst`](Self::worst).
    pub worst_mixed_error: f64,
}

impl JacobianCheck {
    /// `true` if every entry agrees to `tol` in the mixed sense
    /// `|analytic - numeric| <= tol (1 + |numeric|)`: absolute for small entries, relative for
    /// large ones. Central differences with a good step are accurate to about `1e-8` relative
    /// (`eps^(2/3)`), so `tol = 1e-6` is a sensible choice.
    #[must_use]
    pub fn passes(&self, tol: f64) -> bool {
        self.worst_mixed_error <= tol
    }
}

/// Compares `problem.jacobian` at `x` with central differences of `problem.residuals`.
///
/// Parameter `j` is perturbed by `h_j = step * max(1, |x_j|)`; `step ~ eps^(1/3) ~ 6e-6` balances
/// truncation and rounding error for central differences.
///
/// # Errors
/// [`LmError::DimensionMismatch`] or [`LmError::EmptyProblem`] for a bad `x`;
/// [`LmError::InvalidConfig`] for a step that is not positive and finite;
/// [`LmError::NonFiniteResidual`] or [`LmError::NonFiniteJacobian`] when an evaluation is not
/// finite.
pub fn check_jacobian<P: LeastSquaresProblem + ?Sized>(
    problem: &mut P,
    x: &[f64],
    step: f64,
) -> Result<JacobianCheck, LmError> {
    if !(step.is_finite() && step > 0.0) {
        return Err(LmError::InvalidConfig {
            setting: "step",
            value: step,
            reason: "must be positive and finite",
        });
    }
    let (m, n) = checked_dims(problem, x)?;
    let mut analytic = Mat::<f64>::zeros(m, n);
    problem.jacobian(x, analytic.as_mut());
    let mut numeric = Mat::<f64>::zeros(m, n);
    finite_difference_jacobian(problem, x, step, numeric.as_mut())?;

    let mut out = JacobianCheck {
        max_abs_error: 0.0,
        max_rel_error: 0.0,
        worst: (0, 0),
        worst_analytic: analytic[(0, 0)],
        worst_numeric: numeric[(0, 0)],
        worst_mixed_error: 0.0,
    };
    for j in 0..n {
        for i in 0..m {
            let (a, d) = (analytic[(i, j)], numeric[(i, j)]);
            if !a.is_finite() {
                return Err(LmError::NonFiniteJacobian {
                    row: i,
                    col: j,
                    value: a,
                    iteration: 0,
                });
            }
            let err = (a - d).abs();
            let scale = a.abs().max(d.abs());
            let rel = if scale > 0.0 { err / scale } else { 0.0 };
            let mixed = err / (1.0 + d.abs());
            out.max_abs_error = out.max_abs_error.max(err);
            out.max_rel_error = out.max_rel_error.max(rel);
            if mixed > out.worst_mixed_error {
                out.worst_mixed_error = mixed;
                out.worst = (i, j);
                out.worst_analytic = a;
                out.worst_numeric = d;
            }
        }
    }
    Ok(out)
}

/// Central-difference Jacobian of `problem` at `x` into `out` (`m x n`), with the steps of
/// [`check_jacobian`]. Useful to solve a problem whose derivatives are not yet written.
///
/// # Errors
/// As [`check_jacobian`].
pub fn finite_difference_jacobian<P: LeastSquaresProblem + ?Sized>(
    problem: &mut P,
    x: &[f64],
    step: f64,
    mut out: MatMut<'_, f64>,
) -> Result<(), LmError> {
    if !(step.is_finite() && step > 0.0) {
        return Err(LmError::InvalidConfig {
            setting: "step",
            value: step,
            reason: "must be positive and finite",
        });
    }
    let (m, n) = checked_dims(problem, x)?;
    if out.nrows() != m || out.ncols() != n {
        return Err(LmError::DimensionMismatch {
            what: "Jacobian output (rows x columns)",
            expected: m * n,
            found: out.nrows() * out.ncols(),
        });
    }
    let mut xp = x.to_vec();
    let mut rp = vec![0.0; m];
    let mut rm = vec![0.0; m];
    for j in 0..n {
        let h = step * x[j].abs().max(1.0);
        xp[j] = x[j] + h;
        let hp = xp[j] - x[j];
        problem.residuals(&xp, &mut rp);
        xp[j] = x[j] - h;
        let hm = x[j] - xp[j];
        problem.residuals(&xp, &mut rm);
        xp[j] = x[j];
        for i in 0..m {
            for value in [rp[i], rm[i]] {
                if !value.is_finite() {
                    return Err(LmError::NonFiniteResidual {
                        index: i,
                        value,
                        param: j,
                    });
                }
            }
            // The representable steps hp, hm, not h, so that rounding of x +- h does not bias.
            out[(i, j)] = (rp[i] - rm[i]) / (hp + hm);
        }
    }
    Ok(())
}

fn checked_dims<P: LeastSquaresProblem + ?Sized>(
    problem: &P,
    x: &[f64],
) -> Result<(usize, usize), LmError> {
    let (m, n) = (problem.num_residuals(), problem.num_params());
    if m == 0 || n == 0 {
        return Err(LmError::EmptyProblem {
            num_params: n,
            num_residuals: m,
        });
    }
    if x.len() != n {
        return Err(LmError::DimensionMismatch {
            what: "x",
            expected: n,
            found: x.len(),
        });
    }
    if let Some((index, &value)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(LmError::NonFiniteStart { index, value });
    }
    Ok((m, n))
}
