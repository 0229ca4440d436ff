//! Stage 4: the controlled rolling from the end of sensing to the grasp.

use super::{Planned, ProcedureError, Sensed, pair_distance};
use crate::scene::Experiment;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use rollgrasp_control::{Command, ControlKind, ControlLaw, ObjectMotion, Observation, control_law};
use rollgrasp_geometry::wrap;
use rollgrasp_kinematics::{Motion, State};

/// One control step: the command computed at the step's start and the true state at its end.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlStep {
    /// The command held over the step (with the law's own contact estimate).
    pub command: Command,
    /// The true state at the end of the step.
    pub state: State,
}

/// One controlled rolling from the end of sensing to `tau`.
#[derive(Debug, Clone)]
pub struct ControlRun {
    /// Which law drove.
    pub kind: ControlKind,
    /// The control period, seconds.
    pub period: f64,
    /// The arrival time used (whole periods), seconds after the control started.
    pub tau: f64,
    /// The law's unwrapped goal positions (in the estimate's lift).
    pub goal: (f64, f64),
    /// Every step, in order.
    pub steps: Vec<ControlStep>,
    /// The true state at the end.
    pub final_state: State,
    /// The true final contacts on the object, in `[0, L)`.
    pub final_contacts: (f64, f64),
    /// Largest distance, the short way round, between a true final contact and its target
    /// ([`Outcome::grasp_target`](super::Outcome::grasp_target)).
    pub error: f64,
}

/// The law's name as the command line and the report spell it.
pub fn kind_name(kind: ControlKind) -> &'static str {
    match kind {
        ControlKind::OpenLoop => "open-loop",
        ControlKind::Feedback => "feedback",
    }
}

/// The noise stream of the control phase: a separate ChaCha8 stream of the scene's seed, so
/// that the sensing data are the same with or without a control phase, and both laws see the
/// same noise.
const CONTROL_NOISE_STREAM: u64 = 1;

/// Stage 4: rolls from the end of sensing under `law` until its `tau`. At every control period
/// the sensors are read from the true state (with the scene's noise), the law turns the
/// observation into finger rates, and the true state is advanced with those rates held for
/// the period; the object's true rate is the `omega_object` profile's mean over the period
/// (`Prescribed`) or what the kinematics decide (`Gripper`). The run's error is measured
/// against `target`, the grasp targets for the true contacts.
pub fn control(
    experiment: &Experiment,
    sensed: &Sensed,
    planned: &Planned,
    law: ControlKind,
    target: (f64, f64),
) -> Result<ControlRun, ProcedureError> {
    let origin = || experiment.origin().to_string();
    let hand = experiment.hand();
    let rolling = &sensed.rolling;
    let noise = experiment.noise();
    let (l_finger, l_finger_bar) = experiment.finger_perimeters();
    let law_error = |error| ProcedureError::Law {
        origin: origin(),
        law,
        error,
    };
    let mut driver: Box<dyn ControlLaw + Send> = control_law(
        law,
        hand,
        &planned.plan,
        &planned.start(),
        ObjectMotion::from(experiment.motion()),
        &experiment.grasp().control_options(),
    )
    .map_err(law_error)?;
    let dt = driver.period();
    let tau = driver.tau();
    let n = (tau / dt).round().max(1.0) as usize;
    let mut rng = ChaCha8Rng::seed_from_u64(experiment.seed());
    rng.set_stream(CONTROL_NOISE_STREAM);
    let mut normal = move || -> f64 { rng.sample(StandardNormal) };
    let t0 = sensed.end.t;
    let mut state = sensed.end;
    let mut steps = Vec::with_capacity(n);
    for k in 0..n {
        let obs = Observation {
            t: k as f64 * dt,
            u: wrap(state.u + noise.u * normal(), l_finger),
            u_bar: wrap(state.u_bar + noise.u * normal(), l_finger_bar),
            theta: state.theta + noise.theta * normal(),
            theta_bar: state.theta_bar + noise.theta * normal(),
        };
        let command = driver.command(&obs).map_err(law_error)?;
        // The object's true rate: the profile's mean over the step (its angle is then
        // exact at every step end); the gripper model ignores it.
        let (a, b) = (t0 + k as f64 * dt, t0 + (k + 1) as f64 * dt);
        let omega_object = match rolling.motion() {
            Motion::Prescribed { omega_object, .. } => {
                (omega_object.angle(b) - omega_object.angle(a)) / dt
            }
            Motion::Gripper { .. } => 0.0,
        };
        state = rolling
            .advance(
                &state,
                b - state.t,
                command.omega,
                command.omega_bar,
                omega_object,
            )
            .map_err(|error| ProcedureError::Motion {
                origin: origin(),
                law,
                error,
            })?;
        steps.push(ControlStep { command, state });
    }
    let l = experiment.perimeter();
    let final_contacts = (wrap(state.s, l), wrap(state.s_bar, l));
    Ok(ControlRun {
        kind: law,
        period: dt,
        tau,
        goal: driver.goal(),
        steps,
        final_state: state,
        final_contacts,
        error: pair_distance(final_contacts, target, l),
    })
}
