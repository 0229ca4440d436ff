//! Fused localization: equation (12) plus the hand's own kinematics (issue 6). The method,
//! the residuals and the pruned search (and why it is as rigorous as equation (12)'s) are
//! documented at [`localize_fused`], where rustdoc shows them.

mod grid;

use faer::MatMut;
use nalgebra::Vector2;
use rollgrasp_geometry::{Curve, CurvePoint, Shape, periodic_distance, rot90, shortest_step};

pub(super) use grid::FusedGrid;

use super::{
    COST_FLOOR_PER_EQUATION, ILL_CONDITIONED, INDISTINGUISHABLE_VARIANCES, Localizable,
    Localization, LocalizationError, LocalizationProblem, LocalizationWarning, LocalizeOptions,
    Localizer, NoiseModel, Placement, Sample, Strategy, curvature_spread,
};
use crate::lm::{LeastSquaresProblem, LevenbergMarquardt, Report};

/// Settings of [`localize_fused`] beyond [`LocalizeOptions`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FusedOptions {
    /// Standard deviation of each coordinate of the measured offsets (length); zero means
    /// unknown (unit weight, variance estimated from the residuals). Overrides
    /// [`LocalizeOptions::offset_noise`].
    pub offset_noise: f64,
}

/// One finger's contact point on itself at one sample, fixed by the reading.
#[derive(Debug, Clone, Copy)]
struct Reading {
    /// `alpha(u_k)` in the finger's frame.
    point: Vector2<f64>,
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
    fn unrotate(&self, v: Vector2<f64>) -> Vector2<f64> {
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
/// the weighted offset residuals, two per sample (see [`localize_fused`]).
#[derive(Debug, Clone)]
pub struct FusedProblem<'a> {
    base: LocalizationProblem<'a>,
    object: &'a Shape,
    /// How far each contact rolled since sample 0, samples `0..=n` (the first is 0).
    du: Vec<f64>,
    du_bar: Vec<f64>,
    /// Equation (12)'s measured side `d_1..d_n`.
    d: Vec<f64>,
    first: Vec<Reading>,
    second: Vec<Reading>,
    /// `R(-phi_alpha_bar) alpha_bar(u_bar_k)`: finger 2's origin seen from its contact, in the
    /// contact's tangent frame.
    lever_bar: Vec<Vector2<f64>>,
    offsets: Vec<Vector2<f64>>,
    weight: f64,
    /// Variance of every residual implied by the noise model (0 when unknown).
    variance: f64,
    noise: NoiseModel,
    offset_noise: f64,
    weight_at: Option<(f64, f64)>,
    /// The object at every contact of the last evaluation: finger 1's `n + 1`, then finger 2's.
    cache_x: Option<[f64; 2]>,
    cache: Vec<CurvePoint>,
}

fn unwrap(readings: impl Iterator<Item = f64>, period: f64) -> Vec<f64> {
    let mut out: Vec<f64> = Vec::new();
    let mut prev = 0.0;
    for raw in readings {
        let next = out
            .last()
            .map_or(raw, |&last| last + shortest_step(prev, raw, period));
        out.push(next);
        prev = raw;
    }
    out
}

impl<'a> FusedProblem<'a> {
    /// Builds the fused problem from samples that all carry their measured
    /// [`offset`](Sample::offset). `weight_at` is the placement where the noise model's
    /// residual variance sets the weight `w` (a previous answer, for instance); with `None`
    /// the weight is provisionally set at `(0, 0)` and [`Localizer::solve`] moves it to the
    /// best node of its grid before searching.
    ///
    /// # Errors
    /// As [`LocalizationProblem::new`]; [`LocalizationError::MissingOffset`] names the first
    /// sample without an offset, [`LocalizationError::NonFinite`] a non-finite offset
    /// (`offset.x`, `offset.y`), [`LocalizationError::InvalidOption`] an invalid option or
    /// weight placement.
    pub fn new(
        object: &'a Shape,
        finger: &Shape,
        finger_bar: &Shape,
        samples: &[Sample],
        options: &LocalizeOptions,
        weight_at: Option<(f64, f64)>,
    ) -> Result<Self, LocalizationError> {
        options.validate()?;
        let base = LocalizationProblem::new(object, finger, finger_bar, samples)?;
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
        if let Some((a, b)) = weight_at {
            for (option, value) in [("weight_at.s0", a), ("weight_at.s0_bar", b)] {
                if !value.is_finite() {
                    return Err(LocalizationError::InvalidOption {
                        option,
                        value,
                        reason: "must be finite",
                    });
                }
            }
        }
        let u = unwrap(samples.iter().map(|s| s.u), finger.perimeter());
        let u_bar = unwrap(samples.iter().map(|s| s.u_bar), finger_bar.perimeter());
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
            noise: options.noise,
            offset_noise: options.offset_noise,
            weight_at: None,
            cache_x: None,
            cache: Vec::new(),
        };
        let (a, b) = weight_at.unwrap_or((0.0, 0.0));
        problem.reweight(a, b);
        problem.weight_at = weight_at;
        Ok(problem)
    }

    /// The equation-(12) problem inside.
    #[must_use]
    pub fn base(&self) -> &LocalizationProblem<'a> {
        &self.base
    }

    /// The weight `w` of the offset residuals.
    #[must_use]
    pub fn weight(&self) -> f64 {
        self.weight
    }

    /// Number of samples (`n + 1`; each has two offset residuals).
    #[must_use]
    pub fn num_samples(&self) -> usize {
        self.offsets.len()
    }

    /// Sets the weight `w` from the noise model's residual variance at `(s0, s0_bar)` (see
    /// [`localize_fused`]); a no-op for the weight when a noise level is unknown.
    pub fn reweight(&mut self, s0: f64, s0_bar: f64) {
        let n = self.base.num_equations();
        let sigma12_sq = if self.noise.is_zero() {
            0.0
        } else {
            let cov = self.base.residual_covariance(s0, s0_bar, &self.noise);
            (0..n).map(|i| cov[(i, i)]).sum::<f64>() / n as f64
        };
        (self.weight, self.variance) = if sigma12_sq > 0.0 && self.offset_noise > 0.0 {
            (sigma12_sq.sqrt() / self.offset_noise, sigma12_sq)
        } else {
            (1.0, 0.0)
        };
        self.weight_at = Some((s0, s0_bar));
    }

    /// The predicted offset at sample `k` for the placement `(s0, s0_bar)`: finger 2's frame
    /// origin in finger 1's frame. `k` must be below [`num_samples`](Self::num_samples).
    #[must_use]
    pub fn predicted_offset(&self, k: usize, s0: f64, s0_bar: f64) -> Vector2<f64> {
        let (p, q) = self.contacts(k, s0, s0_bar);
        self.error(k, &p, &q) + self.offsets[k]
    }

    /// The fused cost `sum r^2` at `(s0, s0_bar)`.
    #[must_use]
    pub fn cost(&self, s0: f64, s0_bar: f64) -> f64 {
        let mut c = self.base.cost(s0, s0_bar);
        for k in 0..self.offsets.len() {
            let (p, q) = self.contacts(k, s0, s0_bar);
            c += self.weight * self.weight * self.error(k, &p, &q).norm_squared();
        }
        c
    }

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

    /// `J^T J` and, with a noise model, the middle of the sandwich covariance,
    /// `sum_m sigma_m^2 (J^T g_m) (J^T g_m)^T` with `g_m` the change of the residuals per unit
    /// of measurement `m`: every reading, every rotation after the first sample and every
    /// offset coordinate. Every residual depends on the shared first readings and each offset
    /// residual on its sample's readings too, so the residuals are correlated and the
    /// covariance must come from the measurements themselves. All analytic:
    /// `dr_i/du_i = -(k_beta(s_i) + k_alpha(u_i))`, `dr_i/du_0 = k_beta(s_i) + k_alpha(u_0)`
    /// (the opposite for the second finger), `dr_i/dtheta_i = -1`, `dr_i/dtheta_bar_i = 1`;
    /// `e_k` moves with `u_k` by `d_u - de/ds` (the reading and the object contact both move)
    /// and with `u_0` by `de/ds` (`s_k = s0 - (u_k - u_0)`), and with `o_k` by `-1`.
    fn information(&mut self, x: [f64; 2]) -> ([[f64; 2]; 2], [[f64; 2]; 2]) {
        self.refresh(x[0], x[1]);
        let m = self.du.len();
        let n = m - 1;
        let w = self.weight;
        let w2 = w * w;
        let terms: Vec<OffsetTerms> = (0..m)
            .map(|k| self.offset_terms(k, &self.cache[k], &self.cache[m + k]))
            .collect();
        let rows: Vec<[f64; 2]> = (0..n).map(|i| self.row12(i)).collect();
        let mut a = [[0.0; 2]; 2];
        let add = |acc: &mut [[f64; 2]; 2], v: [f64; 2], s: f64| {
            for r in 0..2 {
                for c in 0..2 {
                    acc[r][c] += s * v[r] * v[c];
                }
            }
        };
        for row in &rows {
            add(&mut a, *row, 1.0);
        }
        for t in &terms {
            for axis in 0..2 {
                add(&mut a, [w * t.d_s0[axis], w * t.d_s0_bar[axis]], 1.0);
            }
        }
        let mut mid = [[0.0; 2]; 2];
        if self.variance == 0.0 {
            return (a, mid);
        }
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
        (a, mid)
    }
}

impl<'a> Localizable<'a> for FusedProblem<'a> {
    fn equation12(&mut self) -> &mut LocalizationProblem<'a> {
        &mut self.base
    }
    fn fused(&mut self) -> Option<&mut FusedProblem<'a>> {
        Some(self)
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

/// Fused localization (equation 12 plus the measured offsets), global search (described
/// below). `offsets[k]` is sample `k`'s offset, finger 2's frame origin in finger 1's frame;
/// it replaces any [`Sample::offset`]. The same as [`localize`](super::localize) with
/// [`Strategy::Fused`] on samples that carry these offsets, with
/// [`LocalizeOptions::offset_noise`] set to `fused.offset_noise`.
///
/// The result's costs are fused costs (equation 12's plus the weighted offset terms), in the
/// units of equation (12); `equivalent` counts the answers that fit equally well, which on an
/// object with `k`-fold symmetry are only the `k` true symmetries (both contacts moved by the
/// same multiple of `L / k`).
///
/// # The offsets
///
/// A real hand knows where its fingers are: its joint encoders give finger 2's frame origin in
/// finger 1's frame, the *offset* `o_k`, at every sample ([`Sample::offset`]). The placement
/// `(s0, s0_bar)` predicts it: the contacts at sample `k` are `(u_k, s_k = s0 - du_k)` and
/// `(u_bar_k, s_bar_k = s0_bar - du_bar_k)`, the finger poses in the object frame follow from
/// the contact geometry (CONTRACT section 2), and the predicted offset is
/// `R(-psi_1) (p_2 - p_1)`. That is two more equations per sample, and unlike equation (12)
/// they tell apart configurations that only look alike to the rotations: on an ellipse,
/// equation (12) cannot distinguish moving one finger by half the perimeter, but the offset
/// between the fingers changes completely; only moving both (turning the object by a half
/// turn, a true symmetry) leaves everything unchanged.
///
/// # Residuals and weights
///
/// `r = [r_1..r_n (equation 12); w e_k for k = 0..=n]`, with the offset error in finger 1's
/// frame
///
/// ```text
/// e_k = alpha(u_k) - o_k - R(phi_alpha(u_k) - phi_beta(s_k)) (p_2,k - beta(s_k)),
/// p_2,k = beta(s_bar_k) + R(phi_beta(s_bar_k) - phi_alpha_bar(u_bar_k)) alpha_bar(u_bar_k)
/// ```
///
/// (finger 2's origin in the object frame), which is the predicted minus the measured offset.
/// Everything is in the units of equation (12) (radians): with a noise model,
/// `w = sigma_12 / sigma_offset`, `sigma_12^2` the mean variance of the equation-(12)
/// residuals that the noise model gives at a placement (the best node of the grid below,
/// unless the problem was built with one), so that every residual has about the same
/// variance; when either level is unknown (zero), `w = 1` and the variance is estimated from
/// the residuals. Both fingers' readings are fixed by the data, so a residual evaluation costs
/// the same `2 (n + 1)` object evaluations as equation (12)'s alone, and the Jacobian is
/// analytic from the same points: with `v = p_2 - beta(s_k)` and `R(Delta) v` as above,
/// `de/ds0 = k_beta(s_k) rot90(R(Delta) v) + T_alpha-frame`, where the last term is
/// `(cos phi_alpha(u_k), sin phi_alpha(u_k))`, and
/// `de/ds0_bar = -R(Delta) (T_beta(s_bar_k) + k_beta(s_bar_k) rot90(p_2 - beta(s_bar_k)))`.
///
/// # Search, and why it is as rigorous as equation (12)'s and much cheaper
///
/// Write the fused cost as `C_f = C_12 + W`, `C_12` equation (12)'s cost and `W = w^2 sum_k
/// |e_k|^2 >= 0`. The offset residuals change fast with the placement (a finger's origin
/// moves by up to `1 + |k_beta| |o|` per unit of contact motion), so a grid fine enough to
/// bound `W` between its nodes would have to be far finer than equation (12)'s. Instead the
/// search uses only equation (12)'s proven resolution:
///
/// 1. **Grid.** On equation (12)'s grid (`M x M`, `h = L / M`, the side chosen as for
///    [`Strategy::Global`]), `C_12` is one matrix product (module documentation of
///    [`localization`](super)), and `W` separates too: `|e_k|^2 = |q_k(a) - p_2,k(b)|^2`
///    with `q_k(a) = beta(a - du_k) + R(phi_beta - phi_alpha(u_k)) (alpha(u_k) - o_k)`, a
///    function of the first coordinate alone. The tangent angle, point and tangent at the
///    shifted nodes `a_j - du_k` come from cubic Hermite interpolation of node values, exact
///    at the nodes and good to `O(h^4)` between them. The band `b_12 = (h/2)
///    sqrt(sum_i (A_i + B_i)^2)` bounds `|r_12(x) - r_12(node)|` for the node nearest to any
///    `x`, from the residuals' curvature rates measured on the grid.
/// 2. **Upper bound.** The grid minima of `C_12` within its own band are the candidates of
///    equation (12); the [`LocalizeOptions::refine`] of them with the lowest `C_f` are
///    refined with Levenberg-Marquardt on the fused residuals. Any refined cost is an upper
///    bound `f` on the fused minimum.
/// 3. **Pruning.** Every placement `x` with `C_f(x) <= f`, in particular every fused global
///    minimum and every answer as good as it, has `C_12(x) <= C_f(x) <= f` because `W >= 0`.
///    Its nearest node `n` then has `sqrt(C_12(n)) <= sqrt(f) + b_12 =: tau`. So the set
///    `S` of nodes with `sqrt(C_12) <= tau` holds a node next to each of them, and nothing
///    outside `S` needs to be looked at: `W`, hence `C_f`, is evaluated on `S` alone (a few
///    per cent of the grid once `f` is near the noise level).
/// 4. **Refinement.** Descending on `C_f` within `S` from the node next to such an `x` ends
///    at a local minimum of `C_f` restricted to `S` (a node below its neighbours in `S`);
///    every such minimum is refined on the fused residuals, cheapest first, skipping those
///    next to an answer already found and those whose `C_12` has left the band as `f`
///    drops. Exactly as for equation (12), an answer as good as the best could only be
///    missed by a refinement that starts next to it and wanders off, which needs a basin a
///    few grid cells wide. If more than [`LocalizeOptions::max_refine`] minima qualify, a
///    warning says so.
///
/// The candidates that may be as good as the best are then polished with the full-precision
/// solver ([`LocalizeOptions::solver`]), as in equation (12)'s search.
///
/// Before this search, each fused solve ran equation (12)'s global search, refined every
/// equation-(12) grid minimum within a loose band on the fused residuals (with the finger
/// poses evaluated afresh for the residuals and again for the Jacobian), and took the
/// uncertainty's measurement sensitivities by rebuilding the problem twice per measurement:
/// 28 to 65 ms per solve in the study. Now the sensitivities are analytic too, and the time
/// is a few times that of [`Strategy::Global`] (`benches/fused.rs`; figures in
/// `docs/online.md`).
///
/// # Errors
/// [`LocalizationError::InvalidOption`] when the number of offsets differs from the number of
/// samples; otherwise as [`FusedProblem::new`] and [`Localizer::new`].
pub fn localize_fused(
    object: &Shape,
    finger: &Shape,
    finger_bar: &Shape,
    samples: &[Sample],
    offsets: &[(f64, f64)],
    fused: &FusedOptions,
    options: &LocalizeOptions,
) -> Result<Localization, LocalizationError> {
    localize_fused_from(
        object, finger, finger_bar, samples, offsets, fused, options, None,
    )
}

/// As [`localize_fused`]; with `warm = Some(guess)`, only Levenberg-Marquardt from `guess`
/// (the online localizer's cheap update) instead of the global search, with the weight set at
/// `guess`.
///
/// # Errors
/// As [`localize_fused`], and [`LocalizationError::InvalidOption`] for a non-finite guess.
#[allow(clippy::too_many_arguments)] // the shapes, the data and two option sets
pub fn localize_fused_from(
    object: &Shape,
    finger: &Shape,
    finger_bar: &Shape,
    samples: &[Sample],
    offsets: &[(f64, f64)],
    fused: &FusedOptions,
    options: &LocalizeOptions,
    warm: Option<(f64, f64)>,
) -> Result<Localization, LocalizationError> {
    if offsets.len() != samples.len() {
        return Err(LocalizationError::InvalidOption {
            option: "offsets",
            value: offsets.len() as f64,
            reason: "needs one offset per sample",
        });
    }
    let with: Vec<Sample> = samples
        .iter()
        .zip(offsets)
        .map(|(s, &o)| Sample {
            offset: Some(o),
            ..*s
        })
        .collect();
    let options = LocalizeOptions {
        offset_noise: fused.offset_noise,
        ..*options
    };
    let mut localizer = Localizer::new(options)?;
    // The grid's buffers (a few hundred kilobytes) from this thread's last call: fresh ones
    // cost more in page faults than the search itself.
    if let Some((grid, ws)) = SCRATCH.with(std::cell::Cell::take) {
        (localizer.fused_grid, localizer.ws) = (grid, ws);
    }
    let found = match warm {
        None => localizer.localize(object, finger, finger_bar, &with, &Strategy::Fused),
        Some(guess) => localizer.localize_fused_near(object, finger, finger_bar, &with, guess),
    };
    SCRATCH.with(|cell| cell.set(Some((localizer.fused_grid, localizer.ws))));
    found
}

thread_local! {
    /// The buffers of [`localize_fused_from`]'s last search on this thread.
    static SCRATCH: std::cell::Cell<Option<(FusedGrid, crate::lm::Workspace)>> =
        const { std::cell::Cell::new(None) };
}

impl Localizer {
    /// The fused problem refined from `guess` alone (no global search), the weight set at
    /// `guess`: the cheap update of an online localizer whose previous answer is `guess`.
    ///
    /// # Errors
    /// As [`FusedProblem::new`]; [`LocalizationError::InvalidOption`] for a non-finite guess.
    pub fn localize_fused_near(
        &mut self,
        object: &Shape,
        finger: &Shape,
        finger_bar: &Shape,
        samples: &[Sample],
        guess: (f64, f64),
    ) -> Result<Localization, LocalizationError> {
        for (option, value) in [("guess.s0", guess.0), ("guess.s0_bar", guess.1)] {
            if !value.is_finite() {
                return Err(LocalizationError::InvalidOption {
                    option,
                    value,
                    reason: "must be finite",
                });
            }
        }
        let mut problem = FusedProblem::new(
            object,
            finger,
            finger_bar,
            samples,
            &self.options,
            Some(guess),
        )?;
        self.log.clear();
        let solver = self.options.solver;
        let found = vec![self.refine_fused(solver, &mut problem, guess)?];
        Ok(self.finish_fused(&mut problem, found, Vec::new(), None))
    }

    /// [`Strategy::Fused`]: the pruned global search described at [`localize_fused`].
    pub(super) fn fused_global(
        &mut self,
        problem: &mut FusedProblem<'_>,
    ) -> Result<Localization, LocalizationError> {
        self.log.clear();
        let l = problem.base.perimeter();
        let spread = curvature_spread(problem.object);
        let m = self
            .options
            .grid_size
            .unwrap_or_else(|| super::grid::grid_side(l, spread, self.options.grid_resolution));
        let h = l / m as f64;
        let mut grid = std::mem::take(&mut self.fused_grid);
        let band = grid.build(problem, m);
        if problem.weight_at.is_none() {
            // The weight from the noise model at the best node of equation (12); the grid's
            // offset tables do not depend on it.
            let (j, lc) = grid.best_c12_node();
            problem.reweight(j as f64 * h, lc as f64 * h);
        }
        let w2 = problem.weight * problem.weight;
        let mut warnings = Vec::new();
        let mut found: Vec<(Placement, Report)> = Vec::new();

        // Equation (12)'s candidates: its grid minima within its own band, the lowest fused
        // cost first; the cheapest `refine` of them give the first upper bound.
        let minima12 = grid.c12_minima(band);
        let lowest12 = minima12.first().map_or(0.0, |c| c.2.max(0.0));
        let mut candidates: Vec<(usize, usize, f64)> = minima12
            .iter()
            .take_while(|c| c.2.max(0.0).sqrt() <= lowest12.sqrt() + band)
            .map(|&(j, lc, c12)| (j, lc, c12 + w2 * grid.offset_cost(j, lc)))
            .collect();
        candidates.sort_by(|a, b| a.2.total_cmp(&b.2));
        let screening = self.options.screening;
        let mut best = f64::INFINITY;
        for &(j, lc, _) in candidates.iter().take(self.options.refine.max(1)) {
            let start = (j as f64 * h, lc as f64 * h);
            if near_found(&found, start, h, l) {
                continue;
            }
            let (p, r) = self.refine_fused(screening, problem, start)?;
            best = best.min(p.cost);
            found.push((p, r));
        }

        // Everything as good as `best` has C_12 <= best: only nodes within equation (12)'s
        // band of that can be next to it, and of those only the ones whose cell's lower
        // bound of the fused cost is at most `best`.
        let threshold = {
            let t = best.max(0.0).sqrt() + band;
            t * t
        };
        let minima = grid.fused_minima(threshold, best, w2);
        for &(j, lc, _, lower) in &minima {
            if lower > best {
                continue;
            }
            let start = (j as f64 * h, lc as f64 * h);
            if near_found(&found, start, h, l) {
                continue;
            }
            if found.len() >= self.options.max_refine {
                warnings.push(LocalizationWarning::RefinementLimit {
                    limit: self.options.max_refine,
                });
                break;
            }
            let (p, r) = self.refine_fused(screening, problem, start)?;
            best = best.min(p.cost);
            found.push((p, r));
        }
        self.fused_grid = grid;
        self.polish_fused(problem, &mut found)?;
        Ok(self.finish_fused(problem, found, warnings, Some(m)))
    }

    /// Levenberg-Marquardt on the fused residuals from `start`.
    fn refine_fused(
        &mut self,
        solver: LevenbergMarquardt,
        problem: &mut FusedProblem<'_>,
        start: (f64, f64),
    ) -> Result<(Placement, Report), LocalizationError> {
        let l = problem.base.perimeter();
        self.refine_periodic(solver, problem, l, start)
    }

    /// The screened candidates that may be as good as the best, refined again with the
    /// full-precision solver and put in their place (a screened duplicate of an answer already
    /// polished is dropped), by the same code as equation (12)'s search.
    fn polish_fused(
        &mut self,
        problem: &mut FusedProblem<'_>,
        found: &mut Vec<(Placement, Report)>,
    ) -> Result<(), LocalizationError> {
        let l = problem.base.perimeter();
        let tolerance = |_: &Self, problem: &FusedProblem<'_>, best: &Placement| {
            equivalence(problem, best.cost).0
        };
        // Duplicates only at the same place: the fused search refines each symmetric copy.
        self.polish_periodic(problem, l, l, tolerance, found)
    }

    fn finish_fused(
        &mut self,
        problem: &mut FusedProblem<'_>,
        mut found: Vec<(Placement, Report)>,
        mut warnings: Vec<LocalizationWarning>,
        grid_size: Option<usize>,
    ) -> Localization {
        let l = problem.base.perimeter();
        let (solutions, best_report) = super::distinct_solutions(&mut found, l);
        let best = super::best_of(&solutions);
        let (tolerance, variance) = equivalence(problem, best.cost);
        let equivalent = super::equally_good(&solutions, tolerance);
        super::solution_warnings(equivalent, best_report.as_ref(), &mut warnings);
        let covariance = uncertainty(problem, &best, variance, &mut warnings);
        let std = super::standard_deviations(covariance, l, &mut warnings);
        Localization {
            s0: best.s0,
            s0_bar: best.s0_bar,
            cost: best.cost,
            perimeter: l,
            solutions,
            equivalent,
            std,
            covariance,
            residual_variance: variance,
            warnings,
            grid_size,
            reports: std::mem::take(&mut self.log),
        }
    }
}

/// A start right next to a refined answer lies in its basin.
fn near_found(found: &[(Placement, Report)], start: (f64, f64), h: f64, l: f64) -> bool {
    found.iter().any(|(p, _)| {
        periodic_distance(p.s0, start.0, l) < 1.5 * h
            && periodic_distance(p.s0_bar, start.1, l) < 1.5 * h
    })
}

/// The cost margin of "equally good" and the residual variance behind it.
fn equivalence(problem: &FusedProblem<'_>, best_cost: f64) -> (f64, f64) {
    let n = problem.num_residuals();
    let variance = if problem.variance > 0.0 {
        problem.variance
    } else if n > 2 {
        best_cost / (n - 2) as f64
    } else {
        0.0
    };
    (
        n as f64 * COST_FLOOR_PER_EQUATION + INDISTINGUISHABLE_VARIANCES * variance,
        variance,
    )
}

/// First-order covariance: the sandwich `A^-1 (sum_m sigma_m^2 J^T g_m g_m^T J) A^-1`,
/// `A = J^T J`, `g_m` the change of the residuals per unit of measurement `m`, with a noise
/// model; else `sigma^2 A^-1` with `sigma^2` estimated from the residuals.
fn uncertainty(
    problem: &mut FusedProblem<'_>,
    best: &Placement,
    variance: f64,
    warnings: &mut Vec<LocalizationWarning>,
) -> Option<[[f64; 2]; 2]> {
    if !best.s0.is_finite() {
        return None;
    }
    let (a, mid) = problem.information([best.s0, best.s0_bar]);
    let (p, q, r) = (a[0][0], a[0][1], a[1][1]);
    let mean = 0.5 * (p + r);
    let root = (0.25 * (p - r) * (p - r) + q * q).sqrt();
    let (lmax, lmin) = (mean + root, mean - root);
    let ratio = if lmax > 0.0 { lmin / lmax } else { 0.0 };
    if ratio.is_nan() || ratio <= ILL_CONDITIONED {
        warnings.push(LocalizationWarning::IllConditioned { ratio });
        return None;
    }
    let det = p * r - q * q;
    let inv = [[r / det, -q / det], [-q / det, p / det]];
    if problem.variance == 0.0 {
        return Some(inv.map(|row| row.map(|v| v * variance)));
    }
    let mut out = [[0.0; 2]; 2];
    for a in 0..2 {
        for b in 0..2 {
            let mut acc = 0.0;
            for c in 0..2 {
                for d in 0..2 {
                    acc += inv[a][c] * mid[c][d] * inv[d][b];
                }
            }
            out[a][b] = acc;
        }
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rollgrasp_geometry::ShapeSpec;

    /// Arbitrary (not physical) samples with offsets: the sensitivities are a property of the
    /// residual functions, whatever the data.
    fn samples() -> Vec<Sample> {
        (0..9)
            .map(|k| {
                let t = k as f64;
                Sample {
                    t,
                    u: 0.21 * t + 0.05 * (1.3 * t).sin(),
                    u_bar: 0.4 - 0.13 * t,
                    theta: 0.3 * t,
                    theta_bar: -0.1 * t + 0.02 * t * t,
                    offset: Some((2.0 + 0.1 * t.cos(), -1.0 + 0.05 * t)),
                }
            })
            .collect()
    }

    #[test]
    fn analytic_sensitivities_match_rebuilt_problems() {
        let object = ShapeSpec::Ellipse { a: 2.0, b: 1.2 }
            .build()
            .expect("ellipse");
        let finger = ShapeSpec::Ellipse { a: 0.5, b: 0.35 }
            .build()
            .expect("finger");
        let finger_bar = ShapeSpec::Disk { radius: 0.4 }.build().expect("disk");
        let options = LocalizeOptions {
            noise: NoiseModel {
                u: 0.01,
                theta: 0.02,
            },
            offset_noise: 0.03,
            ..LocalizeOptions::default()
        };
        let data = samples();
        let x = [1.3, 5.2];
        let at = Some((x[0], x[1]));
        let mut problem =
            FusedProblem::new(&object, &finger, &finger_bar, &data, &options, at).expect("ok");
        let (_, mid) = problem.information(x);
        let rows = {
            let mut j = faer::Mat::<f64>::zeros(problem.num_residuals(), 2);
            problem.jacobian(&x, j.as_mut());
            j
        };
        // The same sum by central differences of problems rebuilt on perturbed data, with the
        // weight held at this problem's.
        let residuals = |data: &[Sample]| {
            let mut p = FusedProblem::new(&object, &finger, &finger_bar, data, &options, at)
                .expect("perturbed");
            p.weight = problem.weight;
            p.variance = problem.variance;
            let mut r = vec![0.0; p.num_residuals()];
            p.residuals(&x, &mut r);
            r
        };
        let eps = 1e-6;
        let mut expected = [[0.0; 2]; 2];
        let (su, st, so) = (0.01f64, 0.02f64, 0.03f64);
        for k in 0..data.len() {
            for field in 0..6 {
                let sigma = match field {
                    0 | 1 => su,
                    2 | 3 if k == 0 => continue,
                    2 | 3 => st,
                    _ => so,
                };
                let shifted = |d: f64| {
                    let mut s = data.clone();
                    let x = &mut s[k];
                    let (ox, oy) = x.offset.expect("offset");
                    match field {
                        0 => x.u += d,
                        1 => x.u_bar += d,
                        2 => x.theta += d,
                        3 => x.theta_bar += d,
                        4 => x.offset = Some((ox + d, oy)),
                        _ => x.offset = Some((ox, oy + d)),
                    }
                    residuals(&s)
                };
                let (plus, minus) = (shifted(eps), shifted(-eps));
                let mut v = [0.0; 2];
                for i in 0..plus.len() {
                    let g = (plus[i] - minus[i]) / (2.0 * eps);
                    v[0] += rows[(i, 0)] * g;
                    v[1] += rows[(i, 1)] * g;
                }
                for a in 0..2 {
                    for b in 0..2 {
                        expected[a][b] += sigma * sigma * v[a] * v[b];
                    }
                }
            }
        }
        for a in 0..2 {
            for b in 0..2 {
                let scale = expected[a][a].abs().max(expected[b][b].abs());
                assert!(
                    (mid[a][b] - expected[a][b]).abs() <= 1e-6 * scale,
                    "{a}{b}: analytic {mid:?} vs differences {expected:?}"
                );
            }
        }
    }
}
