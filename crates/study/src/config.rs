//! What a study runs, which part of it a shard runs, and the manifest that says both.

use crate::error::StudyError;
use rollgrasp_sim::{Noise, Scene};
use serde::{Deserialize, Serialize};

/// What a study runs: its size, seed, noise levels and which parts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyConfig {
    /// Number of trials (indices `0..trials`).
    pub trials: u64,
    /// The study's seed; trial `i` uses [`trial_seed`](crate::trial_seed)`(seed, i)`.
    pub seed: u64,
    /// Noise levels: each trial draws one, `sigma`, and uses it as the standard deviation of
    /// the tactile readings (arc length) and of the rotations (radians).
    pub noise_levels: Vec<f64>,
    /// Number of starts of the `MultiStart` strategy.
    pub multistart: usize,
    /// Also localize with the fused residuals (readings plus measured finger offsets, whose
    /// noise is the trial's `sigma`).
    pub fused: bool,
    /// Trials with index below this also run the whole procedure with both control laws.
    pub grasp_trials: u64,
    /// The one scene every trial runs, instead of a random scene per trial (absent: random
    /// scenes). Each trial gives it its own sensing seed; see [`NoiseSource`] for its noise.
    /// Held in the manifest, so that a merge checks that its shards ran the same scene.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scene: Option<Scene>,
}

/// Where the noise of a study's noisy readings comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NoiseSource {
    /// Each trial draws one of [`StudyConfig::noise_levels`] (random scenes, and a given
    /// scene whose sensors are exact).
    Levels,
    /// The given scene's own noise model (`sensing.noise`), the same for every trial.
    Scene,
}

impl NoiseSource {
    /// `levels` or `scene`, as the command's output names it.
    pub fn as_str(self) -> &'static str {
        match self {
            NoiseSource::Levels => "levels",
            NoiseSource::Scene => "scene",
        }
    }
}

impl Default for StudyConfig {
    fn default() -> StudyConfig {
        StudyConfig {
            trials: 10_000,
            seed: 1,
            noise_levels: vec![0.001, 0.003, 0.01],
            multistart: 20,
            fused: true,
            grasp_trials: 200,
            scene: None,
        }
    }
}

impl StudyConfig {
    /// The most trials a study may have: `10^7`. The trials stream (memory holds one batch of
    /// rows), so the cap bounds the run's time and the size of its rows file (a few
    /// gigabytes), not its memory.
    pub const MAX_TRIALS: u64 = 10_000_000;

    /// The most worker threads a study may be given (`--threads`).
    pub const MAX_THREADS: usize = 256;

    /// Checks every setting; errors name it.
    pub fn validate(&self) -> Result<(), StudyError> {
        let invalid = |field: &str, reason: String| StudyError::InvalidConfig {
            field: field.to_string(),
            reason,
        };
        if self.trials == 0 {
            return Err(invalid("trials", "must be at least 1".into()));
        }
        if self.trials > StudyConfig::MAX_TRIALS {
            return Err(invalid(
                "trials",
                format!(
                    "must be at most {} (10^7), got {}",
                    StudyConfig::MAX_TRIALS,
                    self.trials
                ),
            ));
        }
        if self.grasp_trials > StudyConfig::MAX_TRIALS {
            return Err(invalid(
                "grasp_trials",
                format!(
                    "must be at most {} (10^7), got {}",
                    StudyConfig::MAX_TRIALS,
                    self.grasp_trials
                ),
            ));
        }
        if self.noise_levels.is_empty() {
            return Err(invalid("noise_levels", "at least one is needed".into()));
        }
        for &s in &self.noise_levels {
            if !(s.is_finite() && s > 0.0) {
                return Err(invalid(
                    "noise_levels",
                    format!("each must be finite and positive, got {s}"),
                ));
            }
        }
        if self.multistart == 0 {
            return Err(invalid("multistart", "must be at least 1".into()));
        }
        let max_starts = rollgrasp_estimation::MultiStartOptions::MAX_STARTS;
        if self.multistart > max_starts {
            return Err(invalid(
                "multistart",
                format!("must be at most {max_starts}, got {}", self.multistart),
            ));
        }
        Ok(())
    }

    /// The strategies run on every trial, with their table names, in table order. `fused`
    /// needs measured finger offsets: it is left out when [`fused`](Self::fused) is off, and
    /// for a given scene whose own noise model measures no offsets.
    pub fn strategies(&self) -> Vec<&'static str> {
        let mut v = vec![SINGLE, MULTI, GLOBAL];
        if self.fused && self.measures_offsets() {
            v.push(FUSED);
        }
        v
    }

    /// Whether the trials' hand measures the finger offsets: always for random scenes and for
    /// a given scene with exact sensors (the study adds offsets of the drawn noise level),
    /// else when the scene's noise model says so.
    pub fn measures_offsets(&self) -> bool {
        self.noise_source() == NoiseSource::Levels
            || self
                .scene
                .as_ref()
                .is_some_and(|s| s.sensing.noise.measures_offsets())
    }

    /// Where the noisy readings' noise comes from: the given scene's own noise model when it
    /// has any noise, else the drawn [`noise_levels`](Self::noise_levels).
    pub fn noise_source(&self) -> NoiseSource {
        match &self.scene {
            Some(scene) if is_noisy(&scene.sensing.noise) => NoiseSource::Scene,
            _ => NoiseSource::Levels,
        }
    }
}

/// Whether any of `noise`'s standard deviations is positive.
pub(crate) fn is_noisy(noise: &Noise) -> bool {
    noise.u > 0.0 || noise.theta > 0.0 || noise.offset.is_some_and(|o| o > 0.0)
}

/// The table name of the `SingleStart` strategy (one seeded random start): the name the
/// command line gives it (`--strategy single`).
pub(crate) const SINGLE: &str = "single";
/// The table name of the `MultiStart` strategy.
pub(crate) const MULTI: &str = "multi";
/// The table name of the `Global` strategy.
pub(crate) const GLOBAL: &str = "global";
/// The table name of the `Fused` strategy.
pub(crate) const FUSED: &str = "fused";

/// One shard of a study: the trials whose index is `index` modulo `count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// This shard, `0..count`.
    pub index: u64,
    /// The number of shards, at least 1.
    pub count: u64,
}

impl Shard {
    /// The whole study as one shard.
    pub const WHOLE: Shard = Shard { index: 0, count: 1 };

    /// Parses `I/N` with `0 <= I < N`.
    pub fn parse(text: &str) -> Result<Shard, StudyError> {
        let invalid = |reason: String| StudyError::InvalidConfig {
            field: "--shard".into(),
            reason,
        };
        let (i, n) = text
            .split_once('/')
            .ok_or_else(|| invalid(format!("expected I/N (for example 0/4), got {text:?}")))?;
        let parse = |s: &str, what: &str| {
            s.trim()
                .parse::<u64>()
                .map_err(|_| invalid(format!("{what} in {text:?} is not a whole number")))
        };
        let (index, count) = (parse(i, "I")?, parse(n, "N")?);
        if count == 0 {
            return Err(invalid(format!("N must be at least 1 in {text:?}")));
        }
        if index >= count {
            return Err(invalid(format!(
                "I must be below N (shards are numbered 0 to N-1), got {text:?}"
            )));
        }
        Ok(Shard { index, count })
    }

    /// Whether trial `i` belongs to this shard.
    pub fn contains(&self, trial: u64) -> bool {
        trial % self.count == self.index
    }

    /// The trials of this shard among `0..trials`, in order.
    pub fn trials(&self, trials: u64) -> impl Iterator<Item = u64> + use<> {
        let (index, count) = (self.index, self.count);
        (index..trials).step_by(usize::try_from(count).unwrap_or(usize::MAX))
    }

    /// How many of the trials `0..trials` this shard holds (without listing them).
    pub fn trial_count(&self, trials: u64) -> u64 {
        if self.index >= trials {
            0
        } else {
            (trials - self.index - 1) / self.count.max(1) + 1
        }
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// The manifest every study folder holds (`study.ron`): the configuration and the shard, so
/// that a merge can check its inputs belong together.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// The study.
    pub config: StudyConfig,
    /// Which shard this folder holds.
    pub shard: Shard,
}

impl Manifest {
    /// The manifest as RON text.
    pub fn to_ron_string(&self) -> Result<String, StudyError> {
        ron::ser::to_string_pretty(self, ron::ser::PrettyConfig::default()).map_err(|e| {
            StudyError::InvalidConfig {
                field: "manifest".into(),
                reason: e.to_string(),
            }
        })
    }

    /// Parses a manifest and checks it (a shard `index` below its `count`, a `count` of at
    /// least 1, a valid configuration); `origin` names it in messages.
    pub fn from_ron_str(text: &str, origin: &str) -> Result<Manifest, StudyError> {
        let manifest: Manifest = ron::from_str(text).map_err(|e| StudyError::BadRow {
            origin: origin.to_string(),
            line: e.span.start.line,
            reason: e.code.to_string(),
        })?;
        let bad = |reason: String| StudyError::InvalidConfig {
            field: format!("{origin}: shard"),
            reason,
        };
        if manifest.shard.count == 0 {
            return Err(bad("count must be at least 1, got 0".into()));
        }
        if manifest.shard.index >= manifest.shard.count {
            return Err(bad(format!(
                "index must be below count, got {}/{}",
                manifest.shard.index, manifest.shard.count
            )));
        }
        manifest.config.validate().map_err(|e| match e {
            StudyError::InvalidConfig { field, reason } => StudyError::InvalidConfig {
                field: format!("{origin}: config.{field}"),
                reason,
            },
            other => other,
        })?;
        Ok(manifest)
    }
}
