//! The sensing phase of a scene, simulated exactly.

use crate::data::{Measurements, Truth};
use crate::error::SimError;
use crate::scene::Experiment;
use crate::sensing::{SensorWarning, add_offsets, sense, truth};
use rollgrasp_kinematics::{Rolling, RollingOptions, State};

/// The result of [`simulate`]: what the sensors read, what really happened, and warnings for
/// the user (printed on stderr by the command line).
#[derive(Debug, Clone, PartialEq)]
pub struct SimulationOutput {
    /// What the sensors read at each sample time.
    pub measurements: Measurements,
    /// The true contacts and rotations at each sample time.
    pub truth: Truth,
    /// Readings that move too far between samples to be unwrapped.
    pub warnings: Vec<SensorWarning>,
}

/// The scene's motion and the true states it passes through at the sample times.
#[derive(Debug, Clone)]
pub struct Rolled {
    /// The simulator of the scene's motion (shapes, motion model, poses of any state).
    pub rolling: Rolling,
    /// The true state at every sample time, in order.
    pub states: Vec<State>,
}

/// Simulates the sensing phase of `experiment`: rolls the fingers along the exact
/// configurations of equation (10) (with the contact and collision checks along the motion),
/// and reads the sensors at every sample time: the tactile readings and finger rotations, and,
/// when the scene's hand measures them (`noise.offset` present), each sample's finger offset
/// (finger 2's frame origin in finger 1's frame, [`Rolling::offset`], with that noise from a
/// stream of its own, so that the other readings are those of a hand without the offset
/// sensor).
///
/// Errors name the experiment's origin and, for a motion that cannot be carried out, the time
/// and the finger.
pub fn simulate(experiment: &Experiment) -> Result<SimulationOutput, SimError> {
    let rolled = roll(experiment)?;
    let (measurements, warnings) = read_sensors(experiment, &rolled);
    Ok(SimulationOutput {
        measurements,
        truth: truth(&rolled.states, experiment.perimeter()),
        warnings,
    })
}

/// The experiment's motion (exact configurations of equation 10) and its states at the
/// experiment's sample times; shared by [`simulate`], the whole procedure and the study.
pub fn roll(experiment: &Experiment) -> Result<Rolled, SimError> {
    roll_at(experiment, experiment.sample_times())
}

/// [`roll`] at the given times instead of the experiment's.
pub(crate) fn roll_at(experiment: &Experiment, times: &[f64]) -> Result<Rolled, SimError> {
    let motion_error = |error| SimError::Motion {
        origin: experiment.origin().to_string(),
        error,
    };
    let rolling = Rolling::new(
        experiment.hand().clone(),
        *experiment.initial(),
        experiment.motion().clone(),
        RollingOptions::default(),
    )
    .map_err(motion_error)?;
    let states = rolling.exact(times).map_err(motion_error)?;
    Ok(Rolled { rolling, states })
}

/// What the experiment's sensors read along `rolled`, with its noise and seed: the tactile
/// readings and rotations, then each sample's finger offset; and the readings that moved too
/// far to be unwrapped. Shared by [`simulate`] and the whole procedure, so both read the same
/// data.
pub(crate) fn read_sensors(
    experiment: &Experiment,
    rolled: &Rolled,
) -> (Measurements, Vec<SensorWarning>) {
    let noise = experiment.noise();
    let (mut measurements, warnings) = sense(
        &rolled.states,
        experiment.finger_perimeters(),
        noise,
        experiment.seed(),
    );
    if let Some(sigma) = noise.offset {
        add_offsets(
            &mut measurements,
            &rolled.rolling,
            &rolled.states,
            sigma,
            experiment.seed(),
        );
    }
    (measurements, warnings)
}
