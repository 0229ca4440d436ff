//! The control loop's options.

use crate::error::{ControlError, positive};
use serde::{Deserialize, Serialize};

/// Options of the control loop (all optional in a scene, with these defaults).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ControlOptions {
    /// Control rate, Hz: the law is called and its command held every `1 / rate_hz` seconds
    /// (default 200).
    pub rate_hz: f64,
    /// Time to reach the targets, seconds; `None` (default) takes the plan's `tau`, which
    /// respects the angular-speed limit. Rounded up to a whole number of control periods.
    pub tau: Option<f64>,
    /// Window, seconds, over which the object's orientation is fitted to estimate its rate
    /// under `Prescribed` (default 0.1).
    pub rate_window: f64,
    /// The feedback law clips `|omega - omega_object|` at this multiple of the plan's
    /// `omega_max` (default 2).
    pub saturation: f64,
    /// How long, seconds, the feedback law keeps correcting after `tau` before it holds
    /// (default 0.05).
    pub settle: f64,
}

impl Default for ControlOptions {
    fn default() -> ControlOptions {
        ControlOptions {
            rate_hz: 200.0,
            tau: None,
            rate_window: 0.1,
            saturation: 2.0,
            settle: 0.05,
        }
    }
}

impl ControlOptions {
    /// Checks every option's range.
    pub fn validate(&self) -> Result<(), ControlError> {
        positive("control.rate_hz", self.rate_hz)?;
        if let Some(t) = self.tau {
            positive("control.tau", t)?;
        }
        positive("control.rate_window", self.rate_window)?;
        positive("control.saturation", self.saturation)?;
        if !(self.settle.is_finite() && self.settle >= 0.0) {
            return Err(ControlError::InvalidOption {
                field: "control.settle",
                value: self.settle,
                reason: "must be finite and not negative",
            });
        }
        Ok(())
    }

    /// The control period `1 / rate_hz`, seconds.
    pub fn period(&self) -> f64 {
        1.0 / self.rate_hz
    }
}
