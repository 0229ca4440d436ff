//! Motion models: who fixes the world frame and who decides the object's angular velocity.

use crate::error::KinematicsError;
use crate::profile::Profile;
use rollgrasp_geometry::Finger;
use serde::{Deserialize, Serialize};

/// How the hand and the object move.
///
/// RON: `Prescribed(omega: ..., omega_bar: ..., omega_object: ...)` or
/// `Gripper(omega: ..., omega_bar: ...)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Motion {
    /// The object's frame origin stays at the world origin; all three angular velocities are
    /// given (the paper's simulation, section 5).
    Prescribed {
        /// Finger 1's angular velocity.
        omega: Profile,
        /// Finger 2's angular velocity.
        omega_bar: Profile,
        /// The object's angular velocity.
        omega_object: Profile,
    },
    /// Finger 1's frame origin is pinned at the world origin, finger 2's slides on the positive
    /// x-axis; the object's angular velocity follows from the kinematics.
    Gripper {
        /// Finger 1's angular velocity.
        omega: Profile,
        /// Finger 2's angular velocity.
        omega_bar: Profile,
    },
}

impl Motion {
    /// Validates every profile, naming it (`motion.omega`, ...).
    pub fn validate(&self) -> Result<(), KinematicsError> {
        match self {
            Motion::Prescribed {
                omega,
                omega_bar,
                omega_object,
            } => {
                omega.validate("motion.omega")?;
                omega_bar.validate("motion.omega_bar")?;
                omega_object.validate("motion.omega_object")
            }
            Motion::Gripper { omega, omega_bar } => {
                omega.validate("motion.omega")?;
                omega_bar.validate("motion.omega_bar")
            }
        }
    }

    /// Finger 1's profile.
    pub fn omega(&self) -> &Profile {
        match self {
            Motion::Prescribed { omega, .. } | Motion::Gripper { omega, .. } => omega,
        }
    }

    /// Finger 2's profile.
    pub fn omega_bar(&self) -> &Profile {
        match self {
            Motion::Prescribed { omega_bar, .. } | Motion::Gripper { omega_bar, .. } => omega_bar,
        }
    }

    /// The profile of `finger` (`omega` or `omega_bar`).
    pub fn finger_profile(&self, finger: Finger) -> &Profile {
        match finger {
            Finger::First => self.omega(),
            Finger::Second => self.omega_bar(),
        }
    }

    /// The object's profile under `Prescribed` (`None` under `Gripper`, where the object's
    /// rate follows from the fingers').
    pub fn object_profile(&self) -> Option<&Profile> {
        match self {
            Motion::Prescribed { omega_object, .. } => Some(omega_object),
            Motion::Gripper { .. } => None,
        }
    }

    /// All rate breakpoints in `(0, t_end)`, sorted, without duplicates.
    pub fn breakpoints(&self, t_end: f64) -> Vec<f64> {
        self.breakpoints_between(f64::NEG_INFINITY, t_end)
    }

    /// The rate breakpoints after 0 and strictly between `lo` and `hi`, sorted, without
    /// duplicates: logarithmic in the number of steps plus the number returned.
    pub fn breakpoints_between(&self, lo: f64, hi: f64) -> Vec<f64> {
        let mut all = self.omega().breakpoints_between(lo, hi);
        all.extend(self.omega_bar().breakpoints_between(lo, hi));
        if let Some(omega_object) = self.object_profile() {
            all.extend(omega_object.breakpoints_between(lo, hi));
        }
        all.sort_by(f64::total_cmp);
        all.dedup();
        all
    }
}
