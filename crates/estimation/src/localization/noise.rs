//! The residual covariance in factored form, and the generalized least-squares problem and
//! information matrix on it, in time and memory linear in the samples.
//!
//! The residuals of equation (11) share the first readings `u_0` and `u_bar_0`, so their
//! covariance ([`LocalizationProblem::residual_covariance`]) is a diagonal plus a matrix of rank
//! two:
//!
//! ```text
//! S = D + U U^T,    D = diag(own variance of each residual),    U = sigma_u [a  b]
//! ```
//!
//! with `a_i`, `b_i` residual `i`'s sensitivities to `u_0` and `u_bar_0`. Forming `S` costs
//! `n^2` memory and factoring it `n^3` time; this module never does either.
//!
//! * The generalized least-squares estimate `min r^T S^-1 r` is the least-squares estimate of
//!   the problem with two nuisance parameters `z` (the errors of the shared readings, in units
//!   of their standard deviation) and residuals `D^-1/2 (r - U z)` and `z`: minimizing over `z`
//!   gives back `r^T S^-1 r` exactly (the Woodbury identity), so the solver sees `n + 2`
//!   residuals in four unknowns instead of a dense whitening.
//! * The information matrix `J^T S^-1 J` is, by the same identity,
//!   `J^T D^-1 J - C^T M^-1 C` with `C = U^T D^-1 J` and `M = I + U^T D^-1 U`, both `2 x 2`.

use faer::MatMut;
use rollgrasp_geometry::Curve;

use super::{LocalizationProblem, NoiseModel};
use crate::lm::LeastSquaresProblem;

/// The residual covariance `S = D + U U^T` at one placement, factored.
#[derive(Debug, Clone)]
pub(crate) struct NoiseStructure {
    /// `1 / D_i`: every own variance is positive.
    inverse_own: Vec<f64>,
    /// Row `i` of `U`.
    shared: Vec<[f64; 2]>,
}

impl NoiseStructure {
    /// The structure of `problem`'s residual covariance at `(s0, s0_bar)` under `noise`;
    /// `None` when some residual has no noise of its own (`S` may then be singular).
    pub(crate) fn new(
        problem: &LocalizationProblem<'_>,
        s0: f64,
        s0_bar: f64,
        noise: &NoiseModel,
    ) -> Option<Self> {
        let n = problem.num_equations();
        let mut inverse_own = Vec::with_capacity(n);
        let mut shared = Vec::with_capacity(n);
        for i in 0..n {
            let (own, a, b) = problem.noise_terms(i, s0, s0_bar, noise);
            if !(own > 0.0 && own.is_finite()) {
                return None;
            }
            inverse_own.push(1.0 / own);
            shared.push([noise.u * a, noise.u * b]);
        }
        Some(Self {
            inverse_own,
            shared,
        })
    }

    /// `M = I + U^T D^-1 U`.
    fn capacitance(&self) -> [[f64; 2]; 2] {
        let mut uwu = [[0.0; 2]; 2];
        for (u, w) in self.shared.iter().zip(&self.inverse_own) {
            for p in 0..2 {
                for q in 0..2 {
                    uwu[p][q] += w * u[p] * u[q];
                }
            }
        }
        capacitance(uwu)
    }

    /// The information matrix `J^T S^-1 J` of the rows `jacobian` (one `[d/ds0, d/ds0_bar]`
    /// per residual); `None` when it is not finite.
    pub(crate) fn information(&self, jacobian: &[[f64; 2]]) -> Option<[[f64; 2]; 2]> {
        let mut jwj = [[0.0; 2]; 2];
        let mut c = [[0.0; 2]; 2];
        for ((j, u), w) in jacobian.iter().zip(&self.shared).zip(&self.inverse_own) {
            for p in 0..2 {
                for q in 0..2 {
                    jwj[p][q] += w * j[p] * j[q];
                    c[p][q] += w * u[p] * j[q];
                }
            }
        }
        let m_inv = inverse_2x2(self.capacitance())?;
        let info = minus_woodbury(jwj, &c, &m_inv, &c);
        info.iter().flatten().all(|v| v.is_finite()).then_some(info)
    }

    /// `r^T S^-1 r` by the Woodbury identity.
    #[cfg(test)]
    pub(crate) fn quadratic_form(&self, r: &[f64]) -> f64 {
        let mut rwr = 0.0;
        let mut ur = [0.0; 2];
        for ((ri, u), w) in r.iter().zip(&self.shared).zip(&self.inverse_own) {
            rwr += w * ri * ri;
            ur[0] += w * u[0] * ri;
            ur[1] += w * u[1] * ri;
        }
        let m_inv = inverse_2x2(self.capacitance()).unwrap_or([[0.0; 2]; 2]);
        let mut correction = 0.0;
        for p in 0..2 {
            for q in 0..2 {
                correction += ur[p] * m_inv[p][q] * ur[q];
            }
        }
        rwr - correction
    }
}

/// `M = I + U^T D^-1 U` from `U^T D^-1 U`.
pub(crate) fn capacitance(uwu: [[f64; 2]; 2]) -> [[f64; 2]; 2] {
    [[1.0 + uwu[0][0], uwu[0][1]], [uwu[1][0], 1.0 + uwu[1][1]]]
}

/// `a - c^T m_inv d`, the Woodbury identity's correction of a `2 x 2` block (`c`, `d` the
/// blocks `U^T D^-1 X` and `U^T D^-1 Y` of the two sides).
pub(crate) fn minus_woodbury(
    a: [[f64; 2]; 2],
    c: &[[f64; 2]; 2],
    m_inv: &[[f64; 2]; 2],
    d: &[[f64; 2]; 2],
) -> [[f64; 2]; 2] {
    let mut out = a;
    for (p, row) in out.iter_mut().enumerate() {
        for (q, v) in row.iter_mut().enumerate() {
            for (r, m_row) in m_inv.iter().enumerate() {
                for (t, m) in m_row.iter().enumerate() {
                    *v -= c[r][p] * m * d[t][q];
                }
            }
        }
    }
    out
}

/// The inverse of a `2 x 2` matrix; `None` when it is singular or not finite.
pub(crate) fn inverse_2x2(m: [[f64; 2]; 2]) -> Option<[[f64; 2]; 2]> {
    let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    if !(det.is_finite() && det != 0.0) {
        return None;
    }
    let inv = [
        [m[1][1] / det, -m[0][1] / det],
        [-m[1][0] / det, m[0][0] / det],
    ];
    inv.iter().flatten().all(|v| v.is_finite()).then_some(inv)
}

/// The generalized least-squares problem on `inner`: parameters `(s0, s0_bar, z_1, z_2)`,
/// residuals `D_i^-1/2 (r_i - U_i z)` for every equation and then `z_1`, `z_2` (see the module
/// documentation). Its minimum over `z` at fixed `(s0, s0_bar)` is `r^T S^-1 r`.
pub(crate) struct Generalized<'p, 'a> {
    pub(crate) inner: &'p mut LocalizationProblem<'a>,
    pub(crate) noise: NoiseStructure,
    /// `D_i^-1/2`.
    scale: Vec<f64>,
    /// Jacobian of the inner problem.
    inner_jacobian: faer::Mat<f64>,
}

impl<'p, 'a> Generalized<'p, 'a> {
    /// The problem on `inner` with the noise structure `noise` held fixed.
    pub(crate) fn new(inner: &'p mut LocalizationProblem<'a>, noise: NoiseStructure) -> Self {
        let scale = noise.inverse_own.iter().map(|w| w.sqrt()).collect();
        let n = inner.num_equations();
        Self {
            inner,
            noise,
            scale,
            inner_jacobian: faer::Mat::zeros(n, 2),
        }
    }
}

impl LeastSquaresProblem for Generalized<'_, '_> {
    fn num_params(&self) -> usize {
        4
    }

    fn num_residuals(&self) -> usize {
        self.inner.num_residuals() + 2
    }

    fn residuals(&mut self, x: &[f64], out: &mut [f64]) {
        let n = self.inner.num_residuals();
        self.inner.residuals(&x[..2], &mut out[..n]);
        for ((r, u), w) in out[..n].iter_mut().zip(&self.noise.shared).zip(&self.scale) {
            *r = w * (*r - u[0] * x[2] - u[1] * x[3]);
        }
        out[n] = x[2];
        out[n + 1] = x[3];
    }

    fn jacobian(&mut self, x: &[f64], mut out: MatMut<'_, f64>) {
        let n = self.inner.num_residuals();
        self.inner_jacobian.fill(0.0);
        self.inner.jacobian(&x[..2], self.inner_jacobian.as_mut());
        for i in 0..n {
            let w = self.scale[i];
            let u = self.noise.shared[i];
            out[(i, 0)] = w * self.inner_jacobian[(i, 0)];
            out[(i, 1)] = w * self.inner_jacobian[(i, 1)];
            out[(i, 2)] = -w * u[0];
            out[(i, 3)] = -w * u[1];
        }
        out[(n, 2)] = 1.0;
        out[(n + 1, 3)] = 1.0;
    }
}

impl LocalizationProblem<'_> {
    /// The rows of the Jacobian at `(s0, s0_bar)`.
    pub(crate) fn jacobian_rows(&self, s0: f64, s0_bar: f64) -> Vec<[f64; 2]> {
        let object = self.object();
        let ka = object.curvature(s0);
        let kb = object.curvature(s0_bar);
        let (du, du_bar) = self.rolled();
        du.iter()
            .zip(du_bar)
            .map(|(d, d_bar)| {
                [
                    object.curvature(s0 - d) - ka,
                    kb - object.curvature(s0_bar - d_bar),
                ]
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::Mat;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use rollgrasp_geometry::{Hand, ShapeSpec};

    use crate::localization::Sample;

    /// The lower Cholesky factor of a dense symmetric matrix, row-major: the reference the
    /// factored forms are held to.
    fn cholesky(a: &Mat<f64>) -> Vec<f64> {
        let n = a.nrows();
        let mut c = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..=i {
                let mut sum = a[(i, j)];
                for k in 0..j {
                    sum -= c[i * n + k] * c[j * n + k];
                }
                if i == j {
                    assert!(sum > 0.0, "not positive definite");
                    c[i * n + i] = sum.sqrt();
                } else {
                    c[i * n + j] = sum / c[j * n + j];
                }
            }
        }
        c
    }

    fn forward_substitute(c: &[f64], v: &mut [f64]) {
        let n = v.len();
        for i in 0..n {
            let sum = v[i] - (0..i).map(|k| c[i * n + k] * v[k]).sum::<f64>();
            v[i] = sum / c[i * n + i];
        }
    }

    fn random_case(rng: &mut ChaCha8Rng) -> (Hand, Vec<Sample>, NoiseModel, f64, f64) {
        let a = rng.random_range(1.2..3.0);
        let object = ShapeSpec::Ellipse { a, b: 1.0 }.build().expect("ellipse");
        let finger = ShapeSpec::Disk {
            radius: rng.random_range(0.2..1.0),
        }
        .build()
        .expect("disk");
        let hand = Hand {
            object,
            finger: finger.clone(),
            finger_bar: finger,
        };
        let n = rng.random_range(4..40);
        let samples = (0..n)
            .map(|k| Sample {
                t: k as f64,
                u: 0.05 * k as f64 + rng.random_range(-0.01..0.01),
                u_bar: -0.04 * k as f64 + rng.random_range(-0.01..0.01),
                theta: rng.random_range(-0.5..0.5),
                theta_bar: rng.random_range(-0.5..0.5),
                offset: None,
            })
            .collect();
        let noise = NoiseModel::new(rng.random_range(1e-4..1e-1), rng.random_range(0.0..1e-1));
        let l = hand.object.perimeter();
        (
            hand,
            samples,
            noise,
            rng.random_range(0.0..l),
            rng.random_range(0.0..l),
        )
    }

    #[test]
    fn factored_forms_agree_with_the_dense_covariance() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for _ in 0..50 {
            let (hand, samples, noise, s0, s0_bar) = random_case(&mut rng);
            let mut problem = LocalizationProblem::new(&hand, &samples).expect("problem");
            let n = problem.num_equations();
            let structure = NoiseStructure::new(&problem, s0, s0_bar, &noise).expect("structure");
            let factor = cholesky(&problem.residual_covariance(s0, s0_bar, &noise));

            let mut r = vec![0.0; n];
            problem.residuals(&[s0, s0_bar], &mut r);
            let mut white = r.clone();
            forward_substitute(&factor, &mut white);
            let dense: f64 = white.iter().map(|v| v * v).sum();
            let factored = structure.quadratic_form(&r);
            assert!(
                (dense - factored).abs() <= 1e-9 * dense.abs().max(1e-300),
                "r^T S^-1 r: dense {dense}, factored {factored}"
            );

            let rows = problem.jacobian_rows(s0, s0_bar);
            let mut columns = [vec![0.0; n], vec![0.0; n]];
            for (c, column) in columns.iter_mut().enumerate() {
                for i in 0..n {
                    column[i] = rows[i][c];
                }
                forward_substitute(&factor, column);
            }
            let info = structure.information(&rows).expect("information");
            for p in 0..2 {
                for q in 0..2 {
                    let d: f64 = (0..n).map(|i| columns[p][i] * columns[q][i]).sum();
                    let scale = (info[0][0] * info[1][1]).sqrt();
                    assert!(
                        (d - info[p][q]).abs() <= 1e-9 * scale,
                        "information[{p}][{q}]: dense {d}, factored {}",
                        info[p][q]
                    );
                }
            }
        }
    }

    #[test]
    fn the_augmented_problem_profiles_to_the_generalized_cost() {
        let mut rng = ChaCha8Rng::seed_from_u64(12);
        for _ in 0..20 {
            let (hand, samples, noise, s0, s0_bar) = random_case(&mut rng);
            let mut problem = LocalizationProblem::new(&hand, &samples).expect("problem");
            let n = problem.num_equations();
            let structure = NoiseStructure::new(&problem, s0, s0_bar, &noise).expect("structure");
            let mut r = vec![0.0; n];
            problem.residuals(&[s0, s0_bar], &mut r);
            let expected = structure.quadratic_form(&r);
            // At fixed (s0, s0_bar) the augmented residuals are linear in z: one Gauss-Newton
            // step from z = 0 reaches the minimum over z.
            let mut g = Generalized::new(&mut problem, structure);
            let mut out = vec![0.0; n + 2];
            g.residuals(&[s0, s0_bar, 0.0, 0.0], &mut out);
            let mut jac = Mat::zeros(n + 2, 4);
            g.jacobian(&[s0, s0_bar, 0.0, 0.0], jac.as_mut());
            let mut a = [[0.0; 2]; 2];
            let mut b = [0.0; 2];
            for i in 0..n + 2 {
                for p in 0..2 {
                    b[p] += jac[(i, 2 + p)] * out[i];
                    for q in 0..2 {
                        a[p][q] += jac[(i, 2 + p)] * jac[(i, 2 + q)];
                    }
                }
            }
            let inv = inverse_2x2(a).expect("invertible");
            let z = [
                -(inv[0][0] * b[0] + inv[0][1] * b[1]),
                -(inv[1][0] * b[0] + inv[1][1] * b[1]),
            ];
            g.residuals(&[s0, s0_bar, z[0], z[1]], &mut out);
            let profiled: f64 = out.iter().map(|v| v * v).sum();
            assert!(
                (profiled - expected).abs() <= 1e-9 * expected.abs().max(1e-300),
                "profiled {profiled}, r^T S^-1 r {expected}"
            );
        }
    }
}
