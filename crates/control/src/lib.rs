//! # rollgrasp-control: from a localized hand to an antipodal grasp
//!
//! The layer of the paper's section 4. Once the fingers have localized themselves on the
//! object (the estimation layer), they keep rolling, now under control, until both contacts
//! reach a pair of antipodal points at the same time, where squeezing holds the object. This
//! crate decides where to go and how to steer; the simulation layer runs the loop.
//!
//! * **Where**: [`GraspPlanner`] (or [`plan_grasp`]) examines every antipodal pair, both
//!   assignments of the fingers to its ends and both directions of travel of each contact,
//!   keeps the candidates whose whole paths keep the contact condition, keep the fingers apart
//!   and out of the object, and whose chord runs inside the object, and picks the one reached
//!   soonest under a limit on the fingers' angular speed relative to the object. The
//!   [`GraspPlan`] says why, and lists every alternative with its time and [`Rejection`].
//! * **The object's rate**: [`ObjectRateEstimator`] differences the object's orientation, which
//!   follows from a finger's rotation and its contacts (`Prescribed`), or evaluates the gripper
//!   model at the estimated contacts (`Gripper`); its documentation gives the method.
//! * **How**: two [`ControlLaw`]s, [`OpenLoop`] (the paper's law, corrected to move from the
//!   present contacts to the targets) and [`Feedback`] (time to go on the tactile readings,
//!   so errors do not accumulate). A law sees only [`Observation`]s, what a hand would
//!   sense, plus the plan and the localization ([`ControlStart`]); never the simulator's state.
//! * **Did it work**: [`check_grasp`] tests the final contacts: normals opposite within a
//!   tolerance, chord inside both friction cones.
//!
//! Conventions: `s` is the arc-length position of a contact on the object, `u` on a finger,
//! each counter-clockwise on its own boundary, barred for finger 2; rolling without slipping
//! moves them by `ds/dt = -du/dt = (omega - omega_object) / (k_alpha(u) + k_beta(s))` (the
//! paper's equations (7) and (8)), so a contact exists only while `k_alpha(u) + k_beta(s) > 0`.
//! Every position a law keeps is unwrapped (followed continuously); readings come in wrapped,
//! as a sensor reports them, and are unwrapped by the shortest step ([`ContactTracker`]).
//! Errors are [`ControlError`]s and rejections [`Rejection`]s, each with a stable `code()`.
//!
//! The shapes come as the geometry layer's [`Hand`](rollgrasp_geometry::Hand) (the same
//! value the simulator is built from), and the finger poses and relative curvatures are the
//! kinematics layer's formulas, so the controller and the simulator cannot disagree about the
//! geometry; what they must never share is the state.
//!
//! ## Example
//!
//! Plan a grasp on an ellipse and roll there with the feedback law, against an exact
//! stand-in for the hand: disk fingers on an ellipse turning at a constant rate.
//!
//! ```
//! use rollgrasp_control::*;
//! use rollgrasp_geometry::{Curve, ShapeSpec, periodic_distance, wrap};
//! use rollgrasp_geometry::Hand;
//!
//! let object = ShapeSpec::Ellipse { a: 2.0, b: 1.0 }.build()?;
//! let disk = ShapeSpec::Disk { radius: 0.4 }.build()?;
//! let hand = Hand { object, finger: disk.clone(), finger_bar: disk };
//! let (l, lf) = (hand.object.perimeter(), hand.finger.perimeter());
//!
//! // Localized contacts at the control start (here: the truth).
//! let (mut u, mut u_bar, mut s, mut s_bar) = (0.0, 0.0, 1.0, 6.0);
//! let contacts = ContactEstimate { u, u_bar, s, s_bar };
//! let plan = plan_grasp(&hand, &contacts, &PlanOptions::default())?;
//!
//! let start = ControlStart { contacts, omega_object: Some(-0.4) };
//! let options = ControlOptions::default();
//! let mut law = Feedback::new(&hand, &plan, &start, ObjectMotion::Prescribed, &options)?;
//! let dt = law.period();
//! let (mut theta, mut theta_bar) = (0.0, 0.0);
//! let steps = (law.tau() / dt).round() as usize;
//! for k in 0..steps {
//!     let (t, u_w, u_bar_w) = (k as f64 * dt, wrap(u, lf), wrap(u_bar, lf));
//!     let obs = Observation { t, u: u_w, u_bar: u_bar_w, theta, theta_bar };
//!     let cmd = law.command(&obs)?;
//!     // Disk fingers, object turning at -0.4 rad/s: for small steps the contact moves by
//!     // (omega - omega_object) dt / K (a crude stand-in for the kinematics layer).
//!     for (w, u, s) in [(cmd.omega, &mut u, &mut s), (cmd.omega_bar, &mut u_bar, &mut s_bar)] {
//!         let k = 2.5 + hand.object.curvature(*s);
//!         let d = (w + 0.4) * dt / k;
//!         *s += d;
//!         *u -= d;
//!     }
//!     theta += cmd.omega * dt;
//!     theta_bar += cmd.omega_bar * dt;
//! }
//! // The feedback absorbs the stand-in's first-order error.
//! let error = periodic_distance(s, plan.target.0, l)
//!     .max(periodic_distance(s_bar, plan.target.1, l));
//! assert!(error < 1e-3 * l, "error {error}");
//! let check = check_grasp(&hand.object, s, s_bar, &GraspCheckOptions::default())?;
//! assert!(check.holds, "{}", check.reason);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![deny(missing_docs)]

mod check;
mod contact;
mod error;
mod law;
mod plan;
mod rate;

pub use check::{GraspCheck, GraspCheckOptions, check_grasp};
pub use contact::{ContactEstimate, ContactTracker};
pub use error::ControlError;
pub use law::{
    Command, ControlKind, ControlLaw, ControlOptions, ControlStart, Feedback, Observation,
    OpenLoop, control_law,
};
pub use plan::{
    Candidate, GraspPlan, GraspPlanner, PairTarget, PlanOptions, Rejection, RejectionCounts,
    RejectionKind, plan_grasp,
};
pub use rate::{ObjectMotion, ObjectRateEstimator, gripper_coefficients, object_orientation};

/// The most control periods a law runs to reach its targets (`tau * rate_hz`, rounded up):
/// `10^6`, 83 minutes at the default 200 Hz. A law refuses a longer run with
/// [`ControlError::TooManySteps`] before it starts, so no option or plan can make a caller
/// loop or allocate without bound.
pub const MAX_CONTROL_STEPS: usize = 1_000_000;
