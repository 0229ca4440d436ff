//! The kinematics layer's integration tests, in one binary:
//!
//! * `eq10`: the property suite of equation (10) on random hands and motions (what
//!   `cargo xtask proptest` runs);
//! * `errors`: contact loss and collisions stop a motion with an error naming the time and the
//!   finger;
//! * `figure6`: the paper's Figure 6 against an independent high-accuracy computation;
//! * `gripper`: the `Gripper` motion model.
//!
//! The hands come from `rollgrasp-test-support`; what only these suites share is below.

mod eq10;
mod errors;
mod figure6;
mod gripper;

use rollgrasp_geometry::Curve;
use rollgrasp_kinematics::{Initial, Motion, Profile, Rolling, State};

/// Equation (10)'s residuals between two states of one motion, finger 1's first:
/// `Phi_alpha(u_a, u_b) - Phi_beta(s_a, s_b) + (theta_b - theta_a) - (theta_object_b -
/// theta_object_a)`, zero when the fingers roll without slipping.
pub fn eq10_residuals(rolling: &Rolling, a: &State, b: &State) -> [f64; 2] {
    let h = rolling.hand();
    let d_obj = b.theta_object - a.theta_object;
    [
        h.finger.total_curvature(a.u, b.u) - h.object.total_curvature(a.s, b.s)
            + (b.theta - a.theta)
            - d_obj,
        h.finger_bar.total_curvature(a.u_bar, b.u_bar) - h.object.total_curvature(a.s_bar, b.s_bar)
            + (b.theta_bar - a.theta_bar)
            - d_obj,
    ]
}

/// Constant angular velocities under `Prescribed`.
pub fn prescribed(omega: f64, omega_bar: f64, omega_object: f64) -> Motion {
    Motion::Prescribed {
        omega: Profile::Constant(omega),
        omega_bar: Profile::Constant(omega_bar),
        omega_object: Profile::Constant(omega_object),
    }
}

/// The initial contacts at `s` and `s_bar` on the object, at each finger's origin point
/// (`u = u_bar = 0`), the object unrotated.
pub fn initial(s: f64, s_bar: f64) -> Initial {
    Initial {
        s,
        s_bar,
        u: 0.0,
        u_bar: 0.0,
        theta_object: 0.0,
    }
}
