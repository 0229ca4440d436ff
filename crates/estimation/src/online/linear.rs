//! Equation (12) kept up to date in constant time per sample: the equations of the stream
//! built one sample at a time, and for each tracked minimum the sums that give the
//! Gauss-Newton step, the cost and the covariance there.
//!
//! The cost `sum r_i^2` near a placement `x_a` is, to second order in `dx = x - x_a`,
//! `R + 2 g^T dx + dx^T H dx` with `R = sum r_i^2`, `g = sum J_i r_i` and `H = sum J_i J_i^T`
//! at `x_a`: sums over the equations, so one more sample adds one term to each. With a noise
//! model the generalized cost `r^T S^-1 r`, `S = D + U U^T` (see the localization's noise
//! module), needs the same sums weighted by `1 / D_i` and three more with the rows `U_i`, and
//! the Woodbury identity gives its step and its information matrix from `2 x 2` blocks.
//!
//! The sums hold at the placement where they were taken. The minimum moves a little with every
//! sample, so a second set is taken at a newer placement a fixed number of equations per
//! update, beside the first, and replaces it once it covers every equation: each update costs
//! the same whatever the length of the stream, and the sums in use lag the answer by a few
//! updates' drift, whose effect on the step is of second order in that drift.

// The 2 x 2 algebra of the model reads as the formulas do, with indices.
#![allow(clippy::needless_range_loop)]

use rollgrasp_geometry::{Curve, Hand, Shape, periodic_distance, shortest_step, wrap};

use crate::localization::problem::measured_side;
use crate::localization::{
    COST_FLOOR_PER_EQUATION, INDISTINGUISHABLE_VARIANCES, Localization, NoiseModel, Sample,
    capacitance, inverse_2x2, invert_information, minus_woodbury,
};

/// Equations per update that the newer set of sums takes in.
pub(super) const EQUATIONS_PER_UPDATE: usize = 128;
/// Up to this many equations, every update solves the whole problem by Levenberg-Marquardt
/// from the previous answer, as a batch localization would, and takes the sums there.
pub(super) const FULL_REBUILD: usize = 96;
/// Levenberg-Marquardt iterations of [`Track::converge`] at most.
const DAMPED_ITERATIONS: usize = 60;
/// A linearized step longer than this fraction of the perimeter leaves the region where the
/// quadratic model holds: the localizer searches globally instead.
const LARGEST_STEP: f64 = 0.02;

/// The equations (11) of a stream of samples, built one sample at a time exactly as
/// [`LocalizationProblem`](crate::LocalizationProblem) builds them from the whole stream.
#[derive(Debug, Clone, Default)]
pub(super) struct Stream {
    du: Vec<f64>,
    du_bar: Vec<f64>,
    d: Vec<f64>,
    /// Finger curvatures at the unwrapped readings of samples `1..`.
    k_finger: Vec<f64>,
    k_finger_bar: Vec<f64>,
    first: Option<First>,
    /// The last raw readings and their unwrapped values.
    last_raw: (f64, f64),
    last: (f64, f64),
    rolled: bool,
}

#[derive(Debug, Clone, Copy)]
struct First {
    /// The sample itself: its readings are the unwrapped ones' origin.
    sample: Sample,
    k_finger: f64,
    k_finger_bar: f64,
}

impl Stream {
    /// Adds a sample (already checked: finite values, increasing time).
    pub(super) fn push(&mut self, hand: &Hand, s: &Sample) {
        let Some(first) = self.first else {
            self.first = Some(First {
                sample: *s,
                k_finger: hand.finger.curvature(s.u),
                k_finger_bar: hand.finger_bar.curvature(s.u_bar),
            });
            self.last_raw = (s.u, s.u_bar);
            self.last = (s.u, s.u_bar);
            return;
        };
        let u = self.last.0 + shortest_step(self.last_raw.0, s.u, hand.finger.perimeter());
        let u_bar =
            self.last.1 + shortest_step(self.last_raw.1, s.u_bar, hand.finger_bar.perimeter());
        self.last_raw = (s.u, s.u_bar);
        self.last = (u, u_bar);
        let origin = (first.sample.u, first.sample.u_bar);
        self.du.push(u - origin.0);
        self.du_bar.push(u_bar - origin.1);
        self.d
            .push(measured_side(hand, &first.sample, origin, s, (u, u_bar)));
        self.k_finger.push(hand.finger.curvature(u));
        self.k_finger_bar.push(hand.finger_bar.curvature(u_bar));
        self.rolled |= u != origin.0 || u_bar != origin.1;
    }

    /// Removes the last sample (one that the localizer then rejects).
    pub(super) fn pop(&mut self, hand: &Hand, samples: &[Sample]) {
        // Rebuilt from the samples kept: rejections are rare and end a failed update.
        *self = Stream::default();
        for s in samples {
            self.push(hand, s);
        }
    }

    /// Number of equations (samples minus one).
    pub(super) fn len(&self) -> usize {
        self.d.len()
    }

    /// Whether either finger has rolled since the first sample.
    pub(super) fn rolled(&self) -> bool {
        self.rolled
    }
}

/// The sums at one placement, over the first [`count`](Self::count) equations.
#[derive(Debug, Clone, Copy)]
pub(super) struct Sums {
    /// Where the residuals and the Jacobian are taken.
    at: [f64; 2],
    /// Where the residual covariance is taken (a batch localization takes it at the
    /// least-squares minimum, and moves to the generalized one from there).
    noise_at: [f64; 2],
    angle_curvature: [(f64, f64); 2],
    count: usize,
    rr: f64,
    g: [f64; 2],
    h: [[f64; 2]; 2],
    /// Weighted by `1 / D_i`: `r^2`, `J r`, `J J^T`, `U r`, `U J^T`, `U U^T`; and the sum
    /// of the residual variances.
    rrw: f64,
    gw: [f64; 2],
    hw: [[f64; 2]; 2],
    ur: [f64; 2],
    uj: [[f64; 2]; 2],
    uu: [[f64; 2]; 2],
    variance: f64,
    /// Some own variance was not positive: the generalized model does not exist.
    degenerate: bool,
}

impl Sums {
    fn new(object: &Shape, (at, noise_at): ([f64; 2], [f64; 2])) -> Self {
        Self {
            at,
            noise_at,
            angle_curvature: [object.angle_curvature(at[0]), object.angle_curvature(at[1])],
            count: 0,
            rr: 0.0,
            g: [0.0; 2],
            h: [[0.0; 2]; 2],
            rrw: 0.0,
            gw: [0.0; 2],
            hw: [[0.0; 2]; 2],
            ur: [0.0; 2],
            uj: [[0.0; 2]; 2],
            uu: [[0.0; 2]; 2],
            variance: 0.0,
            degenerate: false,
        }
    }

    /// Takes in equation `i` of `stream`.
    fn add(&mut self, object: &Shape, stream: &Stream, i: usize, noise: &NoiseModel) {
        let [(angle_a, curvature_a), (angle_b, curvature_b)] = self.angle_curvature;
        let (angle, curvature) = object.angle_curvature(self.at[0] - stream.du[i]);
        let (angle_bar, curvature_bar) = object.angle_curvature(self.at[1] - stream.du_bar[i]);
        let r = (angle - angle_a) - (angle_bar - angle_b) - stream.d[i];
        let j = [curvature - curvature_a, curvature_b - curvature_bar];
        self.count += 1;
        self.rr += r * r;
        for p in 0..2 {
            self.g[p] += j[p] * r;
            for q in 0..2 {
                self.h[p][q] += j[p] * j[q];
            }
        }
        if noise.is_zero() {
            return;
        }
        let first = stream
            .first
            .map_or((0.0, 0.0), |f| (f.k_finger, f.k_finger_bar));
        let (curvature, curvature_bar) = if self.noise_at == self.at {
            (curvature, curvature_bar)
        } else {
            (
                object.curvature(self.noise_at[0] - stream.du[i]),
                object.curvature(self.noise_at[1] - stream.du_bar[i]),
            )
        };
        let su2 = noise.u * noise.u;
        let own_a = curvature + stream.k_finger[i];
        let own_b = curvature_bar + stream.k_finger_bar[i];
        let own = su2 * (own_a * own_a + own_b * own_b) + 2.0 * noise.theta * noise.theta;
        let u = [
            noise.u * (curvature + first.0),
            noise.u * (curvature_bar + first.1),
        ];
        self.variance += own + u[0] * u[0] + u[1] * u[1];
        if !(own > 0.0 && own.is_finite()) {
            self.degenerate = true;
            return;
        }
        let w = 1.0 / own;
        self.rrw += w * r * r;
        for p in 0..2 {
            self.gw[p] += w * j[p] * r;
            self.ur[p] += w * u[p] * r;
            for q in 0..2 {
                self.hw[p][q] += w * j[p] * j[q];
                self.uj[p][q] += w * u[p] * j[q];
                self.uu[p][q] += w * u[p] * u[q];
            }
        }
    }

    /// The minimum of the model, or `None` when the model has none (a singular information
    /// matrix, a non-finite step).
    /// The model of the objective: its value, half its gradient and half its Hessian at the
    /// sums' placement. With `generalized` (and a noise model) `r^T S^-1 r` by the Woodbury
    /// identity, else `sum r_i^2`.
    fn model(&self, generalized: bool) -> Option<(f64, [f64; 2], [[f64; 2]; 2])> {
        if !generalized {
            return Some((self.rr, self.g, self.h));
        }
        if self.degenerate {
            return None;
        }
        let m_inv = inverse_2x2(capacitance(self.uu))?;
        // The vectors as the first columns of 2 x 2 blocks.
        let column = |v: [f64; 2]| [[v[0], 0.0], [v[1], 0.0]];
        let ur = column(self.ur);
        let value = minus_woodbury([[self.rrw, 0.0], [0.0, 0.0]], &ur, &m_inv, &ur)[0][0];
        let gradient = minus_woodbury(column(self.gw), &self.uj, &m_inv, &ur);
        let info = minus_woodbury(self.hw, &self.uj, &m_inv, &self.uj);
        Some((value, [gradient[0][0], gradient[1][0]], info))
    }

    /// The Levenberg-Marquardt step with damping `lambda` (Marquardt's scaling) on the model
    /// of [`model`](Self::model).
    fn damped_step(&self, generalized: bool, lambda: f64) -> Option<(f64, [f64; 2])> {
        let (value, gradient, mut info) = self.model(generalized)?;
        info[0][0] *= 1.0 + lambda;
        info[1][1] *= 1.0 + lambda;
        let inv = inverse_2x2(info)?;
        let step = [
            -(inv[0][0] * gradient[0] + inv[0][1] * gradient[1]),
            -(inv[1][0] * gradient[0] + inv[1][1] * gradient[1]),
        ];
        (step[0].is_finite() && step[1].is_finite()).then_some((value, step))
    }

    fn solve(&self, noise: &NoiseModel, l: f64) -> Option<Answer> {
        let n = self.count;
        let (_, gradient, info) = self.model(!noise.is_zero())?;
        let newton = |info: [[f64; 2]; 2], gradient: [f64; 2]| -> Option<[f64; 2]> {
            let inv = inverse_2x2(info)?;
            let step = [
                -(inv[0][0] * gradient[0] + inv[0][1] * gradient[1]),
                -(inv[1][0] * gradient[0] + inv[1][1] * gradient[1]),
            ];
            (step[0].is_finite() && step[1].is_finite()).then_some(step)
        };
        let ols = newton(self.h, self.g)?;
        let step = newton(info, gradient)?;
        let mut cost = self.rr;
        for p in 0..2 {
            cost += 2.0 * self.g[p] * step[p];
            for q in 0..2 {
                cost += step[p] * self.h[p][q] * step[q];
            }
        }
        let cost = cost.max(0.0);
        let residual_variance = if !noise.is_zero() {
            self.variance / n.max(1) as f64
        } else if n > 2 {
            cost / (n - 2) as f64
        } else {
            0.0
        };
        let covariance = invert_information(info).ok().map(|c| {
            let scale = if noise.is_zero() {
                residual_variance
            } else {
                1.0
            };
            c.map(|row| row.map(|v| v * scale))
        });
        Some(Answer {
            s0: wrap(self.at[0] + step[0], l),
            s0_bar: wrap(self.at[1] + step[1], l),
            ols: (wrap(self.at[0] + ols[0], l), wrap(self.at[1] + ols[1], l)),
            step: step[0].abs().max(step[1].abs()),
            cost,
            std: covariance.map(|c| (c[0][0].sqrt(), c[1][1].sqrt())),
            tolerance: n as f64 * COST_FLOOR_PER_EQUATION
                + INDISTINGUISHABLE_VARIANCES * residual_variance,
        })
    }
}

/// The minimum of a track's model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Answer {
    pub s0: f64,
    pub s0_bar: f64,
    /// The least-squares minimum of `sum r_i^2`: with a noise model the answer is the
    /// generalized least-squares minimum with the residual covariance taken here, as a batch
    /// localization weighs it.
    pub ols: (f64, f64),
    /// The length of the step from the sums' placement to the answer, the larger coordinate.
    pub step: f64,
    /// `sum r_i^2` at the answer, by the model.
    pub cost: f64,
    pub std: Option<(f64, f64)>,
    /// The cost margin within which another answer fits as well (as the batch localization's).
    pub tolerance: f64,
}

impl Answer {
    /// The answer of a batch localization `found` over `equations` equations, reached from
    /// `previous`.
    pub(super) fn of(found: &Localization, equations: usize, previous: &Answer) -> Self {
        let l = found.perimeter;
        Self {
            s0: found.s0,
            s0_bar: found.s0_bar,
            ols: (found.s0, found.s0_bar),
            step: periodic_distance(found.s0, previous.s0, l).max(periodic_distance(
                found.s0_bar,
                previous.s0_bar,
                l,
            )),
            cost: found.cost,
            std: found.std,
            tolerance: equations as f64 * COST_FLOOR_PER_EQUATION
                + INDISTINGUISHABLE_VARIANCES * found.residual_variance,
        }
    }
}

/// One minimum of equation (12) followed through the stream.
#[derive(Debug, Clone)]
pub(super) struct Track {
    active: Sums,
    building: Sums,
    answer: Answer,
}

impl Answer {
    /// Where the next sums are taken: the residuals at the answer, the covariance at the
    /// least-squares minimum.
    fn points(&self) -> ([f64; 2], [f64; 2]) {
        ([self.s0, self.s0_bar], [self.ols.0, self.ols.1])
    }
}

impl Track {
    /// A track of the minimum at `at` over every equation of `stream` (time linear in them:
    /// only after a global search, which costs more).
    pub(super) fn new(
        object: &Shape,
        stream: &Stream,
        at: (f64, f64),
        noise: &NoiseModel,
    ) -> Option<Self> {
        let l = object.perimeter();
        let at = [at.0, at.1];
        let mut active = full(object, stream, (at, at), noise);
        let mut answer = active.solve(noise, l)?;
        if !noise.is_zero() {
            // The covariance belongs at the least-squares minimum.
            active = full(object, stream, (at, [answer.ols.0, answer.ols.1]), noise);
            answer = active.solve(noise, l)?;
        }
        Some(Self {
            active,
            building: Sums::new(object, answer.points()),
            answer,
        })
    }

    /// A track whose answer, `answer`, comes from a solve over every equation of `stream`:
    /// the sums are taken there (time linear in the equations, at most [`FULL_REBUILD`]).
    pub(super) fn solved(
        object: &Shape,
        stream: &Stream,
        mut answer: Answer,
        noise: &NoiseModel,
    ) -> Self {
        let at = [answer.s0, answer.s0_bar];
        let mut active = full(object, stream, (at, at), noise);
        if !noise.is_zero()
            && let Some(model) = active.solve(noise, object.perimeter())
        {
            answer.ols = model.ols;
            active = full(object, stream, answer.points(), noise);
        }
        Self {
            active,
            building: Sums::new(object, answer.points()),
            answer,
        }
    }

    /// The minimum over every equation of `stream` from the current answer, as a batch
    /// localization finds it: Levenberg-Marquardt on `sum r_i^2`, then, with a noise model,
    /// on the generalized cost with the residual covariance at that least-squares minimum.
    /// Each iteration takes the sums afresh (time linear in the equations). `None` when the
    /// iteration does not settle.
    pub(super) fn converge(
        &mut self,
        object: &Shape,
        stream: &Stream,
        noise: &NoiseModel,
    ) -> Option<Answer> {
        let l = object.perimeter();
        let start = [self.answer.s0, self.answer.s0_bar];
        let ols = damped(object, stream, noise, (start, start), false)?;
        let sums = if noise.is_zero() {
            ols
        } else {
            damped(object, stream, noise, (ols.at, ols.at), true)?
        };
        let mut answer = sums.solve(noise, l)?;
        answer.ols = (wrap(ols.at[0], l), wrap(ols.at[1], l));
        self.active = sums;
        self.building = Sums::new(object, answer.points());
        self.answer = answer;
        Some(answer)
    }

    /// The current answer.
    pub(super) fn answer(&self) -> Answer {
        self.answer
    }

    /// Takes in the newest equation of `stream`; `None` when the model breaks down (the
    /// localizer then searches globally).
    pub(super) fn update(
        &mut self,
        object: &Shape,
        stream: &Stream,
        noise: &NoiseModel,
    ) -> Option<Answer> {
        let l = object.perimeter();
        let n = stream.len();
        self.active.add(object, stream, n - 1, noise);
        let end = (self.building.count + EQUATIONS_PER_UPDATE).min(n);
        for i in self.building.count..end {
            self.building.add(object, stream, i, noise);
        }
        if self.building.count == n {
            let fresh = Sums::new(object, self.answer.points());
            self.active = std::mem::replace(&mut self.building, fresh);
        }
        self.answer = self.active.solve(noise, l)?;
        (self.answer.step <= LARGEST_STEP * l).then_some(self.answer)
    }
}

/// Levenberg-Marquardt on the objective of [`Sums::model`] from `points`, the covariance held
/// where `points` puts it; the sums at the minimum, or `None` when it does not settle.
fn damped(
    object: &Shape,
    stream: &Stream,
    noise: &NoiseModel,
    (mut at, noise_at): ([f64; 2], [f64; 2]),
    generalized: bool,
) -> Option<Sums> {
    let l = object.perimeter();
    let mut sums = full(object, stream, (at, noise_at), noise);
    let mut lambda = 1e-4;
    for _ in 0..DAMPED_ITERATIONS {
        let (value, step) = sums.damped_step(generalized, lambda)?;
        if step[0].abs().max(step[1].abs()) <= 1e-12 * l {
            return Some(sums);
        }
        let trial_at = [at[0] + step[0], at[1] + step[1]];
        let trial = full(object, stream, (trial_at, noise_at), noise);
        let (trial_value, _, _) = trial.model(generalized)?;
        if trial_value <= value {
            let settled = value - trial_value <= 1e-14 * value;
            at = trial_at;
            sums = trial;
            lambda = (lambda / 4.0).max(1e-12);
            if settled {
                return Some(sums);
            }
        } else {
            lambda *= 8.0;
            if lambda > 1e12 {
                return None;
            }
        }
    }
    None
}

/// The sums at `at` (residuals, covariance) over every equation of `stream`.
fn full(object: &Shape, stream: &Stream, at: ([f64; 2], [f64; 2]), noise: &NoiseModel) -> Sums {
    let mut sums = Sums::new(object, at);
    for i in 0..stream.len() {
        sums.add(object, stream, i, noise);
    }
    sums
}
