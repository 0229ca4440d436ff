//! What the hand knows about its contacts: the contacts estimated from the
//! localization, and the unwrapping of tactile readings.

use crate::error::{ControlError, finite};
use rollgrasp_geometry::{Curve, Finger, Shape, shortest_step, wrap};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Where the hand believes both contacts are, in arc length, all four positions unwrapped
/// (followed continuously), so that `s = s0 - (u - u0)` holds exactly for each finger.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ContactEstimate {
    /// Finger 1's contact on its own boundary (the tactile reading, unwrapped).
    pub u: f64,
    /// Finger 2's contact on its own boundary (the tactile reading, unwrapped).
    pub u_bar: f64,
    /// Finger 1's contact on the object.
    pub s: f64,
    /// Finger 2's contact on the object.
    pub s_bar: f64,
}

impl ContactEstimate {
    /// The contacts now, from the localization result and the readings since.
    ///
    /// `s0`, `s0_bar` are the localized object contacts at the sensing start, when the readings
    /// were `u0`, `u0_bar`; `u`, `u_bar` are the readings now, **unwrapped** relative to `u0`,
    /// `u0_bar` (followed through every sample by the shortest step, as [`ContactTracker`] does).
    /// Rolling without slipping moves the two points of a contact by equal arc lengths in
    /// opposite directions (`ds/dt = -du/dt`, the paper's equations (7) and (8)), so
    /// `s = s0 - (u - u0)`.
    pub fn from_localization(
        s0: f64,
        s0_bar: f64,
        u0: f64,
        u0_bar: f64,
        u: f64,
        u_bar: f64,
    ) -> ContactEstimate {
        ContactEstimate {
            u,
            u_bar,
            s: s0 - (u - u0),
            s_bar: s0_bar - (u_bar - u0_bar),
        }
    }

    /// `(u, s)` of `which` finger: its contact on its own boundary and on the object.
    pub(crate) fn positions(&self, which: Finger) -> (f64, f64) {
        match which {
            Finger::First => (self.u, self.s),
            Finger::Second => (self.u_bar, self.s_bar),
        }
    }

    /// Checks that all four positions are finite.
    pub fn validate(&self, t: f64) -> Result<(), ControlError> {
        finite("contact estimate u", self.u, t)?;
        finite("contact estimate u_bar", self.u_bar, t)?;
        finite("contact estimate s", self.s, t)?;
        finite("contact estimate s_bar", self.s_bar, t)?;
        Ok(())
    }
}

/// Follows the two tactile readings (reported wrapped into `[0, L_finger)`) continuously, by
/// the shortest step between consecutive readings, and keeps the object contacts in step with
/// `s = s_start - (u - u_start)`.
///
/// The shortest step is right as long as a reading moves less than half the finger's perimeter
/// between two readings, which any sensible sampling rate guarantees.
#[derive(Debug, Clone)]
pub struct ContactTracker {
    current: ContactEstimate,
    perimeter: f64,
    perimeter_bar: f64,
}

impl ContactTracker {
    /// Starts from the estimate `start` (whose `u`, `u_bar` are the latest readings, in any
    /// lift) on fingers of perimeters `perimeter` and `perimeter_bar`.
    pub fn new(start: ContactEstimate, perimeter: f64, perimeter_bar: f64) -> ContactTracker {
        ContactTracker {
            current: start,
            perimeter,
            perimeter_bar,
        }
    }

    /// Takes the next pair of readings (wrapped or not) and returns the updated estimate.
    pub fn update(&mut self, u: f64, u_bar: f64) -> ContactEstimate {
        let du = shortest_step(wrap(self.current.u, self.perimeter), u, self.perimeter);
        let du_bar = shortest_step(
            wrap(self.current.u_bar, self.perimeter_bar),
            u_bar,
            self.perimeter_bar,
        );
        self.current.u += du;
        self.current.s -= du;
        self.current.u_bar += du_bar;
        self.current.s_bar -= du_bar;
        self.current
    }

    /// The latest estimate.
    pub fn current(&self) -> ContactEstimate {
        self.current
    }
}

/// A finger's pose in the object frame when it touches the object with its point at `u` at the
/// object's `s` (orientation `psi = phi_beta(s) - phi_alpha(u) + pi`, origin
/// `beta(s) - R(psi) alpha(u)`), and the relative curvature `k_alpha(u) + k_beta(s)`: the
/// kinematics layer's formulas, the same the simulator uses.
pub(crate) use rollgrasp_kinematics::{finger_pose_in_object as finger_pose, relative_curvature};

/// The finger's orientation relative to the object, `psi(u, s)`, with the lifted tangent
/// angles, so that it is continuous along a rolling motion.
pub(crate) fn relative_orientation(object: &Shape, finger: &Shape, u: f64, s: f64) -> f64 {
    object.tangent_angle(s) - finger.tangent_angle(u) + PI
}

#[cfg(test)]
mod tests {
    use super::*;
    use rollgrasp_geometry::ShapeSpec;
    use rollgrasp_test_support::hands::shape;

    #[test]
    fn tracker_unwraps_across_the_finger_origin() {
        let l = 2.0;
        let start = ContactEstimate::from_localization(5.0, 1.0, 0.0, 0.0, 1.9, 0.1);
        assert_eq!(start.s, 3.1);
        let mut tracker = ContactTracker::new(start, l, l);
        // Finger 1 crosses its origin forwards (1.9 -> 0.05 is +0.15), finger 2 backwards.
        let estimate = tracker.update(0.05, 1.95);
        assert!((estimate.u - 2.05).abs() < 1e-12, "u = {}", estimate.u);
        assert!((estimate.s - (5.0 - 2.05)).abs() < 1e-12);
        assert!(
            (estimate.u_bar - (-0.05)).abs() < 1e-12,
            "u_bar = {}",
            estimate.u_bar
        );
        assert!((estimate.s_bar - 1.05).abs() < 1e-12);
        assert_eq!(estimate.positions(Finger::First), (estimate.u, estimate.s));
        assert_eq!(
            estimate.positions(Finger::Second),
            (estimate.u_bar, estimate.s_bar)
        );
    }

    #[test]
    fn finger_pose_puts_the_contact_points_together_with_opposite_tangents() {
        let object = shape(ShapeSpec::Ellipse { a: 2.0, b: 1.0 });
        let finger = shape(ShapeSpec::Ellipse { a: 0.5, b: 0.3 });
        for (u, s) in [(0.1, 0.2), (1.0, 4.0), (-0.7, 8.5)] {
            let pose = finger_pose(&object, &finger, u, s);
            let finger_point = pose * finger.point(u);
            assert!((finger_point - object.point(s)).norm() < 1e-12);
            let finger_tangent = pose.rotation * finger.tangent(u);
            assert!((finger_tangent + object.tangent(s)).norm() < 1e-12);
            let psi = relative_orientation(&object, &finger, u, s);
            assert!(
                (pose.rotation.angle() - psi).rem_euclid(std::f64::consts::TAU) < 1e-9
                    || (pose.rotation.angle() - psi).rem_euclid(std::f64::consts::TAU)
                        > std::f64::consts::TAU - 1e-9
            );
        }
    }
}
