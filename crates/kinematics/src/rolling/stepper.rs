//! The march: from a state to each requested time, step by step, with the rotations held to
//! what the collision checks allow (conservative advancement).
//!
//! Between two collision checks a finger can move, relative to the object, by at most its
//! rotation relative to the object times its diameter (it rolls about its contact). Each
//! check's clearance is a budget of such motion; a step spends from it, and a check whose
//! budget runs low is made again, which sets a new budget. On the exact path, under `Gripper`
//! a step is also bounded by how far a contact may travel (its Newton solve continues from the
//! last state), and with `Sine` profiles, whose rates change, by how far a contact could swing
//! out and back between the step's ends, unseen by the solve that joins them.

use super::Rolling;
use super::checks::Clearances;
use super::drive::Drive;
use super::evaluated::{EvaluatedState, Reference};
use super::state::State;
use crate::error::KinematicsError;
use crate::per_finger::PerFinger;
use rollgrasp_geometry::Finger;

/// Which path a march follows.
#[derive(Debug, Clone, Copy)]
pub(super) enum Path {
    /// Equation (10), solved at each step's end.
    Exact,
    /// Equations (4) to (8), integrated by Dop853.
    Ode(OdeTolerances),
}

/// The ODE path's error control.
#[derive(Debug, Clone, Copy)]
pub(super) struct OdeTolerances {
    pub rtol: f64,
    pub atol: f64,
}

/// Why a step could not be taken.
pub(super) enum StepFailure {
    /// The step is too long to be trusted (a solve left its range); a shorter one may do.
    TooFar,
    /// The motion fails somewhere on the step.
    Error(KinematicsError),
}

impl From<KinematicsError> for StepFailure {
    fn from(e: KinematicsError) -> Self {
        StepFailure::Error(e)
    }
}

/// The motion (in the object frame) one collision check allows before the next.
#[derive(Debug, Clone, Copy)]
pub(super) struct Allowance {
    pub allowed: f64,
    pub used: f64,
}

impl Allowance {
    fn new(allowed: f64) -> Allowance {
        Allowance { allowed, used: 0.0 }
    }

    #[inline]
    fn remaining(&self) -> f64 {
        self.allowed - self.used
    }
}

/// How far the fingers may move before the next collision checks: each finger against the
/// object, and the two fingers against each other.
#[derive(Debug, Clone, Copy)]
pub(super) struct Budget {
    pub object: PerFinger<Allowance>,
    pub gap: Allowance,
}

/// How much of each budget one step spends.
#[derive(Debug, Clone, Copy)]
pub(super) struct Travel {
    pub object: PerFinger<f64>,
    pub gap: f64,
}

impl Budget {
    /// Whether `travel` spends more than some budget has left.
    fn overdrawn_by(&self, travel: &Travel) -> bool {
        Finger::BOTH
            .iter()
            .any(|&f| self.object[f].used + travel.object[f] > self.object[f].allowed)
            || self.gap.used + travel.gap > self.gap.allowed
    }
}

/// The angular velocities at one state, and the contact rates they give.
#[derive(Debug, Clone, Copy)]
pub(super) struct Velocities {
    /// `omega`, `omega_bar`.
    pub finger: PerFinger<f64>,
    /// `omega_object`, prescribed or (under `Gripper`) from the model.
    pub object: f64,
    /// `du/dt`, `du_bar/dt` (equations 4 to 8).
    pub contact: PerFinger<f64>,
}

/// The smallest motion budget between collision checks, as a fraction of the collision
/// tolerance: small, so that a violation cannot slip in unchecked before the step that reports
/// it (the report's time is then exact), yet positive, so that a march near contact advances.
pub(super) const BUDGET_FLOOR: f64 = 1e-9;
/// The most step attempts one march may make; a legitimate motion takes a few hundred per
/// second of rolling.
const MAX_STEP_ATTEMPTS: usize = 250_000;
/// The attempts added to a march's budget for every time it must stop at (a sample, or a
/// breakpoint of a `Steps` profile): each one ends a step, so a motion that only stops at a
/// million samples needs a million steps whatever its rates, and the budget grows in
/// proportion to the input rather than capping the sample count below the documented one.
const ATTEMPTS_PER_STOP: usize = 8;

/// What the steps of one march share: the simulator, the drive, the reference state of
/// equation (10), the path, and the segment being stepped through.
pub(super) struct Stepper<'a> {
    pub rolling: &'a Rolling,
    pub drive: Drive<'a>,
    pub reference: Reference,
    pub path: Path,
    /// A time strictly inside the current segment between breakpoints (see [`Drive::rates`]).
    pub mid: f64,
    /// How far a point of each finger can be from its contact.
    reach: PerFinger<f64>,
    /// A bound on how fast the rates change (rad/s^2).
    rate_change_bound: f64,
    /// Step attempts so far. Bounds the work of one march: absurd rates (say 1e12 rad/s)
    /// would otherwise shrink the steps to rounding level and march for hours.
    attempts: usize,
    /// The budget of attempts: [`MAX_STEP_ATTEMPTS`] plus [`ATTEMPTS_PER_STOP`] for every
    /// stop met so far.
    max_attempts: usize,
}

impl Rolling {
    /// Marches from `from` through `times` along `path`; `clearances` are `from`'s, when
    /// already known (otherwise `from` is checked first).
    pub(super) fn march(
        &self,
        drive: Drive,
        from: &State,
        times: &[f64],
        path: Path,
        clearances: Option<Clearances>,
    ) -> Result<Vec<State>, KinematicsError> {
        let stepper = Stepper {
            rolling: self,
            reference: self.reference(from),
            rate_change_bound: drive.rate_change_bound(),
            drive,
            path,
            mid: from.t,
            reach: PerFinger::from_fn(|f| self.collider.reach(f)),
            attempts: 0,
            max_attempts: MAX_STEP_ATTEMPTS,
        };
        stepper.march(from, times, clearances)
    }

    /// The error for a march that cannot advance. Contact loss is caught before the contacts
    /// speed up without bound, so under `Gripper` the cause is the approach of a singular
    /// configuration, where `omega_object ~ 1 / (1 + A + B)` diverges.
    pub(super) fn stall_error(
        &self,
        cur: &EvaluatedState,
        t: f64,
        what: &'static str,
    ) -> KinematicsError {
        if self.is_gripper() {
            KinematicsError::Singular {
                t,
                denominator: cur.denominator().unwrap_or(f64::NAN),
            }
        } else {
            KinematicsError::NoConvergence { what, t }
        }
    }

    /// The budgets that clearances `c` allow.
    fn budget(&self, c: &Clearances) -> Budget {
        Budget {
            object: PerFinger::from_fn(|f| Allowance::new(self.object_allowance(c.object[f]))),
            gap: Allowance::new(self.gap_allowance(c.gap)),
        }
    }

    /// The motion a finger's clearance from the object allows.
    pub(super) fn object_allowance(&self, clearance: f64) -> f64 {
        (0.9 * (clearance + self.penetration_tolerance))
            .max(BUDGET_FLOOR * self.penetration_tolerance)
    }

    /// The motion the fingers' gap allows.
    pub(super) fn gap_allowance(&self, gap: f64) -> f64 {
        (0.9 * (gap - self.options.min_finger_gap)).max(BUDGET_FLOOR * self.penetration_tolerance)
    }
}

impl Stepper<'_> {
    fn march(
        mut self,
        from: &State,
        times: &[f64],
        clearances: Option<Clearances>,
    ) -> Result<Vec<State>, KinematicsError> {
        let rolling = self.rolling;
        let mut cur = rolling.evaluate(&self.reference, *from);
        if rolling.is_gripper() && cur.gripper.is_none() {
            return Err(KinematicsError::Singular {
                t: from.t,
                denominator: f64::NAN,
            });
        }
        let clearances = match clearances {
            Some(c) => c,
            None => rolling
                .check_state(&cur)
                .map_err(|e| rolling.locate(e, &cur.state))?,
        };
        let mut budget = rolling.budget(&clearances);
        let mut out = Vec::with_capacity(times.len());
        for &target in times {
            let mut ends = self.drive.breakpoints(cur.state.t, target);
            ends.push(target);
            for end in ends {
                self.max_attempts = self.max_attempts.saturating_add(ATTEMPTS_PER_STOP);
                self.mid = 0.5 * (cur.state.t + end);
                while cur.state.t != end {
                    cur = self
                        .step(&cur, end, &mut budget)
                        .map_err(|e| self.locate(&cur, e))?;
                }
            }
            out.push(cur.state);
        }
        Ok(out)
    }

    /// `error`, found on a step from `cur`, with the contacts at its time: the state there when
    /// the step reaches it, else the state just before it (the failure often stops the solve
    /// at its own time), else `cur`'s (the last state that passed every check).
    fn locate(&self, cur: &EvaluatedState, error: KinematicsError) -> KinematicsError {
        let mut at = cur.state;
        if let Some(t) = error.time().filter(|t| *t != cur.state.t) {
            let span = t - cur.state.t;
            for back in [0.0, 1e-12, 1e-9, 1e-6, 1e-3] {
                if let Ok(there) = self.propagate(cur, t - back * span)
                    && there.state.s.is_finite()
                    && there.state.s_bar.is_finite()
                {
                    at = there.state;
                    break;
                }
            }
        }
        self.rolling.locate(error, &at)
    }

    /// One accepted step from `cur` towards `end` (in the current segment): as long as the
    /// budgets allow, halved while it spends too much or its solve fails, and checked.
    fn step(
        &mut self,
        cur: &EvaluatedState,
        end: f64,
        budget: &mut Budget,
    ) -> Result<EvaluatedState, KinematicsError> {
        let span = end - cur.state.t;
        let direction = span.signum();
        let mut dt = self.step_length(cur, span, budget);
        let dt_min = 1e-13 * (1.0 + cur.state.t.abs());
        if !(dt > dt_min) {
            dt = dt_min;
        }
        loop {
            self.attempts += 1;
            if self.attempts > self.max_attempts {
                return Err(KinematicsError::TooManySteps {
                    t: cur.state.t,
                    steps: self.max_attempts,
                });
            }
            let t_next = if dt >= span.abs() * (1.0 - 1e-12) {
                end
            } else {
                cur.state.t + direction * dt
            };
            let shrinkable = dt > 2.0 * dt_min;
            let next = match self.propagate(cur, t_next) {
                Ok(next) => next,
                Err(StepFailure::TooFar) if shrinkable => {
                    dt *= 0.5;
                    continue;
                }
                Err(StepFailure::TooFar) => {
                    return Err(self
                        .rolling
                        .stall_error(cur, t_next, "contact continuation"));
                }
                Err(StepFailure::Error(err)) => return Err(self.refine(cur, t_next, err)),
            };
            let travel = self.travel(cur, &next);
            let contact_too_far = matches!(self.path, Path::Exact)
                && self.rolling.is_gripper()
                && Finger::BOTH.iter().any(|&f| {
                    (next.state.on_finger(f) - cur.state.on_finger(f)).abs()
                        > 2.0 * self.rolling.scan_length
                });
            if (budget.overdrawn_by(&travel) || contact_too_far) && shrinkable {
                dt *= 0.5;
                continue;
            }
            if let Err(err) = self.check_step(cur, &next, budget, travel) {
                return Err(self.refine(cur, t_next, err));
            }
            return Ok(next);
        }
    }

    /// The longest step from `cur` over `span` that the budgets allow, and on the exact path
    /// the contact travel and (with `Sine` rates) the change of the rates.
    fn step_length(&self, cur: &EvaluatedState, span: f64, budget: &Budget) -> f64 {
        let rolling = self.rolling;
        let velocities = self.velocities(cur);
        let relative_rate =
            PerFinger::from_fn(|f| (velocities.finger[f] - velocities.object).abs());
        let mut dt = span.abs();
        for f in Finger::BOTH {
            dt = dt.min(budget.object[f].remaining() / (relative_rate[f] * self.reach[f]));
        }
        dt = dt.min(
            budget.gap.remaining()
                / (relative_rate.first * self.reach.first
                    + relative_rate.second * self.reach.second),
        );
        if matches!(self.path, Path::Exact) {
            if rolling.is_gripper() {
                for f in Finger::BOTH {
                    dt = dt.min(rolling.scan_length / velocities.contact[f].abs());
                }
            }
            if self.rate_change_bound > 0.0 {
                let smallest = cur
                    .contacts
                    .first
                    .relative_curvature()
                    .min(cur.contacts.second.relative_curvature());
                dt = dt.min((2.0 * rolling.scan_length * smallest / self.rate_change_bound).sqrt());
            }
        }
        dt
    }

    /// What the step from `cur` to `next` spends of the budgets: each finger turns about its
    /// contact, relative to the object, by its rotation less the object's.
    fn travel(&self, cur: &EvaluatedState, next: &EvaluatedState) -> Travel {
        let object_turn = next.state.theta_object - cur.state.theta_object;
        let object = PerFinger::from_fn(|f| {
            let relative_turn =
                ((next.state.rotation(f) - cur.state.rotation(f)) - object_turn).abs();
            relative_turn * self.reach[f]
        });
        Travel {
            object,
            gap: object.first + object.second,
        }
    }

    /// The angular velocities and contact rates at `at`.
    pub(super) fn velocities(&self, at: &EvaluatedState) -> Velocities {
        let rates = self.drive.rates(at.state.t, self.mid);
        let object = if self.rolling.is_gripper() {
            at.gripper
                .map(|g| (g.a * rates.finger.first + g.b * rates.finger.second) / g.denominator())
                .unwrap_or(0.0)
        } else {
            rates.object
        };
        Velocities {
            finger: rates.finger,
            object,
            contact: PerFinger::from_fn(|f| {
                (object - rates.finger[f]) / at.contacts[f].relative_curvature()
            }),
        }
    }

    /// The state at `t` from `cur` (in the same segment between breakpoints).
    pub(super) fn propagate(
        &self,
        cur: &EvaluatedState,
        t: f64,
    ) -> Result<EvaluatedState, StepFailure> {
        match self.path {
            Path::Exact if self.rolling.is_gripper() => self.step_gripper(cur, t),
            Path::Exact => self.step_prescribed(cur, t),
            Path::Ode(tolerances) => self.step_ode(cur, t, tolerances),
        }
    }
}
