//! The ODE path: equations (4) to (8) integrated by `ode_solvers`' Dop853 (order 8, error
//! controlled) over each step, with the vector `y = (u, u_bar, theta_object, t)`.
//!
//! A spline's curvature has a corner at each knot, where a Runge-Kutta step is only
//! second-order accurate and its error estimate can miss the corner (see `knots`). So an
//! integration stops after the first step that carries a contact across a knot, the crossing
//! is located by Newton's method in time on short integrations, and the integration restarts
//! there: no step straddles a corner, as no step straddles a `Steps` breakpoint.
//!
//! Time is a state component with rate 1 (the system is autonomous) because ode_solvers
//! 0.6.2's DOP853 tableau has `c12 = 0` where Hairer's has `c12 = 1`: stage 12 of a
//! time-dependent system is evaluated at the wrong time, an O(h) error that its step control
//! answers with tiny steps (659 steps instead of 1 over 0.01 s with a `Sine` rate, and a 1e-9
//! error at rtol 1e-12). An autonomous system only sees the `a` coefficients.

use super::Rolling;
use super::evaluated::{EvaluatedState, Reference};
use super::state::State;
use super::stepper::{OdeTolerances, StepFailure, Stepper};
use crate::error::KinematicsError;
use crate::knots::{KNOT_SLACK, first_crossing};
use crate::per_finger::PerFinger;
use nalgebra::Vector4;
use ode_solvers::{Dop853, OutputType, System};
use rollgrasp_geometry::{Curve, Finger};
use std::cell::Cell;

/// The most knot crossings one ODE step may locate: a legitimate step crosses a few.
const MAX_KNOT_CROSSINGS: usize = 10_000;

/// A time and the ODE vector there.
#[derive(Debug, Clone, Copy)]
struct OdePoint {
    t: f64,
    y: Vector4<f64>,
}

/// One of the four contact positions the ODE vector gives.
#[derive(Debug, Clone, Copy)]
enum Position {
    /// The contact's position on the finger (`u` or `u_bar`), a component of the vector.
    OnFinger(Finger),
    /// The finger's contact on the object (`s` or `s_bar`), rolled from the reference.
    OnObject(Finger),
}

impl Position {
    /// All four, in the order a tie between crossings is settled.
    const ALL: [Position; 4] = [
        Position::OnFinger(Finger::First),
        Position::OnFinger(Finger::Second),
        Position::OnObject(Finger::First),
        Position::OnObject(Finger::Second),
    ];

    /// The position at the ODE vector `y`.
    fn at(self, reference: &Reference, y: &Vector4<f64>) -> f64 {
        match self {
            Position::OnFinger(f) => finger_component(y, f),
            Position::OnObject(f) => reference.state.rolled_on_object(f, finger_component(y, f)),
        }
    }

    /// The position's rate given the contact rates `du/dt` (`ds/dt = -du/dt`).
    fn rate(self, contact_rate: &PerFinger<f64>) -> f64 {
        match self {
            Position::OnFinger(f) => contact_rate[f],
            Position::OnObject(f) => -contact_rate[f],
        }
    }
}

/// `finger`'s contact position in the ODE vector.
#[inline]
fn finger_component(y: &Vector4<f64>, finger: Finger) -> f64 {
    match finger {
        Finger::First => y[0],
        Finger::Second => y[1],
    }
}

/// Both contact positions in the ODE vector.
#[inline]
fn finger_components(y: &Vector4<f64>) -> PerFinger<f64> {
    PerFinger::from_fn(|f| finger_component(y, f))
}

/// A Dop853 step that carried a contact position across the knot at `knot` (unwrapped).
#[derive(Debug, Clone, Copy)]
struct KnotCrossing {
    position: Position,
    knot: f64,
    /// The knot slack of that curve (length).
    slack: f64,
    /// The step's start, before the knot.
    before: OdePoint,
    /// The step's end, past it.
    after: OdePoint,
}

/// One integration from a point to an end time.
#[derive(Debug, Clone, Copy)]
struct Leg {
    from: OdePoint,
    to: f64,
    /// The gripper's `1 + A + B` at `from` (`None` under `Prescribed`).
    denominator: Option<f64>,
    /// Stop after the first step across a knot.
    stop_at_knots: bool,
}

/// How one integration ended.
enum LegEnd {
    /// The end time was reached with this ODE vector.
    Reached(Vector4<f64>),
    /// Stopped after a step across a knot.
    Knot(KnotCrossing),
}

/// The right-hand side's rates at one ODE vector.
struct OdeRates {
    /// `du/dt`, `du_bar/dt`.
    contact: PerFinger<f64>,
    /// `omega_object`.
    object: f64,
}

impl Rolling {
    /// The knots a contact position can cross and their period.
    fn knots_of(&self, position: Position) -> (&[f64], f64) {
        match position {
            Position::OnFinger(f) => (
                &self.knots.fingers[f],
                self.hand.finger_shape(f).perimeter(),
            ),
            Position::OnObject(_) => (&self.knots.object, self.hand.object.perimeter()),
        }
    }
}

impl Stepper<'_> {
    /// The ODE path from `cur` to `t`: Dop853 runs that stop after the first step carrying a
    /// contact across a knot of a spline (a curvature corner, see `knots`), locate the crossing
    /// and restart there, so that no step straddles a corner (as no step straddles a `Steps`
    /// breakpoint).
    pub(super) fn step_ode(
        &self,
        cur: &EvaluatedState,
        t: f64,
        tolerances: OdeTolerances,
    ) -> Result<EvaluatedState, StepFailure> {
        let stop_at_knots = self.rolling.knots.any();
        let mut leg = Leg {
            from: OdePoint {
                t: cur.state.t,
                y: Vector4::new(
                    cur.state.u,
                    cur.state.u_bar,
                    cur.state.theta_object,
                    cur.state.t,
                ),
            },
            to: t,
            denominator: cur.denominator(),
            stop_at_knots,
        };
        let mut crossings = 0usize;
        loop {
            match self.integrate(cur, &leg, tolerances)? {
                LegEnd::Reached(y_end) => {
                    let state = self.ode_state(t, &y_end);
                    return Ok(self.rolling.evaluate(&self.reference, state));
                }
                LegEnd::Knot(crossing) => {
                    crossings += 1;
                    if crossings > MAX_KNOT_CROSSINGS {
                        return Err(StepFailure::Error(KinematicsError::NoConvergence {
                            what: "knot crossing location",
                            t: crossing.after.t,
                        }));
                    }
                    let mut restart = self.locate_knot(cur, &crossing, tolerances)?;
                    restart.y[3] = restart.t;
                    leg.from = restart;
                    leg.denominator = self.ode_denominator(&restart.y);
                }
            }
        }
    }

    /// Finds the time a contact reaches the knot of `crossing` (to within half the knot slack
    /// of its position) by Newton's method in time, each iterate integrated from the latest
    /// point known to lie before the knot and kept inside the bracket the crossing step gives.
    fn locate_knot(
        &self,
        cur: &EvaluatedState,
        crossing: &KnotCrossing,
        tolerances: OdeTolerances,
    ) -> Result<OdePoint, StepFailure> {
        let position = |y: &Vector4<f64>| crossing.position.at(&self.reference, y);
        let side_before = (position(&crossing.before.y) - crossing.knot).signum();
        let mut before = crossing.before;
        let mut after = crossing.after;
        let (p_before, p_after) = (position(&before.y), position(&after.y));
        let mut tau =
            before.t + (after.t - before.t) * (crossing.knot - p_before) / (p_after - p_before);
        for _ in 0..60 {
            let (lo, hi) = (before.t.min(after.t), before.t.max(after.t));
            if !(tau > lo && tau < hi) {
                tau = 0.5 * (before.t + after.t);
                if !(tau > lo && tau < hi) {
                    // The bracket is down to rounding: restart just past the knot.
                    break;
                }
            }
            let leg = Leg {
                from: before,
                to: tau,
                denominator: self.ode_denominator(&before.y),
                stop_at_knots: false,
            };
            let LegEnd::Reached(y) = self.integrate(cur, &leg, tolerances)? else {
                return Err(StepFailure::TooFar);
            };
            let miss = position(&y) - crossing.knot;
            if miss.abs() <= 0.5 * crossing.slack {
                return Ok(OdePoint { t: tau, y });
            }
            if miss.signum() == side_before {
                before = OdePoint { t: tau, y };
            } else {
                after = OdePoint { t: tau, y };
            }
            let rate = crossing.position.rate(&self.ode_rates(&y).contact);
            tau -= miss / rate;
        }
        Ok(after)
    }

    /// One Dop853 run over `leg`; with `leg.stop_at_knots`, it stops after the first step that
    /// carries a contact across a knot.
    fn integrate(
        &self,
        cur: &EvaluatedState,
        leg: &Leg,
        tolerances: OdeTolerances,
    ) -> Result<LegEnd, StepFailure> {
        let rolling = self.rolling;
        let (x0, y0, t) = (leg.from.t, leg.from.y, leg.to);
        let crossing = Cell::new(None);
        let system = OdeSystem {
            stepper: self,
            denominator: leg.denominator,
            stop_at_knots: leg.stop_at_knots,
            previous: leg.from,
            crossing: &crossing,
        };
        if (t - x0).abs() <= 1e-12 * (1.0 + t.abs()) {
            // A sliver between a breakpoint and a sample time that rounding put next to it: one
            // Euler step is exact to rounding there, and Dop853 would refuse the step size.
            let mut dy = Vector4::zeros();
            system.system(x0, &y0, &mut dy);
            return Ok(LegEnd::Reached(y0 + dy * (t - x0)));
        }
        let mut solver = Dop853::new(system, x0, t, t - x0, y0, tolerances.rtol, tolerances.atol);
        solver.set_output(OutputType::Sparse);
        let result = solver.integrate();
        let (Some(&y), Some(&t_last)) = (solver.y_out().last(), solver.x_out().last()) else {
            return Err(StepFailure::Error(KinematicsError::NoConvergence {
                what: "Dop853 integration",
                t,
            }));
        };
        if let Some(c) = crossing.get() {
            return Ok(LegEnd::Knot(c));
        }
        // The system was moved into the solver; re-check the last output here.
        let last = rolling.evaluate(&self.reference, self.positions_state(cur, t_last, &y));
        for f in Finger::BOTH {
            rolling.check_contact(f, t_last, last.contacts[f].relative_curvature())?;
        }
        if result.is_err() {
            return Err(StepFailure::Error(rolling.stall_error(
                cur,
                t_last,
                "Dop853 integration",
            )));
        }
        if t_last != t && (t_last - t).abs() > 1e-12 * (1.0 + t.abs()) {
            // Stopped early by the event check in `solout` (singularity).
            return Err(StepFailure::Error(KinematicsError::Singular {
                t: t_last,
                denominator: last.denominator().unwrap_or(f64::NAN),
            }));
        }
        Ok(LegEnd::Reached(y))
    }

    /// A state at `t` with the contact positions of the ODE vector `y` and `cur`'s rotations
    /// (enough to evaluate the contacts).
    fn positions_state(&self, cur: &EvaluatedState, t: f64, y: &Vector4<f64>) -> State {
        let from = &self.reference.state;
        State {
            t,
            u: y[0],
            u_bar: y[1],
            s: from.rolled_on_object(Finger::First, y[0]),
            s_bar: from.rolled_on_object(Finger::Second, y[1]),
            ..cur.state
        }
    }

    /// The state at `t` from the ODE vector `y`: the object contacts follow from
    /// `s = s_ref - (u - u_ref)` and the rotations from the closed-form profile angles (the
    /// object's only under `Prescribed`; under `Gripper` it is integrated).
    fn ode_state(&self, t: f64, y: &Vector4<f64>) -> State {
        let angles = self.drive.angles(t);
        let from = &self.reference.state;
        State {
            t,
            u: y[0],
            u_bar: y[1],
            s: from.rolled_on_object(Finger::First, y[0]),
            s_bar: from.rolled_on_object(Finger::Second, y[1]),
            theta: angles.finger.first,
            theta_bar: angles.finger.second,
            theta_object: if self.rolling.is_gripper() {
                y[2]
            } else {
                angles.object
            },
        }
    }

    /// The gripper's `1 + A + B` at an ODE vector (`None` under `Prescribed`).
    fn ode_denominator(&self, y: &Vector4<f64>) -> Option<f64> {
        if !self.rolling.is_gripper() {
            return None;
        }
        let contacts = self
            .rolling
            .contacts(&self.reference.state, finger_components(y));
        Rolling::gripper_terms(&contacts).map(|g| g.denominator())
    }

    /// Equations (4) to (8) at the ODE vector `y = (u, u_bar, theta_object, t)`: the contact
    /// rates and the object's rate.
    fn ode_rates(&self, y: &Vector4<f64>) -> OdeRates {
        let rolling = self.rolling;
        let contacts = rolling.contacts(&self.reference.state, finger_components(y));
        let rates = self.drive.rates(y[3], self.mid);
        let object = if rolling.is_gripper() {
            Rolling::gripper_terms(&contacts).map_or(0.0, |g| {
                (g.a * rates.finger.first + g.b * rates.finger.second) / g.denominator()
            })
        } else {
            rates.object
        };
        // Past a lost contact the rates do not exist; keep them finite so that the step is
        // completed and the event check rejects it.
        let floor = rolling.options.contact_margin.max(1e-300);
        OdeRates {
            contact: PerFinger::from_fn(|f| {
                (object - rates.finger[f]) / contacts[f].relative_curvature().max(floor)
            }),
            object,
        }
    }
}

/// Equations (4) to (8) for Dop853: `y = (u, u_bar, theta_object, t)` (time is carried to
/// make the system autonomous, see the module documentation).
struct OdeSystem<'a> {
    stepper: &'a Stepper<'a>,
    /// The gripper's `1 + A + B` at the last accepted step (its sign must not change).
    denominator: Option<f64>,
    /// Stop after a step across a knot (and record it in `crossing`).
    stop_at_knots: bool,
    /// The last accepted step's end.
    previous: OdePoint,
    crossing: &'a Cell<Option<KnotCrossing>>,
}

impl OdeSystem<'_> {
    /// The first knot crossing (by linear interpolation along the step) of the four contact
    /// positions on the step from the previous point to `(t, y)`.
    fn first_crossing(&self, t: f64, y: &Vector4<f64>) -> Option<KnotCrossing> {
        let rolling = self.stepper.rolling;
        let reference = &self.stepper.reference;
        let before = self.previous;
        let mut first: Option<(f64, KnotCrossing)> = None;
        for position in Position::ALL {
            let (knots, period) = rolling.knots_of(position);
            let a = position.at(reference, &before.y);
            let b = position.at(reference, y);
            let slack = KNOT_SLACK * period;
            if let Some(knot) = first_crossing(knots, period, a, b, slack) {
                let fraction = (knot - a) / (b - a);
                if first.as_ref().is_none_or(|(f, _)| fraction < *f) {
                    first = Some((
                        fraction,
                        KnotCrossing {
                            position,
                            knot,
                            slack,
                            before,
                            after: OdePoint { t, y: *y },
                        },
                    ));
                }
            }
        }
        first.map(|(_, crossing)| crossing)
    }
}

impl System<f64, Vector4<f64>> for OdeSystem<'_> {
    fn system(&self, _t: f64, y: &Vector4<f64>, dy: &mut Vector4<f64>) {
        let rates = self.stepper.ode_rates(y);
        dy[0] = rates.contact.first;
        dy[1] = rates.contact.second;
        dy[2] = rates.object;
        dy[3] = 1.0;
    }

    fn solout(&mut self, t: f64, y: &Vector4<f64>, _dy: &Vector4<f64>) -> bool {
        let rolling = self.stepper.rolling;
        let contacts = rolling.contacts(&self.stepper.reference.state, finger_components(y));
        let margin = rolling.options.contact_margin;
        if !(contacts.first.relative_curvature() > margin
            && contacts.second.relative_curvature() > margin)
        {
            return true;
        }
        if rolling.is_gripper() {
            let d = Rolling::gripper_terms(&contacts).map_or(f64::NAN, |g| g.denominator());
            let flipped = self.denominator.is_some_and(|b| b.signum() != d.signum());
            if !(d.abs() > rolling.options.singular_tolerance) || flipped {
                return true;
            }
            self.denominator = Some(d);
        }
        if self.stop_at_knots {
            if let Some(crossing) = self.first_crossing(t, y) {
                self.crossing.set(Some(crossing));
                return true;
            }
            self.previous = OdePoint { t, y: *y };
        }
        false
    }
}
