//! The optional `grasp` block of a scene: how the whole procedure localizes, plans, controls
//! and checks the grasp.

use crate::error::SimError;
use rollgrasp_control::{ControlKind, ControlOptions, GraspCheckOptions, PlanOptions};
use rollgrasp_estimation::{MultiStartOptions, Strategy};
use rollgrasp_geometry::Short;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// The optional `grasp` block of a scene: how `run` and `demo` localize, plan, control and
/// check the grasp. Every field has a default, and so does the whole block.
///
/// ```ron
/// grasp: (controller: OpenLoop, omega_max: 1.5, tau: Some(3.0), rate_hz: 100.0, mu: 0.4),
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GraspSettings {
    /// The control law (default `Feedback`; or `OpenLoop`, the paper's law corrected).
    pub controller: ControlKind,
    /// Largest angular speed of a finger relative to the object, rad/s (default 2): the
    /// planner's limit, which sets the time to the grasp.
    pub omega_max: f64,
    /// Time to reach the grasp, seconds; `None` (default) takes the planner's, which respects
    /// `omega_max`. Rounded up to whole control periods.
    pub tau: Option<f64>,
    /// Control rate, Hz (default 200).
    pub rate_hz: f64,
    /// Coulomb friction coefficient at the contacts (default 0.5); friction cones of
    /// half-angle `atan(mu)`.
    pub mu: f64,
    /// Largest angle, radians, by which the two inward normals may miss being opposite for
    /// the grasp to hold (default 5 degrees).
    pub normal_tolerance: f64,
    /// How the localization searches (default: [`Strategy::for_samples`], `fused` when the
    /// simulated samples carry the finger offsets, else `global`; or `multi(starts: 20,
    /// seed: 1)`, `single(seed: 1)`, written bare as in `strategy: global`).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        with = "bare_strategy"
    )]
    pub strategy: Option<Strategy>,
}

/// `strategy: global` in a scene file rather than `strategy: Some(global)`.
mod bare_strategy {
    use rollgrasp_estimation::Strategy;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer>(value: &Option<Strategy>, s: S) -> Result<S::Ok, S::Error> {
        match value {
            Some(strategy) => strategy.serialize(s),
            None => s.serialize_none(),
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Strategy>, D::Error> {
        Strategy::deserialize(d).map(Some)
    }
}

impl Default for GraspSettings {
    fn default() -> GraspSettings {
        let control = ControlOptions::default();
        let check = GraspCheckOptions::default();
        GraspSettings {
            controller: ControlKind::default(),
            omega_max: PlanOptions::default().omega_max,
            tau: control.tau,
            rate_hz: control.rate_hz,
            mu: check.mu,
            normal_tolerance: check.normal_tolerance,
            strategy: None,
        }
    }
}

impl GraspSettings {
    /// True when every field has its default (the block is then left out of written scenes).
    pub fn is_default(&self) -> bool {
        *self == GraspSettings::default()
    }

    /// Checks every value, as [`Scene::build`](crate::Scene::build) does; errors name
    /// `origin` and the field (`grasp.mu`).
    pub(crate) fn check(&self, origin: &str) -> Result<(), SimError> {
        let invalid = |field: &str, value: f64, what: &str| SimError::InvalidScene {
            origin: origin.to_string(),
            field: format!("grasp.{field}"),
            reason: format!("must be {what}, got {}", Short(value)),
        };
        for (field, value) in [
            ("omega_max", self.omega_max),
            ("rate_hz", self.rate_hz),
            ("mu", self.mu),
            ("normal_tolerance", self.normal_tolerance),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(invalid(field, value, "a finite positive number"));
            }
        }
        if self.normal_tolerance >= PI {
            return Err(invalid(
                "normal_tolerance",
                self.normal_tolerance,
                "below pi radians",
            ));
        }
        if let Some(tau) = self.tau
            && !(tau.is_finite() && tau > 0.0)
        {
            return Err(invalid("tau", tau, "a finite positive number of seconds"));
        }
        // Far beyond any real hand, and a run of billions of steps would look like a hang;
        // below 1 Hz the law holds one command for seconds, and a tiny rate for ages.
        if !(1.0..=1e6).contains(&self.rate_hz) {
            return Err(invalid(
                "rate_hz",
                self.rate_hz,
                "from 1 to 1e6 Hz (the control law holds each command for 1 / rate_hz seconds)",
            ));
        }
        if let Some(tau) = self.tau {
            let steps = tau * self.rate_hz;
            let max = rollgrasp_control::MAX_CONTROL_STEPS as f64;
            if steps > max {
                return Err(SimError::InvalidScene {
                    origin: origin.to_string(),
                    field: "grasp.tau".into(),
                    reason: format!(
                        "tau * rate_hz = {tau:.3e} s * {:.3e} Hz = {steps:.3e} control steps; at most {max:.0e} are supported",
                        self.rate_hz
                    ),
                });
            }
        }
        if let Some(Strategy::MultiStart(multi)) = &self.strategy {
            if multi.starts > MultiStartOptions::MAX_STARTS {
                return Err(SimError::InvalidScene {
                    origin: origin.to_string(),
                    field: "grasp.strategy.starts".into(),
                    reason: format!(
                        "must be at most {}, got {}",
                        MultiStartOptions::MAX_STARTS,
                        multi.starts
                    ),
                });
            }
            if multi.starts == 0 {
                return Err(invalid("strategy.starts", 0.0, "at least 1"));
            }
        }
        Ok(())
    }

    /// The planner's options.
    pub fn plan_options(&self) -> PlanOptions {
        PlanOptions {
            omega_max: self.omega_max,
            ..PlanOptions::default()
        }
    }

    /// The control loop's options.
    pub fn control_options(&self) -> ControlOptions {
        ControlOptions {
            rate_hz: self.rate_hz,
            tau: self.tau,
            ..ControlOptions::default()
        }
    }

    /// The grasp check's options.
    pub fn check_options(&self) -> GraspCheckOptions {
        GraspCheckOptions {
            mu: self.mu,
            normal_tolerance: self.normal_tolerance,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settings_default_and_check() {
        let s = GraspSettings::default();
        assert!(s.is_default());
        assert!(s.check("x").is_ok());
        let bad = GraspSettings {
            mu: -1.0,
            ..s.clone()
        };
        let e = bad.check("scene.ron").expect_err("negative mu");
        assert!(
            e.to_string().contains("scene.ron") && e.to_string().contains("grasp.mu"),
            "{e}"
        );
        let bad = GraspSettings {
            tau: Some(f64::NAN),
            ..s
        };
        assert!(
            bad.check("x")
                .expect_err("NaN tau")
                .to_string()
                .contains("grasp.tau")
        );
    }
}
