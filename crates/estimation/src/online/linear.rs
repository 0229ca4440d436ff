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

use crate::lm::{Report, Termination};
use crate::localization::problem::{Equations, LocalizationProblem, measured_side};
use crate::localization::{
    COST_FLOOR_PER_EQUATION, INDISTINGUISHABLE_VARIANCES, Localization, NoiseModel, Sample,
    capacitance, inverse_2x2, invert_information, minus_woodbury,
};

/// Equations per update that the newer set of sums of the best minimum takes in.
pub(super) const EQUATIONS_PER_UPDATE: usize = 128;
/// The same for the other minima, which count only through their costs: a quarter, so that
/// following three of them beside the best costs less than following the best.
pub(super) const EQUATIONS_PER_UPDATE_OTHERS: usize = EQUATIONS_PER_UPDATE / 4;
/// Up to this many equations, every update solves the whole problem for the best minimum by
/// Levenberg-Marquardt from its previous answer, as a batch localization would, and takes the
/// sums there.
pub(super) const FULL_REBUILD: usize = 64;
/// [`generalized_minimum`] stops at this many of the 1-sigma: far below anything the data
/// resolve, and one Newton step below where the online localizer stops.
const BATCH_SETTLED_SIGMAS: f64 = 1e-6;
/// The damping a solve starts with.
const INITIAL_DAMPING: f64 = 1e-4;
/// Levenberg-Marquardt iterations of [`Track::converge`] at most.
const DAMPED_ITERATIONS: usize = 60;
/// Equations' worth of passes that a solve after the model of the sums has broken down may
/// take in one update (at least four passes: two for each of the two solves); a solve that has
/// not settled then goes on at the next update.
const CONVERGE_EQUATIONS: usize = 4 * EQUATIONS_PER_UPDATE;

/// The passes over `equations` equations that [`CONVERGE_EQUATIONS`] allows.
pub(super) fn pass_budget(equations: usize) -> usize {
    (CONVERGE_EQUATIONS / equations.max(1)).max(4)
}

/// [`damped`] stops once the step to the minimum is below this many of the answer's
/// 1-sigma: its answer is then the batch localization's to a small fraction of the 1-sigma
/// (a thousandth where the last step converges at all).
const SETTLED_SIGMAS: f64 = 1e-3;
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
    /// Finger curvatures at the unwrapped readings of every sample, the first included (as
    /// [`Equations`] holds them).
    k_finger: Vec<f64>,
    k_finger_bar: Vec<f64>,
    /// The first sample: its readings are the unwrapped ones' origin.
    first: Option<Sample>,
    /// The last raw readings and their unwrapped values.
    last_raw: (f64, f64),
    last: (f64, f64),
    rolled: bool,
}

impl Stream {
    /// Adds a sample (already checked: finite values, increasing time).
    pub(super) fn push(&mut self, hand: &Hand, s: &Sample) {
        let Some(first) = self.first else {
            self.first = Some(*s);
            self.k_finger.push(hand.finger.curvature(s.u));
            self.k_finger_bar.push(hand.finger_bar.curvature(s.u_bar));
            self.last_raw = (s.u, s.u_bar);
            self.last = (s.u, s.u_bar);
            return;
        };
        let u = self.last.0 + shortest_step(self.last_raw.0, s.u, hand.finger.perimeter());
        let u_bar =
            self.last.1 + shortest_step(self.last_raw.1, s.u_bar, hand.finger_bar.perimeter());
        self.last_raw = (s.u, s.u_bar);
        self.last = (u, u_bar);
        let origin = (first.u, first.u_bar);
        self.du.push(u - origin.0);
        self.du_bar.push(u_bar - origin.1);
        self.d
            .push(measured_side(hand, &first, origin, s, (u, u_bar)));
        self.k_finger.push(hand.finger.curvature(u));
        self.k_finger_bar.push(hand.finger_bar.curvature(u_bar));
        self.rolled |= u != origin.0 || u_bar != origin.1;
    }

    /// The equations as the sums read them, laid out as a batch problem's
    /// ([`LocalizationProblem::equations`]).
    pub(super) fn equations(&self) -> Equations<'_> {
        Equations {
            du: &self.du,
            du_bar: &self.du_bar,
            d: &self.d,
            k_finger: &self.k_finger,
            k_finger_bar: &self.k_finger_bar,
        }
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
    /// The second-order terms of the Hessian, taken only by [`Sums::with_second_order`]
    /// (`None` otherwise): `dk/ds` at the placement, and with `q_i` the diagonal of the
    /// second derivatives of residual `i`, `sum r_i q_i`, `sum r_i q_i / D_i` and
    /// `sum U_i q_i^T / D_i`.
    second: Option<SecondOrder>,
}

/// See [`Sums::second`].
#[derive(Debug, Clone, Copy, Default)]
struct SecondOrder {
    slope: [f64; 2],
    rq: [f64; 2],
    rqw: [f64; 2],
    uq: [[f64; 2]; 2],
}

impl Sums {
    fn new<C: Curve>(object: &C, (at, noise_at): ([f64; 2], [f64; 2])) -> Self {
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
            second: None,
        }
    }

    /// Empty sums at `at` that also take the second-order terms of the Hessian, for the
    /// Newton steps of [`damped`].
    fn with_second_order<C: Curve>(object: &C, (at, noise_at): ([f64; 2], [f64; 2])) -> Self {
        let (_, _, slope_a) = object.angle_curvature_slope(at[0]);
        let (_, _, slope_b) = object.angle_curvature_slope(at[1]);
        Self {
            second: Some(SecondOrder {
                slope: [slope_a, slope_b],
                ..SecondOrder::default()
            }),
            ..Self::new(object, (at, noise_at))
        }
    }

    /// Takes in equation `i` of `stream`; `held`, when given, holds the object's curvatures
    /// at the covariance's placement for every equation (they do not change while an
    /// iteration moves the residuals' placement).
    #[inline(always)]
    fn add<C: Curve>(
        &mut self,
        object: &C,
        equations: &Equations<'_>,
        i: usize,
        noise: &NoiseModel,
        held: Option<&[(f64, f64)]>,
    ) {
        let [(angle_a, curvature_a), (angle_b, curvature_b)] = self.angle_curvature;
        let (du, du_bar) = (equations.du[i], equations.du_bar[i]);
        let (position, position_bar) = (self.at[0] - du, self.at[1] - du_bar);
        // `q`: the diagonal of residual i's second derivatives (its cross term is 0).
        let ((angle, curvature), (angle_bar, curvature_bar), q) = match &self.second {
            None => (
                object.angle_curvature(position),
                object.angle_curvature(position_bar),
                [0.0; 2],
            ),
            Some(second) => {
                let (angle, curvature, slope) = object.angle_curvature_slope(position);
                let (angle_bar, curvature_bar, slope_bar) =
                    object.angle_curvature_slope(position_bar);
                (
                    (angle, curvature),
                    (angle_bar, curvature_bar),
                    [slope - second.slope[0], second.slope[1] - slope_bar],
                )
            }
        };
        let r = (angle - angle_a) - (angle_bar - angle_b) - equations.d[i];
        let j = [curvature - curvature_a, curvature_b - curvature_bar];
        if let Some(second) = &mut self.second {
            for p in 0..2 {
                second.rq[p] += r * q[p];
            }
        }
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
        // Equation i is of sample i + 1; the shared readings are sample 0's.
        let first = (equations.k_finger[0], equations.k_finger_bar[0]);
        let (curvature, curvature_bar) = if let Some(held) = held {
            held[i]
        } else if self.noise_at == self.at {
            (curvature, curvature_bar)
        } else {
            (
                object.curvature(self.noise_at[0] - du),
                object.curvature(self.noise_at[1] - du_bar),
            )
        };
        let su2 = noise.u * noise.u;
        let own_a = curvature + equations.k_finger[i + 1];
        let own_b = curvature_bar + equations.k_finger_bar[i + 1];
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
        if let Some(second) = &mut self.second {
            for p in 0..2 {
                second.rqw[p] += w * r * q[p];
                for m in 0..2 {
                    second.uq[m][p] += w * u[m] * q[p];
                }
            }
        }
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

    /// [`model`](Self::model) with half the full Hessian where the second-order terms were
    /// taken and it is positive definite (Newton's model, whose steps converge
    /// quadratically where Gauss-Newton's converge only linearly: with noisy data the
    /// residuals are not small); Gauss-Newton's otherwise.
    fn newton_model(&self, generalized: bool) -> Option<(f64, [f64; 2], [[f64; 2]; 2])> {
        let (value, gradient, info) = self.model(generalized)?;
        let Some(full) = self.full_hessian(generalized, info) else {
            return Some((value, gradient, info));
        };
        let det = full[0][0] * full[1][1] - full[0][1] * full[1][0];
        let positive = full[0][0] > 0.0 && full[1][1] > 0.0 && det > 0.0 && det.is_finite();
        Some((value, gradient, if positive { full } else { info }))
    }

    /// Half the objective's Hessian: Gauss-Newton's `info` plus the second-order terms, or
    /// `None` where they were not taken.
    fn full_hessian(&self, generalized: bool, info: [[f64; 2]; 2]) -> Option<[[f64; 2]; 2]> {
        let second = self.second.as_ref()?;
        let extra = if generalized {
            // sum_i (S^-1 r)_i q_i, with S^-1 r = D^-1 r - D^-1 U M^-1 U^T D^-1 r.
            let m_inv = inverse_2x2(capacitance(self.uu))?;
            let c = [
                m_inv[0][0] * self.ur[0] + m_inv[0][1] * self.ur[1],
                m_inv[1][0] * self.ur[0] + m_inv[1][1] * self.ur[1],
            ];
            [0, 1].map(|p| second.rqw[p] - c[0] * second.uq[0][p] - c[1] * second.uq[1][p])
        } else {
            second.rq
        };
        let mut full = info;
        full[0][0] += extra[0];
        full[1][1] += extra[1];
        Some(full)
    }

    /// Whether the undamped step to the minimum of the model is shorter than `sigmas`
    /// (usually [`SETTLED_SIGMAS`]) of the answer's 1-sigma (in the metric of its covariance): the
    /// minimum is then known far more precisely than the data determine it, and another
    /// iteration would not change the answer that a batch localization gives by any amount
    /// that matters. With exact data (no noise model, residuals at rounding) this never
    /// holds before the step's own floor does.
    fn within_sigma(&self, generalized: bool, noise: &NoiseModel, sigmas: f64) -> bool {
        let Some((_, step)) = self.damped_step(generalized, 0.0) else {
            return false;
        };
        let Some((_, _, info)) = self.model(generalized) else {
            return false;
        };
        let mut distance = 0.0;
        for p in 0..2 {
            for q in 0..2 {
                distance += step[p] * info[p][q] * step[q];
            }
        }
        // The covariance is `info^-1` for the generalized cost, `sigma^2 h^-1` for `sum r^2`.
        let variance = if generalized {
            1.0
        } else if !noise.is_zero() {
            self.variance / self.count.max(1) as f64
        } else if self.count > 2 {
            self.rr / (self.count - 2) as f64
        } else {
            return false;
        };
        distance.is_finite() && distance <= sigmas * sigmas * variance
    }

    /// The Levenberg-Marquardt step with damping `lambda` (Marquardt's scaling) on the model
    /// of [`newton_model`](Self::newton_model).
    fn damped_step(&self, generalized: bool, lambda: f64) -> Option<(f64, [f64; 2])> {
        let (value, gradient, mut info) = self.newton_model(generalized)?;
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
    /// The answer is the minimum (to [`SETTLED_SIGMAS`], or by the model of one set of
    /// sums); `false` after a [`converge`](Track::converge) that spent its budget first.
    settled: bool,
    /// The damping each of the two solves of an unsettled [`converge`](Track::converge)
    /// reached, for the next one to go on with (an undamped step that was refused would
    /// otherwise be tried again at every update).
    damping: [f64; 2],
    /// The sums were taken over every equation at a global search's answer and no sample
    /// has come since: one sample on, their model holds, and no solve is needed.
    fresh: bool,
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
        let mut active = full(object, &stream.equations(), (at, at), noise);
        let mut answer = active.solve(noise, l)?;
        if !noise.is_zero() {
            // The covariance belongs at the least-squares minimum.
            active = full(
                object,
                &stream.equations(),
                (at, [answer.ols.0, answer.ols.1]),
                noise,
            );
            answer = active.solve(noise, l)?;
        }
        Some(Self {
            active,
            building: Sums::new(object, answer.points()),
            answer,
            settled: true,
            damping: [INITIAL_DAMPING; 2],
            fresh: true,
        })
    }

    /// A track whose answer, `answer`, comes from a solve over every equation of `stream`:
    /// the sums are taken there (time linear in the equations: only where following has
    /// failed, after a batch solve that costs more).
    pub(super) fn solved(
        object: &Shape,
        stream: &Stream,
        mut answer: Answer,
        noise: &NoiseModel,
    ) -> Self {
        let at = [answer.s0, answer.s0_bar];
        let mut active = full(object, &stream.equations(), (at, at), noise);
        if !noise.is_zero()
            && let Some(model) = active.solve(noise, object.perimeter())
        {
            answer.ols = model.ols;
            active = full(object, &stream.equations(), answer.points(), noise);
        }
        Self {
            active,
            building: Sums::new(object, answer.points()),
            answer,
            settled: true,
            damping: [INITIAL_DAMPING; 2],
            fresh: false,
        }
    }

    /// The minimum over every equation of `stream` from the current answer, as a batch
    /// localization finds it: Levenberg-Marquardt on `sum r_i^2`, then, with a noise model,
    /// on the generalized cost with the residual covariance at that least-squares minimum.
    /// Each iteration takes the sums afresh (time linear in the equations). `None` when the
    /// iteration does not settle.
    ///
    /// With a `budget` (passes over the equations), an iteration that has not settled when
    /// the budget is spent keeps the best placement reached, and the track is not
    /// [`settled`](Track::settled): the next update goes on from there. Half the budget
    /// goes to each solve.
    pub(super) fn converge(
        &mut self,
        object: &Shape,
        stream: &Stream,
        noise: &NoiseModel,
        budget: Option<usize>,
    ) -> Option<Answer> {
        let passes = budget.map_or(DAMPED_ITERATIONS + 1, |b| (b / 2).max(2));
        let l = object.perimeter();
        // Each minimum from where it was one sample ago: one more sample moves it by a small
        // part of its uncertainty.
        let start = [self.answer.ols.0, self.answer.ols.1];
        // With a noise model the least-squares minimum only places the covariance, which
        // varies slowly with it: a tenth of the precision is enough there.
        let settled = if noise.is_zero() {
            SETTLED_SIGMAS
        } else {
            10.0 * SETTLED_SIGMAS
        };
        let [mut ols_damping, mut damping] = if self.settled {
            [INITIAL_DAMPING; 2]
        } else {
            self.damping
        };
        let (ols, ols_settled) = damped(
            object,
            &stream.equations(),
            noise,
            (start, start),
            false,
            (settled, passes),
            &mut ols_damping,
        )?;
        let (sums, settled) = if noise.is_zero() {
            (ols, ols_settled)
        } else {
            let start = [self.answer.s0, self.answer.s0_bar];
            let (sums, settled) = damped(
                object,
                &stream.equations(),
                noise,
                (start, ols.at),
                true,
                (SETTLED_SIGMAS, passes),
                &mut damping,
            )?;
            (sums, settled && ols_settled)
        };
        let mut answer = sums.solve(noise, l)?;
        answer.ols = (wrap(ols.at[0], l), wrap(ols.at[1], l));
        if !settled {
            // The iteration's own placement, not the Gauss-Newton step from it (which
            // overshoots where the residuals are large): the next solve goes on from here.
            answer.s0 = wrap(sums.at[0], l);
            answer.s0_bar = wrap(sums.at[1], l);
        }
        // Later equations add to these sums through the Gauss-Newton model alone.
        let mut sums = sums;
        sums.second = None;
        self.active = sums;
        self.building = Sums::new(object, answer.points());
        self.answer = answer;
        self.settled = settled;
        self.damping = [ols_damping, damping];
        self.fresh = false;
        Some(answer)
    }

    /// Whether the sums are a global search's, with no sample since (see [`Track::fresh`]).
    pub(super) fn fresh(&self) -> bool {
        self.fresh
    }

    /// Whether the answer is the minimum (see [`Track::converge`]).
    pub(super) fn settled(&self) -> bool {
        self.settled
    }

    /// The current answer.
    pub(super) fn answer(&self) -> Answer {
        self.answer
    }

    /// Takes in the newest equation of `stream`, and up to `per_update` equations into the
    /// newer set of sums; `None` when the model breaks down (the localizer then searches
    /// globally).
    pub(super) fn update(
        &mut self,
        object: &Shape,
        stream: &Stream,
        noise: &NoiseModel,
        per_update: usize,
    ) -> Option<Answer> {
        let l = object.perimeter();
        let n = stream.len();
        let equations = stream.equations();
        self.fresh = false;
        self.active.add(object, &equations, n - 1, noise, None);
        let end = (self.building.count + per_update.max(1)).min(n);
        for i in self.building.count..end {
            self.building.add(object, &equations, i, noise, None);
        }
        if self.building.count == n {
            let fresh = Sums::new(object, self.answer.points());
            self.active = std::mem::replace(&mut self.building, fresh);
        }
        // A step beyond the model's reach leaves the last answer in place: the solve that
        // follows starts from it, not from the model's extrapolation.
        let answer = self.active.solve(noise, l)?;
        (answer.step <= LARGEST_STEP * l).then(|| {
            self.answer = answer;
            self.settled = true;
            answer
        })
    }
}

/// Levenberg-Marquardt (with Newton's model where it is positive definite) on the objective
/// of [`Sums::model`] from `points`, the covariance held where `points` puts it, until the
/// step is below `sigmas` of the 1-sigma or at the rounding floor; the sums at the minimum
/// (for `sum r^2`, without the noise model's sums) and `true`, or after `passes` passes over
/// the equations the sums at the best placement reached and `false`; `None` when it fails.
fn damped(
    object: &Shape,
    equations: &Equations<'_>,
    noise: &NoiseModel,
    (at, noise_at): ([f64; 2], [f64; 2]),
    generalized: bool,
    (sigmas, passes): (f64, usize),
    damping: &mut f64,
) -> Option<(Sums, bool)> {
    damped_counted(
        object,
        equations,
        noise,
        (at, noise_at),
        generalized,
        (sigmas, passes),
        damping,
    )
    .map(|(sums, settled, _)| (sums, settled))
}

/// What a run of [`damped_counted`] did, for a solver's report.
#[derive(Debug, Clone, Copy)]
struct Counts {
    /// Accepted steps.
    accepted: usize,
    /// Passes over the equations (each evaluates the residuals and their derivatives).
    passes: usize,
    /// The objective at the start and at the end.
    initial: f64,
    last: f64,
}

/// [`damped`], also counting what it did.
fn damped_counted(
    object: &Shape,
    equations: &Equations<'_>,
    noise: &NoiseModel,
    (mut at, noise_at): ([f64; 2], [f64; 2]),
    generalized: bool,
    (sigmas, passes): (f64, usize),
    damping: &mut f64,
) -> Option<(Sums, bool, Counts)> {
    let l = object.perimeter();
    // `sum r^2` needs no covariance: its sums are taken without the noise model's.
    let exact = NoiseModel::default();
    let noise = if generalized { noise } else { &exact };
    let held: Option<Vec<(f64, f64)>> = (generalized && !noise.is_zero()).then(|| {
        (0..equations.d.len())
            .map(|i| {
                (
                    object.curvature(noise_at[0] - equations.du[i]),
                    object.curvature(noise_at[1] - equations.du_bar[i]),
                )
            })
            .collect()
    });
    let held = held.as_deref();
    let mut sums = full_second_order(object, equations, (at, noise_at), noise, held);
    let mut lambda = *damping;
    let mut counts = Counts {
        accepted: 0,
        passes: 1,
        initial: sums.model(generalized)?.0,
        last: 0.0,
    };
    for pass in 1..=DAMPED_ITERATIONS {
        let (value, step) = sums.damped_step(generalized, lambda)?;
        counts.last = value;
        if step[0].abs().max(step[1].abs()) <= 1e-12 * l
            || sums.within_sigma(generalized, noise, sigmas)
        {
            return Some((sums, true, counts));
        }
        if pass >= passes {
            *damping = lambda;
            return Some((sums, false, counts));
        }
        let trial_at = [at[0] + step[0], at[1] + step[1]];
        let trial = full_second_order(object, equations, (trial_at, noise_at), noise, held);
        counts.passes += 1;
        // A placement without a model (a non-finite residual) counts as a refused step.
        let trial_value = trial.model(generalized).map_or(f64::INFINITY, |m| m.0);
        if trial_value <= value {
            let settled = value - trial_value <= 1e-14 * value;
            at = trial_at;
            sums = trial;
            lambda = (lambda / 4.0).max(1e-12);
            counts.accepted += 1;
            counts.last = trial_value;
            if settled {
                return Some((sums, true, counts));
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

/// The generalized least-squares minimum of a batch `problem` near `start`, the residual
/// covariance held at `start` (as the batch's four-unknown form weighs it), by
/// the Levenberg-Marquardt iteration on Newton's model that the online localizer uses, and
/// its report; `None` where that iteration fails (a singular model), for the caller to fall
/// back on the general solver. Gauss-Newton's steps on the four-parameter form of the same
/// cost converge linearly where the residuals are not small, and often spend the whole
/// budget of evaluations.
pub(crate) fn generalized_minimum(
    problem: &LocalizationProblem<'_>,
    start: [f64; 2],
    noise: &NoiseModel,
) -> Option<([f64; 2], Report)> {
    let equations = problem.equations();
    let object = problem.object();
    let (sums, settled, counts) = damped_counted(
        object,
        &equations,
        noise,
        (start, start),
        true,
        (BATCH_SETTLED_SIGMAS, DAMPED_ITERATIONS + 1),
        &mut INITIAL_DAMPING.clone(),
    )?;
    // The last step from the sums' placement: none where its model is singular (the
    // iteration stopped on a step below its floor).
    let step = sums
        .damped_step(true, 0.0)
        .map_or([0.0; 2], |(_, step)| step);
    let report = Report {
        iterations: counts.accepted,
        residual_evaluations: counts.passes,
        jacobian_evaluations: counts.passes,
        initial_cost: counts.initial,
        final_cost: counts.last,
        termination: if settled {
            Termination::StepConverged
        } else {
            Termination::MaxEvaluations
        },
    };
    Some(([sums.at[0] + step[0], sums.at[1] + step[1]], report))
}

/// [`full`] with the second-order terms of the Hessian.
fn full_second_order(
    object: &Shape,
    equations: &Equations<'_>,
    at: ([f64; 2], [f64; 2]),
    noise: &NoiseModel,
    held: Option<&[(f64, f64)]>,
) -> Sums {
    // One dispatch on the shape per pass, so that the curve's evaluation is inlined into
    // the loop.
    match object {
        Shape::Disk(c) => all_equations(Sums::with_second_order(c, at), c, equations, noise, held),
        Shape::Ellipse(c) => {
            all_equations(Sums::with_second_order(c, at), c, equations, noise, held)
        }
        Shape::ClosedSpline(c) => {
            all_equations(Sums::with_second_order(c, at), c, equations, noise, held)
        }
    }
}

/// The sums at `at` (residuals, covariance) over every equation of `stream`.
fn full(
    object: &Shape,
    equations: &Equations<'_>,
    at: ([f64; 2], [f64; 2]),
    noise: &NoiseModel,
) -> Sums {
    match object {
        Shape::Disk(c) => all_equations(Sums::new(c, at), c, equations, noise, None),
        Shape::Ellipse(c) => all_equations(Sums::new(c, at), c, equations, noise, None),
        Shape::ClosedSpline(c) => all_equations(Sums::new(c, at), c, equations, noise, None),
    }
}

/// `sums` with every equation of `stream` taken in (`held`: see [`Sums::add`]).
fn all_equations<C: Curve>(
    mut sums: Sums,
    object: &C,
    equations: &Equations<'_>,
    noise: &NoiseModel,
    held: Option<&[(f64, f64)]>,
) -> Sums {
    for i in 0..equations.d.len() {
        sums.add(object, equations, i, noise, held);
    }
    sums
}

#[cfg(test)]
mod tests {
    use super::*;
    use rollgrasp_geometry::{FIGURE6_POINTS, ShapeSpec};

    /// A stream of arbitrary (noisy-looking) samples on the Figure 6 spline with disk
    /// fingers: the costs below are those of whatever data arrive.
    fn stream(hand: &Hand) -> Stream {
        let mut stream = Stream::default();
        for i in 0..40 {
            let t = f64::from(i) * 0.05;
            let wobble = 0.01 * (7.0 * t).sin();
            stream.push(
                hand,
                &Sample {
                    t,
                    u: 0.3 * t + wobble,
                    u_bar: 0.1 - 0.25 * t,
                    theta: 0.8 * t + 0.5 * wobble,
                    theta_bar: 1.4 * t - wobble,
                    offset: None,
                },
            );
        }
        stream
    }

    /// The objective at `at`, the covariance held at `noise_at`.
    fn value(
        hand: &Hand,
        stream: &Stream,
        at: [f64; 2],
        noise_at: [f64; 2],
        noise: &NoiseModel,
    ) -> f64 {
        let generalized = !noise.is_zero();
        full(&hand.object, &stream.equations(), (at, noise_at), noise)
            .model(generalized)
            .expect("a model")
            .0
    }

    fn figure6_hand() -> Hand {
        Hand {
            object: ShapeSpec::ClosedSpline {
                points: FIGURE6_POINTS.to_vec(),
            }
            .build()
            .expect("spline"),
            finger: ShapeSpec::Disk { radius: 0.4 }.build().expect("disk"),
            finger_bar: ShapeSpec::Disk { radius: 0.4 }.build().expect("disk"),
        }
    }

    /// Figure 6's motion sampled 20 times a second for its 3 s, with a deterministic
    /// pseudo-noise of about `sigma` on every reading and rotation.
    fn figure6_stream(hand: &Hand, sigma: f64) -> Stream {
        let mut stream = Stream::default();
        for sample in figure6_samples(hand, sigma) {
            stream.push(hand, &sample);
        }
        stream
    }

    /// The samples of [`figure6_stream`].
    fn figure6_samples(hand: &Hand, sigma: f64) -> Vec<Sample> {
        use rollgrasp_kinematics::{Initial, Motion, Profile, Rolling, RollingOptions};
        let initial = Initial {
            s: 2.44,
            s_bar: 6.41,
            u: 0.0,
            u_bar: 0.0,
            theta_object: 0.0,
        };
        let motion = Motion::Prescribed {
            omega: Profile::Constant(std::f64::consts::FRAC_PI_4),
            omega_bar: Profile::Constant(1.5 * std::f64::consts::PI),
            omega_object: Profile::Constant(-0.4),
        };
        let rolling = Rolling::new(hand.clone(), initial, motion, RollingOptions::default())
            .expect("Figure 6 rolls");
        let times: Vec<f64> = (0..=60).map(|k| f64::from(k) / 20.0).collect();
        let states = rolling.exact(&times).expect("Figure 6 rolls");
        let wobble = |k: usize, j: f64| sigma * (1.7 * k as f64 + 2.3 * j).sin() * 1.4;
        states
            .iter()
            .enumerate()
            .map(|(k, state)| {
                let turn = if k == 0 { 0.0 } else { 1.0 };
                Sample {
                    t: state.t,
                    u: state.u + wobble(k, 0.0),
                    u_bar: state.u_bar + wobble(k, 1.0),
                    theta: state.theta - states[0].theta + turn * wobble(k, 2.0),
                    theta_bar: state.theta_bar - states[0].theta_bar + turn * wobble(k, 3.0),
                    offset: None,
                }
            })
            .collect()
    }

    /// The batch's generalized least-squares solve: a stationary point of `r^T S^-1 r` (the
    /// covariance held at the start) in a few passes, where Gauss-Newton on the four-unknown
    /// form takes hundreds; and a batch problem's equations are those its samples push onto a
    /// stream.
    #[test]
    fn the_batch_generalized_solve_reaches_a_stationary_point_in_few_passes() {
        let hand = figure6_hand();
        let noise = NoiseModel::new(2e-3, 2e-3);
        let samples = figure6_samples(&hand, noise.u);
        let problem = LocalizationProblem::new(&hand, &samples).expect("a problem");
        let pushed = figure6_stream(&hand, noise.u);
        let (built, streamed) = (problem.equations(), pushed.equations());
        assert_eq!(
            (built.du, built.du_bar, built.d),
            (streamed.du, streamed.du_bar, streamed.d)
        );
        assert_eq!(
            (built.k_finger, built.k_finger_bar),
            (streamed.k_finger, streamed.k_finger_bar)
        );
        let start = [2.45, 6.40];
        let (x, report) = generalized_minimum(&problem, start, &noise).expect("a minimum");
        assert!(report.termination.is_converged(), "{report:?}");
        assert!(report.residual_evaluations <= 12, "{report:?}");
        // Its gradient vanishes: a central difference of the cost on either side.
        let f = |a: f64, b: f64| {
            full(&hand.object, &built, ([a, b], start), &noise)
                .model(true)
                .expect("a model")
                .0
        };
        let (_, _, info) = full(&hand.object, &built, (x, start), &noise)
            .model(true)
            .expect("a model");
        let h = 1e-5;
        let gradient = [
            (f(x[0] + h, x[1]) - f(x[0] - h, x[1])) / (2.0 * h),
            (f(x[0], x[1] + h) - f(x[0], x[1] - h)) / (2.0 * h),
        ];
        // To first order a step of one 1-sigma changes the cost by under 1e-4 (one of 0.05
        // sigma from the minimum would change it by about 0.1).
        let sigma = [1.0 / info[0][0].sqrt(), 1.0 / info[1][1].sqrt()];
        for p in 0..2 {
            assert!(
                gradient[p].abs() * sigma[p] <= 1e-4,
                "gradient {gradient:?} at {x:?}, 1-sigma {sigma:?}"
            );
        }
    }

    /// A track made at a search's answer is fresh until the next sample: one sample on, the
    /// model of its sums gives the answer that a solve over every equation gives, to a small
    /// part of the 1-sigma, so the update after a search needs no solve.
    #[test]
    fn a_fresh_track_follows_one_sample_by_its_model() {
        let hand = figure6_hand();
        let noise = NoiseModel::new(2e-3, 2e-3);
        let samples = figure6_samples(&hand, noise.u);
        let mut stream = Stream::default();
        for sample in &samples[..40] {
            stream.push(&hand, sample);
        }
        // The minimum over the first 40 samples, as a search leaves it.
        let mut solved = Track::new(&hand.object, &stream, (2.45, 6.40), &noise).expect("track");
        let found = solved
            .converge(&hand.object, &stream, &noise, None)
            .expect("a minimum");
        let mut fresh =
            Track::new(&hand.object, &stream, (found.s0, found.s0_bar), &noise).expect("track");
        assert!(fresh.fresh());
        stream.push(&hand, &samples[40]);
        let followed = fresh
            .update(&hand.object, &stream, &noise, EQUATIONS_PER_UPDATE)
            .expect("the model holds");
        assert!(!fresh.fresh());
        let exact = solved
            .converge(&hand.object, &stream, &noise, None)
            .expect("a minimum");
        let (sa, sb) = exact.std.expect("a 1-sigma");
        let l = hand.object.perimeter();
        assert!(
            periodic_distance(followed.s0, exact.s0, l) <= 0.02 * sa
                && periodic_distance(followed.s0_bar, exact.s0_bar, l) <= 0.02 * sb,
            "{followed:?} against {exact:?}"
        );
    }

    /// A solve with a budget that runs out keeps its best placement and says it has not
    /// settled; solving again from there, update after update, reaches the minimum that a
    /// solve without a budget reaches, to a small part of the 1-sigma.
    #[test]
    fn a_budgeted_solve_goes_on_where_it_stopped() {
        let hand = figure6_hand();
        let noise = NoiseModel::new(2e-3, 2e-3);
        let stream = figure6_stream(&hand, noise.u);
        let mut whole = Track::new(&hand.object, &stream, (2.5, 6.3), &noise).expect("a track");
        let reached = whole
            .converge(&hand.object, &stream, &noise, None)
            .expect("a minimum");
        assert!(whole.settled());
        // From beside that minimum, well inside its basin.
        let start = (reached.s0 + 0.05, reached.s0_bar - 0.1);
        let mut budgeted = Track::new(&hand.object, &stream, start, &noise).expect("a track");
        budgeted
            .converge(&hand.object, &stream, &noise, Some(4))
            .expect("a placement");
        assert!(!budgeted.settled(), "four passes from 0.2 away settled");
        let mut updates = 1;
        while !budgeted.settled() {
            budgeted
                .converge(&hand.object, &stream, &noise, Some(4))
                .expect("a placement");
            updates += 1;
            assert!(updates < 20, "not settled after {updates} budgets");
        }
        let answer = budgeted.answer();
        let (sa, sb) = reached.std.expect("a 1-sigma");
        let l = hand.object.perimeter();
        assert!(
            periodic_distance(answer.s0, reached.s0, l) <= 1e-2 * sa
                && periodic_distance(answer.s0_bar, reached.s0_bar, l) <= 1e-2 * sb,
            "{answer:?} against {reached:?}"
        );
    }

    /// Newton's model is the objective's own second-order expansion: its half Hessian is
    /// half the finite-difference Hessian of the objective, with and without a noise model
    /// (where Gauss-Newton's lacks the residuals' second derivatives, by far more than the
    /// difference's error here).
    #[test]
    fn the_newton_model_has_the_objectives_hessian() {
        let hand = figure6_hand();
        let stream = stream(&hand);
        let noise_at = [2.5, 6.3];
        let mut cases = [0; 2];
        for noise in [NoiseModel::default(), NoiseModel::new(2e-3, 2e-3)] {
            let generalized = !noise.is_zero();
            // A minimum of the objective, where the Hessian is positive definite, beside it,
            // and far from it.
            let start = [2.44, 6.41];
            let minimum = damped(
                &hand.object,
                &stream.equations(),
                &noise,
                (start, noise_at),
                generalized,
                (SETTLED_SIGMAS, DAMPED_ITERATIONS),
                &mut INITIAL_DAMPING.clone(),
            )
            .expect("a minimum")
            .0
            .at;
            let beside = [minimum[0] + 0.01, minimum[1] - 0.005];
            for at in [minimum, beside, start, [1.0, 4.0], [5.2, 0.7]] {
                let sums = full_second_order(
                    &hand.object,
                    &stream.equations(),
                    (at, noise_at),
                    &noise,
                    None,
                );
                let (_, gradient, gauss_newton) = sums.model(generalized).expect("a model");
                let newton = sums
                    .full_hessian(generalized, gauss_newton)
                    .expect("second-order terms");
                let det = newton[0][0] * newton[1][1] - newton[0][1] * newton[1][0];
                let positive = newton[0][0] > 0.0 && det > 0.0;
                let (_, _, used) = sums.newton_model(generalized).expect("a model");
                assert_eq!(used, if positive { newton } else { gauss_newton });
                cases[usize::from(positive)] += 1;
                let h = 1e-4;
                let f = |da: f64, db: f64| {
                    value(&hand, &stream, [at[0] + da, at[1] + db], noise_at, &noise)
                };
                // Half the Hessian, and half the gradient, by central differences.
                let half = [
                    [
                        (f(h, 0.0) - 2.0 * f(0.0, 0.0) + f(-h, 0.0)) / (2.0 * h * h),
                        (f(h, h) - f(h, -h) - f(-h, h) + f(-h, -h)) / (8.0 * h * h),
                    ],
                    [
                        (f(h, h) - f(h, -h) - f(-h, h) + f(-h, -h)) / (8.0 * h * h),
                        (f(0.0, h) - 2.0 * f(0.0, 0.0) + f(0.0, -h)) / (2.0 * h * h),
                    ],
                ];
                let slope = [
                    (f(h, 0.0) - f(-h, 0.0)) / (4.0 * h),
                    (f(0.0, h) - f(0.0, -h)) / (4.0 * h),
                ];
                let scale = half[0][0].abs().max(half[1][1].abs());
                let mut gauss_newton_error: f64 = 0.0;
                for p in 0..2 {
                    assert!(
                        (gradient[p] - slope[p]).abs() <= 1e-5 * (scale + slope[p].abs()),
                        "noise {noise:?} at {at:?}: gradient {gradient:?} against {slope:?}"
                    );
                    for q in 0..2 {
                        assert!(
                            (newton[p][q] - half[p][q]).abs() <= 1e-4 * scale,
                            "noise {noise:?} at {at:?}: {newton:?} against {half:?}"
                        );
                        gauss_newton_error =
                            gauss_newton_error.max((gauss_newton[p][q] - half[p][q]).abs());
                    }
                }
                // The residuals are not small: Gauss-Newton's differs visibly.
                assert!(
                    gauss_newton_error > 1e-3 * scale,
                    "noise {noise:?} at {at:?}"
                );
            }
        }
        // Both a positive definite Hessian (Newton's model) and an indefinite one
        // (Gauss-Newton's) were met.
        assert!(cases[0] > 0 && cases[1] > 0, "{cases:?}");
    }
}
