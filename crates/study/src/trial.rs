//! One trial: its scene simulated once, the sensors read exactly and with noise, every
//! strategy localizing from both, and for the first trials the whole procedure with both laws.

use crate::config::{FUSED, MULTI, NoiseSource, SINGLE, StudyConfig};
use crate::draw::{TrialScene, trial_scene};
use crate::error::StudyError;
use crate::reason;
use crate::rows::{Record, Row};
use rollgrasp_control::ControlKind;
use rollgrasp_estimation::{
    FusedOptions, GridOptions, Localization, LocalizationError, LocalizeOptions, Localizer,
    MultiStartOptions, NoiseModel, Sample, SingleStartOptions, Strategy,
};
use rollgrasp_geometry::{Hand, Shape, wrap};
use rollgrasp_sim::{
    Experiment, Measurements, Noise, ProcedureOptions, Rolled, Scene, SimError, add_offsets,
    equivalents, kind_name, roll, run_procedure, sense, symmetry_order,
};
use std::time::Instant;

/// A localization succeeds when its error is within this many of its own reported 1-sigma
/// uncertainties (plus `SUCCESS_FLOOR` of the perimeter).
pub const SIGMA_FACTOR: f64 = 5.0;
/// The error, as a fraction of the perimeter, below which a localization always succeeds: far
/// above the solver's precision on exact data, far below the width of any basin.
pub const SUCCESS_FLOOR: f64 = 1e-6;

/// `detail` of a failed localization whose reported equally good answers include the truth.
pub(crate) const AMBIGUOUS: &str = "ambiguous";

/// Runs trials, keeping the localizers' buffers between them (one runner per thread).
#[derive(Debug)]
pub struct TrialRunner {
    config: StudyConfig,
    /// One localizer per noise level (index 0: exact data, then `config.noise_levels`, or
    /// the given scene's noise model when the noise comes from it).
    localizers: Vec<Localizer>,
}

impl TrialRunner {
    /// A runner for `config` (checked first).
    pub fn new(config: &StudyConfig) -> Result<TrialRunner, StudyError> {
        config.validate()?;
        let models: Vec<NoiseModel> = match (&config.scene, config.noise_source()) {
            (Some(scene), NoiseSource::Scene) => {
                let n = &scene.sensing.noise;
                vec![NoiseModel::new(n.u, n.theta)]
            }
            _ => config
                .noise_levels
                .iter()
                .map(|&s| NoiseModel::new(s, s))
                .collect(),
        };
        let field = match config.noise_source() {
            NoiseSource::Scene => "scene.sensing.noise",
            NoiseSource::Levels => "noise_levels",
        };
        let localizers = std::iter::once(NoiseModel::new(0.0, 0.0))
            .chain(models)
            .map(|model| {
                localizer(model).map_err(|e| StudyError::InvalidConfig {
                    field: field.into(),
                    reason: e.to_string(),
                })
            })
            .collect::<Result<_, _>>()?;
        Ok(TrialRunner {
            config: config.clone(),
            localizers,
        })
    }

    /// The study's configuration.
    pub fn config(&self) -> &StudyConfig {
        &self.config
    }

    /// Runs trial `index`: draws its scene, simulates the sensing, localizes from exact and
    /// noisy data with every strategy, and (for the first `grasp_trials`) runs the whole
    /// procedure with both laws. A scene the simulator refuses gives one rejected scene row.
    pub fn run(&mut self, index: u64) -> Vec<Row> {
        let mut trial = trial_scene(&self.config, index);
        let shapes = std::mem::take(&mut trial.shapes);
        let mut rows = Vec::new();
        let mut scene_row = Row::new(&trial, Record::Scene, f64::NAN);
        scene_row.noise = trial.noise;
        let (experiment, rolled, mut clean) =
            match simulate(&trial.scene, shapes, &format!("study trial {index}")) {
                Ok(simulated) => simulated,
                Err(e) => {
                    scene_row.detail = match e {
                        Refused::Sim(e) => reason::rejected(&e),
                        Refused::Unwrappable(_) => reason::UNWRAPPABLE.into(),
                    };
                    rows.push(scene_row);
                    return rows;
                }
            };
        let hand = experiment.hand();
        let l = experiment.perimeter();
        scene_row.perimeter = l;
        scene_row.ok = true;
        rows.push(scene_row);
        let perimeters = experiment.finger_perimeters();
        let (mut noisy, _) = sense(&rolled.states, perimeters, experiment.noise(), trial.seed);
        let symmetry = symmetry_order(&hand.object);
        let initial = experiment.initial();
        let truths = equivalents(initial.s, initial.s_bar, symmetry, l);
        let level = match self.config.noise_source() {
            NoiseSource::Scene => 1,
            NoiseSource::Levels => self
                .config
                .noise_levels
                .iter()
                .position(|&s| s == trial.noise)
                .map_or(0, |p| p + 1),
        };
        let offset_noise = experiment.noise().offset.unwrap_or(0.0);
        let strategies = self.config.strategies();
        let fused = strategies.contains(&FUSED);
        for (data, sigma, offset_sigma, slot) in [
            (&mut clean, 0.0, 0.0, 0),
            (&mut noisy, trial.noise, offset_noise, level),
        ] {
            if fused {
                // The scene's offset noise for the noisy data, none for the exact.
                add_offsets(
                    data,
                    &rolled.rolling,
                    &rolled.states,
                    offset_sigma,
                    trial.seed,
                );
            }
            let samples = data.estimation_samples();
            for &name in &strategies {
                let mut row = Row::new(&trial, Record::Localization, l);
                row.noise = sigma;
                row.label = name.to_string();
                let strategy = self.strategy(name, trial.seed, offset_sigma);
                let clock = Instant::now();
                let result = localize(&mut self.localizers[slot], hand, &samples, &strategy);
                row.time_us = clock.elapsed().as_secs_f64() * 1e6;
                fill_localization(&mut row, result, &truths, symmetry, l);
                rows.push(row);
            }
        }
        if index < self.config.grasp_trials {
            rows.extend(grasp_rows(&trial, &experiment));
        }
        rows
    }

    /// The strategy of table name `name`, seeded by the trial; the fused one with offsets of
    /// noise level `offset_sigma`.
    fn strategy(&self, name: &str, seed: u64, offset_sigma: f64) -> Strategy {
        match name {
            SINGLE => Strategy::SingleStart(SingleStartOptions::new(None, seed)),
            MULTI => Strategy::MultiStart(MultiStartOptions::new(self.config.multistart, seed)),
            FUSED => Strategy::Fused(FusedOptions::default().with_offset_noise(offset_sigma)),
            _ => Strategy::Global(GridOptions::default()),
        }
    }
}

/// The localizer for data of noise `model`; each localization sets its strategy.
fn localizer(model: NoiseModel) -> Result<Localizer, LocalizationError> {
    Localizer::new(LocalizeOptions::default().with_noise(model))
}

/// Why the simulator refuses a trial's scene.
enum Refused {
    /// The scene does not build or its motion cannot be carried out.
    Sim(SimError),
    /// Exact readings move by more than half a finger between two samples.
    Unwrappable(String),
}

/// Builds `scene`, rolls its sensing motion and reads the sensors exactly: what every trial
/// needs before it localizes, or why the scene is refused.
fn simulate(
    scene: &Scene,
    shapes: [Option<Shape>; 3],
    origin: &str,
) -> Result<(Experiment, Rolled, Measurements), Refused> {
    let experiment = scene
        .clone()
        .build_with_shapes(origin, shapes)
        .map_err(Refused::Sim)?;
    let rolled = roll(&experiment).map_err(Refused::Sim)?;
    let (clean, warnings) = sense(
        &rolled.states,
        experiment.finger_perimeters(),
        &Noise::new(0.0, 0.0),
        scene.sensing.seed,
    );
    if let Some(w) = warnings.first() {
        // Readings that jump by half a finger between samples cannot be unwrapped: no hand
        // could localize from them, so the scene is not a fair trial.
        return Err(Refused::Unwrappable(w.to_string()));
    }
    Ok((experiment, rolled, clean))
}

/// Checks, before any trial runs, that the simulator accepts the given scene of a study
/// ([`StudyConfig::scene`]; nothing to check for random scenes): it builds, its sensing
/// motion rolls, and its exact readings can be unwrapped. Every trial runs the same scene and
/// motion (only the noise differs), so a scene that passes is accepted by every trial, and one
/// that fails is an error here instead of a rejected row per trial. `origin` names the scene
/// in the message (usually its file).
pub fn check_scene(config: &StudyConfig, origin: &str) -> Result<(), StudyError> {
    let Some(scene) = &config.scene else {
        return Ok(());
    };
    simulate(scene, [None, None, None], origin)
        .map(|_| ())
        .map_err(|e| StudyError::Scene {
            reason: match e {
                Refused::Sim(e) => e.to_string(),
                Refused::Unwrappable(w) => format!("{origin}: {w} (sensing.interval)"),
            },
        })
}

/// The one call of the estimation layer's localization in this crate.
fn localize(
    localizer: &mut Localizer,
    hand: &Hand,
    samples: &[Sample],
    strategy: &Strategy,
) -> Result<Localization, LocalizationError> {
    localizer.set_strategy(*strategy)?;
    localizer.localize(hand, samples)
}

/// Signed `a - b` the short way round, in `(-L/2, L/2]`.
fn signed_difference(a: f64, b: f64, l: f64) -> f64 {
    let d = wrap(a - b, l);
    if d > 0.5 * l { d - l } else { d }
}

/// Fills `row` with a localization's result: its signed errors to the nearest of `truths`,
/// its reported variances, and whether it succeeded.
pub(crate) fn fill_localization(
    row: &mut Row,
    result: Result<rollgrasp_estimation::Localization, LocalizationError>,
    truths: &[(f64, f64)],
    symmetry: usize,
    l: f64,
) {
    let found = match result {
        Ok(found) => found,
        Err(e) => {
            row.detail = reason::localization(&e).to_string();
            return;
        }
    };
    let (e0, e1) = nearest_truth(found.s0, found.s0_bar, truths, l);
    row.e0 = e0;
    row.e1 = e1;
    row.error = e0.abs().max(e1.abs());
    if let Some(c) = found.covariance {
        row.var0 = c[0][0];
        row.var1 = c[1][1];
    }
    let sigma = if row.noise > 0.0 {
        row.var0.max(row.var1).sqrt()
    } else {
        0.0
    };
    let sigma = if sigma.is_finite() { sigma } else { 0.0 };
    let tolerance = SUCCESS_FLOOR * l + SIGMA_FACTOR * sigma;
    row.ok = row.error <= tolerance;
    // Beyond the object's own symmetry (k-fold: k^2 answers of equation 12, each contact moved
    // by its own multiple of L/k) the estimator may say that other answers fit as well. When
    // the truth is among them the data could not tell, which is not the same failure as
    // missing the truth: such rows are marked, still counted as failures.
    if !row.ok && found.equivalent > symmetry * symmetry {
        let among = found.equivalents().iter().any(|p| {
            let (a, b) = nearest_truth(p.s0, p.s0_bar, truths, l);
            a.abs().max(b.abs()) <= tolerance
        });
        if among {
            row.detail = AMBIGUOUS.into();
        }
    }
}

/// The signed errors `(s0, s0_bar)` of an answer to the nearest of `truths` (short way round).
fn nearest_truth(s0: f64, s0_bar: f64, truths: &[(f64, f64)], l: f64) -> (f64, f64) {
    truths
        .iter()
        .map(|t| {
            (
                signed_difference(s0, t.0, l),
                signed_difference(s0_bar, t.1, l),
            )
        })
        .fold((f64::INFINITY, f64::INFINITY), |best, e| {
            if e.0.abs().max(e.1.abs()) < best.0.abs().max(best.1.abs()) {
                e
            } else {
                best
            }
        })
}

/// The whole procedure on the trial's noisy scene with the feedback law, the open-loop law
/// compared from the same start: one row per law, each checked at its own final contacts.
fn grasp_rows(trial: &TrialScene, experiment: &Experiment) -> Vec<Row> {
    let options = ProcedureOptions {
        // The library's default: fused, since the study's scenes measure the offsets.
        strategy: None,
        controller: Some(ControlKind::Feedback),
        compare_control: true,
        ..ProcedureOptions::default()
    };
    let laws = [ControlKind::Feedback, ControlKind::OpenLoop];
    let base = |kind: ControlKind| {
        let mut row = Row::new(trial, Record::Grasp, experiment.perimeter());
        row.noise = trial.noise;
        row.label = kind_name(kind).to_string();
        row
    };
    match run_procedure(experiment, &options, &mut |_| {}) {
        Err(e) => {
            let reason = reason::procedure(&e);
            laws.iter()
                .map(|&k| {
                    let mut row = base(k);
                    row.detail = reason.clone();
                    row
                })
                .collect()
        }
        Ok(out) => {
            let mut rows = Vec::new();
            let runs = std::iter::once((&out.control, out.timings.control))
                .chain(out.comparison.as_ref().map(|c| (c, out.timings.comparison)));
            for (run, time) in runs {
                let mut row = base(run.kind);
                row.error = run.error;
                row.e0 = out.localization_error;
                row.time_us = time * 1e6;
                match rollgrasp_sim::procedure::check(experiment, run) {
                    Ok(c) => row.ok = c.holds,
                    Err(e) => row.detail = reason::procedure(&e),
                }
                rows.push(row);
            }
            rows
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::draw::ObjectKind;
    use crate::summary::Summary;

    fn row(trial: u64, record: Record, label: &str, noise: f64, ok: bool, error: f64) -> Row {
        Row {
            trial,
            record,
            object: ObjectKind::Spline,
            perimeter: 10.0,
            noise,
            label: label.into(),
            ok,
            error,
            e0: error,
            e1: -0.5 * error,
            var0: 0.01,
            var1: 0.04,
            time_us: 12.5,
            detail: if ok {
                String::new()
            } else {
                "contact_lost".into()
            },
        }
    }

    fn placement(s0: f64, s0_bar: f64) -> rollgrasp_estimation::Placement {
        rollgrasp_estimation::Placement {
            s0,
            s0_bar,
            cost: 1e-6,
        }
    }

    fn found(
        solutions: Vec<rollgrasp_estimation::Placement>,
        equivalent: usize,
    ) -> rollgrasp_estimation::Localization {
        rollgrasp_estimation::Localization {
            s0: solutions[0].s0,
            s0_bar: solutions[0].s0_bar,
            cost: solutions[0].cost,
            perimeter: 10.0,
            solutions,
            equivalent,
            std: Some((1e-3, 1e-3)),
            covariance: Some([[1e-6, 0.0], [0.0, 1e-6]]),
            residual_variance: 1e-6,
            warnings: Vec::new(),
            grid_size: None,
            reports: Vec::new(),
            certificate: None,
        }
    }

    #[test]
    fn a_missed_truth_among_the_reported_equals_is_marked_ambiguous() {
        let truths = [(2.0, 7.0)];
        let best_wrong = placement(4.0, 7.0);
        let truth_like = placement(2.0 + 1e-4, 7.0 - 1e-4);
        let mut marked = row(0, Record::Localization, "global", 0.01, false, f64::NAN);
        marked.detail.clear();
        let mut unmarked = marked.clone();
        let mut only_best = marked.clone();
        // Truth reported as equally good: a failure, but marked.
        fill_localization(
            &mut marked,
            Ok(found(vec![best_wrong, truth_like], 2)),
            &truths,
            1,
            10.0,
        );
        assert!(!marked.ok);
        assert_eq!(marked.detail, AMBIGUOUS);
        assert!((marked.error - 2.0).abs() < 1e-12, "{}", marked.error);
        // The truth is a solution but not among the equals: a plain miss.
        fill_localization(
            &mut unmarked,
            Ok(found(vec![best_wrong, truth_like], 1)),
            &truths,
            1,
            10.0,
        );
        assert!(!unmarked.ok);
        assert!(unmarked.detail.is_empty());
        // Two equals, but a 2-fold symmetric object has four by itself (k^2): not marked.
        fill_localization(
            &mut only_best,
            Ok(found(vec![best_wrong, truth_like], 2)),
            &truths,
            2,
            10.0,
        );
        assert!(only_best.detail.is_empty());
        let mut s = Summary::default();
        s.add(&marked);
        s.add(&unmarked);
        let g = &s.localization[0].1;
        assert_eq!((g.trials, g.successes, g.ambiguous), (2, 0, 1));
    }
}
