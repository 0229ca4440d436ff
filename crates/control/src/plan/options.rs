//! The grasp planner's options.

use crate::error::{ControlError, positive};
use serde::{Deserialize, Serialize};

/// Options of the grasp planner (all optional in a scene, with these defaults).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlanOptions {
    /// Largest angular speed of a finger relative to the object, `|omega - omega_object|`,
    /// rad/s (default 2).
    pub omega_max: f64,
    /// Contact-condition samples per object perimeter along each path (default 400; at least
    /// 16 per path).
    pub samples: usize,
    /// Fractions of the way at which collisions are checked (default 32).
    pub collision_samples: usize,
    /// Smallest allowed gap between the two fingers, as a fraction of the object's perimeter
    /// `L` (default 0.002: 0.02 on an object of perimeter 10), so that the same scene at any
    /// scale gets the same plan.
    pub min_gap: f64,
    /// The relative curvature must stay above this along each path, as a fraction of the
    /// object's mean curvature `2 pi / L` (default 0.16: 0.1 on an object of perimeter 2 pi
    /// / 0.625 = 10): near zero the contact speeds up without bound and the contact is about to
    /// be lost. Relative, so that the same scene at any scale gets the same plan.
    pub curvature_margin: f64,
    /// Shortest allowed `tau`, seconds (default 0.1), for targets already (nearly) reached.
    pub min_tau: f64,
}

impl Default for PlanOptions {
    fn default() -> PlanOptions {
        PlanOptions {
            omega_max: 2.0,
            samples: 400,
            collision_samples: 32,
            min_gap: 0.002,
            curvature_margin: 0.16,
            min_tau: 0.1,
        }
    }
}

impl PlanOptions {
    /// The smallest allowed gap between the fingers, in length units, for an object of
    /// perimeter `l`.
    pub fn min_gap_for(&self, l: f64) -> f64 {
        self.min_gap * l
    }

    /// The smallest allowed relative curvature, 1/length, for an object of perimeter `l`.
    pub fn curvature_margin_for(&self, l: f64) -> f64 {
        self.curvature_margin * std::f64::consts::TAU / l
    }

    /// Checks every option's range.
    pub fn validate(&self) -> Result<(), ControlError> {
        positive("plan.omega_max", self.omega_max)?;
        positive("plan.min_tau", self.min_tau)?;
        if !(self.min_gap.is_finite() && self.min_gap >= 0.0) {
            return Err(ControlError::InvalidOption {
                field: "plan.min_gap",
                value: self.min_gap,
                reason: "must be finite and not negative",
            });
        }
        if !self.curvature_margin.is_finite() {
            return Err(ControlError::InvalidOption {
                field: "plan.curvature_margin",
                value: self.curvature_margin,
                reason: "must be finite",
            });
        }
        if self.samples < 1 || self.collision_samples < 1 {
            return Err(ControlError::InvalidOption {
                field: "plan.samples / plan.collision_samples",
                value: self.samples.min(self.collision_samples) as f64,
                reason: "must be at least 1",
            });
        }
        Ok(())
    }
}
