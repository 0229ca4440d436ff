//! Sensing that stops as soon as it knows (issue 6): the sensing phase of a scene fed sample by
//! sample to the estimation layer's [`OnlineLocalizer`], ending at the first sample after
//! which the answer is unique and certain to a tolerance; and the measured finger offsets
//! (finger 2's frame origin in finger 1's frame) that the fused localization uses.

use crate::data::{Measurements, Truth};
use crate::error::SimError;
use crate::scene::Scene;
use crate::sensing::{sense, truth};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use rollgrasp_estimation::{
    Estimate, FusedOptions, GridOptions, LocalizationError, LocalizeOptions, NoiseModel,
    OnlineLocalizer, OnlineOptions, Sample, Strategy, Update,
};
use rollgrasp_geometry::Curve;
use rollgrasp_kinematics::{Rolling, RollingOptions, State};
use std::time::Duration;

/// The noise stream of the offsets, apart from the readings' so that adding offsets leaves the
/// other readings of a scene unchanged.
const OFFSET_STREAM: u64 = 0x6f66_6673_6574;

/// Writes the measured offset into every sample of `measurements` (one per state): the exact
/// [`Rolling::offset`] plus independent Gaussian noise of standard deviation `sigma` on each
/// coordinate, drawn from `seed` on a stream of its own (two draws per sample, `x` then `y`),
/// so that the other readings do not change. [`simulate`](crate::simulate) calls it with the
/// scene's `noise.offset`.
pub fn add_offsets(
    measurements: &mut Measurements,
    rolling: &Rolling,
    states: &[State],
    sigma: f64,
    seed: u64,
) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(OFFSET_STREAM);
    for (sample, state) in measurements.samples.iter_mut().zip(states) {
        let o = rolling.offset(state);
        let ex: f64 = rng.sample(StandardNormal);
        let ey: f64 = rng.sample(StandardNormal);
        sample.offset = Some((o.x + sigma * ex, o.y + sigma * ey));
    }
}

/// Settings of [`sense_until_certain`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StopOptions {
    /// Stop when both 1-sigma uncertainties are below this (arc length) and the answer is
    /// unique.
    pub tolerance: f64,
    /// Roll at most this long, in seconds (default: the scene's `sensing.duration`).
    pub max_duration: Option<f64>,
    /// Measure the finger offsets (with the scene's `noise.offset`, as
    /// [`simulate`](crate::simulate) does) and use them (fused localization); default `true`.
    /// `false` gives the contract's samples alone (equation 12).
    pub offsets: bool,
    /// After certification, repeat the global search every this many updates.
    pub recheck_every: usize,
}

impl Default for StopOptions {
    fn default() -> Self {
        Self {
            tolerance: 0.01,
            max_duration: None,
            offsets: true,
            recheck_every: rollgrasp_estimation::DEFAULT_RECHECK_EVERY,
        }
    }
}

/// Why [`sense_until_certain`] failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum OnlineError {
    /// The scene is invalid or its motion cannot be carried out.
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

/// Simulates the sensing phase of `scene` sample by sample (the same readings as
/// [`simulate`](crate::simulate)), feeding each to an [`OnlineLocalizer`] whose noise model is
/// the scene's, and stops at the first sample after which it is certain to
/// `options.tolerance`, or at `options.max_duration`.
///
/// # Errors
/// [`OnlineError::Sim`] for an invalid scene or a motion that fails (naming the time and the
/// finger); [`OnlineError::Localization`] for a disk-like object or invalid options.
pub fn sense_until_certain(
    scene: &Scene,
    origin: &str,
    options: &StopOptions,
) -> Result<OnlineRun, OnlineError> {
    let hand = scene.hand(origin)?;
    let motion_error = |error| SimError::Motion {
        origin: origin.to_string(),
        error,
    };
    let mut sensing = scene.sensing.clone();
    if let Some(d) = options.max_duration {
        sensing.duration = d;
    }
    let times = sensing.sample_times();
    let rolling = Rolling::new(
        hand.clone(),
        scene.initial,
        scene.motion.clone(),
        RollingOptions::default(),
    )
    .map_err(motion_error)?;
    let states = rolling.exact(&times).map_err(motion_error)?;
    let perimeters = (hand.finger.perimeter(), hand.finger_bar.perimeter());
    let noise = &scene.sensing.noise;
    let (mut measurements, _) = sense(&states, perimeters, noise, scene.sensing.seed);
    if options.offsets {
        add_offsets(
            &mut measurements,
            &rolling,
            &states,
            noise.offset,
            scene.sensing.seed,
        );
    }
    let fed =
        feed(&hand, &measurements, scene, options).map_err(|error| OnlineError::Localization {
            origin: origin.to_string(),
            error,
        })?;
    let taken = fed.updates.len();
    measurements.samples.truncate(taken);
    let seconds = measurements.samples.last().map_or(0.0, |s| s.t);
    Ok(OnlineRun {
        truth: truth(&states[..taken], hand.object.perimeter()),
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

/// The online localizer of `options` with the scene's noise model (offsets used when the
/// samples carry them), fed `measurements` sample by sample until it is certain.
pub(crate) fn feed(
    hand: &rollgrasp_geometry::Hand,
    measurements: &Measurements,
    scene: &Scene,
    options: &StopOptions,
) -> Result<Fed, LocalizationError> {
    let noise = &scene.sensing.noise;
    let strategy = if options.offsets {
        Strategy::Fused(FusedOptions::default().with_offset_noise(noise.offset))
    } else {
        Strategy::Global(GridOptions::default())
    };
    let online_options = OnlineOptions::default()
        .with_tolerance(options.tolerance)
        .with_recheck_every(options.recheck_every)
        .with_localize(
            LocalizeOptions::new(strategy).with_noise(NoiseModel::new(noise.u, noise.theta)),
        );
    let mut online = OnlineLocalizer::new(hand, online_options)?;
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
