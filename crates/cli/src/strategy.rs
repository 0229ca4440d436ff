//! The localization strategy and noise model as every command names them: one set of flags
//! (`--strategy single|multi|global|fused`, `--starts`, `--seed`, `--guess`, `--noise-u`,
//! `--noise-theta`, `--noise-offset`), one description in text and figure captions
//! ([`describe`]), and one JSON shape ([`StrategyJson`], [`NoiseJson`]).
//!
//! The default strategy is the paper's setting unless the data say more: `fused` when every
//! sample carries a measured finger offset, else `global` (for `run` and `demo`, the scene's
//! `grasp.strategy` first). The default seed of the random guesses is the scene's
//! `sensing.seed`, so `localize` on the measurements of a scene picks the guesses `run` picks.
//! The default noise model is the scene's `sensing.noise`.

use crate::json::InitialContacts;
use rollgrasp_estimation::{
    FusedOptions, GridOptions, MultiStartOptions, NoiseModel, Sample, SingleStartOptions, Strategy,
};
use rollgrasp_geometry::Short;
use rollgrasp_sim::Noise;
use serde::Serialize;

/// `--seed`: a whole number from 0 to 2^64 - 1, said in those terms when it is not.
fn seed(text: &str) -> Result<u64, String> {
    text.parse::<u64>().map_err(|_| {
        format!("`{text}` is not a seed: a whole number from 0 to 18446744073709551615")
    })
}

/// Most random starts `--starts` accepts: the estimation layer's cap, each start one
/// Levenberg-Marquardt solve.
pub const MAX_STARTS: usize = MultiStartOptions::MAX_STARTS;

/// The strategies, as the flag names them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum StrategyName {
    /// Levenberg-Marquardt from one guess (`--guess`, or a seeded random one), as in the paper.
    Single,
    /// The best of `--starts` seeded random guesses (the paper's remedy).
    Multi,
    /// A grid search that cannot miss the answer's basin, then Levenberg-Marquardt.
    Global,
    /// As `global`, with the measured finger offsets as two more equations per sample (needs
    /// an offset in every sample).
    Fused,
}

/// The strategy flags, shared by `localize`, `run` and `demo`.
#[derive(Debug, Clone, clap::Args)]
pub struct StrategyArgs {
    /// Localization strategy [default: `fused` when every sample carries a finger offset, else
    /// `global`; for `run`, the scene's `grasp.strategy` first].
    #[arg(long, value_enum)]
    pub strategy: Option<StrategyName>,
    /// `multi`: number of random starts (1 to 10000).
    #[arg(long, default_value_t = 20, value_name = "N",
          value_parser = crate::commands::between(1, MAX_STARTS))]
    pub starts: usize,
    /// `single` / `multi`: seed of the random guesses [default: the scene's `sensing.seed`].
    #[arg(long, value_name = "S", value_parser = seed)]
    pub seed: Option<u64>,
    /// `single`: the initial guess `S0,S0_BAR` (random when absent).
    #[arg(long, value_name = "S0,S0_BAR", value_parser = parse_pair)]
    pub guess: Option<(f64, f64)>,
}

/// A flag combination that means nothing: exit 2, like clap's own usage errors.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct UsageError(pub String);

impl StrategyArgs {
    /// The strategy the flags name, `None` when `--strategy` is absent; `seed` is the default
    /// of `--seed`. `--guess` without `--strategy single` is a [`UsageError`].
    pub fn chosen(&self, seed: u64) -> Result<Option<Strategy>, UsageError> {
        if self.guess.is_some() && self.strategy != Some(StrategyName::Single) {
            return Err(UsageError(
                "--guess is the start of `--strategy single` and means nothing without it"
                    .to_string(),
            ));
        }
        let seed = self.seed.unwrap_or(seed);
        Ok(self.strategy.map(|name| match name {
            StrategyName::Single => {
                Strategy::SingleStart(SingleStartOptions::new(self.guess, seed))
            }
            StrategyName::Multi => Strategy::MultiStart(MultiStartOptions::new(self.starts, seed)),
            StrategyName::Global => Strategy::Global(GridOptions::default()),
            StrategyName::Fused => Strategy::Fused(FusedOptions::default()),
        }))
    }

    /// [`chosen`](Self::chosen), else the default for `samples` ([`Strategy::for_samples`]).
    pub fn for_samples(&self, seed: u64, samples: &[Sample]) -> Result<Strategy, UsageError> {
        Ok(self
            .chosen(seed)?
            .unwrap_or_else(|| Strategy::for_samples(samples)))
    }
}

fn parse_pair(text: &str) -> Result<(f64, f64), String> {
    let (a, b) = text
        .split_once(',')
        .ok_or_else(|| format!("expected two numbers `S0,S0_BAR`, got `{text}`"))?;
    let num = |s: &str| match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(v) => Err(format!("`{s}` must be a finite number, got {v}")),
        Err(e) => Err(format!("`{s}` is not a number: {e}")),
    };
    Ok((num(a)?, num(b)?))
}

/// The noise-model flags, shared by `localize` and `track`.
#[derive(Debug, Clone, clap::Args)]
pub struct NoiseArgs {
    /// Standard deviation of the tactile readings (arc length) [default: the scene's
    /// `sensing.noise.u`]; 0 = unknown, estimated from the residuals.
    #[arg(long, value_name = "SIGMA", value_parser = noise_level)]
    pub noise_u: Option<f64>,
    /// Standard deviation of the finger rotations (radians) [default: the scene's
    /// `sensing.noise.theta`].
    #[arg(long, value_name = "SIGMA", value_parser = noise_level)]
    pub noise_theta: Option<f64>,
    /// Standard deviation of each finger-offset coordinate (length), for `fused` [default:
    /// the scene's `sensing.noise.offset`]; 0 = unknown.
    #[arg(long, value_name = "SIGMA", value_parser = noise_level)]
    pub noise_offset: Option<f64>,
}

fn noise_level(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(v) if v == 0.0 || rollgrasp_estimation::NOISE_LEVELS.contains(&v) => Ok(v),
        Ok(v) => Err(format!(
            "a standard deviation {}, got {}",
            rollgrasp_estimation::NOISE_LEVELS_ALLOWED,
            Short(v)
        )),
        Err(e) => Err(format!("`{text}` is not a number: {e}")),
    }
}

/// The noise model in use and where it came from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoiseChoice {
    /// Readings and rotations.
    pub model: NoiseModel,
    /// Each finger-offset coordinate (0 = unknown).
    pub offset: f64,
    /// Where the numbers came from.
    pub source: NoiseSource,
}

/// Where a noise model came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum NoiseSource {
    /// Every number from the scene's `sensing.noise`.
    Scene,
    /// At least one number from a `--noise-*` flag, the others from the scene.
    Flags,
}

impl NoiseArgs {
    /// The flags' noise model, each number absent from the flags taken from `scene`.
    pub fn resolve(&self, scene: &Noise) -> NoiseChoice {
        let from_flags =
            self.noise_u.is_some() || self.noise_theta.is_some() || self.noise_offset.is_some();
        NoiseChoice {
            model: NoiseModel::new(
                self.noise_u.unwrap_or(scene.u),
                self.noise_theta.unwrap_or(scene.theta),
            ),
            offset: self.noise_offset.or(scene.offset).unwrap_or(0.0),
            source: if from_flags {
                NoiseSource::Flags
            } else {
                NoiseSource::Scene
            },
        }
    }
}

impl NoiseChoice {
    /// The model of a scene's `sensing.noise`.
    pub fn of_scene(scene: &Noise) -> NoiseChoice {
        NoiseArgs {
            noise_u: None,
            noise_theta: None,
            noise_offset: None,
        }
        .resolve(scene)
    }

    /// `strategy` with this model's offset noise when it is fused.
    pub fn apply(&self, strategy: Strategy) -> Strategy {
        match strategy {
            Strategy::Fused(fused) => Strategy::Fused(fused.with_offset_noise(self.offset)),
            other => other,
        }
    }

    /// The model in words: `u 0.002, theta 0.001 (from the scene)`, or that it is unknown.
    pub fn describe(&self, fused: bool) -> String {
        let source = match self.source {
            NoiseSource::Scene => "from the scene",
            NoiseSource::Flags => "from the flags",
        };
        if self.model.is_zero() && (!fused || self.offset == 0.0) {
            return format!("none given ({source}): the 1-sigma uses the residuals' variance");
        }
        let mut text = format!(
            "u {}, theta {}",
            short(self.model.u),
            short(self.model.theta)
        );
        if fused {
            text += &format!(", offset {}", short(self.offset));
        }
        format!("{text} ({source})")
    }
}

/// `x` briefly: as written when short (`0.002`), else in scientific notation.
fn short(x: f64) -> String {
    let plain = format!("{x}");
    if plain.len() <= 8 {
        plain
    } else {
        format!("{x:.3e}")
    }
}

/// What data a strategy uses, as every output says it.
pub fn data_of(strategy: &Strategy) -> &'static str {
    match strategy {
        Strategy::Fused(_) => "equation (12) + finger offsets",
        _ => "equation (12): readings and rotations",
    }
}

/// The flag's name of a strategy.
pub fn name_of(strategy: &Strategy) -> &'static str {
    match strategy {
        Strategy::SingleStart(_) => "single",
        Strategy::MultiStart(_) => "multi",
        Strategy::Fused(_) => "fused",
        _ => "global",
    }
}

/// A strategy in words, for the text outputs and the figures' captions:
/// `multi (20 starts, seed 7) on equation (12): readings and rotations`.
pub fn describe(strategy: &Strategy) -> String {
    let name = name_of(strategy);
    let parameters = match strategy {
        Strategy::SingleStart(o) => match o.guess {
            Some((a, b)) => format!(" (from s0 = {}, s0_bar = {})", Short(a), Short(b)),
            None => format!(" (random guess, seed {})", o.seed),
        },
        Strategy::MultiStart(o) => format!(" ({} starts, seed {})", o.starts, o.seed),
        _ => String::new(),
    };
    format!("{name}{parameters} on {}", data_of(strategy))
}

/// A strategy in every JSON document: its name, its parameters (only those it has) and the
/// data it uses.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StrategyJson {
    /// What it uses: `equation (12): readings and rotations` or `equation (12) + finger
    /// offsets`.
    pub data: &'static str,
    /// `single` with `--guess`: the guess.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub guess: Option<InitialContacts>,
    /// `single`, `multi`, `global` or `fused`.
    pub name: &'static str,
    /// `single` (without a guess) and `multi`: the seed of the random guesses.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// `multi`: the number of starts.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub starts: Option<usize>,
}

impl From<&Strategy> for StrategyJson {
    fn from(strategy: &Strategy) -> StrategyJson {
        let (guess, seed, starts) = match strategy {
            Strategy::SingleStart(o) => match o.guess {
                Some(g) => (Some(InitialContacts::from(g)), None, None),
                None => (None, Some(o.seed), None),
            },
            Strategy::MultiStart(o) => (None, Some(o.seed), Some(o.starts)),
            _ => (None, None, None),
        };
        StrategyJson {
            data: data_of(strategy),
            guess,
            name: name_of(strategy),
            seed,
            starts,
        }
    }
}

/// The noise model in every JSON document.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct NoiseJson {
    /// Each finger-offset coordinate (the fused strategy's), 0 = unknown.
    pub offset: f64,
    /// `scene` or `flags`.
    pub source: NoiseSource,
    /// The finger rotations', radians; 0 = unknown.
    pub theta: f64,
    /// The tactile readings', arc length; 0 = unknown (estimated from the residuals).
    pub u: f64,
}

impl From<&NoiseChoice> for NoiseJson {
    fn from(n: &NoiseChoice) -> NoiseJson {
        NoiseJson {
            offset: n.offset,
            source: n.source,
            theta: n.model.theta,
            u: n.model.u,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::json::tests::assert_keys_sorted;

    fn args(strategy: Option<StrategyName>, guess: Option<(f64, f64)>) -> StrategyArgs {
        StrategyArgs {
            strategy,
            starts: 20,
            seed: None,
            guess,
        }
    }

    #[test]
    fn a_guess_without_single_is_a_usage_error() {
        for other in [
            None,
            Some(StrategyName::Multi),
            Some(StrategyName::Global),
            Some(StrategyName::Fused),
        ] {
            let e = args(other, Some((1.0, 2.0)))
                .chosen(3)
                .expect_err("refused");
            assert!(e.to_string().contains("--guess"), "{e}");
        }
        let single = args(Some(StrategyName::Single), Some((1.0, 2.0)))
            .chosen(3)
            .expect("fine");
        assert_eq!(
            single,
            Some(Strategy::SingleStart(SingleStartOptions::new(
                Some((1.0, 2.0)),
                3
            )))
        );
    }

    #[test]
    fn the_seed_defaults_to_the_scenes_and_the_flag_wins() {
        let mut a = args(Some(StrategyName::Multi), None);
        assert_eq!(
            a.chosen(9).expect("fine"),
            Some(Strategy::MultiStart(MultiStartOptions::new(20, 9)))
        );
        a.seed = Some(4);
        assert_eq!(
            a.chosen(9).expect("fine"),
            Some(Strategy::MultiStart(MultiStartOptions::new(20, 4)))
        );
    }

    #[test]
    fn every_strategy_says_what_data_it_uses() {
        let cases = [
            (
                Strategy::SingleStart(SingleStartOptions::new(None, 7)),
                "single (random guess, seed 7) on equation (12): readings and rotations",
                r#"{"data":"equation (12): readings and rotations","name":"single","seed":7}"#,
            ),
            (
                Strategy::SingleStart(SingleStartOptions::new(Some((2.0, 6.5)), 7)),
                "single (from s0 = 2, s0_bar = 6.5) on equation (12): readings and rotations",
                r#"{"data":"equation (12): readings and rotations","guess":{"s0":2.0,"s0_bar":6.5},"name":"single"}"#,
            ),
            (
                Strategy::MultiStart(MultiStartOptions::new(20, 1)),
                "multi (20 starts, seed 1) on equation (12): readings and rotations",
                r#"{"data":"equation (12): readings and rotations","name":"multi","seed":1,"starts":20}"#,
            ),
            (
                Strategy::Global(GridOptions::default()),
                "global on equation (12): readings and rotations",
                r#"{"data":"equation (12): readings and rotations","name":"global"}"#,
            ),
            (
                Strategy::Fused(FusedOptions::default()),
                "fused on equation (12) + finger offsets",
                r#"{"data":"equation (12) + finger offsets","name":"fused"}"#,
            ),
        ];
        for (strategy, text, json) in cases {
            assert_eq!(describe(&strategy), text);
            let document = StrategyJson::from(&strategy);
            assert_keys_sorted(&document);
            assert_eq!(serde_json::to_string(&document).expect("serializes"), json);
        }
    }

    #[test]
    fn the_noise_model_comes_from_the_flags_or_else_the_scene() {
        let scene = Noise::new(0.002, 0.001).with_offsets(0.003);
        let none = NoiseArgs {
            noise_u: None,
            noise_theta: None,
            noise_offset: None,
        };
        let n = none.resolve(&scene);
        assert_eq!(n.source, NoiseSource::Scene);
        assert_eq!((n.model.u, n.model.theta, n.offset), (0.002, 0.001, 0.003));
        assert_eq!(n.describe(false), "u 0.002, theta 0.001 (from the scene)");
        let some = NoiseArgs {
            noise_u: Some(0.01),
            ..none
        };
        let n = some.resolve(&scene);
        assert_eq!(n.source, NoiseSource::Flags);
        assert_eq!((n.model.u, n.model.theta), (0.01, 0.001));
        assert_eq!(
            n.describe(true),
            "u 0.01, theta 0.001, offset 0.003 (from the flags)"
        );
        let exact = NoiseChoice::of_scene(&Noise::new(0.0, 0.0));
        assert!(
            exact
                .describe(false)
                .starts_with("none given (from the scene)")
        );
        assert_eq!(
            exact.apply(Strategy::Fused(FusedOptions::default())),
            Strategy::Fused(FusedOptions::default().with_offset_noise(0.0))
        );
    }
}
