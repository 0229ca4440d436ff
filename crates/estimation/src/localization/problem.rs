//! The residuals of equations (11) and (12), their Jacobian, and how measurement noise enters
//! them.

use faer::{Mat, MatMut};
use rollgrasp_geometry::{Curve, Hand, Shape, shortest_step};

use super::{LocalizationError, NoiseModel, Sample};
use crate::lm::LeastSquaresProblem;

/// Checks the samples: at least 3, every value finite, times strictly increasing.
pub(crate) fn validate_samples(samples: &[Sample]) -> Result<(), LocalizationError> {
    if samples.len() < 3 {
        return Err(LocalizationError::TooFewSamples {
            count: samples.len(),
        });
    }
    for (index, s) in samples.iter().enumerate() {
        for (field, value) in [
            ("t", s.t),
            ("u", s.u),
            ("u_bar", s.u_bar),
            ("theta", s.theta),
            ("theta_bar", s.theta_bar),
        ] {
            if !value.is_finite() {
                return Err(LocalizationError::NonFinite {
                    index,
                    field,
                    value,
                });
            }
        }
    }
    for (index, w) in samples.windows(2).enumerate() {
        if w[1].t.partial_cmp(&w[0].t) != Some(std::cmp::Ordering::Greater) {
            return Err(LocalizationError::TimeNotIncreasing {
                index: index + 1,
                previous: w[0].t,
                time: w[1].t,
            });
        }
    }
    Ok(())
}

/// How many finger perimeters a reading may lie from its finger (see
/// [`LocalizationError::ReadingOffFinger`]): a log may unwrap its readings over a few turns, but
/// not a thousand.
pub const MAX_READING_TURNS: f64 = 1000.0;

/// Checks that every reading lies within [`MAX_READING_TURNS`] perimeters of its finger.
pub(crate) fn validate_readings(hand: &Hand, samples: &[Sample]) -> Result<(), LocalizationError> {
    for (index, s) in samples.iter().enumerate() {
        check_readings(hand, index, s)?;
    }
    Ok(())
}

/// [`validate_readings`] for one sample.
pub(crate) fn check_readings(
    hand: &Hand,
    index: usize,
    s: &Sample,
) -> Result<(), LocalizationError> {
    for (field, value, perimeter) in [
        ("u", s.u, hand.finger.perimeter()),
        ("u_bar", s.u_bar, hand.finger_bar.perimeter()),
    ] {
        if value.abs() > MAX_READING_TURNS * perimeter {
            return Err(LocalizationError::ReadingOffFinger {
                index,
                field,
                value,
                perimeter,
            });
        }
    }
    Ok(())
}

/// Readings made continuous: each step between consecutive samples is taken the short way
/// around the finger.
pub(crate) fn unwrap_readings(readings: impl Iterator<Item = f64>, period: f64) -> Vec<f64> {
    let mut out: Vec<f64> = Vec::new();
    let mut prev_raw = 0.0;
    for raw in readings {
        let next = match out.last() {
            None => raw,
            Some(&last) => last + shortest_step(prev_raw, raw, period),
        };
        out.push(next);
        prev_raw = raw;
    }
    out
}

/// The measured side `d_i` of equation (11) for sample `s` with unwrapped readings `u`, against
/// the first sample `first` with readings `u0` (see [`LocalizationProblem`]).
pub(crate) fn measured_side(
    hand: &Hand,
    first: &Sample,
    u0: (f64, f64),
    s: &Sample,
    u: (f64, f64),
) -> f64 {
    hand.finger.total_curvature(u0.0, u.0) - hand.finger_bar.total_curvature(u0.1, u.1)
        + (s.theta - first.theta)
        - (s.theta_bar - first.theta_bar)
}

/// Finger localization as a least-squares problem in `x = (s0, s0_bar)`, equations (11)-(12):
///
/// ```text
/// r_i(s0, s0_bar) = f_i(s0, s0_bar) - d_i,                                   i = 1..n
/// f_i = Phi_beta(s0, s0 - du_i) - Phi_beta(s0_bar, s0_bar - du_bar_i)
/// d_i = Phi_alpha(u_0, u_i) - Phi_alpha_bar(u_bar_0, u_bar_i) + theta_i - theta_bar_i
/// ```
///
/// with `du_i = u_i - u_0` from the unwrapped readings and `theta_i` counted from sample 0.
/// Equation (10) for each finger, `Phi_alpha(u0, u_i) - Phi_beta(s0, s_i) + theta_i` = the
/// object's rotation, with `s_i = s0 - du_i`, gives `f_i = d_i` for the true contacts once the
/// two fingers' versions are subtracted. The cost is `sum r_i^2`, equation (12) as it stands.
///
/// The Jacobian is analytic: `d Phi_beta(s0, s0 - du) / d s0 = k_beta(s0 - du) - k_beta(s0)`.
/// [`residuals`](LeastSquaresProblem::residuals) evaluates the curve once per point for the
/// tangent angle and the curvature together and keeps the curvatures, so the
/// [`jacobian`](LeastSquaresProblem::jacobian) that the solver asks for at the same point costs
/// no curve evaluation.
///
/// Positions may be any reals (they are periodic); the finger shapes are arbitrary.
#[derive(Debug, Clone)]
pub struct LocalizationProblem<'a> {
    object: &'a Shape,
    perimeter: f64,
    du: Vec<f64>,
    du_bar: Vec<f64>,
    d: Vec<f64>,
    /// Finger curvature at each unwrapped reading, samples 0..=n.
    k_finger: Vec<f64>,
    k_finger_bar: Vec<f64>,
    /// Point of the last residual evaluation and the object curvatures found there:
    /// `[k(s0), k(s0_bar), k(s0 - du_1..n), k(s0_bar - du_bar_1..n)]`.
    cache_x: Option<[f64; 2]>,
    cache_k: Vec<f64>,
}

/// What [`LocalizationProblem::equations`] gives: the readings' travel `du`, `du_bar` and the
/// measured side `d` of each equation, and the finger curvatures at every sample's unwrapped
/// readings (samples `0..=n`).
pub(crate) struct Equations<'p> {
    pub du: &'p [f64],
    pub du_bar: &'p [f64],
    pub d: &'p [f64],
    pub k_finger: &'p [f64],
    pub k_finger_bar: &'p [f64],
}

impl<'a> LocalizationProblem<'a> {
    /// Builds the problem from the hand's shapes and the samples.
    ///
    /// # Errors
    /// [`LocalizationError::TooFewSamples`], [`LocalizationError::NonFinite`] and
    /// [`LocalizationError::TimeNotIncreasing`] name the sample at fault;
    /// [`LocalizationError::ConstantCurvature`] for a disk-like object;
    /// [`LocalizationError::NoRolling`] when no reading of either finger ever changes.
    pub fn new(hand: &'a Hand, samples: &[Sample]) -> Result<Self, LocalizationError> {
        let Hand {
            object,
            finger,
            finger_bar,
        } = hand;
        validate_samples(samples)?;
        validate_readings(hand, samples)?;
        if object.is_constant_curvature() {
            return Err(LocalizationError::ConstantCurvature {
                curvature: object.curvature_range().1,
            });
        }
        let u = unwrap_readings(samples.iter().map(|s| s.u), finger.perimeter());
        let u_bar = unwrap_readings(samples.iter().map(|s| s.u_bar), finger_bar.perimeter());
        if u.iter().all(|&v| v == u[0]) && u_bar.iter().all(|&v| v == u_bar[0]) {
            return Err(LocalizationError::NoRolling);
        }
        let first = &samples[0];
        let n = samples.len() - 1;
        let mut du = Vec::with_capacity(n);
        let mut du_bar = Vec::with_capacity(n);
        let mut d = Vec::with_capacity(n);
        for (i, s) in samples.iter().enumerate().skip(1) {
            du.push(u[i] - u[0]);
            du_bar.push(u_bar[i] - u_bar[0]);
            d.push(measured_side(
                hand,
                first,
                (u[0], u_bar[0]),
                s,
                (u[i], u_bar[i]),
            ));
        }
        Ok(Self {
            object,
            perimeter: object.perimeter(),
            du,
            du_bar,
            d,
            k_finger: u.iter().map(|&v| finger.curvature(v)).collect(),
            k_finger_bar: u_bar.iter().map(|&v| finger_bar.curvature(v)).collect(),
            cache_x: None,
            cache_k: vec![0.0; 2 * n + 2],
        })
    }

    /// The object's perimeter `L`.
    pub(crate) fn perimeter(&self) -> f64 {
        self.perimeter
    }

    /// The object.
    pub(crate) fn object(&self) -> &'a Shape {
        self.object
    }

    /// Number of equations `n` (samples minus one).
    #[must_use]
    pub fn num_equations(&self) -> usize {
        self.d.len()
    }

    /// How far each contact has rolled since sample 0 on the finger, `du_i = u_i - u_0`
    /// (unwrapped), for the first and the second finger; the object contact moved by `-du_i`.
    pub(crate) fn rolled(&self) -> (&[f64], &[f64]) {
        (&self.du, &self.du_bar)
    }

    /// The measured side `d_i` of equation (11).
    #[must_use]
    pub fn measured(&self) -> &[f64] {
        &self.d
    }

    /// The cost `sum r_i^2` at `(s0, s0_bar)`.
    #[must_use]
    pub fn cost(&self, s0: f64, s0_bar: f64) -> f64 {
        let pa = self.object.tangent_angle(s0);
        let pb = self.object.tangent_angle(s0_bar);
        let mut c = 0.0;
        for i in 0..self.d.len() {
            let r = (self.object.tangent_angle(s0 - self.du[i]) - pa)
                - (self.object.tangent_angle(s0_bar - self.du_bar[i]) - pb)
                - self.d[i];
            c += r * r;
        }
        c
    }

    /// The `n x 2` Jacobian at `(s0, s0_bar)` into a new matrix.
    #[must_use]
    pub fn jacobian_at(&self, s0: f64, s0_bar: f64) -> Mat<f64> {
        let ka = self.object.curvature(s0);
        let kb = self.object.curvature(s0_bar);
        Mat::from_fn(self.d.len(), 2, |i, j| {
            if j == 0 {
                self.object.curvature(s0 - self.du[i]) - ka
            } else {
                kb - self.object.curvature(s0_bar - self.du_bar[i])
            }
        })
    }

    /// Covariance `n x n` of the residuals at `(s0, s0_bar)` caused by the measurement noise,
    /// to first order: every reading `u_k`, `u_bar_k` (sample 0 included) carries independent
    /// noise of standard deviation `noise.u`, every rotation `theta_k`, `theta_bar_k` with
    /// `k >= 1` of `noise.theta`.
    ///
    /// Residual `i` depends on `u_0` and `u_i` through both sides of equation (11):
    /// `dr_i/du_i = -(k_beta(s_i) + k_alpha(u_i))`, `dr_i/du_0 = k_beta(s_i) + k_alpha(u_0)`,
    /// the opposite signs for the second finger, and `dr_i/dtheta_i = -1`,
    /// `dr_i/dtheta_bar_i = 1`. The shared `u_0` and `u_bar_0` correlate all residuals.
    ///
    /// The matrix takes memory quadratic in the samples; the localization itself never forms
    /// it but works with its factored form (diagonal plus rank two).
    #[must_use]
    pub fn residual_covariance(&self, s0: f64, s0_bar: f64, noise: &NoiseModel) -> Mat<f64> {
        let n = self.d.len();
        let su2 = noise.u * noise.u;
        let (shared, shared_bar) = self.shared_sensitivities(s0, s0_bar);
        let mut cov = Mat::from_fn(n, n, |i, j| {
            su2 * (shared[i] * shared[j] + shared_bar[i] * shared_bar[j])
        });
        for i in 0..n {
            cov[(i, i)] += self.own_variance(i, s0, s0_bar, noise);
        }
        cov
    }

    /// The 1-sigma of each residual at `(s0, s0_bar)` under `noise`: the square roots of the
    /// diagonal of [`residual_covariance`](Self::residual_covariance), in time and memory
    /// linear in the samples (the covariance itself is quadratic).
    #[must_use]
    pub fn residual_std(&self, s0: f64, s0_bar: f64, noise: &NoiseModel) -> Vec<f64> {
        let su2 = noise.u * noise.u;
        let (shared, shared_bar) = self.shared_sensitivities(s0, s0_bar);
        (0..self.d.len())
            .map(|i| {
                (su2 * (shared[i] * shared[i] + shared_bar[i] * shared_bar[i])
                    + self.own_variance(i, s0, s0_bar, noise))
                .sqrt()
            })
            .collect()
    }

    /// Each residual's sensitivity to the shared first readings `u_0` and `u_bar_0`.
    fn shared_sensitivities(&self, s0: f64, s0_bar: f64) -> (Vec<f64>, Vec<f64>) {
        let n = self.d.len();
        let shared: Vec<f64> = (0..n)
            .map(|i| self.object.curvature(s0 - self.du[i]) + self.k_finger[0])
            .collect();
        let shared_bar: Vec<f64> = (0..n)
            .map(|i| self.object.curvature(s0_bar - self.du_bar[i]) + self.k_finger_bar[0])
            .collect();
        (shared, shared_bar)
    }

    /// Residual `i`'s variance from its own readings `u_i`, `u_bar_i`, `theta_i`,
    /// `theta_bar_i`.
    /// The equations' data.
    pub(crate) fn equations(&self) -> Equations<'_> {
        Equations {
            du: &self.du,
            du_bar: &self.du_bar,
            d: &self.d,
            k_finger: &self.k_finger,
            k_finger_bar: &self.k_finger_bar,
        }
    }

    fn own_variance(&self, i: usize, s0: f64, s0_bar: f64, noise: &NoiseModel) -> f64 {
        let su2 = noise.u * noise.u;
        let st2 = noise.theta * noise.theta;
        let a = self.object.curvature(s0 - self.du[i]) + self.k_finger[i + 1];
        let b = self.object.curvature(s0_bar - self.du_bar[i]) + self.k_finger_bar[i + 1];
        su2 * (a * a + b * b) + 2.0 * st2
    }

    /// Residual `i`'s own variance and its sensitivities to the shared readings `u_0` and
    /// `u_bar_0` at `(s0, s0_bar)`: the terms of row `i` of
    /// [`residual_covariance`](Self::residual_covariance), which is
    /// `diag(own) + sigma_u^2 (a a^T + b b^T)`.
    pub(crate) fn noise_terms(
        &self,
        i: usize,
        s0: f64,
        s0_bar: f64,
        noise: &NoiseModel,
    ) -> (f64, f64, f64) {
        let a = self.object.curvature(s0 - self.du[i]) + self.k_finger[0];
        let b = self.object.curvature(s0_bar - self.du_bar[i]) + self.k_finger_bar[0];
        (self.own_variance(i, s0, s0_bar, noise), a, b)
    }

    /// The mean of the residual variances at `(s0, s0_bar)` under `noise` (the mean of the
    /// diagonal of [`residual_covariance`](Self::residual_covariance)), in linear time.
    #[must_use]
    pub fn mean_residual_variance(&self, s0: f64, s0_bar: f64, noise: &NoiseModel) -> f64 {
        let n = self.d.len();
        if n == 0 {
            return 0.0;
        }
        let su2 = noise.u * noise.u;
        (0..n)
            .map(|i| {
                let (own, a, b) = self.noise_terms(i, s0, s0_bar, noise);
                own + su2 * (a * a + b * b)
            })
            .sum::<f64>()
            / n as f64
    }

    fn refresh(&mut self, a: f64, b: f64, out: Option<&mut [f64]>) {
        // One dispatch on the shape per refresh rather than one per evaluation, so that the
        // concrete curve's evaluation is inlined into the loops below: the parts of it that are
        // not needed here (point, unit tangent) are then dropped, and consecutive evaluations
        // overlap in the CPU instead of waiting on a call each.
        let object = self.object;
        match object {
            Shape::Disk(c) => self.refresh_with(c, a, b, out),
            Shape::Ellipse(c) => self.refresh_with(c, a, b, out),
            Shape::ClosedSpline(c) => self.refresh_with(c, a, b, out),
        }
        self.cache_x = Some([a, b]);
    }

    #[inline(always)]
    fn refresh_with<C: Curve>(&mut self, object: &C, a: f64, b: f64, out: Option<&mut [f64]>) {
        let n = self.d.len();
        let (angle_a, curvature_a) = object.angle_curvature(a);
        let (angle_b, curvature_b) = object.angle_curvature(b);
        self.cache_k[0] = curvature_a;
        self.cache_k[1] = curvature_b;
        let (head, tail) = self.cache_k.split_at_mut(2 + n);
        let ka = &mut head[2..2 + n];
        let kb = &mut tail[..n];
        let (du, du_bar, d) = (&self.du[..n], &self.du_bar[..n], &self.d[..n]);
        match out {
            Some(out) => {
                let out = &mut out[..n];
                // One finger's contacts after the other: consecutive positions are close, so
                // the curve's piece lookups repeat their path.
                for i in 0..n {
                    let (angle, curvature) = object.angle_curvature(a - du[i]);
                    out[i] = angle - angle_a - d[i];
                    ka[i] = curvature;
                }
                for i in 0..n {
                    let (angle, curvature) = object.angle_curvature(b - du_bar[i]);
                    out[i] -= angle - angle_b;
                    kb[i] = curvature;
                }
            }
            None => {
                for i in 0..n {
                    ka[i] = object.curvature(a - du[i]);
                    kb[i] = object.curvature(b - du_bar[i]);
                }
            }
        }
    }
}

impl LeastSquaresProblem for LocalizationProblem<'_> {
    fn num_params(&self) -> usize {
        2
    }

    fn num_residuals(&self) -> usize {
        self.d.len()
    }

    fn residuals(&mut self, x: &[f64], out: &mut [f64]) {
        self.refresh(x[0], x[1], Some(out));
    }

    fn jacobian(&mut self, x: &[f64], mut out: MatMut<'_, f64>) {
        if self.cache_x != Some([x[0], x[1]]) {
            self.refresh(x[0], x[1], None);
        }
        let n = self.d.len();
        let (ka0, kb0) = (self.cache_k[0], self.cache_k[1]);
        for i in 0..n {
            out[(i, 0)] = self.cache_k[2 + i] - ka0;
            out[(i, 1)] = kb0 - self.cache_k[2 + n + i];
        }
    }
}
