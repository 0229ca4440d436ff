//! Two fingers rolling on the object: exact configurations from equation (10), the ODE path of
//! equations (4) to (8), and the checks along the motion.

use crate::collide::Collider;
use crate::contact::{GripperTerms, gripper_terms_from, omega_object_from_terms, pose_from_points};
use crate::error::KinematicsError;
use crate::knots::{KNOT_SLACK, first_crossing, knot_positions};
use crate::motion::Motion;
use crate::profile::Profile;
use nalgebra::{Isometry2, Point2, Vector2, Vector4};
use ode_solvers::{Dop853, OutputType, System};
use rollgrasp_geometry::{Curve, CurvePoint, Finger, Hand};
use serde::{Deserialize, Serialize};
use std::cell::Cell;
use std::f64::consts::{PI, TAU};

/// The starting contacts, as a scene's `initial` block:
/// `(s: 2.44, s_bar: 6.41, u: 0.0, u_bar: 0.0, theta_object: 0.0)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Initial {
    /// Finger 1's contact on the object.
    pub s: f64,
    /// Finger 2's contact on the object.
    pub s_bar: f64,
    /// The contact on finger 1.
    pub u: f64,
    /// The contact on finger 2.
    pub u_bar: f64,
    /// The object's world orientation at `t = 0` (`Prescribed` only; `Gripper` computes it).
    #[serde(default)]
    pub theta_object: f64,
}

/// One configuration of the hand and the object at time `t`.
///
/// Positions are unwrapped (continuous in time, `s(t) = s(0) - (u(t) - u(0))`); `theta` and
/// `theta_bar` are the fingers' rotations since `t = 0`; `theta_object` is the object's world
/// orientation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct State {
    /// Time in seconds.
    pub t: f64,
    /// The contact on finger 1.
    pub u: f64,
    /// The contact on finger 2.
    pub u_bar: f64,
    /// Finger 1's contact on the object.
    pub s: f64,
    /// Finger 2's contact on the object.
    pub s_bar: f64,
    /// Finger 1's rotation since `t = 0`.
    pub theta: f64,
    /// Finger 2's rotation since `t = 0`.
    pub theta_bar: f64,
    /// The object's world orientation.
    pub theta_object: f64,
}

/// World poses of the object and both fingers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Poses {
    /// The object's body frame in the world.
    pub object: Isometry2<f64>,
    /// Finger 1's body frame in the world.
    pub finger: Isometry2<f64>,
    /// Finger 2's body frame in the world.
    pub finger_bar: Isometry2<f64>,
}

/// Tolerances of the simulator's checks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RollingOptions {
    /// The contact condition is `k_alpha + k_beta > contact_margin` (1/length). Default `1e-6`.
    pub contact_margin: f64,
    /// The penetration depth tolerated before a collision is an error, as a fraction of the
    /// object's perimeter (it also sets the resolution of the collision measures).
    /// Default `1e-4`.
    pub collision_tolerance: f64,
    /// The fingers collide when their gap is at most this (length). Default `0`.
    pub min_finger_gap: f64,
    /// `|1 + A + B|` at most this is a singular gripper configuration. Default `1e-9`.
    pub singular_tolerance: f64,
    /// The contact condition is checked at least this often along each finger's path, as a
    /// fraction of the perimeter of the curves with varying curvature. Default `1/200`.
    pub scan_fraction: f64,
}

impl Default for RollingOptions {
    fn default() -> Self {
        RollingOptions {
            contact_margin: 1e-6,
            collision_tolerance: 1e-4,
            min_finger_gap: 0.0,
            singular_tolerance: crate::contact::SINGULAR_TOLERANCE,
            scan_fraction: 1.0 / 200.0,
        }
    }
}

impl RollingOptions {
    fn validate(&self) -> Result<(), KinematicsError> {
        let checks = [
            (
                "contact_margin",
                self.contact_margin,
                self.contact_margin >= 0.0,
            ),
            (
                "collision_tolerance",
                self.collision_tolerance,
                self.collision_tolerance > 0.0,
            ),
            ("min_finger_gap", self.min_finger_gap, true),
            (
                "singular_tolerance",
                self.singular_tolerance,
                self.singular_tolerance >= 0.0,
            ),
            (
                "scan_fraction",
                self.scan_fraction,
                self.scan_fraction > 0.0 && self.scan_fraction <= 0.5,
            ),
        ];
        for (name, v, ok) in checks {
            if !(v.is_finite() && ok) {
                return Err(KinematicsError::InvalidRequest(format!(
                    "RollingOptions.{name} = {v} is out of range"
                )));
            }
        }
        Ok(())
    }
}

/// The rolling simulator: a hand, its starting contacts, a motion model and the checks.
#[derive(Debug, Clone)]
pub struct Rolling {
    hand: Hand,
    initial: Initial,
    motion: Motion,
    options: RollingOptions,
    init: State,
    collider: Collider,
    /// Largest contact travel between two checks of the contact condition.
    du: f64,
    /// Absolute collision tolerance.
    tol: f64,
    /// Clearances at the initial state.
    init_clear: Clearances,
    /// Knot positions (curvature corners) of the object, finger 1 and finger 2, where the ODE
    /// path stops and restarts.
    knots: [Vec<f64>; 3],
}

/// Where the `exact` path differs from the ODE path.
#[derive(Debug, Clone, Copy)]
enum Path {
    Exact,
    Ode { rtol: f64, atol: f64 },
}

/// The angular velocities driving a march.
#[derive(Debug, Clone, Copy)]
enum Drive<'a> {
    /// The motion's profiles; the object's orientation at `t = 0` for `Prescribed`.
    Profiles(&'a Motion, f64),
    /// Rates held from `t0`, with the angles there.
    Held {
        t0: f64,
        angle0: [f64; 3],
        rate: [f64; 3],
    },
}

impl Drive<'_> {
    /// Finger 1's, finger 2's rotation and the prescribed object orientation at `t`.
    fn angles(&self, t: f64) -> [f64; 3] {
        match self {
            Drive::Profiles(m, th0) => [
                m.omega().angle(t),
                m.omega_bar().angle(t),
                match m {
                    Motion::Prescribed { omega_object, .. } => th0 + omega_object.angle(t),
                    Motion::Gripper { .. } => f64::NAN,
                },
            ],
            Drive::Held { t0, angle0, rate } => {
                let dt = t - t0;
                [
                    angle0[0] + rate[0] * dt,
                    angle0[1] + rate[1] * dt,
                    angle0[2] + rate[2] * dt,
                ]
            }
        }
    }

    /// The rates at `t`, where `mid` is a time strictly inside the current segment between
    /// breakpoints: a step rate is taken there, so that an integrator stage at the segment's
    /// end does not see the next step's value.
    fn rates(&self, t: f64, mid: f64) -> [f64; 3] {
        let at = |p: &Profile| match p {
            Profile::Steps(_) => p.rate(mid),
            _ => p.rate(t),
        };
        match self {
            Drive::Profiles(m, _) => [
                at(m.omega()),
                at(m.omega_bar()),
                match m {
                    Motion::Prescribed { omega_object, .. } => at(omega_object),
                    Motion::Gripper { .. } => f64::NAN,
                },
            ],
            Drive::Held { rate, .. } => *rate,
        }
    }

    /// Breakpoints strictly between `a` and `b`, ordered from `a` to `b`.
    fn breakpoints(&self, a: f64, b: f64) -> Vec<f64> {
        let Drive::Profiles(m, _) = self else {
            return Vec::new();
        };
        let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
        let mut v: Vec<f64> = m
            .breakpoints(hi)
            .into_iter()
            .filter(|&x| x > lo && x < hi)
            .collect();
        if a > b {
            v.reverse();
        }
        v
    }

    /// A bound on how fast the rates change (rad/s^2), from the sine profiles.
    fn rate_change_bound(&self) -> f64 {
        let Drive::Profiles(m, _) = self else {
            return 0.0;
        };
        let sine = |p: &Profile| match p {
            Profile::Sine {
                amplitude,
                frequency,
                ..
            } => amplitude.abs() * TAU * frequency.abs(),
            _ => 0.0,
        };
        let mut b = sine(m.omega()) + sine(m.omega_bar());
        if let Motion::Prescribed { omega_object, .. } = m {
            b += sine(omega_object);
        }
        b
    }
}

/// One finger's contact, evaluated.
#[derive(Debug, Clone, Copy)]
struct Cp {
    u: f64,
    s: f64,
    a: CurvePoint,
    b: CurvePoint,
}

impl Cp {
    #[inline]
    fn k(&self) -> f64 {
        self.a.curvature + self.b.curvature
    }
    #[inline]
    fn pose(&self) -> Isometry2<f64> {
        pose_from_points(&self.a, &self.b)
    }
}

/// The state a march measures its angles and positions from.
#[derive(Debug, Clone, Copy)]
struct Reference {
    u: [f64; 2],
    s: [f64; 2],
    phi_a: [f64; 2],
    phi_b: [f64; 2],
    theta: [f64; 3],
}

impl Reference {
    /// Equation (10)'s curvature side for finger `i`, `Phi_alpha(u_r, u) - Phi_beta(s_r, s)`.
    #[inline]
    fn h(&self, i: usize, cp: &Cp) -> f64 {
        (cp.a.angle - self.phi_a[i]) - (cp.b.angle - self.phi_b[i])
    }
}

/// A march's cursor: the state plus what it took to evaluate it.
#[derive(Debug, Clone, Copy)]
struct Snap {
    st: State,
    cp: [Cp; 2],
    terms: Option<GripperTerms>,
}

/// Clearances measured at one state.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Clearances {
    object: [f64; 2],
    gap: f64,
}

/// How far the fingers may move (in the object frame) before the next collision check.
#[derive(Debug, Clone, Copy)]
struct Budget {
    allowed: [f64; 3],
    used: [f64; 3],
}

enum StepFail {
    TooFar,
    Error(KinematicsError),
}

impl From<KinematicsError> for StepFail {
    fn from(e: KinematicsError) -> Self {
        StepFail::Error(e)
    }
}

/// Outcome of the monotone 1-D contact solve.
enum Solve {
    Root(Cp),
    Lost { k: f64 },
}

/// The smallest motion budget between collision checks, as a fraction of the collision
/// tolerance: small, so that a violation cannot slip in unchecked before the step that reports
/// it (the report's time is then exact), yet positive, so that a march near contact advances.
const BUDGET_FLOOR: f64 = 1e-9;
/// The most step attempts one call of the marching loop may make (see `march`); a legitimate
/// motion takes a few hundred per second of rolling.
const MAX_STEP_ATTEMPTS: usize = 250_000;

fn finger_of(i: usize) -> Finger {
    if i == 0 {
        Finger::First
    } else {
        Finger::Second
    }
}

fn wrap_pi(x: f64) -> f64 {
    x - TAU * ((x + PI) / TAU).floor()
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
        for (field, value) in [
            ("s", initial.s),
            ("s_bar", initial.s_bar),
            ("u", initial.u),
            ("u_bar", initial.u_bar),
            ("theta_object", initial.theta_object),
        ] {
            if !value.is_finite() {
                return Err(KinematicsError::NonFiniteInitial { field, value });
            }
        }
        motion.validate()?;
        options.validate()?;
        let l_obj = hand.object.perimeter();
        let tol = options.collision_tolerance * l_obj;
        let collider = Collider::new(&hand.object, [&hand.finger, &hand.finger_bar], tol)?;
        let mut varying: Vec<f64> = Vec::new();
        for shape in [&hand.object, &hand.finger, &hand.finger_bar] {
            if !shape.is_constant_curvature() {
                varying.push(shape.perimeter());
            }
        }
        let scale = varying.iter().copied().fold(f64::INFINITY, f64::min);
        let scale = if scale.is_finite() {
            scale
        } else {
            hand.finger.perimeter().min(hand.finger_bar.perimeter())
        };
        let du = options.scan_fraction * scale;
        let knots = [
            knot_positions(&hand.object),
            knot_positions(&hand.finger),
            knot_positions(&hand.finger_bar),
        ];
        let mut rolling = Rolling {
            hand,
            initial,
            motion,
            options,
            init: State {
                t: 0.0,
                u: initial.u,
                u_bar: initial.u_bar,
                s: initial.s,
                s_bar: initial.s_bar,
                theta: 0.0,
                theta_bar: 0.0,
                theta_object: initial.theta_object,
            },
            collider,
            du,
            tol,
            init_clear: Clearances {
                object: [0.0; 2],
                gap: 0.0,
            },
            knots,
        };
        let r = rolling.reference(&rolling.init);
        let mut snap = rolling.snap(&r, rolling.init);
        if rolling.is_gripper() {
            let terms = snap.terms.ok_or(KinematicsError::Singular {
                t: 0.0,
                denominator: f64::NAN,
            })?;
            rolling.init.theta_object = terms.theta_object();
            snap.st.theta_object = rolling.init.theta_object;
        }
        rolling.init_clear = rolling.check_state(&snap)?;
        Ok(rolling)
    }

    /// The hand.
    pub fn hand(&self) -> &Hand {
        &self.hand
    }

    /// The motion model.
    pub fn motion(&self) -> &Motion {
        &self.motion
    }

    /// The starting contacts as given.
    pub fn initial(&self) -> &Initial {
        &self.initial
    }

    /// The options.
    pub fn options(&self) -> &RollingOptions {
        &self.options
    }

    /// The state at `t = 0` (under `Gripper` with the computed object orientation).
    pub fn initial_state(&self) -> State {
        self.init
    }

    fn is_gripper(&self) -> bool {
        matches!(self.motion, Motion::Gripper { .. })
    }

    /// Exact configurations at increasing `times` (the first may be 0), from equation (10): a
    /// monotone 1-D root per finger under `Prescribed`, a 2-D Newton solve with the axis
    /// constraint under `Gripper`. The contact condition and the collisions are checked along
    /// the whole motion, not only at the given times; the first failure is an error naming its
    /// time and finger.
    pub fn exact(&self, times: &[f64]) -> Result<Vec<State>, KinematicsError> {
        check_times(times, 0.0, true)?;
        let drive = Drive::Profiles(&self.motion, self.initial.theta_object);
        self.march(drive, &self.init, times, Path::Exact, Some(self.init_clear))
    }

    /// Exact configurations at `times` starting from `from` instead of the initial state;
    /// `times` may run backward (all before `from.t`, decreasing) or forward.
    pub fn exact_from(&self, from: &State, times: &[f64]) -> Result<Vec<State>, KinematicsError> {
        let forward = check_direction(times, from.t)?;
        check_times(times, from.t, forward)?;
        let drive = Drive::Profiles(&self.motion, self.initial.theta_object);
        self.march(drive, from, times, Path::Exact, None)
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
        let drive = Drive::Profiles(&self.motion, self.initial.theta_object);
        self.march(
            drive,
            &self.init,
            times,
            Path::Ode { rtol, atol },
            Some(self.init_clear),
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
        let drive = Drive::Profiles(&self.motion, self.initial.theta_object);
        self.march(drive, from, times, Path::Ode { rtol, atol }, None)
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
            t0: from.t,
            angle0: [from.theta, from.theta_bar, from.theta_object],
            rate: [
                omega,
                omega_bar,
                if self.is_gripper() { 0.0 } else { omega_object },
            ],
        };
        let out = self.march(drive, from, &[from.t + dt], Path::Exact, None)?;
        out.into_iter()
            .next()
            .ok_or_else(|| KinematicsError::InvalidRequest("advance: no state".into()))
    }

    /// World poses of the object and both fingers in `state`, per the motion model.
    pub fn poses(&self, state: &State) -> Poses {
        let f1 = self.finger_in_object(0, state.u, state.s);
        let f2 = self.finger_in_object(1, state.u_bar, state.s_bar);
        let rot = Isometry2::rotation(state.theta_object);
        let object = match self.motion {
            Motion::Prescribed { .. } => rot,
            Motion::Gripper { .. } => {
                let p1 = rot.rotation * f1.translation.vector;
                Isometry2::new(-p1, state.theta_object)
            }
        };
        Poses {
            object,
            finger: object * f1,
            finger_bar: object * f2,
        }
    }

    /// Finger 2's frame origin expressed in finger 1's frame (what a real hand's joint encoders
    /// report).
    pub fn offset(&self, state: &State) -> Vector2<f64> {
        let f1 = self.finger_in_object(0, state.u, state.s);
        let f2 = self.finger_in_object(1, state.u_bar, state.s_bar);
        f1.inverse_transform_point(&Point2::from(f2.translation.vector))
            .coords
    }

    /// The relative curvatures `k_alpha + k_beta` of both contacts in `state`.
    pub fn relative_curvatures(&self, state: &State) -> [f64; 2] {
        [
            self.hand.finger.curvature(state.u) + self.hand.object.curvature(state.s),
            self.hand.finger_bar.curvature(state.u_bar) + self.hand.object.curvature(state.s_bar),
        ]
    }

    /// The gap between the two fingers in `state` (negative or 0 when they overlap).
    pub fn finger_gap(&self, state: &State) -> f64 {
        let f1 = self.finger_in_object(0, state.u, state.s);
        let f2 = self.finger_in_object(1, state.u_bar, state.s_bar);
        self.collider.finger_gap(&f1, &f2)
    }

    /// Each finger's clearance from the object away from its contact in `state` (negative: the
    /// penetration depth).
    pub fn object_clearances(&self, state: &State) -> [f64; 2] {
        let f1 = self.finger_in_object(0, state.u, state.s);
        let f2 = self.finger_in_object(1, state.u_bar, state.s_bar);
        [
            self.collider.object_clearance(
                0,
                &f1,
                &self.hand.object.eval(state.s),
                state.s,
                state.u,
            ),
            self.collider.object_clearance(
                1,
                &f2,
                &self.hand.object.eval(state.s_bar),
                state.s_bar,
                state.u_bar,
            ),
        ]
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
        let c1 = self.hand.object.point(state.s);
        let c2 = self.hand.object.point(state.s_bar);
        let f1 = self.finger_in_object(0, state.u, state.s);
        let f2 = self.finger_in_object(1, state.u_bar, state.s_bar);
        let terms = gripper_terms_from(
            Point2::from(f1.translation.vector),
            c1,
            Point2::from(f2.translation.vector),
            c2,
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

    /// The error for a march that cannot advance. Contact loss is caught before the contacts
    /// speed up without bound, so under `Gripper` the cause is the approach of a singular
    /// configuration, where `omega_object ~ 1 / (1 + A + B)` diverges.
    fn stall_error(&self, cur: &Snap, t: f64, what: &'static str) -> KinematicsError {
        if self.is_gripper() {
            KinematicsError::Singular {
                t,
                denominator: cur.terms.map_or(f64::NAN, |g| g.denominator()),
            }
        } else {
            KinematicsError::NoConvergence { what, t }
        }
    }

    fn finger_in_object(&self, i: usize, u: f64, s: f64) -> Isometry2<f64> {
        pose_from_points(
            &self
                .hand
                .finger_shape(if i == 0 {
                    Finger::First
                } else {
                    Finger::Second
                })
                .eval(u),
            &self.hand.object.eval(s),
        )
    }

    // ---------------------------------------------------------------------------------------
    // Internals.

    fn reference(&self, st: &State) -> Reference {
        let f = &self.hand;
        Reference {
            u: [st.u, st.u_bar],
            s: [st.s, st.s_bar],
            phi_a: [
                f.finger.tangent_angle(st.u),
                f.finger_bar.tangent_angle(st.u_bar),
            ],
            phi_b: [
                f.object.tangent_angle(st.s),
                f.object.tangent_angle(st.s_bar),
            ],
            theta: [st.theta, st.theta_bar, st.theta_object],
        }
    }

    #[inline]
    fn cp(&self, i: usize, r: &Reference, u: f64) -> Cp {
        let s = r.s[i] - (u - r.u[i]);
        Cp {
            u,
            s,
            a: self
                .hand
                .finger_shape(if i == 0 {
                    Finger::First
                } else {
                    Finger::Second
                })
                .eval(u),
            b: self.hand.object.eval(s),
        }
    }

    fn terms(cp: &[Cp; 2]) -> Option<GripperTerms> {
        let p1 = cp[0].pose();
        let p2 = cp[1].pose();
        gripper_terms_from(
            Point2::from(p1.translation.vector),
            cp[0].b.point,
            Point2::from(p2.translation.vector),
            cp[1].b.point,
        )
    }

    fn snap(&self, r: &Reference, st: State) -> Snap {
        let cp = [self.cp(0, r, st.u), self.cp(1, r, st.u_bar)];
        let terms = if self.is_gripper() {
            Self::terms(&cp)
        } else {
            None
        };
        Snap { st, cp, terms }
    }

    /// Full checks of one state: contact condition, singularity, collisions.
    fn check_state(&self, snap: &Snap) -> Result<Clearances, KinematicsError> {
        let t = snap.st.t;
        for i in 0..2 {
            let k = snap.cp[i].k();
            if !(k > self.options.contact_margin) {
                return Err(KinematicsError::ContactLost {
                    t,
                    finger: finger_of(i),
                    relative_curvature: k,
                });
            }
        }
        if self.is_gripper() {
            self.check_singular(snap, None)?;
        }
        let mut object = [0.0; 2];
        for (i, o) in object.iter_mut().enumerate() {
            *o = self.check_object(snap, i)?;
        }
        let gap = self.check_gap(snap)?;
        Ok(Clearances { object, gap })
    }

    fn check_singular(&self, snap: &Snap, before: Option<f64>) -> Result<(), KinematicsError> {
        let t = snap.st.t;
        let d = snap.terms.map_or(f64::NAN, |g| g.denominator());
        let flipped = before.is_some_and(|b| b.signum() != d.signum());
        if !(d.abs() > self.options.singular_tolerance) || flipped {
            return Err(KinematicsError::Singular { t, denominator: d });
        }
        Ok(())
    }

    fn check_object(&self, snap: &Snap, i: usize) -> Result<f64, KinematicsError> {
        let c = self.collider.object_clearance(
            i,
            &snap.cp[i].pose(),
            &snap.cp[i].b,
            snap.cp[i].s,
            snap.cp[i].u,
        );
        if c < -self.tol {
            return Err(KinematicsError::FingerObjectCollision {
                t: snap.st.t,
                finger: finger_of(i),
                depth: -c,
            });
        }
        Ok(c)
    }

    fn check_gap(&self, snap: &Snap) -> Result<f64, KinematicsError> {
        let gap = self
            .collider
            .finger_gap(&snap.cp[0].pose(), &snap.cp[1].pose());
        if !(gap > self.options.min_finger_gap) {
            return Err(KinematicsError::FingerFingerCollision { t: snap.st.t, gap });
        }
        Ok(gap)
    }

    fn budget_for(&self, c: &Clearances) -> [f64; 3] {
        let floor = BUDGET_FLOOR * self.tol;
        [
            (0.9 * (c.object[0] + self.tol)).max(floor),
            (0.9 * (c.object[1] + self.tol)).max(floor),
            (0.9 * (c.gap - self.options.min_finger_gap)).max(floor),
        ]
    }

    /// Finger rates `(omega, omega_bar)`, the object's rate and the contact rates at `snap`.
    fn rates_at(&self, drive: &Drive, snap: &Snap, mid: f64) -> ([f64; 2], f64, [f64; 2]) {
        let w = drive.rates(snap.st.t, mid);
        let wo = if self.is_gripper() {
            snap.terms
                .map(|g| (g.a * w[0] + g.b * w[1]) / g.denominator())
                .unwrap_or(0.0)
        } else {
            w[2]
        };
        let ud = [(wo - w[0]) / snap.cp[0].k(), (wo - w[1]) / snap.cp[1].k()];
        ([w[0], w[1]], wo, ud)
    }

    #[allow(clippy::too_many_arguments)]
    fn march(
        &self,
        drive: Drive,
        from: &State,
        times: &[f64],
        path: Path,
        clear: Option<Clearances>,
    ) -> Result<Vec<State>, KinematicsError> {
        let r = self.reference(from);
        let mut cur = self.snap(&r, *from);
        if self.is_gripper() && cur.terms.is_none() {
            return Err(KinematicsError::Singular {
                t: from.t,
                denominator: f64::NAN,
            });
        }
        let clear = match clear {
            Some(c) => c,
            None => self.check_state(&cur)?,
        };
        let mut budget = Budget {
            allowed: self.budget_for(&clear),
            used: [0.0; 3],
        };
        let reach = [self.collider.reach(0), self.collider.reach(1)];
        let m2 = drive.rate_change_bound();
        let mut out = Vec::with_capacity(times.len());
        // Bounds the work of one call: absurd rates (say 1e12 rad/s) would otherwise shrink the
        // steps to rounding level and march for hours.
        let mut attempts: usize = 0;
        for &target in times {
            let mut ends = drive.breakpoints(cur.st.t, target);
            ends.push(target);
            for e in ends {
                let mid = 0.5 * (cur.st.t + e);
                while cur.st.t != e {
                    let span = e - cur.st.t;
                    let dir = span.signum();
                    let (w, wo, ud) = self.rates_at(&drive, &cur, mid);
                    let psid = [(w[0] - wo).abs(), (w[1] - wo).abs()];
                    let mut dt = span.abs();
                    for i in 0..2 {
                        let rem = budget.allowed[i] - budget.used[i];
                        dt = dt.min(rem / (psid[i] * reach[i]));
                    }
                    let rem = budget.allowed[2] - budget.used[2];
                    dt = dt.min(rem / (psid[0] * reach[0] + psid[1] * reach[1]));
                    if matches!(path, Path::Exact) {
                        if self.is_gripper() {
                            for v in ud {
                                dt = dt.min(self.du / v.abs());
                            }
                        }
                        if m2 > 0.0 {
                            let kmin = cur.cp[0].k().min(cur.cp[1].k());
                            dt = dt.min((2.0 * self.du * kmin / m2).sqrt());
                        }
                    }
                    let dt_min = 1e-13 * (1.0 + cur.st.t.abs());
                    if !(dt > dt_min) {
                        dt = dt_min;
                    }
                    loop {
                        attempts += 1;
                        if attempts > MAX_STEP_ATTEMPTS {
                            return Err(KinematicsError::TooManySteps {
                                t: cur.st.t,
                                steps: MAX_STEP_ATTEMPTS,
                            });
                        }
                        let t_next = if dt >= span.abs() * (1.0 - 1e-12) {
                            e
                        } else {
                            cur.st.t + dir * dt
                        };
                        let shrinkable = dt > 2.0 * dt_min;
                        let next = match self.propagate(&drive, &r, &cur, t_next, path, mid) {
                            Ok(n) => n,
                            Err(StepFail::TooFar) if shrinkable => {
                                dt *= 0.5;
                                continue;
                            }
                            Err(StepFail::TooFar) => {
                                return Err(self.stall_error(&cur, t_next, "contact continuation"));
                            }
                            Err(StepFail::Error(err)) => {
                                return Err(self.refine(&drive, &r, &cur, t_next, path, mid, err));
                            }
                        };
                        // Motion of each finger relative to the object bounds how much any
                        // clearance can shrink: the finger turns about its contact by dpsi.
                        let dpsi = [
                            ((next.st.theta - cur.st.theta)
                                - (next.st.theta_object - cur.st.theta_object))
                                .abs(),
                            ((next.st.theta_bar - cur.st.theta_bar)
                                - (next.st.theta_object - cur.st.theta_object))
                                .abs(),
                        ];
                        let inc = [
                            dpsi[0] * reach[0],
                            dpsi[1] * reach[1],
                            dpsi[0] * reach[0] + dpsi[1] * reach[1],
                        ];
                        let over = (0..3).any(|j| budget.used[j] + inc[j] > budget.allowed[j]);
                        let too_far = matches!(path, Path::Exact)
                            && self.is_gripper()
                            && ((next.st.u - cur.st.u).abs() > 2.0 * self.du
                                || (next.st.u_bar - cur.st.u_bar).abs() > 2.0 * self.du);
                        if (over || too_far) && shrinkable {
                            dt *= 0.5;
                            continue;
                        }
                        if let Err(err) = self.check_step(&cur, &next, path, &mut budget, inc) {
                            return Err(self.refine(&drive, &r, &cur, t_next, path, mid, err));
                        }
                        cur = next;
                        break;
                    }
                }
            }
            out.push(cur.st);
        }
        Ok(out)
    }

    /// Checks of one accepted step: the contact condition along the way, the singularity, and
    /// the collision checks whose budget ran low.
    fn check_step(
        &self,
        cur: &Snap,
        next: &Snap,
        path: Path,
        budget: &mut Budget,
        inc: [f64; 3],
    ) -> Result<(), KinematicsError> {
        // The exact Prescribed solve already scanned the contact condition along the way.
        let scanned = matches!(path, Path::Exact) && !self.is_gripper();
        if !scanned {
            self.scan_contacts(cur, next)?;
        }
        if self.is_gripper() {
            self.check_singular(next, cur.terms.map(|g| g.denominator()))?;
        }
        for (used, add) in budget.used.iter_mut().zip(inc) {
            *used += add;
        }
        for i in 0..2 {
            if budget.allowed[i] - budget.used[i] <= 0.25 * budget.allowed[i] {
                let c = self.check_object(next, i)?;
                budget.allowed[i] = (0.9 * (c + self.tol)).max(BUDGET_FLOOR * self.tol);
                budget.used[i] = 0.0;
            }
        }
        if budget.allowed[2] - budget.used[2] <= 0.25 * budget.allowed[2] {
            let gap = self.check_gap(next)?;
            budget.allowed[2] =
                (0.9 * (gap - self.options.min_finger_gap)).max(BUDGET_FLOOR * self.tol);
            budget.used[2] = 0.0;
        }
        Ok(())
    }

    /// The contact condition at points spaced at most `du` between two states.
    fn scan_contacts(&self, cur: &Snap, next: &Snap) -> Result<(), KinematicsError> {
        let t = next.st.t;
        let r = Reference {
            u: [cur.st.u, cur.st.u_bar],
            s: [cur.st.s, cur.st.s_bar],
            phi_a: [0.0; 2],
            phi_b: [0.0; 2],
            theta: [0.0; 3],
        };
        for i in 0..2 {
            let k_end = next.cp[i].k();
            if !(k_end > self.options.contact_margin) {
                return Err(KinematicsError::ContactLost {
                    t,
                    finger: finger_of(i),
                    relative_curvature: k_end,
                });
            }
            let (a, b) = (cur.cp[i].u, next.cp[i].u);
            let n = ((b - a).abs() / self.du).ceil() as usize;
            for j in 1..n {
                let u = a + (b - a) * j as f64 / n as f64;
                let k = self.cp(i, &r, u).k();
                if !(k > self.options.contact_margin) {
                    return Err(KinematicsError::ContactLost {
                        t,
                        finger: finger_of(i),
                        relative_curvature: k,
                    });
                }
            }
        }
        Ok(())
    }

    /// Narrows a failure found on the step from `cur` to `t_fail` down to its first time, by
    /// bisection on "the step to `t` passes every check"; returns the error seen nearest to the
    /// boundary.
    #[allow(clippy::too_many_arguments)]
    fn refine(
        &self,
        drive: &Drive,
        r: &Reference,
        cur: &Snap,
        t_fail: f64,
        path: Path,
        mid: f64,
        mut err: KinematicsError,
    ) -> KinematicsError {
        let (mut good, mut bad) = (cur.st.t, t_fail);
        for _ in 0..64 {
            if (bad - good).abs() <= 1e-13 * (1.0 + bad.abs()) {
                break;
            }
            let tm = 0.5 * (good + bad);
            let result = match self.propagate(drive, r, cur, tm, path, mid) {
                Ok(next) => {
                    let scanned = matches!(path, Path::Exact) && !self.is_gripper();
                    let scan = if scanned {
                        Ok(())
                    } else {
                        self.scan_contacts(cur, &next)
                    };
                    scan.and_then(|_| {
                        if self.is_gripper() {
                            self.check_singular(&next, cur.terms.map(|g| g.denominator()))?;
                        }
                        self.check_state(&next).map(|_| ())
                    })
                }
                Err(StepFail::Error(e)) => Err(e),
                Err(StepFail::TooFar) => Err(KinematicsError::NoConvergence {
                    what: "contact continuation",
                    t: tm,
                }),
            };
            match result {
                Ok(()) => good = tm,
                Err(e) => {
                    bad = tm;
                    err = e;
                }
            }
        }
        err
    }

    /// The state at `t` from `cur` (same segment between breakpoints).
    fn propagate(
        &self,
        drive: &Drive,
        r: &Reference,
        cur: &Snap,
        t: f64,
        path: Path,
        mid: f64,
    ) -> Result<Snap, StepFail> {
        match path {
            Path::Exact if self.is_gripper() => self.step_gripper(drive, r, cur, t, mid),
            Path::Exact => self.step_prescribed(drive, r, cur, t),
            Path::Ode { rtol, atol } => self.step_ode(drive, r, cur, t, mid, rtol, atol),
        }
    }

    fn step_prescribed(
        &self,
        drive: &Drive,
        r: &Reference,
        cur: &Snap,
        t: f64,
    ) -> Result<Snap, StepFail> {
        let ang = drive.angles(t);
        let mut cp = cur.cp;
        for i in 0..2 {
            // Equation (10): h_i(u) = (theta_object - theta_object_r) - (theta_i - theta_i_r).
            let c = (ang[2] - r.theta[2]) - (ang[i] - r.theta[i]);
            match self.solve_monotone(i, r, &cur.cp[i], c) {
                Solve::Root(x) => cp[i] = x,
                Solve::Lost { k } => {
                    return Err(StepFail::Error(KinematicsError::ContactLost {
                        t,
                        finger: finger_of(i),
                        relative_curvature: k,
                    }));
                }
            }
        }
        let st = State {
            t,
            u: cp[0].u,
            u_bar: cp[1].u,
            s: cp[0].s,
            s_bar: cp[1].s,
            theta: ang[0],
            theta_bar: ang[1],
            theta_object: ang[2],
        };
        Ok(Snap {
            st,
            cp,
            terms: None,
        })
    }

    /// Solves `h_i(u) = c` from the contact `start` by Newton's method with steps of at most
    /// `du`, checking the contact condition at every iterate: the iterates chain from the start
    /// to the root, so the condition is checked at least every `du` along the way. A bracket is
    /// kept once the root is passed, and steps that leave it bisect instead.
    fn solve_monotone(&self, i: usize, r: &Reference, start: &Cp, c: f64) -> Solve {
        let margin = self.options.contact_margin;
        let g = |x: &Cp| r.h(i, x) - c;
        let g0 = g(start);
        if g0 == 0.0 {
            return Solve::Root(*start);
        }
        // `before` is the last iterate known to lie before the root (same sign as g0, valid
        // contact); `after` the nearest one past it, once found.
        let mut before = *start;
        let mut g_before = g0;
        let mut after: Option<Cp> = None;
        let mut x = *start;
        let mut gx = g0;
        let max_iter = 64 + (1e7 as usize);
        for _ in 0..max_iter {
            let k = x.k();
            let mut un = x.u - gx / k;
            let step = un - x.u;
            if step.abs() > self.du {
                un = x.u + self.du.copysign(step);
            }
            if let Some(a) = &after {
                let (lo, hi) = if before.u < a.u {
                    (before.u, a.u)
                } else {
                    (a.u, before.u)
                };
                if !(un > lo && un < hi) {
                    un = 0.5 * (before.u + a.u);
                }
            }
            let moved = (un - x.u).abs();
            let xn = self.cp(i, r, un);
            let gn = g(&xn);
            if !(xn.k() > margin) {
                if gn.signum() == g0.signum() && gn != 0.0 {
                    // The condition fails before the root is reached.
                    return Solve::Lost { k: xn.k() };
                }
                // Past the root: the root lies between `before` and `xn`; keep the valid side.
                let mut bad = xn;
                let mut ok = before;
                for _ in 0..60 {
                    let m = self.cp(i, r, 0.5 * (ok.u + bad.u));
                    if m.k() > margin {
                        if g(&m).signum() != g0.signum() {
                            after = Some(m);
                            break;
                        }
                        ok = m;
                    } else {
                        bad = m;
                    }
                    if (bad.u - ok.u).abs() <= 4.0 * f64::EPSILON * (1.0 + ok.u.abs()) {
                        return Solve::Lost { k: bad.k() };
                    }
                }
                before = ok;
                g_before = g(&ok);
                let Some(a) = after else {
                    return Solve::Lost { k: bad.k() };
                };
                x = if g_before.abs() < g(&a).abs() {
                    before
                } else {
                    a
                };
                gx = g(&x);
                continue;
            }
            if gn == 0.0 {
                return Solve::Root(xn);
            }
            if gn.signum() == g0.signum() {
                before = xn;
                g_before = gn;
            } else {
                after = Some(xn);
            }
            x = xn;
            gx = gn;
            let width = after.map_or(f64::INFINITY, |a| (a.u - before.u).abs());
            let tol = 2.0 * f64::EPSILON * (1.0 + un.abs());
            if moved <= tol || width <= tol {
                // Return the better of the two bracket ends.
                return match after {
                    Some(a) if g(&a).abs() < g_before.abs() => Solve::Root(a),
                    Some(_) => Solve::Root(before),
                    None => Solve::Root(x),
                };
            }
        }
        Solve::Lost { k: x.k() }
    }

    fn step_gripper(
        &self,
        drive: &Drive,
        r: &Reference,
        cur: &Snap,
        t: f64,
        mid: f64,
    ) -> Result<Snap, StepFail> {
        let ang = drive.angles(t);
        let d1 = ang[0] - r.theta[0];
        let d2 = ang[1] - r.theta[1];
        let (_, _, ud) = self.rates_at(drive, cur, mid);
        let dt = t - cur.st.t;
        let mut x = [cur.st.u + ud[0] * dt, cur.st.u_bar + ud[1] * dt];
        for k in 0..2 {
            if !x[k].is_finite() || (x[k] - cur.cp[k].u).abs() > 2.0 * self.du {
                x[k] = cur.cp[k].u + (2.0 * self.du).copysign(ud[k] * dt);
            }
        }
        let scale = 1.0 + cur.st.u.abs() + cur.st.u_bar.abs();
        let mut cp = [self.cp(0, r, x[0]), self.cp(1, r, x[1])];
        let mut converged = false;
        for _ in 0..40 {
            let terms = Self::terms(&cp).ok_or(StepFail::TooFar)?;
            let h1 = r.h(0, &cp[0]);
            let h2 = r.h(1, &cp[1]);
            let theta_o = r.theta[2] + h1 + d1;
            let g1 = h2 + d2 - h1 - d1;
            let g2 = wrap_pi(theta_o + terms.g.y.atan2(terms.g.x));
            let (k1, k2) = (cp[0].k(), cp[1].k());
            // J = [[-K1, K2], [K1 (1 + A), K2 B]], det = -K1 K2 (1 + A + B).
            let (j11, j12, j21, j22) = (-k1, k2, k1 * (1.0 + terms.a), k2 * terms.b);
            let det = j11 * j22 - j12 * j21;
            if !(det.abs() > 0.0 && det.is_finite()) {
                return Err(StepFail::Error(KinematicsError::Singular {
                    t,
                    denominator: terms.denominator(),
                }));
            }
            let dx0 = -(j22 * g1 - j12 * g2) / det;
            let dx1 = -(-j21 * g1 + j11 * g2) / det;
            if !(dx0.abs() <= 2.0 * self.du && dx1.abs() <= 2.0 * self.du) {
                return Err(StepFail::TooFar);
            }
            x = [x[0] + dx0, x[1] + dx1];
            cp = [self.cp(0, r, x[0]), self.cp(1, r, x[1])];
            if dx0.abs() + dx1.abs() <= 8.0 * f64::EPSILON * scale {
                converged = true;
                break;
            }
        }
        if !converged {
            return Err(StepFail::TooFar);
        }
        let terms = Self::terms(&cp);
        let theta_o = r.theta[2] + r.h(0, &cp[0]) + d1;
        let st = State {
            t,
            u: cp[0].u,
            u_bar: cp[1].u,
            s: cp[0].s,
            s_bar: cp[1].s,
            theta: ang[0],
            theta_bar: ang[1],
            theta_object: theta_o,
        };
        Ok(Snap { st, cp, terms })
    }

    /// The ODE path from `cur` to `t`: Dop853 runs that stop after the first step carrying a
    /// contact across a knot of a spline (a curvature corner, see `knots`), locate the crossing
    /// and restart there, so that no step straddles a corner (as no step straddles a `Steps`
    /// breakpoint).
    #[allow(clippy::too_many_arguments)]
    fn step_ode(
        &self,
        drive: &Drive,
        r: &Reference,
        cur: &Snap,
        t: f64,
        mid: f64,
        rtol: f64,
        atol: f64,
    ) -> Result<Snap, StepFail> {
        let run = OdeRun {
            drive,
            r,
            mid,
            rtol,
            atol,
        };
        let knot_stop = self.knots.iter().any(|k| !k.is_empty());
        let mut x = cur.st.t;
        let mut y = Vector4::new(cur.st.u, cur.st.u_bar, cur.st.theta_object, cur.st.t);
        let mut last_d = cur.terms.map(|g| g.denominator());
        let mut crossings = 0usize;
        loop {
            match self.ode_run(&run, cur, x, y, t, last_d, knot_stop)? {
                Run::Reached(y_end) => {
                    return Ok(self.snap(r, ode_state(drive, r, t, &y_end, self.is_gripper())));
                }
                Run::Knot(c) => {
                    crossings += 1;
                    if crossings > MAX_KNOT_CROSSINGS {
                        return Err(StepFail::Error(KinematicsError::NoConvergence {
                            what: "knot crossing location",
                            t: c.xc,
                        }));
                    }
                    let (xs, mut ys) = self.locate_knot(&run, cur, &c)?;
                    ys[3] = xs;
                    x = xs;
                    y = ys;
                    last_d = self.ode_denominator(r, &y);
                }
            }
        }
    }

    /// Finds the time a contact reaches the knot of `c` (to within half the knot slack of its
    /// position) by Newton's method in time, each iterate integrated from the latest point
    /// known to lie before the knot and kept inside the bracket the crossing step gives.
    fn locate_knot(
        &self,
        run: &OdeRun,
        cur: &Snap,
        c: &KnotCrossing,
    ) -> Result<(f64, Vector4<f64>), StepFail> {
        let pos = |y: &Vector4<f64>| ode_position(run.r, c.comp, y);
        let before = (pos(&c.yp) - c.q).signum();
        let (mut xb, mut yb) = (c.xp, c.yp);
        let (mut xa, mut ya) = (c.xc, c.yc);
        let (pb, pa) = (pos(&yb), pos(&ya));
        let mut tau = xb + (xa - xb) * (c.q - pb) / (pa - pb);
        for _ in 0..60 {
            let (lo, hi) = (xb.min(xa), xb.max(xa));
            if !(tau > lo && tau < hi) {
                tau = 0.5 * (xb + xa);
                if !(tau > lo && tau < hi) {
                    // The bracket is down to rounding: restart just past the knot.
                    break;
                }
            }
            let last_d = self.ode_denominator(run.r, &yb);
            let Run::Reached(y) = self.ode_run(run, cur, xb, yb, tau, last_d, false)? else {
                return Err(StepFail::TooFar);
            };
            let g = pos(&y) - c.q;
            if g.abs() <= 0.5 * c.slack {
                return Ok((tau, y));
            }
            if g.signum() == before {
                xb = tau;
                yb = y;
            } else {
                xa = tau;
                ya = y;
            }
            let (ud, _, _) = self.ode_rhs(run, &y);
            let rate = match c.comp {
                0 => ud[0],
                1 => ud[1],
                2 => -ud[0],
                _ => -ud[1],
            };
            tau -= g / rate;
        }
        Ok((xa, ya))
    }

    /// One Dop853 run from `(x0, y0)` to `t`; with `knot_stop`, it stops after the first step
    /// that carries a contact across a knot.
    #[allow(clippy::too_many_arguments)]
    fn ode_run(
        &self,
        run: &OdeRun,
        cur: &Snap,
        x0: f64,
        y0: Vector4<f64>,
        t: f64,
        last_d: Option<f64>,
        knot_stop: bool,
    ) -> Result<Run, StepFail> {
        let r = run.r;
        let crossing = Cell::new(None);
        let sys = OdeSystem {
            rolling: self,
            run,
            last_d,
            knot_stop,
            prev: (x0, y0),
            crossing: &crossing,
        };
        if (t - x0).abs() <= 1e-12 * (1.0 + t.abs()) {
            // A sliver between a breakpoint and a sample time that rounding put next to it: one
            // Euler step is exact to rounding there, and Dop853 would refuse the step size.
            let mut dy = Vector4::zeros();
            sys.system(x0, &y0, &mut dy);
            return Ok(Run::Reached(y0 + dy * (t - x0)));
        }
        let mut solver = Dop853::new(sys, x0, t, t - x0, y0, run.rtol, run.atol);
        solver.set_output(OutputType::Sparse);
        let res = solver.integrate();
        let ys = solver.y_out();
        let xs = solver.x_out();
        let (Some(&y), Some(&x_last)) = (ys.last(), xs.last()) else {
            return Err(StepFail::Error(KinematicsError::NoConvergence {
                what: "Dop853 integration",
                t,
            }));
        };
        if let Some(c) = crossing.get() {
            return Ok(Run::Knot(c));
        }
        let fail = {
            // The system was moved into the solver; re-check the last output ourselves.
            let st = State {
                t: x_last,
                u: y[0],
                u_bar: y[1],
                s: r.s[0] - (y[0] - r.u[0]),
                s_bar: r.s[1] - (y[1] - r.u[1]),
                ..cur.st
            };
            let snap = self.snap(r, st);
            let mut e = None;
            for i in 0..2 {
                let k = snap.cp[i].k();
                if !(k > self.options.contact_margin) {
                    e = Some(KinematicsError::ContactLost {
                        t: x_last,
                        finger: finger_of(i),
                        relative_curvature: k,
                    });
                    break;
                }
            }
            e
        };
        if let Some(e) = fail {
            return Err(StepFail::Error(e));
        }
        if res.is_err() {
            return Err(StepFail::Error(self.stall_error(
                cur,
                x_last,
                "Dop853 integration",
            )));
        }
        if x_last != t && (x_last - t).abs() > 1e-12 * (1.0 + t.abs()) {
            // Stopped early by the event check in `solout` (singularity).
            let st = State {
                t: x_last,
                u: y[0],
                u_bar: y[1],
                s: r.s[0] - (y[0] - r.u[0]),
                s_bar: r.s[1] - (y[1] - r.u[1]),
                ..cur.st
            };
            let snap = self.snap(r, st);
            return Err(StepFail::Error(KinematicsError::Singular {
                t: x_last,
                denominator: snap.terms.map_or(f64::NAN, |g| g.denominator()),
            }));
        }
        Ok(Run::Reached(y))
    }

    /// The gripper's `1 + A + B` at an ODE vector (`None` under `Prescribed`).
    fn ode_denominator(&self, r: &Reference, y: &Vector4<f64>) -> Option<f64> {
        if !self.is_gripper() {
            return None;
        }
        let cp = [self.cp(0, r, y[0]), self.cp(1, r, y[1])];
        Self::terms(&cp).map(|g| g.denominator())
    }

    /// Equations (4) to (8) at the ODE vector `y = (u, u_bar, theta_object, t)`: the contact
    /// rates, the object's rate and (under `Gripper`) the terms behind it.
    fn ode_rhs(&self, run: &OdeRun, y: &Vector4<f64>) -> ([f64; 2], f64, Option<GripperTerms>) {
        let cp = [self.cp(0, run.r, y[0]), self.cp(1, run.r, y[1])];
        let w = run.drive.rates(y[3], run.mid);
        let (wo, terms) = if self.is_gripper() {
            let terms = Self::terms(&cp);
            (
                terms.map_or(0.0, |g| (g.a * w[0] + g.b * w[1]) / g.denominator()),
                terms,
            )
        } else {
            (w[2], None)
        };
        // Past a lost contact the rates do not exist; keep them finite so that the step is
        // completed and the event check rejects it.
        let floor = self.options.contact_margin.max(1e-300);
        let k = [cp[0].k().max(floor), cp[1].k().max(floor)];
        ([(wo - w[0]) / k[0], (wo - w[1]) / k[1]], wo, terms)
    }

    /// The knots a position component of the ODE vector can cross and their period:
    /// components 0 and 1 are the contacts on the fingers, 2 and 3 those on the object.
    fn knot_set(&self, comp: usize) -> (&[f64], f64) {
        match comp {
            0 => (&self.knots[1], self.hand.finger.perimeter()),
            1 => (&self.knots[2], self.hand.finger_bar.perimeter()),
            _ => (&self.knots[0], self.hand.object.perimeter()),
        }
    }
}

/// The most knot crossings one ODE step may locate: a legitimate step crosses a few.
const MAX_KNOT_CROSSINGS: usize = 10_000;

/// Position component `comp` of the ODE vector: `u`, `u_bar`, `s`, `s_bar`.
fn ode_position(r: &Reference, comp: usize, y: &Vector4<f64>) -> f64 {
    match comp {
        0 => y[0],
        1 => y[1],
        2 => r.s[0] - (y[0] - r.u[0]),
        _ => r.s[1] - (y[1] - r.u[1]),
    }
}

/// The state at `t` from the ODE vector `(u, u_bar, theta_object, t)`: the object contacts follow
/// from `s = s0 - (u - u0)` and the rotations from the closed-form profile angles (the object's
/// only under `Prescribed`; under `Gripper` it is integrated).
fn ode_state(drive: &Drive, r: &Reference, t: f64, y: &Vector4<f64>, gripper: bool) -> State {
    let ang = drive.angles(t);
    State {
        t,
        u: y[0],
        u_bar: y[1],
        s: r.s[0] - (y[0] - r.u[0]),
        s_bar: r.s[1] - (y[1] - r.u[1]),
        theta: ang[0],
        theta_bar: ang[1],
        theta_object: if gripper { y[2] } else { ang[2] },
    }
}

/// What one ODE run integrates with.
struct OdeRun<'a> {
    drive: &'a Drive<'a>,
    r: &'a Reference,
    mid: f64,
    rtol: f64,
    atol: f64,
}

/// A Dop853 step that carried position component `comp` across the knot at `q` (unwrapped).
#[derive(Debug, Clone, Copy)]
struct KnotCrossing {
    comp: usize,
    q: f64,
    /// The knot slack of that curve (length).
    slack: f64,
    /// The step's start, before the knot.
    xp: f64,
    yp: Vector4<f64>,
    /// The step's end, past it.
    xc: f64,
    yc: Vector4<f64>,
}

/// The outcome of one ODE run.
enum Run {
    /// The end time was reached with this ODE vector.
    Reached(Vector4<f64>),
    /// Stopped after a step across a knot.
    Knot(KnotCrossing),
}

/// Equations (4) to (8) for Dop853: `y = (u, u_bar, theta_object, t)`.
///
/// Time is carried as a state component with rate 1 (the system is made autonomous) because
/// ode_solvers 0.6.2's DOP853 tableau has `c12 = 0` where Hairer's has `c12 = 1`: stage 12 of
/// a time-dependent system is evaluated at the wrong time, an O(h) error that its step control
/// answers with tiny steps (measured: 659 steps instead of 1 over 0.01 s with a `Sine` rate,
/// and a 1e-9 error at rtol 1e-12). An autonomous system only sees the `a` coefficients.
struct OdeSystem<'a> {
    rolling: &'a Rolling,
    run: &'a OdeRun<'a>,
    last_d: Option<f64>,
    /// Stop after a step across a knot (and record it in `crossing`).
    knot_stop: bool,
    /// The last accepted step's end.
    prev: (f64, Vector4<f64>),
    crossing: &'a Cell<Option<KnotCrossing>>,
}

impl System<f64, Vector4<f64>> for OdeSystem<'_> {
    fn system(&self, _t: f64, y: &Vector4<f64>, dy: &mut Vector4<f64>) {
        let (ud, wo, _) = self.rolling.ode_rhs(self.run, y);
        dy[0] = ud[0];
        dy[1] = ud[1];
        dy[2] = wo;
        dy[3] = 1.0;
    }

    fn solout(&mut self, t: f64, y: &Vector4<f64>, _dy: &Vector4<f64>) -> bool {
        let rl = self.rolling;
        let r = self.run.r;
        let cp = [rl.cp(0, r, y[0]), rl.cp(1, r, y[1])];
        if !(cp[0].k() > rl.options.contact_margin && cp[1].k() > rl.options.contact_margin) {
            return true;
        }
        if rl.is_gripper() {
            let d = Rolling::terms(&cp).map_or(f64::NAN, |g| g.denominator());
            let flipped = self.last_d.is_some_and(|b| b.signum() != d.signum());
            if !(d.abs() > rl.options.singular_tolerance) || flipped {
                return true;
            }
            self.last_d = Some(d);
        }
        if self.knot_stop {
            let (xp, yp) = self.prev;
            // The crossing met first along the step (by linear interpolation), of all four
            // contact positions.
            let mut first: Option<(f64, KnotCrossing)> = None;
            for comp in 0..4 {
                let (knots, period) = rl.knot_set(comp);
                let a = ode_position(r, comp, &yp);
                let b = ode_position(r, comp, y);
                let slack = KNOT_SLACK * period;
                if let Some(q) = first_crossing(knots, period, a, b, slack) {
                    let frac = (q - a) / (b - a);
                    if first.as_ref().is_none_or(|(f, _)| frac < *f) {
                        first = Some((
                            frac,
                            KnotCrossing {
                                comp,
                                q,
                                slack,
                                xp,
                                yp,
                                xc: t,
                                yc: *y,
                            },
                        ));
                    }
                }
            }
            if let Some((_, c)) = first {
                self.crossing.set(Some(c));
                return true;
            }
            self.prev = (t, *y);
        }
        false
    }
}

fn check_finite_state(st: &State) -> Result<(), KinematicsError> {
    for (name, v) in [
        ("t", st.t),
        ("u", st.u),
        ("u_bar", st.u_bar),
        ("s", st.s),
        ("s_bar", st.s_bar),
        ("theta", st.theta),
        ("theta_bar", st.theta_bar),
        ("theta_object", st.theta_object),
    ] {
        if !v.is_finite() {
            return Err(KinematicsError::InvalidRequest(format!(
                "state.{name} = {v} must be finite"
            )));
        }
    }
    Ok(())
}

fn check_direction(times: &[f64], t0: f64) -> Result<bool, KinematicsError> {
    Ok(match times.last() {
        Some(&t) if t.is_finite() => t >= t0,
        Some(&t) => {
            return Err(KinematicsError::InvalidRequest(format!(
                "time {t} is not finite"
            )));
        }
        None => true,
    })
}

fn check_times(times: &[f64], t0: f64, forward: bool) -> Result<(), KinematicsError> {
    let mut prev = t0;
    for (k, &t) in times.iter().enumerate() {
        let ordered = if forward { t >= prev } else { t <= prev };
        if !t.is_finite() || !ordered {
            return Err(KinematicsError::InvalidRequest(format!(
                "times[{k}] = {t} must be finite and {} (previous {prev})",
                if forward {
                    "not before the previous time"
                } else {
                    "not after the previous time"
                }
            )));
        }
        prev = t;
    }
    Ok(())
}

fn check_tolerances(rtol: f64, atol: f64) -> Result<(), KinematicsError> {
    if !(rtol.is_finite() && rtol > 0.0 && atol.is_finite() && atol > 0.0) {
        return Err(KinematicsError::InvalidRequest(format!(
            "ODE tolerances must be positive and finite, got rtol = {rtol}, atol = {atol}"
        )));
    }
    Ok(())
}
