//! Stage 3: the grasp plan, from the contacts at the end of sensing as the hand knows them.

use super::{ProcedureError, Sensed};
use crate::error::SimError;
use crate::scene::Experiment;
use rollgrasp_control::{
    ContactEstimate, ContactTracker, ControlStart, GraspPlan, ObjectMotion, ObjectRateEstimator,
    plan_grasp,
};
use rollgrasp_estimation::Localization;

/// What the planning stage gives the control stage.
#[derive(Debug, Clone)]
pub struct Planned {
    /// The contacts at the end of sensing as the hand knows them: the localization carried
    /// along the readings.
    pub contacts: ContactEstimate,
    /// The object's rate estimated over the sensing phase (`Prescribed`), rad/s.
    pub omega_object_estimate: Option<f64>,
    /// The grasp plan.
    pub plan: GraspPlan,
}

impl Planned {
    /// Where the control laws start: the known contacts and the estimated object rate.
    pub fn start(&self) -> ControlStart {
        ControlStart {
            contacts: self.contacts,
            omega_object: self.omega_object_estimate,
        }
    }
}

/// Stage 3: carries the localization along the sensing phase's readings (unwrapped by the
/// shortest step from sample to sample) to the contacts at its end, estimates the object's
/// rate over the whole phase, and plans the grasp from there with the scene's settings.
pub fn plan(
    experiment: &Experiment,
    sensed: &Sensed,
    localization: &Localization,
) -> Result<Planned, ProcedureError> {
    let origin = || experiment.origin().to_string();
    let hand = experiment.hand();
    let samples = &sensed.sensing.measurements.samples;
    let first = samples.first().ok_or_else(|| SimError::InvalidScene {
        origin: origin(),
        field: "sensing".into(),
        reason: "no sample times".into(),
    })?;
    let (l, l_bar) = experiment.finger_perimeters();
    let mut tracker = ContactTracker::new(
        ContactEstimate::from_localization(
            localization.s0,
            localization.s0_bar,
            first.u,
            first.u_bar,
            first.u,
            first.u_bar,
        ),
        l,
        l_bar,
    );
    let model = ObjectMotion::from(experiment.motion());
    // The whole sensing phase as the window, however long it was.
    let window = if sensed.end.t > 0.0 {
        sensed.end.t
    } else {
        experiment.sensing().duration
    };
    let mut rate = ObjectRateEstimator::new(model, window, None).map_err(|error| {
        ProcedureError::RateEstimate {
            origin: origin(),
            error,
        }
    })?;
    for m in samples {
        let c = tracker.update(m.u, m.u_bar);
        // Sample times increase strictly (the scene was built), so this cannot fail; if it
        // did, the control law would estimate the rate from its own observations instead.
        let _ = rate.observe(hand, m.t, &c, m.theta, m.theta_bar);
    }
    let contacts = tracker.current();
    let omega_object_estimate = match model {
        ObjectMotion::Prescribed => Some(rate.measured_rate()),
        ObjectMotion::Gripper => None,
    };
    let plan =
        plan_grasp(hand, &contacts, &experiment.grasp().plan_options()).map_err(|error| {
            ProcedureError::Planning {
                origin: origin(),
                error,
            }
        })?;
    Ok(Planned {
        contacts,
        omega_object_estimate,
        plan,
    })
}
