//! Stage 2: the localization of the contacts at `t_0` from the readings and the shapes alone.

use super::ProcedureError;
use crate::data::Measurements;
use crate::scene::Experiment;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rollgrasp_estimation::{
    Localization, LocalizeOptions, Localizer, Placement, SingleStartOptions, Strategy,
};

/// What the localization stage found, and how it searched.
#[derive(Debug, Clone)]
pub struct Localized {
    /// The localization result.
    pub localization: Localization,
    /// The localization options used: the strategy, and the noise model from the scene's
    /// sensor noise.
    pub options: LocalizeOptions,
    /// The strategy used (also in `options`).
    pub strategy: Strategy,
}

/// One seeded random initial guess and where a single Levenberg-Marquardt start from it ends.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RandomGuess {
    /// The guess `(s0, s0_bar)`, uniform on `[0, L)^2` from the scene's seed.
    pub guess: (f64, f64),
    /// Where the single start ended, with its cost; `None` if that run failed.
    pub result: Option<Placement>,
}

/// Stage 2: localizes the contacts at `t_0` from `measurements` with `strategy`, else the
/// scene's `grasp.strategy`, else [`Strategy::for_samples`] (fused when every sample carries
/// an offset); the noise model is the scene's sensor noise.
pub fn localize(
    experiment: &Experiment,
    measurements: &Measurements,
    strategy: Option<Strategy>,
) -> Result<Localized, ProcedureError> {
    let samples = measurements.estimation_samples();
    let strategy = strategy
        .or(experiment.grasp().strategy)
        .unwrap_or_else(|| Strategy::for_samples(&samples));
    let options = experiment.noise().localize_options(strategy);
    let strategy = options.strategy;
    let localization = Localizer::new(options)
        .and_then(|mut localizer| localizer.localize(experiment.hand(), &samples))
        .map_err(|error| ProcedureError::Localization {
            origin: experiment.origin().to_string(),
            error,
        })?;
    Ok(Localized {
        localization,
        options,
        strategy,
    })
}

/// The paper's Figure 6 (c): one random guess, uniform on `[0, L)^2` from the scene's seed,
/// and where a single start from it goes with `options` (those of the localization stage).
pub fn random_guess(
    experiment: &Experiment,
    measurements: &Measurements,
    options: &LocalizeOptions,
) -> RandomGuess {
    let l = experiment.perimeter();
    let mut rng = ChaCha8Rng::seed_from_u64(experiment.seed());
    let guess = (rng.random::<f64>() * l, rng.random::<f64>() * l);
    let single = Strategy::SingleStart(SingleStartOptions::new(Some(guess), experiment.seed()));
    let samples = measurements.estimation_samples();
    let result = Localizer::new(options.with_strategy(single))
        .and_then(|mut localizer| localizer.localize(experiment.hand(), &samples))
        .ok()
        .map(|r| Placement {
            s0: r.s0,
            s0_bar: r.s0_bar,
            cost: r.cost,
        });
    RandomGuess { guess, result }
}
