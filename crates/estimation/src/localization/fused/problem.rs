//! The fused least-squares problem: equation (12)'s residuals followed by the weighted
//! offset residuals, two per sample, with the analytic Jacobian and the sensitivities of the
//! residuals to every measurement ([`FusedOptions`](crate::FusedOptions) documents them).

use faer::MatMut;
use nalgebra::Vector2;
use rollgrasp_geometry::{Curve, CurvePoint, Hand, Shape, rot90};

use crate::lm::LeastSquaresProblem;
use crate::localization::problem::unwrap_readings;
use crate::localization::{LocalizationError, LocalizationProblem, NoiseModel, Sample};

/// One finger's contact point on itself at one sample, fixed by the reading.
#[derive(Debug, Clone, Copy)]
pub(super) struct Reading {
    /// `alpha(u_k)` in the finger's frame.
    pub(super) point: Vector2<f64>,
    /// The finger's unit tangent there.
    tangent: Vector2<f64>,
    /// The finger's curvature there.
    curvature: f64,
    /// `cos` and `sin` of the finger's tangent angle there.
    cos: f64,
    sin: f64,
}

impl Reading {
    fn at(shape: &Shape, u: f64) -> Self {
        let p = shape.eval(u);
        let (sin, cos) = p.angle.sin_cos();
        Self {
            point: p.point.coords,
            tangent: p.tangent,
            curvature: p.curvature,
            cos,
            sin,
        }
    }

    /// `R(phi) v`.
    fn rotate(&self, v: Vector2<f64>) -> Vector2<f64> {
        Vector2::new(
            self.cos * v.x - self.sin * v.y,
            self.sin * v.x + self.cos * v.y,
        )
    }

    /// `R(-phi) v`.
    pub(super) fn unrotate(&self, v: Vector2<f64>) -> Vector2<f64> {
        Vector2::new(
            self.cos * v.x + self.sin * v.y,
            -self.sin * v.x + self.cos * v.y,
        )
    }
}

/// `R(-phi_beta) v` for the object's tangent frame at `p`.
fn to_local(p: &CurvePoint, v: Vector2<f64>) -> Vector2<f64> {
    Vector2::new(p.tangent.dot(&v), p.normal().dot(&v))
}

/// The geometry of one sample's offset equation at a placement.
struct OffsetTerms {
    /// `de/ds0` and `de/ds0_bar`, unweighted.
    d_s0: Vector2<f64>,
    d_s0_bar: Vector2<f64>,
    /// The derivatives of `e` in each finger's own reading, the object contact held fixed.
    d_u: Vector2<f64>,
    d_u_bar: Vector2<f64>,
}

/// The fused least-squares problem in `x = (s0, s0_bar)`: equation (12)'s residuals followed by
/// the weighted offset residuals, two per sample.
#[derive(Debug, Clone)]
pub(crate) struct FusedProblem<'a> {
    pub(super) base: LocalizationProblem<'a>,
    pub(super) object: &'a Shape,
    /// How far each contact rolled since sample 0, samples `0..=n` (the first is 0).
    pub(super) du: Vec<f64>,
    pub(super) du_bar: Vec<f64>,
    /// Equation (12)'s measured side `d_1..d_n`.
    pub(super) d: Vec<f64>,
    pub(super) first: Vec<Reading>,
    second: Vec<Reading>,
    /// `R(-phi_alpha_bar) alpha_bar(u_bar_k)`: finger 2's origin seen from its contact, in the
    /// contact's tangent frame.
    pub(super) lever_bar: Vec<Vector2<f64>>,
    pub(super) offsets: Vec<Vector2<f64>>,
    /// The weight `w` of the offset residuals.
    pub(super) weight: f64,
    /// Variance of every residual implied by the noise model (0 when unknown).
    pub(super) variance: f64,
    noise: NoiseModel,
    offset_noise: f64,
    /// The placement where the weight was last set, if it was.
    pub(super) weight_at: Option<(f64, f64)>,
    /// The object at every contact of the last evaluation: finger 1's `n + 1`, then finger 2's.
    cache_x: Option<[f64; 2]>,
    cache: Vec<CurvePoint>,
}

impl<'a> FusedProblem<'a> {
    /// Builds the fused problem from samples that all carry their measured
    /// [`offset`](Sample::offset), with the noise model of the readings and rotations and the
    /// standard deviation of each offset coordinate. `weight_at` is the placement where the
    /// noise model's residual variance sets the weight `w` (a previous answer, for instance);
    /// with `None` the weight is provisionally set at `(0, 0)` and the search moves it to the
    /// best node of its grid before searching.
    ///
    /// # Errors
    /// As [`LocalizationProblem::new`]; [`LocalizationError::MissingOffset`] names the first
    /// sample without an offset, [`LocalizationError::NonFinite`] a non-finite offset
    /// (`offset.x`, `offset.y`).
    pub(crate) fn new(
        hand: &'a Hand,
        samples: &[Sample],
        noise: NoiseModel,
        offset_noise: f64,
        weight_at: Option<(f64, f64)>,
    ) -> Result<Self, LocalizationError> {
        let base = LocalizationProblem::new(hand, samples)?;
        let Hand {
            object,
            finger,
            finger_bar,
        } = hand;
        let mut offsets = Vec::with_capacity(samples.len());
        for (index, s) in samples.iter().enumerate() {
            let Some((x, y)) = s.offset else {
                return Err(LocalizationError::MissingOffset { index });
            };
            for (field, value) in [("offset.x", x), ("offset.y", y)] {
                if !value.is_finite() {
                    return Err(LocalizationError::NonFinite {
                        index,
                        field,
                        value,
                    });
                }
            }
            offsets.push(Vector2::new(x, y));
        }
        let u = unwrap_readings(samples.iter().map(|s| s.u), finger.perimeter());
        let u_bar = unwrap_readings(samples.iter().map(|s| s.u_bar), finger_bar.perimeter());
        let second: Vec<Reading> = u_bar.iter().map(|&v| Reading::at(finger_bar, v)).collect();
        let mut problem = Self {
            du: u.iter().map(|v| v - u[0]).collect(),
            du_bar: u_bar.iter().map(|v| v - u_bar[0]).collect(),
            d: base.measured().to_vec(),
            first: u.iter().map(|&v| Reading::at(finger, v)).collect(),
            lever_bar: second.iter().map(|r| r.unrotate(r.point)).collect(),
            second,
            offsets,
            base,
            object,
            weight: 1.0,
            variance: 0.0,
            noise,
            offset_noise,
            weight_at: None,
            cache_x: None,
            cache: Vec::new(),
        };
        let (a, b) = weight_at.unwrap_or((0.0, 0.0));
        problem.reweight(a, b);
        problem.weight_at = weight_at;
        Ok(problem)
    }

    /// Sets the weight `w` from the noise model's residual variance at `(s0, s0_bar)` (see
    /// [`FusedOptions`](crate::FusedOptions)); `w = 1` when a noise level is unknown.
    pub(crate) fn reweight(&mut self, s0: f64, s0_bar: f64) {
        let sigma12_sq = if self.noise.is_zero() {
            0.0
        } else {
            self.base.mean_residual_variance(s0, s0_bar, &self.noise)
        };
        (self.weight, self.variance) = if sigma12_sq > 0.0 && self.offset_noise > 0.0 {
            (sigma12_sq.sqrt() / self.offset_noise, sigma12_sq)
        } else {
            (1.0, 0.0)
        };
        self.weight_at = Some((s0, s0_bar));
    }

    /// The predicted offset at sample `k` for the placement `(s0, s0_bar)`: finger 2's frame
    /// origin in finger 1's frame. `k` must be below the number of samples.
    #[cfg(test)]
    pub(crate) fn predicted_offset(&self, k: usize, s0: f64, s0_bar: f64) -> Vector2<f64> {
        let (p, q) = self.contacts(k, s0, s0_bar);
        self.error(k, &p, &q) + self.offsets[k]
    }

    /// The fused cost `sum r^2` at `(s0, s0_bar)`.
    #[cfg(test)]
    pub(crate) fn cost(&self, s0: f64, s0_bar: f64) -> f64 {
        let mut c = self.base.cost(s0, s0_bar);
        for k in 0..self.offsets.len() {
            let (p, q) = self.contacts(k, s0, s0_bar);
            c += self.weight * self.weight * self.error(k, &p, &q).norm_squared();
        }
        c
    }

    #[cfg(test)]
    fn contacts(&self, k: usize, s0: f64, s0_bar: f64) -> (CurvePoint, CurvePoint) {
        (
            self.object.eval(s0 - self.du[k]),
            self.object.eval(s0_bar - self.du_bar[k]),
        )
    }

    /// `R(Delta) v` and finger 2's arm `p_2 - beta(s_bar_k)` (object frame) at sample `k`,
    /// with `p`, `q` the object at the two contacts.
    fn arms(&self, k: usize, p: &CurvePoint, q: &CurvePoint) -> (Vector2<f64>, Vector2<f64>) {
        let lever = self.lever_bar[k];
        let arm = lever.x * q.tangent + lever.y * q.normal();
        let v = q.point.coords + arm - p.point.coords;
        (self.first[k].rotate(to_local(p, v)), arm)
    }

    fn error(&self, k: usize, p: &CurvePoint, q: &CurvePoint) -> Vector2<f64> {
        let (rv, _) = self.arms(k, p, q);
        self.first[k].point - self.offsets[k] - rv
    }

    fn offset_terms(&self, k: usize, p: &CurvePoint, q: &CurvePoint) -> OffsetTerms {
        let (rv, arm) = self.arms(k, p, q);
        let f1 = &self.first[k];
        let f2 = &self.second[k];
        // R(Delta) w = R(phi_alpha) R(-phi_beta) w.
        let r_delta = |w: Vector2<f64>| f1.rotate(to_local(p, w));
        OffsetTerms {
            d_s0: p.curvature * rot90(rv) + Vector2::new(f1.cos, f1.sin),
            d_s0_bar: -r_delta(q.tangent + q.curvature * rot90(arm)),
            d_u: f1.tangent - f1.curvature * rot90(rv),
            d_u_bar: -r_delta(q.tangent - f2.curvature * rot90(arm)),
        }
    }

    fn refresh(&mut self, a: f64, b: f64) {
        if self.cache_x == Some([a, b]) {
            return;
        }
        let object = self.object;
        self.cache.clear();
        self.cache
            .extend(self.du.iter().map(|d| object.eval(a - d)));
        self.cache
            .extend(self.du_bar.iter().map(|d| object.eval(b - d)));
        self.cache_x = Some([a, b]);
    }

    /// Equation (12)'s Jacobian row `i` (sample `i + 1`) from the cached contacts.
    fn row12(&self, i: usize) -> [f64; 2] {
        let m = self.du.len();
        let (c1, c2) = self.cache.split_at(m);
        [
            c1[i + 1].curvature - c1[0].curvature,
            c2[0].curvature - c2[i + 1].curvature,
        ]
    }

    /// The middle of the sandwich covariance (zero without a noise model),
    /// `sum_m sigma_m^2 (J^T g_m) (J^T g_m)^T` with `g_m` the change of the residuals per unit
    /// of measurement `m`: every reading, every rotation after the first sample and every
    /// offset coordinate. Every residual depends on the shared first readings and each offset
    /// residual on its sample's readings too, so the residuals are correlated and the
    /// covariance must come from the measurements themselves. All analytic:
    /// `dr_i/du_i = -(k_beta(s_i) + k_alpha(u_i))`, `dr_i/du_0 = k_beta(s_i) + k_alpha(u_0)`
    /// (the opposite for the second finger), `dr_i/dtheta_i = -1`, `dr_i/dtheta_bar_i = 1`;
    /// `e_k` moves with `u_k` by `d_u - de/ds` (the reading and the object contact both move)
    /// and with `u_0` by `de/ds` (`s_k = s0 - (u_k - u_0)`), and with `o_k` by `-1`.
    pub(super) fn sandwich_middle(&mut self, x: [f64; 2]) -> [[f64; 2]; 2] {
        let mut mid = [[0.0; 2]; 2];
        if self.variance == 0.0 {
            return mid;
        }
        self.refresh(x[0], x[1]);
        let m = self.du.len();
        let n = m - 1;
        let w = self.weight;
        let w2 = w * w;
        let terms: Vec<OffsetTerms> = (0..m)
            .map(|k| self.offset_terms(k, &self.cache[k], &self.cache[m + k]))
            .collect();
        let rows: Vec<[f64; 2]> = (0..n).map(|i| self.row12(i)).collect();
        let add = |acc: &mut [[f64; 2]; 2], v: [f64; 2], s: f64| {
            for r in 0..2 {
                for c in 0..2 {
                    acc[r][c] += s * v[r] * v[c];
                }
            }
        };
        // J^T g for g on one sample's offset rows, `w delta` there.
        let via_offset = |t: &OffsetTerms, delta: Vector2<f64>| {
            [w2 * t.d_s0.dot(&delta), w2 * t.d_s0_bar.dot(&delta)]
        };
        let plus = |a: [f64; 2], b: [f64; 2]| [a[0] + b[0], a[1] + b[1]];
        let scaled = |r: [f64; 2], s: f64| [r[0] * s, r[1] * s];
        let (su2, st2, so2) = (
            self.noise.u * self.noise.u,
            self.noise.theta * self.noise.theta,
            self.offset_noise * self.offset_noise,
        );
        let (c1, c2) = self.cache.split_at(m);
        // The first readings: every equation.
        let mut v0 = via_offset(&terms[0], terms[0].d_u);
        let mut v0_bar = via_offset(&terms[0], terms[0].d_u_bar);
        for k in 1..m {
            v0 = plus(v0, via_offset(&terms[k], terms[k].d_s0));
            v0_bar = plus(v0_bar, via_offset(&terms[k], terms[k].d_s0_bar));
            let row = rows[k - 1];
            v0 = plus(v0, scaled(row, c1[k].curvature + self.first[0].curvature));
            v0_bar = plus(
                v0_bar,
                scaled(row, -(c2[k].curvature + self.second[0].curvature)),
            );
        }
        add(&mut mid, v0, su2);
        add(&mut mid, v0_bar, su2);
        for k in 1..m {
            let t = &terms[k];
            let row = rows[k - 1];
            let v = plus(
                via_offset(t, t.d_u - t.d_s0),
                scaled(row, -(c1[k].curvature + self.first[k].curvature)),
            );
            add(&mut mid, v, su2);
            let v = plus(
                via_offset(t, t.d_u_bar - t.d_s0_bar),
                scaled(row, c2[k].curvature + self.second[k].curvature),
            );
            add(&mut mid, v, su2);
            // theta_k and theta_bar_k enter equation k alone, with slopes -1 and 1.
            add(&mut mid, row, 2.0 * st2);
        }
        for t in &terms {
            for axis in 0..2 {
                let mut delta = Vector2::zeros();
                delta[axis] = -1.0;
                add(&mut mid, via_offset(t, delta), so2);
            }
        }
        mid
    }
}

impl LeastSquaresProblem for FusedProblem<'_> {
    fn num_params(&self) -> usize {
        2
    }

    fn num_residuals(&self) -> usize {
        self.d.len() + 2 * self.offsets.len()
    }

    fn residuals(&mut self, x: &[f64], out: &mut [f64]) {
        self.refresh(x[0], x[1]);
        let m = self.du.len();
        let n = m - 1;
        let (c1, c2) = self.cache.split_at(m);
        for i in 0..n {
            out[i] = (c1[i + 1].angle - c1[0].angle) - (c2[i + 1].angle - c2[0].angle) - self.d[i];
        }
        for k in 0..m {
            let e = self.weight * self.error(k, &c1[k], &c2[k]);
            out[n + 2 * k] = e.x;
            out[n + 2 * k + 1] = e.y;
        }
    }

    fn jacobian(&mut self, x: &[f64], mut out: MatMut<'_, f64>) {
        self.refresh(x[0], x[1]);
        let m = self.du.len();
        let n = m - 1;
        for i in 0..n {
            let [a, b] = self.row12(i);
            out[(i, 0)] = a;
            out[(i, 1)] = b;
        }
        for k in 0..m {
            let t = self.offset_terms(k, &self.cache[k], &self.cache[m + k]);
            for axis in 0..2 {
                out[(n + 2 * k + axis, 0)] = self.weight * t.d_s0[axis];
                out[(n + 2 * k + axis, 1)] = self.weight * t.d_s0_bar[axis];
            }
        }
    }
}
