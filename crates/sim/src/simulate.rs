//! The sensing phase of a scene, simulated exactly.

use crate::data::{Measurements, Truth};
use crate::error::SimError;
use crate::online::add_offsets;
use crate::scene::Scene;
use crate::sensing::{SensorWarning, sense, truth};
use rollgrasp_geometry::Curve;
use rollgrasp_geometry::Hand;
use rollgrasp_kinematics::KinematicsError;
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

/// Simulates the sensing phase of `scene`: validates it, rolls the fingers along the exact
/// configurations of equation (10) (with the contact and collision checks along the motion),
/// and reads the sensors at every sample time: the tactile readings and finger rotations of
/// the contract, and each sample's measured finger offset (finger 2's frame origin in finger
/// 1's frame, [`Rolling::offset`], with the scene's `noise.offset` from a stream of its own,
/// so that the other readings are those of a hand without the offset sensor).
///
/// Errors name the scene (`scene "<name>"`) and, for a motion that cannot be carried out, the
/// time and the finger.
pub fn simulate(scene: &Scene) -> Result<SimulationOutput, SimError> {
    simulate_named(scene, &format!("scene {:?}", scene.name))
}

/// [`simulate`], with errors naming `origin` (usually the scene file's path) instead of the
/// scene's name.
pub fn simulate_named(scene: &Scene, origin: &str) -> Result<SimulationOutput, SimError> {
    let hand = scene.hand(origin)?;
    let object_perimeter = hand.object.perimeter();
    let motion_error = |error| SimError::Motion {
        origin: origin.to_string(),
        error,
    };
    let (rolling, states) = roll_scene(scene, hand).map_err(motion_error)?;
    let (measurements, warnings) = read_sensors(scene, &rolling, &states);
    Ok(SimulationOutput {
        measurements,
        truth: truth(&states, object_perimeter),
        warnings,
    })
}

/// The scene's motion of `hand` (exact configurations of equation 10) and its states at the
/// scene's sample times; shared by `simulate`, the whole procedure and the study.
pub fn roll_scene(scene: &Scene, hand: Hand) -> Result<(Rolling, Vec<State>), KinematicsError> {
    let rolling = Rolling::new(
        hand,
        scene.initial,
        scene.motion.clone(),
        RollingOptions::default(),
    )?;
    let states = rolling.exact(&scene.sensing.sample_times())?;
    Ok((rolling, states))
}

/// What the scene's sensors read at `states`, with its noise and seed: the tactile readings
/// and rotations, then each sample's finger offset; and the readings that moved too far to be
/// unwrapped. Shared by `simulate` and the whole procedure, so both read the same data.
pub(crate) fn read_sensors(
    scene: &Scene,
    rolling: &Rolling,
    states: &[State],
) -> (Measurements, Vec<SensorWarning>) {
    let hand = rolling.hand();
    let perimeters = (hand.finger.perimeter(), hand.finger_bar.perimeter());
    let (mut measurements, warnings) =
        sense(states, perimeters, &scene.sensing.noise, scene.sensing.seed);
    add_offsets(
        &mut measurements,
        rolling,
        states,
        scene.sensing.noise.offset,
        scene.sensing.seed,
    );
    (measurements, warnings)
}
