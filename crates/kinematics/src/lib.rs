//! # rollgrasp-kinematics: two fingers rolling on a planar object
//!
//! The second layer of rollgrasp, on top of [`rollgrasp_geometry`]: how the contacts of two
//! fingers move on an object's boundary when everything rolls without slipping (the paper's
//! sections 2 and 3). It knows curves, time and angular velocities; it knows nothing about
//! sensors, noise, estimation or files beyond the serde forms of its inputs.
//!
//! ## Pieces
//!
//! * [`finger_pose_in_object`], [`relative_curvature`], [`contact_rates`]: one contact.
//!   A finger touching the object with its point `alpha(u)` at the object's `beta(s)` sits at
//!   orientation `psi = phi_beta(s) - phi_alpha(u) + pi` and origin
//!   `p = beta(s) - R(psi) alpha(u)`; the contact moves by `du/dt = -ds/dt =
//!   (omega_object - omega) / (k_alpha + k_beta)` (equations 4 to 8) and exists only while
//!   `k_alpha + k_beta > 0`.
//! * [`Profile`] (`Constant`, `Sine`, `Steps`) and [`Motion`]: who turns how. `Prescribed`
//!   gives all three angular velocities (the paper's simulation); `Gripper` pins finger 1's
//!   origin at the world origin and slides finger 2's on the positive x-axis, and the object's
//!   rate follows in closed form, [`gripper_omega_object`] (`1 + A + B = 0` is an error). A
//!   [`Steps`] list keeps running sums of its durations and rotations, so a profile is
//!   evaluated in time logarithmic in its number of steps.
//! * [`Rolling`]: the simulator. [`Rolling::exact`] gives exact configurations at any times,
//!   [`Rolling::integrate`] the ODE path, [`Rolling::advance`] one step with held rates (what a
//!   controller does), [`Rolling::poses`] the world poses.
//! * [`KinematicsError`]: why a motion stops or a description is refused, each variant with a
//!   stable machine-readable [`code`](KinematicsError::code); a motion failure comes
//!   [`Located`](KinematicsError::Located), with both contacts' [`FailurePlace`] on the object.
//!
//! ## Method
//!
//! **Exact path** (module `rolling::exact`). Equation (10) fixes each contact from the
//! rotations alone: for a finger, `h(u) = Phi_alpha(u0, u) - Phi_beta(s0, s0 - (u - u0))` must
//! equal `Delta theta_object - Delta theta`, and `h' = k_alpha + k_beta > 0` while the contact
//! is valid. The rotations are closed-form integrals of the profiles (`rolling::drive`), so
//! under `Prescribed` each contact is a monotone 1-D root, found by Newton steps of at most a
//! scan length (the contact condition is checked at every iterate, so at least every scan
//! length along the way) kept inside a bracket once the root is passed: exact to rounding.
//! Under `Gripper` the object's orientation is unknown; eliminating it leaves two equations in
//! `(u, u_bar)`, equation (10) between the fingers and the axis constraint
//! `theta_object + atan2(g_y, g_x) = 0`, whose Jacobian `[[-K1, K2], [K1 (1 + A), K2 B]]`
//! (determinant `-K1 K2 (1 + A + B)`) gives a Newton solve continued from step to step.
//!
//! **ODE path** (module `rolling::ode`). Equations (4) to (8) integrated by `ode_solvers`'
//! Dop853 (order 8, error controlled), piece by piece between sample times and `Steps`
//! breakpoints, so it lands exactly on both. It also stops wherever a contact crosses a knot of
//! a spline (object or finger, module `knots`), where the curvature has a corner: a step across
//! a corner is only second-order accurate and its error estimate can miss it (a 0.2 s step
//! across a knot leaves an 8.6e-9 error at rtol 1e-13). The crossing is located by Newton's
//! method in time on short integrations, and the integration restarts there. ode_solvers
//! 0.6.2's DOP853 tableau has `c12 = 0` where Hairer's has 1, which evaluates one stage of a
//! time-dependent system at the wrong time (659 steps instead of one over 0.01 s with a `Sine`
//! rate, and a 1e-9 error at rtol 1e-12); the system is therefore integrated in autonomous
//! form, time being a fourth state component.
//!
//! **Checks along the motion** (modules `rolling::stepper`, `rolling::checks`, `collide`). Both
//! paths march through the requested times by steps, and stop at the first time a contact
//! condition fails, a finger passes into the object away from its contact, the fingers touch,
//! or (under `Gripper`) the configuration is singular, with an error naming the time, the
//! finger and where both contacts are on the object then. Between two collision checks a finger can move, relative to the object, by at most
//! its rotation relative to the object times its diameter (it rolls about its contact), so
//! each check's clearance sets how far the motion may go before the next one (conservative
//! advancement). A failure is then narrowed down by bisection in time to its first instant.
//! For disk fingers a collision check is closed-form distances to the object's inscribed
//! polygon, skipping runs of vertices by bounding circles; other fingers use
//! [`rollgrasp_geometry::ShapeQuery`].
//!
//! ## Modules
//!
//! `contact` (one contact, the gripper's closed form), `profile` and `motion` (who turns how),
//! `rolling` (the simulator: `state` the types a caller gives and gets, `request` what a
//! request must satisfy, `drive` the rotations and rates a march follows, `evaluated` a state
//! with its contacts evaluated, `stepper` the march, `checks`, `exact`, `ode`), `collide` (the
//! collision measures), `knots` (the curvature corners of splines), `per_finger` (one value
//! per finger, indexed by [`rollgrasp_geometry::Finger`]), `error`.
//!
//! ## Example
//!
//! The paper's Figure 6: a concave spline object, two disks, constant rates.
//!
//! ```
//! use rollgrasp_geometry::{ClosedSpline, Curve, Disk, FIGURE6_POINTS, Shape};
//! use rollgrasp_kinematics::{Initial, Motion, Profile, Rolling, RollingOptions};
//! use rollgrasp_geometry::Hand;
//! use std::f64::consts::PI;
//!
//! let hand = Hand {
//!     object: Shape::ClosedSpline(ClosedSpline::new(&FIGURE6_POINTS)?),
//!     finger: Shape::Disk(Disk::new(0.4)?),
//!     finger_bar: Shape::Disk(Disk::new(0.4)?),
//! };
//! let initial = Initial { s: 2.44, s_bar: 6.41, u: 0.0, u_bar: 0.0, theta_object: 0.0 };
//! let motion = Motion::Prescribed {
//!     omega: Profile::Constant(PI / 4.0),
//!     omega_bar: Profile::Constant(3.0 * PI / 2.0),
//!     omega_object: Profile::Constant(-0.4),
//! };
//! let rolling = Rolling::new(hand, initial, motion, RollingOptions::default())?;
//! let states = rolling.exact(&[0.0, 1.5, 3.0])?;
//! let end = states[2];
//! assert!((end.u - -1.381661605975867).abs() < 1e-9);
//! // Rolling without slipping: the arc lengths traversed on finger and object are equal.
//! assert_eq!(end.s, 2.44 - end.u);
//! // Equation (10) for finger 1, exact to rounding.
//! let h = rolling.hand();
//! let residual = h.finger.total_curvature(0.0, end.u) - h.object.total_curvature(2.44, end.s)
//!     + end.theta
//!     - end.theta_object;
//! assert!(residual.abs() < 1e-12);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![deny(missing_docs)]
// `!(x > limit)` is deliberate throughout: a NaN must fail a check, never pass it.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

mod collide;
mod contact;
mod error;
mod knots;
mod motion;
mod per_finger;
mod profile;
mod rolling;

pub use contact::{
    GripperTerms, SINGULAR_TOLERANCE, contact_rates, finger_pose_in_object, gripper_omega_object,
    gripper_terms, relative_curvature,
};
pub use error::{FailurePlace, KinematicsError};
pub use motion::Motion;
pub use profile::{Profile, Steps};
pub use rolling::{Initial, Poses, Rolling, RollingOptions, State};
