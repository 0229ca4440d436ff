//! Stage 1: the sensing phase, for the scene's whole duration or until the online localizer is
//! certain.

use super::ProcedureError;
use crate::data::Measurements;
use crate::error::SimError;
use crate::online::{StopOptions, feed};
use crate::scene::Experiment;
use crate::sensing::SensorWarning;
use crate::simulate::{Rolled, read_sensors, roll};
use rollgrasp_kinematics::{Rolling, State};

/// The sensing phase as it happened.
#[derive(Debug, Clone)]
pub struct SensingRun {
    /// The true state at every sample time.
    pub states: Vec<State>,
    /// What the sensors read.
    pub measurements: Measurements,
    /// Readings that moved too far between samples to be unwrapped.
    pub warnings: Vec<SensorWarning>,
    /// When sensing was to stop as soon as the online localizer was certain: how it went.
    pub stop: Option<SensingStop>,
}

/// How a sensing phase that was to stop when certain went
/// ([`ProcedureOptions::stop_when_certain`](super::ProcedureOptions::stop_when_certain)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensingStop {
    /// The requested 1-sigma tolerance.
    pub tolerance: f64,
    /// Whether the online localizer became certain before the scene's duration ran out (if
    /// not, sensing took the whole duration).
    pub certain: bool,
    /// Samples taken.
    pub samples: usize,
    /// Seconds of rolling: the time of the last sample taken.
    pub seconds: f64,
    /// The scene's full sensing duration, seconds.
    pub duration: f64,
    /// Samples of the full duration.
    pub full_samples: usize,
    /// Total time of the online updates, seconds.
    pub update_total: f64,
    /// The longest online update, seconds.
    pub update_max: f64,
}

/// What the sensing stage gives the later stages.
#[derive(Debug, Clone)]
pub struct Sensed {
    /// The simulator of the scene's motion, which the control stage goes on rolling.
    pub rolling: Rolling,
    /// The sensing phase: true states, readings, warnings.
    pub sensing: SensingRun,
    /// The true state at the last sample taken, where the control stage starts.
    pub end: State,
}

/// Stage 1: rolls the fingers per the scene's motion and reads the sensors at every sample
/// time (as [`simulate`](crate::simulate) does). With `stop_when_certain`, the readings go to
/// the online localizer one by one, and sensing ends at the first sample after which it is
/// certain to that 1-sigma tolerance (or at the scene's duration).
pub fn sense(
    experiment: &Experiment,
    stop_when_certain: Option<f64>,
) -> Result<Sensed, ProcedureError> {
    let rolled = roll(experiment)?;
    let (mut measurements, mut warnings) = read_sensors(experiment, &rolled);
    let Rolled {
        rolling,
        mut states,
    } = rolled;
    let stop = match stop_when_certain {
        None => None,
        Some(tolerance) => {
            // The states do not depend on when sensing stops: simulate the whole phase, then
            // keep the samples the hand would have taken.
            let full_samples = states.len();
            let stop_options = StopOptions {
                tolerance,
                ..StopOptions::default()
            };
            let fed = feed(experiment, &measurements, &stop_options).map_err(|error| {
                ProcedureError::Localization {
                    origin: experiment.origin().to_string(),
                    error,
                }
            })?;
            let taken = fed.updates.len().max(1);
            states.truncate(taken);
            measurements.samples.truncate(taken);
            warnings.retain(|w| w.sample < taken);
            Some(SensingStop {
                tolerance,
                certain: fed.certain,
                samples: taken,
                seconds: measurements.samples.last().map_or(0.0, |m| m.t),
                duration: experiment.sensing().duration,
                full_samples,
                update_total: fed.updates.iter().map(|u| u.elapsed.as_secs_f64()).sum(),
                update_max: fed
                    .updates
                    .iter()
                    .map(|u| u.elapsed.as_secs_f64())
                    .fold(0.0, f64::max),
            })
        }
    };
    let end = *states.last().ok_or_else(|| SimError::InvalidScene {
        origin: experiment.origin().to_string(),
        field: "sensing".into(),
        reason: "no sample times".into(),
    })?;
    Ok(Sensed {
        rolling,
        sensing: SensingRun {
            states,
            measurements,
            warnings,
            stop,
        },
        end,
    })
}
