//! Fused localization: equation (12) plus the hand's own kinematics (issue 6).
//!
//! A real hand knows where its fingers are: its joint encoders give finger 2's frame origin in
//! finger 1's frame, the *offset* `o_k`, at every sample. The placement `(s0, s0_bar)` predicts
//! it: the contacts at sample `k` are `(u_k, s0 - du_k)` and `(u_bar_k, s0_bar - du_bar_k)`, the
//! finger poses in the object frame follow from the contact geometry (CONTRACT section 2,
//! [`finger_pose_in_object`]), and `o_k = R(-psi_1) (p_2 - p_1)`. That is two more equations
//! per sample, and unlike equation (12) they tell apart configurations that only look alike to
//! the rotations: on an ellipse, equation (12) cannot distinguish moving one finger by half
//! the perimeter, but the offset between the fingers changes completely; only moving both
//! (turning the object by a half turn, a true symmetry) leaves everything unchanged.
//!
//! # Residuals and weights
//!
//! `r = [r_1..r_n (equation 12); w (o_k^pred - o_k) for k = 0..=n]`, in the units of equation
//! (12) (radians): with a noise model, `w = sigma_12 / sigma_offset`, `sigma_12^2` the mean
//! variance of the equation-(12) residuals that the noise model gives at the starting point,
//! so that every residual has about the same variance; when either level is unknown (zero),
//! `w = 1` and the variance is estimated from the residuals. The Jacobian is analytic: with
//! `b_1 = beta(s_1)`, `T_1`, `k_1` its tangent and curvature,
//! `dp_1/ds0 = T_1 - k_1 rot90(b_1 - p_1)`, `dpsi_1/ds0 = k_1`, so
//! `do/ds0 = -k_1 rot90(o) - R(-psi_1) dp_1/ds0` and `do/ds0_bar = R(-psi_1) dp_2/ds0_bar`.
//!
//! # Search
//!
//! The same grid and solver as [`Strategy::Global`](super::Strategy::Global). The fused cost
//! is the equation-(12) cost plus a non-negative term, so a placement whose fused cost is at
//! most the best fused cost `C*_f` has an equation-(12) cost at most `C*_f`: it lies in the
//! band `sqrt(C) <= sqrt(C*_f) + sqrt(n) eps` of equation (12)'s grid (module documentation
//! of [`localization`](super)), and every grid minimum of that band is refined on the fused
//! residuals. The band is wider than equation (12)'s own (`C*_f >= C*_12`), so no basin of the
//! fused cost hides between grid points either.

use faer::MatMut;
use nalgebra::{Isometry2, Point2, Vector2};
use rollgrasp_geometry::{Curve, Shape, periodic_distance, rot90, shortest_step, wrap};
use rollgrasp_kinematics::finger_pose_in_object;

use super::grid::{GridScratch, grid_minima, grid_side};
use super::{
    COST_FLOOR_PER_EQUATION, ILL_CONDITIONED, INDISTINGUISHABLE_VARIANCES, Localization,
    LocalizationError, LocalizationProblem, LocalizationWarning, LocalizeOptions, NoiseModel,
    Placement, SAME_MINIMUM, Sample, curvature_spread,
};
use crate::lm::{LeastSquaresProblem, LevenbergMarquardt, Report, Workspace};

/// Settings of the fused localization beyond [`LocalizeOptions`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FusedOptions {
    /// Standard deviation of each coordinate of the measured offsets (length); zero means
    /// unknown (unit weight, variance estimated from the residuals).
    pub offset_noise: f64,
}

/// The fused least-squares problem in `x = (s0, s0_bar)`: equation (12)'s residuals followed by
/// the weighted offset residuals, two per sample (see the [module documentation](self)).
#[derive(Debug, Clone)]
pub struct FusedProblem<'a> {
    base: LocalizationProblem<'a>,
    object: &'a Shape,
    finger: &'a Shape,
    finger_bar: &'a Shape,
    /// Unwrapped readings, samples `0..=n`.
    u: Vec<f64>,
    u_bar: Vec<f64>,
    offsets: Vec<Vector2<f64>>,
    weight: f64,
    /// Variance of every residual implied by the noise model (0 when unknown).
    variance: f64,
    /// Variance of the equation-(12) residuals from the noise model (0 when unknown).
    sigma12_sq: f64,
    noise: NoiseModel,
    offset_noise: f64,
    samples: Vec<Sample>,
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
    /// Builds the fused problem; `offsets[k]` is sample `k`'s measured offset, `weight_at` the
    /// placement where the noise model's residual variance sets the weights.
    ///
    /// # Errors
    /// As [`LocalizationProblem::new`]; [`LocalizationError::InvalidOption`] when the number
    /// of offsets differs from the number of samples or the offset noise is negative or not
    /// finite; [`LocalizationError::NonFinite`] for a non-finite offset.
    #[allow(clippy::too_many_arguments)] // the shapes, the data, two option sets, the weight point
    pub fn new(
        object: &'a Shape,
        finger: &'a Shape,
        finger_bar: &'a Shape,
        samples: &[Sample],
        offsets: &[(f64, f64)],
        fused: &FusedOptions,
        options: &LocalizeOptions,
        weight_at: Option<(f64, f64)>,
    ) -> Result<Self, LocalizationError> {
        let base = LocalizationProblem::new(object, finger, finger_bar, samples)?;
        if offsets.len() != samples.len() {
            return Err(LocalizationError::InvalidOption {
                option: "offsets",
                value: offsets.len() as f64,
                reason: "needs one offset per sample",
            });
        }
        if !(fused.offset_noise.is_finite() && fused.offset_noise >= 0.0) {
            return Err(LocalizationError::InvalidOption {
                option: "noise.offset",
                value: fused.offset_noise,
                reason: "must be finite and non-negative",
            });
        }
        for (index, &(x, y)) in offsets.iter().enumerate() {
            for (field, value) in [("offset.x", x), ("offset.y", y)] {
                if !value.is_finite() {
                    return Err(LocalizationError::NonFinite {
                        index,
                        field,
                        value,
                    });
                }
            }
        }
        let n = base.num_equations();
        let sigma12_sq = if options.noise.u == 0.0 && options.noise.theta == 0.0 {
            0.0
        } else {
            let (a, b) = weight_at.unwrap_or((0.0, 0.0));
            let cov = base.residual_covariance(a, b, &options.noise);
            (0..n).map(|i| cov[(i, i)]).sum::<f64>() / n as f64
        };
        let (weight, variance) = if sigma12_sq > 0.0 && fused.offset_noise > 0.0 {
            (sigma12_sq.sqrt() / fused.offset_noise, sigma12_sq)
        } else {
            (1.0, 0.0)
        };
        Ok(Self {
            u: unwrap(samples.iter().map(|s| s.u), finger.perimeter()),
            u_bar: unwrap(samples.iter().map(|s| s.u_bar), finger_bar.perimeter()),
            offsets: offsets.iter().map(|&(x, y)| Vector2::new(x, y)).collect(),
            base,
            object,
            finger,
            finger_bar,
            weight,
            variance,
            sigma12_sq,
            noise: options.noise,
            offset_noise: fused.offset_noise,
            samples: samples.to_vec(),
        })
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

    /// The predicted offset at sample `k` for the placement `(s0, s0_bar)`.
    #[must_use]
    pub fn predicted_offset(&self, k: usize, s0: f64, s0_bar: f64) -> Vector2<f64> {
        let (p1, p2) = self.poses(k, s0, s0_bar);
        offset_of(&p1, &p2)
    }

    fn poses(&self, k: usize, s0: f64, s0_bar: f64) -> (Isometry2<f64>, Isometry2<f64>) {
        let s = s0 - (self.u[k] - self.u[0]);
        let s_bar = s0_bar - (self.u_bar[k] - self.u_bar[0]);
        (
            finger_pose_in_object(self.object, self.finger, self.u[k], s),
            finger_pose_in_object(self.object, self.finger_bar, self.u_bar[k], s_bar),
        )
    }

    /// The fused cost `sum r^2` at `(s0, s0_bar)`.
    #[must_use]
    pub fn cost(&self, s0: f64, s0_bar: f64) -> f64 {
        let mut c = self.base.cost(s0, s0_bar);
        for k in 0..self.offsets.len() {
            let e = self.weight * (self.predicted_offset(k, s0, s0_bar) - self.offsets[k]);
            c += e.norm_squared();
        }
        c
    }

    /// The offset rows of the Jacobian at sample `k`: `(do/ds0, do/ds0_bar)`, unweighted.
    fn offset_jacobian(&self, k: usize, s0: f64, s0_bar: f64) -> (Vector2<f64>, Vector2<f64>) {
        let s = s0 - (self.u[k] - self.u[0]);
        let s_bar = s0_bar - (self.u_bar[k] - self.u_bar[0]);
        let (p1, p2) = self.poses(k, s0, s0_bar);
        let o = offset_of(&p1, &p2);
        let b1 = self.object.eval(s);
        let b2 = self.object.eval(s_bar);
        let dp = |b: &rollgrasp_geometry::CurvePoint, p: &Isometry2<f64>| {
            b.tangent - b.curvature * rot90(b.point.coords - p.translation.vector)
        };
        let inv = p1.rotation.inverse();
        let d_s0 = -b1.curvature * rot90(o) - inv * dp(&b1, &p1);
        let d_s0_bar = inv * dp(&b2, &p2);
        (d_s0, d_s0_bar)
    }

    /// The residuals at `x` of the same problem (same weight) on perturbed data; `None` when
    /// the perturbed data are refused.
    fn residuals_for(
        &self,
        samples: &[Sample],
        offsets: &[Vector2<f64>],
        x: [f64; 2],
    ) -> Option<Vec<f64>> {
        let base =
            LocalizationProblem::new(self.object, self.finger, self.finger_bar, samples).ok()?;
        let mut p = FusedProblem {
            base,
            u: unwrap(samples.iter().map(|s| s.u), self.finger.perimeter()),
            u_bar: unwrap(samples.iter().map(|s| s.u_bar), self.finger_bar.perimeter()),
            offsets: offsets.to_vec(),
            samples: Vec::new(),
            ..self.clone()
        };
        let mut out = vec![0.0; p.num_residuals()];
        p.residuals(&x, &mut out);
        Some(out)
    }

    /// `J^T dr/dm` for every noisy measurement `m` (readings, rotations after the first
    /// sample, offset coordinates), by central differences of the residuals under a change of
    /// the measurement, with the measurement's variance. Every residual depends on the shared
    /// first readings and each offset residual on its sample's readings too, so the residuals
    /// are correlated and the covariance must come from the measurements themselves.
    fn measurement_terms(&self, x: [f64; 2], rows: &[[f64; 2]]) -> Vec<([f64; 2], f64)> {
        const H: f64 = 1e-6;
        let mut terms = Vec::new();
        let mut push = |plus: Option<Vec<f64>>, minus: Option<Vec<f64>>, variance: f64| {
            if let (Some(p), Some(m)) = (plus, minus) {
                let mut v = [0.0; 2];
                for (i, row) in rows.iter().enumerate() {
                    let g = (p[i] - m[i]) / (2.0 * H);
                    v[0] += row[0] * g;
                    v[1] += row[1] * g;
                }
                terms.push((v, variance));
            }
        };
        let (su2, st2) = (
            self.noise.u * self.noise.u,
            self.noise.theta * self.noise.theta,
        );
        for k in 0..self.samples.len() {
            for field in 0..4 {
                let variance = if field < 2 { su2 } else { st2 };
                if variance == 0.0 || (field >= 2 && k == 0) {
                    continue;
                }
                let shifted = |d: f64| {
                    let mut samples = self.samples.clone();
                    let s = &mut samples[k];
                    match field {
                        0 => s.u += d,
                        1 => s.u_bar += d,
                        2 => s.theta += d,
                        _ => s.theta_bar += d,
                    }
                    self.residuals_for(&samples, &self.offsets, x)
                };
                push(shifted(H), shifted(-H), variance);
            }
        }
        let so2 = self.offset_noise * self.offset_noise;
        if so2 > 0.0 {
            for k in 0..self.offsets.len() {
                for axis in 0..2 {
                    let shifted = |d: f64| {
                        let mut offsets = self.offsets.clone();
                        offsets[k][axis] += d;
                        self.residuals_for(&self.samples, &offsets, x)
                    };
                    push(shifted(H), shifted(-H), so2);
                }
            }
        }
        terms
    }

    fn jacobian_rows(&self, s0: f64, s0_bar: f64) -> Vec<[f64; 2]> {
        let j = self.base.jacobian_at(s0, s0_bar);
        let mut rows: Vec<[f64; 2]> = (0..j.nrows()).map(|i| [j[(i, 0)], j[(i, 1)]]).collect();
        for k in 0..self.offsets.len() {
            let (a, b) = self.offset_jacobian(k, s0, s0_bar);
            rows.push([self.weight * a.x, self.weight * b.x]);
            rows.push([self.weight * a.y, self.weight * b.y]);
        }
        rows
    }
}

fn offset_of(p1: &Isometry2<f64>, p2: &Isometry2<f64>) -> Vector2<f64> {
    p1.inverse_transform_point(&Point2::from(p2.translation.vector))
        .coords
}

impl LeastSquaresProblem for FusedProblem<'_> {
    fn num_params(&self) -> usize {
        2
    }

    fn num_residuals(&self) -> usize {
        self.base.num_equations() + 2 * self.offsets.len()
    }

    fn residuals(&mut self, x: &[f64], out: &mut [f64]) {
        let n = self.base.num_equations();
        self.base.residuals(x, &mut out[..n]);
        for k in 0..self.offsets.len() {
            let e = self.weight * (self.predicted_offset(k, x[0], x[1]) - self.offsets[k]);
            out[n + 2 * k] = e.x;
            out[n + 2 * k + 1] = e.y;
        }
    }

    fn jacobian(&mut self, x: &[f64], mut out: MatMut<'_, f64>) {
        let n = self.base.num_equations();
        self.base.jacobian(x, out.as_mut().subrows_mut(0, n));
        for k in 0..self.offsets.len() {
            let (a, b) = self.offset_jacobian(k, x[0], x[1]);
            out[(n + 2 * k, 0)] = self.weight * a.x;
            out[(n + 2 * k, 1)] = self.weight * b.x;
            out[(n + 2 * k + 1, 0)] = self.weight * a.y;
            out[(n + 2 * k + 1, 1)] = self.weight * b.y;
        }
    }
}

/// Fused localization (equation 12 plus the measured offsets), global search: see the [module
/// documentation](self). `offsets[k]` is sample `k`'s offset, finger 2's frame origin in
/// finger 1's frame.
///
/// The result's costs are fused costs (equation 12's plus the weighted offset terms), in the
/// units of equation (12); `equivalent` counts the answers that fit equally well, which on an
/// object with `k`-fold symmetry are only the `k` true symmetries (both contacts moved by the
/// same multiple of `L / k`).
///
/// # Errors
/// As [`FusedProblem::new`] and [`Localizer::new`](super::Localizer::new).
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
/// (the online localizer's cheap update) instead of the global search.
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
    options.validate()?;
    if let Some((a, b)) = warm {
        for (option, value) in [("guess.s0", a), ("guess.s0_bar", b)] {
            if !value.is_finite() {
                return Err(LocalizationError::InvalidOption {
                    option,
                    value,
                    reason: "must be finite",
                });
            }
        }
    }
    let mut problem = FusedProblem::new(
        object, finger, finger_bar, samples, offsets, fused, options, warm,
    )?;
    let l = problem.base.perimeter();
    let mut ws = Workspace::new();
    let mut found: Vec<(Placement, Report)> = Vec::new();
    let mut warnings = Vec::new();
    let mut grid_size = None;
    match warm {
        Some(start) => found.push(refine(options.solver, &mut problem, start, &mut ws)?),
        None => {
            // Weights from the equation-(12) answer when the noise model sets them.
            if problem.sigma12_sq > 0.0 {
                let plain = super::localize(
                    object,
                    finger,
                    finger_bar,
                    samples,
                    &super::Strategy::Global,
                    options,
                )?;
                problem = FusedProblem::new(
                    object,
                    finger,
                    finger_bar,
                    samples,
                    offsets,
                    fused,
                    options,
                    Some((plain.s0, plain.s0_bar)),
                )?;
            }
            let spread = curvature_spread(object);
            let m = options
                .grid_size
                .unwrap_or_else(|| grid_side(l, spread, options.grid_resolution));
            grid_size = Some(m);
            let h = l / m as f64;
            let minima = grid_minima(&problem.base, m, &mut GridScratch::default());
            let band = (problem.base.num_equations() as f64).sqrt() * spread * h;
            let mut best = f64::INFINITY;
            for (rank, gm) in minima.iter().enumerate() {
                let in_band = gm.cost.sqrt() <= best.sqrt() + band;
                if rank >= options.refine && !in_band {
                    break;
                }
                if found.len() >= options.max_refine {
                    if in_band {
                        warnings.push(LocalizationWarning::RefinementLimit {
                            limit: options.max_refine,
                        });
                    }
                    break;
                }
                let near = found.iter().any(|(p, _)| {
                    periodic_distance(p.s0, gm.s0, l) < 1.5 * h
                        && periodic_distance(p.s0_bar, gm.s0_bar, l) < 1.5 * h
                });
                if near {
                    continue;
                }
                let (p, r) = refine(options.screening, &mut problem, (gm.s0, gm.s0_bar), &mut ws)?;
                best = best.min(p.cost);
                found.push((p, r));
            }
            // Polish the candidates that may be as good as the best.
            let best = found
                .iter()
                .map(|(p, _)| p.cost)
                .fold(f64::INFINITY, f64::min);
            let (tolerance, _) = equivalence(&problem, best);
            let limit = 2.0 * best + 4.0 * tolerance;
            let starts: Vec<(f64, f64)> = found
                .iter()
                .filter(|(p, _)| p.cost <= limit)
                .map(|(p, _)| (p.s0, p.s0_bar))
                .collect();
            for start in starts {
                found.push(refine(options.solver, &mut problem, start, &mut ws)?);
            }
        }
    }
    Ok(finish(&problem, found, warnings, grid_size))
}

fn refine(
    solver: LevenbergMarquardt,
    problem: &mut FusedProblem<'_>,
    start: (f64, f64),
    ws: &mut Workspace,
) -> Result<(Placement, Report), LocalizationError> {
    let l = problem.base.perimeter();
    // One lap up, as in the plain refinement, for the solver's relative step test.
    let mut x = [wrap(start.0, l) + l, wrap(start.1, l) + l];
    let report = solver.minimize_in_place(problem, &mut x, ws)?;
    let cost = ws.residuals().iter().map(|r| r * r).sum();
    Ok((
        Placement {
            s0: wrap(x[0], l),
            s0_bar: wrap(x[1], l),
            cost,
        },
        report,
    ))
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

fn finish(
    problem: &FusedProblem<'_>,
    mut found: Vec<(Placement, Report)>,
    mut warnings: Vec<LocalizationWarning>,
    grid_size: Option<usize>,
) -> Localization {
    let l = problem.base.perimeter();
    let reports: Vec<Report> = found.iter().map(|(_, r)| *r).collect();
    found.sort_by(|a, b| a.0.cost.total_cmp(&b.0.cost));
    let mut solutions: Vec<Placement> = Vec::with_capacity(found.len());
    let mut best_report = None;
    for (p, r) in &found {
        let seen = solutions.iter().any(|q| {
            periodic_distance(p.s0, q.s0, l) <= SAME_MINIMUM * l
                && periodic_distance(p.s0_bar, q.s0_bar, l) <= SAME_MINIMUM * l
        });
        if !seen {
            if solutions.is_empty() {
                best_report = Some(*r);
            }
            solutions.push(*p);
        }
    }
    let best = solutions.first().copied().unwrap_or(Placement {
        s0: f64::NAN,
        s0_bar: f64::NAN,
        cost: f64::NAN,
    });
    let (tolerance, variance) = equivalence(problem, best.cost);
    let equivalent = solutions
        .iter()
        .take_while(|p| p.cost <= best.cost + tolerance)
        .count()
        .max(1);
    if equivalent > 1 {
        warnings.push(LocalizationWarning::Indistinguishable { count: equivalent });
    }
    if let Some(r) = best_report {
        if !r.termination.is_converged() {
            warnings.push(LocalizationWarning::NotConverged {
                reason: r.termination.to_string(),
            });
        }
    }
    let covariance = uncertainty(problem, &best, variance, &mut warnings);
    Localization {
        s0: best.s0,
        s0_bar: best.s0_bar,
        cost: best.cost,
        perimeter: l,
        solutions,
        equivalent,
        std: covariance.map(|c| (c[0][0].sqrt(), c[1][1].sqrt())),
        covariance,
        residual_variance: variance,
        warnings,
        grid_size,
        reports,
    }
}

/// First-order covariance: the sandwich `A^-1 (sum_m sigma_m^2 J^T g_m g_m^T J) A^-1`,
/// `A = J^T J`, `g_m` the change of the residuals per unit of measurement `m`, with a noise
/// model; else `sigma^2 A^-1` with `sigma^2` estimated from the residuals.
fn uncertainty(
    problem: &FusedProblem<'_>,
    best: &Placement,
    variance: f64,
    warnings: &mut Vec<LocalizationWarning>,
) -> Option<[[f64; 2]; 2]> {
    if !best.s0.is_finite() {
        return None;
    }
    let rows = problem.jacobian_rows(best.s0, best.s0_bar);
    let (mut p, mut q, mut r) = (0.0, 0.0, 0.0);
    for row in &rows {
        p += row[0] * row[0];
        q += row[0] * row[1];
        r += row[1] * row[1];
    }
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
    let mut mid = [[0.0; 2]; 2];
    for (v, variance) in problem.measurement_terms([best.s0, best.s0_bar], &rows) {
        for a in 0..2 {
            for b in 0..2 {
                mid[a][b] += variance * v[a] * v[b];
            }
        }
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
