//! What a caller gives the simulator and gets back: the initial contacts, a configuration at
//! one time, the world poses, and the tolerances of the checks.

use crate::error::KinematicsError;
use nalgebra::Isometry2;
use rollgrasp_geometry::Finger;
use serde::{Deserialize, Serialize};

/// The initial contacts (at `t = 0`), as a scene's `initial` block:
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

impl Initial {
    /// The state these contacts give at `t = 0`: no rotation yet, the object at
    /// `theta_object`.
    pub(crate) fn state(&self) -> State {
        State {
            t: 0.0,
            u: self.u,
            u_bar: self.u_bar,
            s: self.s,
            s_bar: self.s_bar,
            theta: 0.0,
            theta_bar: 0.0,
            theta_object: self.theta_object,
        }
    }

    /// Every value with its field name, to refuse the ones that are not finite.
    pub(crate) fn fields(&self) -> [(&'static str, f64); 5] {
        [
            ("s", self.s),
            ("s_bar", self.s_bar),
            ("u", self.u),
            ("u_bar", self.u_bar),
            ("theta_object", self.theta_object),
        ]
    }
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

impl State {
    /// The contact's position on `finger` (`u` or `u_bar`).
    #[inline]
    pub(crate) fn on_finger(&self, finger: Finger) -> f64 {
        match finger {
            Finger::First => self.u,
            Finger::Second => self.u_bar,
        }
    }

    /// The position on the object of `finger`'s contact (`s` or `s_bar`).
    #[inline]
    pub(crate) fn on_object(&self, finger: Finger) -> f64 {
        match finger {
            Finger::First => self.s,
            Finger::Second => self.s_bar,
        }
    }

    /// `finger`'s rotation since `t = 0` (`theta` or `theta_bar`).
    #[inline]
    pub(crate) fn rotation(&self, finger: Finger) -> f64 {
        match finger {
            Finger::First => self.theta,
            Finger::Second => self.theta_bar,
        }
    }

    /// Where `finger`'s contact sits on the object once it has rolled from this state to
    /// position `u` on the finger: rolling without slipping traverses equal arc lengths,
    /// `s = s_here - (u - u_here)`.
    #[inline]
    pub(crate) fn rolled_on_object(&self, finger: Finger, u: f64) -> f64 {
        self.on_object(finger) - (u - self.on_finger(finger))
    }

    /// Every value with its field name, to refuse the ones that are not finite.
    pub(crate) fn fields(&self) -> [(&'static str, f64); 8] {
        [
            ("t", self.t),
            ("u", self.u),
            ("u_bar", self.u_bar),
            ("s", self.s),
            ("s_bar", self.s_bar),
            ("theta", self.theta),
            ("theta_bar", self.theta_bar),
            ("theta_object", self.theta_object),
        ]
    }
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
    /// Refuses a tolerance that is not finite or out of its range, naming it.
    pub(crate) fn validate(&self) -> Result<(), KinematicsError> {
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
