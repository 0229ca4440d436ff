//! Two fingers rolling on the object: [`Rolling`] holds a hand, its initial contacts, a motion
//! model and the checks, and gives the configuration at any time by one of two paths.
//!
//! * `state`: the types a caller gives and gets (initial contacts, states, poses, options);
//! * `request`: what a caller's times, tolerances and states must satisfy;
//! * `drive`: the rotations and angular velocities a march follows, from the profiles or held;
//! * `evaluated`: a state with its contacts evaluated, and equation (10)'s reference state;
//! * `stepper`: the march to the requested times, step by step (conservative advancement);
//! * `checks`: the checks of a state and of a step, and the bisection to the first failure;
//! * `exact`: a step's end from equation (10);
//! * `ode`: a step by Dop853 on equations (4) to (8).

mod checks;
mod drive;
mod evaluated;
mod exact;
mod ode;
mod request;
mod state;
mod stepper;

pub use state::{Initial, Poses, RollingOptions, State};

use crate::collide::Collider;
use crate::contact::{gripper_terms_from, omega_object_from_terms};
use crate::error::{FailurePlace, KinematicsError};
use crate::knots::knot_positions;
use crate::motion::Motion;
use crate::per_finger::PerFinger;
use checks::Clearances;
use drive::{Angles, Drive, Rates};
use nalgebra::{Isometry2, Point2, Vector2};
use request::{check_direction, check_finite_state, check_times, check_tolerances};
use rollgrasp_geometry::{Curve, Finger, Hand};
use stepper::{OdeTolerances, Path};

/// The rolling simulator: a hand, its initial contacts, a motion model and the checks.
#[derive(Debug, Clone)]
pub struct Rolling {
    hand: Hand,
    initial: Initial,
    motion: Motion,
    options: RollingOptions,
    /// The state at `t = 0` (under `Gripper` with the computed object orientation).
    initial_state: State,
    collider: Collider,
    /// Largest contact travel between two checks of the contact condition.
    scan_length: f64,
    /// The penetration depth tolerated (length): the option's fraction of the perimeter.
    penetration_tolerance: f64,
    /// Clearances at the initial state.
    initial_clearances: Clearances,
    /// Where the ODE path stops and restarts.
    knots: Knots,
}

/// The knot positions (curvature corners) of the three curves.
#[derive(Debug, Clone)]
struct Knots {
    object: Vec<f64>,
    fingers: PerFinger<Vec<f64>>,
}

impl Knots {
    /// Whether any curve has one.
    fn any(&self) -> bool {
        !self.object.is_empty() || !self.fingers.first.is_empty() || !self.fingers.second.is_empty()
    }
}

impl Rolling {
    /// Builds the simulator and validates the initial state: finite values, valid motion
    /// profiles, the contact condition for both fingers, no collision, and under `Gripper` a
    /// non-singular configuration. Under `Gripper` the object's initial orientation is
    /// `-atan2(g_y, g_x)` (`initial.theta_object` is not used).
    ///
    /// Errors name the field, or the finger and `t = 0`.
    pub fn new(
        hand: Hand,
        initial: Initial,
        motion: Motion,
        options: RollingOptions,
    ) -> Result<Rolling, KinematicsError> {
        for (field, value) in initial.fields() {
            if !value.is_finite() {
                return Err(KinematicsError::NonFiniteInitial { field, value });
            }
        }
        motion.validate()?;
        options.validate()?;
        let penetration_tolerance = options.collision_tolerance * hand.object.perimeter();
        let collider = Collider::new(&hand, penetration_tolerance)?;
        // The contact condition is scanned at a fraction of the shortest curve whose curvature
        // varies (of the fingers when all three are disks).
        let shortest_varying = [&hand.object, &hand.finger, &hand.finger_bar]
            .into_iter()
            .filter(|shape| !shape.is_constant_curvature())
            .map(|shape| shape.perimeter())
            .fold(f64::INFINITY, f64::min);
        let scale = if shortest_varying.is_finite() {
            shortest_varying
        } else {
            hand.finger.perimeter().min(hand.finger_bar.perimeter())
        };
        let knots = Knots {
            object: knot_positions(&hand.object),
            fingers: PerFinger::from_fn(|f| knot_positions(hand.finger_shape(f))),
        };
        let mut rolling = Rolling {
            hand,
            initial,
            motion,
            options,
            initial_state: initial.state(),
            collider,
            scan_length: options.scan_fraction * scale,
            penetration_tolerance,
            initial_clearances: Clearances {
                object: PerFinger {
                    first: 0.0,
                    second: 0.0,
                },
                gap: 0.0,
            },
            knots,
        };
        let reference = rolling.reference(&rolling.initial_state);
        let mut start = rolling.evaluate(&reference, rolling.initial_state);
        if rolling.is_gripper() {
            let terms = start.gripper.ok_or(KinematicsError::Singular {
                t: 0.0,
                denominator: f64::NAN,
            })?;
            rolling.initial_state.theta_object = terms.theta_object();
            start.state.theta_object = rolling.initial_state.theta_object;
        }
        rolling.initial_clearances = rolling
            .check_state(&start)
            .map_err(|e| rolling.locate(e, &start.state))?;
        Ok(rolling)
    }

    /// `error` with the contacts of `state` attached, when it is a motion failure.
    pub(crate) fn locate(&self, error: KinematicsError, state: &State) -> KinematicsError {
        error.located(FailurePlace::new(
            state.s,
            state.s_bar,
            self.hand.object.perimeter(),
        ))
    }

    /// The hand.
    pub fn hand(&self) -> &Hand {
        &self.hand
    }

    /// The motion model.
    pub fn motion(&self) -> &Motion {
        &self.motion
    }

    /// The initial contacts as given.
    pub fn initial(&self) -> &Initial {
        &self.initial
    }

    /// The options.
    pub fn options(&self) -> &RollingOptions {
        &self.options
    }

    /// The state at `t = 0` (under `Gripper` with the computed object orientation).
    pub fn initial_state(&self) -> State {
        self.initial_state
    }

    fn is_gripper(&self) -> bool {
        matches!(self.motion, Motion::Gripper { .. })
    }

    /// The drive of the motion's own profiles.
    fn profiles(&self) -> Drive<'_> {
        Drive::Profiles {
            motion: &self.motion,
            initial_orientation: self.initial.theta_object,
        }
    }

    /// Exact configurations at increasing `times` (the first may be 0), from equation (10): a
    /// monotone 1-D root per finger under `Prescribed`, a 2-D Newton solve with the axis
    /// constraint under `Gripper`. The contact condition and the collisions are checked along
    /// the whole motion, not only at the given times; the first failure is an error naming its
    /// time and finger.
    pub fn exact(&self, times: &[f64]) -> Result<Vec<State>, KinematicsError> {
        check_times(times, 0.0, true)?;
        self.march(
            self.profiles(),
            &self.initial_state,
            times,
            Path::Exact,
            Some(self.initial_clearances),
        )
    }

    /// Exact configurations at `times` starting from `from` instead of the initial state;
    /// `times` may run backward (all before `from.t`, decreasing) or forward.
    pub fn exact_from(&self, from: &State, times: &[f64]) -> Result<Vec<State>, KinematicsError> {
        let forward = check_direction(times, from.t)?;
        check_times(times, from.t, forward)?;
        self.march(self.profiles(), from, times, Path::Exact, None)
    }

    /// The ODE path: equations (4) to (8) integrated by `ode_solvers`' Dop853 (order 8, error
    /// controlled by `rtol` and `atol`) from the initial state, segment by segment, landing
    /// exactly on every time in `times` (increasing) and on every breakpoint of a `Steps`
    /// profile. State `(u, u_bar)` under `Prescribed`, `(u, u_bar, theta_object)` under
    /// `Gripper`. Same checks as [`Rolling::exact`].
    pub fn integrate(
        &self,
        times: &[f64],
        rtol: f64,
        atol: f64,
    ) -> Result<Vec<State>, KinematicsError> {
        check_times(times, 0.0, true)?;
        check_tolerances(rtol, atol)?;
        self.march(
            self.profiles(),
            &self.initial_state,
            times,
            Path::Ode(OdeTolerances { rtol, atol }),
            Some(self.initial_clearances),
        )
    }

    /// The ODE path from `from`; `times` may run backward (decreasing, before `from.t`).
    pub fn integrate_from(
        &self,
        from: &State,
        times: &[f64],
        rtol: f64,
        atol: f64,
    ) -> Result<Vec<State>, KinematicsError> {
        let forward = check_direction(times, from.t)?;
        check_times(times, from.t, forward)?;
        check_tolerances(rtol, atol)?;
        self.march(
            self.profiles(),
            from,
            times,
            Path::Ode(OdeTolerances { rtol, atol }),
            None,
        )
    }

    /// One step of length `dt` from `from` with the rates held constant (the control layer
    /// drives the hand this way): `Prescribed` uses `omega`, `omega_bar` and `omega_object`;
    /// `Gripper` ignores `omega_object` and takes it from the model. Exact configurations and
    /// the same checks along the step.
    pub fn advance(
        &self,
        from: &State,
        dt: f64,
        omega: f64,
        omega_bar: f64,
        omega_object: f64,
    ) -> Result<State, KinematicsError> {
        for (name, v) in [
            ("dt", dt),
            ("omega", omega),
            ("omega_bar", omega_bar),
            ("omega_object", omega_object),
        ] {
            if !v.is_finite() {
                return Err(KinematicsError::InvalidRequest(format!(
                    "advance: {name} = {v} must be finite"
                )));
            }
        }
        check_finite_state(from)?;
        let drive = Drive::Held {
            from: from.t,
            angles: Angles {
                finger: PerFinger {
                    first: from.theta,
                    second: from.theta_bar,
                },
                object: from.theta_object,
            },
            rates: Rates {
                finger: PerFinger {
                    first: omega,
                    second: omega_bar,
                },
                object: if self.is_gripper() { 0.0 } else { omega_object },
            },
        };
        let out = self.march(drive, from, &[from.t + dt], Path::Exact, None)?;
        out.into_iter()
            .next()
            .ok_or_else(|| KinematicsError::InvalidRequest("advance: no state".into()))
    }

    /// World poses of the object and both fingers in `state`, per the motion model.
    pub fn poses(&self, state: &State) -> Poses {
        let first = self.finger_in_object(Finger::First, state);
        let second = self.finger_in_object(Finger::Second, state);
        let rotation = Isometry2::rotation(state.theta_object);
        let object = match self.motion {
            Motion::Prescribed { .. } => rotation,
            Motion::Gripper { .. } => {
                let origin = rotation.rotation * first.translation.vector;
                Isometry2::new(-origin, state.theta_object)
            }
        };
        Poses {
            object,
            finger: object * first,
            finger_bar: object * second,
        }
    }

    /// Finger 2's frame origin expressed in finger 1's frame (what a real hand's joint encoders
    /// report).
    pub fn offset(&self, state: &State) -> Vector2<f64> {
        let first = self.finger_in_object(Finger::First, state);
        let second = self.finger_in_object(Finger::Second, state);
        first
            .inverse_transform_point(&Point2::from(second.translation.vector))
            .coords
    }

    /// The relative curvatures `k_alpha + k_beta` of both contacts in `state`, finger 1's
    /// first (the order of [`Finger::BOTH`]).
    pub fn relative_curvatures(&self, state: &State) -> [f64; 2] {
        PerFinger::from_fn(|f| {
            self.hand.finger_shape(f).curvature(state.on_finger(f))
                + self.hand.object.curvature(state.on_object(f))
        })
        .into_array()
    }

    /// The gap between the two fingers in `state` (negative or 0 when they overlap).
    pub fn finger_gap(&self, state: &State) -> f64 {
        let first = self.finger_in_object(Finger::First, state);
        let second = self.finger_in_object(Finger::Second, state);
        self.collider.finger_gap(&first, &second)
    }

    /// Each finger's clearance from the object away from its contact in `state` (negative: the
    /// penetration depth), finger 1's first (the order of [`Finger::BOTH`]).
    pub fn object_clearances(&self, state: &State) -> [f64; 2] {
        PerFinger::from_fn(|f| {
            let s = state.on_object(f);
            self.collider.object_clearance(
                f,
                &self.finger_in_object(f, state),
                &self.hand.object.eval(s),
                s,
                state.on_finger(f),
            )
        })
        .into_array()
    }

    /// The object's angular velocity in `state` given the fingers' (the `Gripper` formula;
    /// under `Prescribed` this is what the kinematics would need for the same finger motion
    /// with finger 1 pinned and finger 2 on the axis). Singular configurations are errors.
    pub fn gripper_omega_object(
        &self,
        state: &State,
        omega: f64,
        omega_bar: f64,
    ) -> Result<f64, KinematicsError> {
        let first = self.finger_in_object(Finger::First, state);
        let second = self.finger_in_object(Finger::Second, state);
        let terms = gripper_terms_from(
            Point2::from(first.translation.vector),
            self.hand.object.point(state.s),
            Point2::from(second.translation.vector),
            self.hand.object.point(state.s_bar),
        )
        .ok_or(KinematicsError::Singular {
            t: state.t,
            denominator: f64::NAN,
        })?;
        omega_object_from_terms(
            &terms,
            omega,
            omega_bar,
            self.options.singular_tolerance,
            state.t,
        )
    }
}
