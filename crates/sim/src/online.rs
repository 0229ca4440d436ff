//! Sensing that stops as soon as it knows: the sensing phase of a scene fed sample by sample
//! to the estimation layer's [`OnlineLocalizer`], ending at the first sample after which the
//! answer is unique and certain to a tolerance.

use crate::data::{Measurements, Truth};
use crate::error::SimError;
use crate::scene::Experiment;
use crate::sensing::{add_offsets, sense, truth};
use crate::simulate::roll_at;
use rollgrasp_estimation::{
    Estimate, FusedOptions, GridOptions, LocalizationError, OnlineLocalizer, OnlineOptions, Sample,
    Strategy, Update,
};
use std::time::Duration;

/// Settings of [`sense_until_certain`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StopOptions {
    /// Stop when both 1-sigma uncertainties are below this (arc length) and the answer is
    /// unique.
    pub tolerance: f64,
    /// Roll at most this long, in seconds (default: the scene's `sensing.duration`).
    pub max_duration: Option<f64>,
    /// Use the finger offsets when the scene's hand measures them (`noise.offset` present, as
    /// [`simulate`](crate::simulate) reads them): fused localization; default `true`. `false`,
    /// or a scene without the offset sensor, gives the readings and rotations alone
    /// (equation 12).
    pub offsets: bool,
    /// Also repeat the global search every this many updates (default: only when the data
    /// call for it and whenever the samples have doubled, see
    /// [`OnlineOptions::recheck_every`]).
    pub recheck_every: Option<usize>,
}

impl Default for StopOptions {
    fn default() -> Self {
        Self {
            tolerance: 0.01,
            max_duration: None,
            offsets: true,
            recheck_every: None,
        }
    }
}

/// Why [`sense_until_certain`] failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum OnlineError {
    /// The motion cannot be carried out (the error names the time and the finger).
    #[error(transparent)]
    Sim(#[from] SimError),
    /// The localizer refused the object, the options or a sample.
    #[error("{origin}: {error}")]
    Localization {
        /// The scene.
        origin: String,
        /// What went wrong.
        error: LocalizationError,
    },
}

impl OnlineError {
    /// A stable machine-readable name of the kind of error, in snake case: the
    /// [`SimError::code`] of a simulation error, `localization` for a localizer's refusal.
    pub fn code(&self) -> &'static str {
        match self {
            OnlineError::Sim(e) => e.code(),
            OnlineError::Localization { .. } => "localization",
        }
    }
}

/// What [`sense_until_certain`] did.
#[derive(Debug, Clone)]
pub struct OnlineRun {
    /// The samples taken (up to and including the one that made the answer certain).
    pub measurements: Measurements,
    /// The truth at those samples.
    pub truth: Truth,
    /// One update per sample.
    pub updates: Vec<Update>,
    /// Whether the answer became certain before the time ran out.
    pub certain: bool,
    /// The last estimate.
    pub estimate: Option<Estimate>,
    /// Seconds of rolling: the time of the last sample taken.
    pub seconds: f64,
}

impl OnlineRun {
    /// Samples taken.
    #[must_use]
    pub fn samples(&self) -> usize {
        self.updates.len()
    }

    /// The longest update.
    #[must_use]
    pub fn max_update(&self) -> Duration {
        self.updates
            .iter()
            .map(|u| u.elapsed)
            .max()
            .unwrap_or_default()
    }

    /// The total time spent in updates.
    #[must_use]
    pub fn total_update(&self) -> Duration {
        self.updates.iter().map(|u| u.elapsed).sum()
    }
}

/// Simulates the sensing phase of `experiment` sample by sample (the same readings as
/// [`simulate`](crate::simulate)), feeding each to an [`OnlineLocalizer`] whose noise model is
/// the scene's, and stops at the first sample after which it is certain to
/// `options.tolerance`, or at `options.max_duration`.
///
/// # Errors
/// [`OnlineError::Sim`] for a motion that fails (naming the time and the finger);
/// [`OnlineError::Localization`] for a disk-like object or invalid options.
pub fn sense_until_certain(
    experiment: &Experiment,
    options: &StopOptions,
) -> Result<OnlineRun, OnlineError> {
    let mut sensing = experiment.sensing().clone();
    if let Some(d) = options.max_duration {
        sensing.duration = d;
    }
    let rolled = roll_at(experiment, &sensing.sample_times())?;
    let noise = experiment.noise();
    let (mut measurements, _) = sense(
        &rolled.states,
        experiment.finger_perimeters(),
        noise,
        experiment.seed(),
    );
    let offsets = noise.offset.filter(|_| options.offsets);
    if let Some(sigma) = offsets {
        add_offsets(
            &mut measurements,
            &rolled.rolling,
            &rolled.states,
            sigma,
            experiment.seed(),
        );
    }
    let fed =
        feed(experiment, &measurements, options).map_err(|error| OnlineError::Localization {
            origin: experiment.origin().to_string(),
            error,
        })?;
    let taken = fed.updates.len();
    measurements.samples.truncate(taken);
    let seconds = measurements.samples.last().map_or(0.0, |s| s.t);
    Ok(OnlineRun {
        truth: truth(&rolled.states[..taken], experiment.perimeter()),
        measurements,
        estimate: fed.estimate,
        updates: fed.updates,
        certain: fed.certain,
        seconds,
    })
}

/// What feeding the samples to the online localizer gave.
pub(crate) struct Fed {
    /// One update per sample taken (up to the first certain one).
    pub(crate) updates: Vec<Update>,
    pub(crate) certain: bool,
    pub(crate) estimate: Option<Estimate>,
}

/// The online localizer of `options` with the experiment's noise model (offsets used when the
/// samples carry them), fed `measurements` sample by sample until it is certain. The one place
/// in this crate that drives the estimation layer's online localizer.
pub(crate) fn feed(
    experiment: &Experiment,
    measurements: &Measurements,
    options: &StopOptions,
) -> Result<Fed, LocalizationError> {
    let strategy = if options.offsets && measurements.samples.iter().all(|s| s.offset.is_some()) {
        Strategy::Fused(FusedOptions::default())
    } else {
        Strategy::Global(GridOptions::default())
    };
    let mut online_options = OnlineOptions::default()
        .with_tolerance(options.tolerance)
        .with_localize(experiment.noise().localize_options(strategy));
    if let Some(every) = options.recheck_every {
        online_options = online_options.with_recheck_every(every);
    }
    let mut online = OnlineLocalizer::new(experiment.hand(), online_options)?;
    let mut updates = Vec::new();
    let mut certain = false;
    for m in &measurements.samples {
        let update = online.push(Sample::from(m))?;
        updates.push(update);
        if update.certain {
            certain = true;
            break;
        }
    }
    Ok(Fed {
        updates,
        certain,
        estimate: online.estimate(),
    })
}
