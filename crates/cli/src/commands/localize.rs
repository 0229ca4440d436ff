//! `rollgrasp localize SCENE MEASUREMENTS`: where the fingers touched the object at `t_0`, from
//! the measurements and the scene's shapes alone (both files as `docs/formats.md` describes
//! them).
//!
//! The scene is parsed but not validated: only its three shapes are built, so a scene whose
//! fingers overlap or whose motion is invalid still localizes (a real hand's data need no
//! simulated motion).

use super::{Context, Status};
use crate::json::{Solution, messages};
use anyhow::Context as _;
use rollgrasp_estimation::{
    FusedOptions, GridOptions, Localization, LocalizeOptions, Localizer, MultiStartOptions,
    NoiseModel, Sample, SingleStartOptions, Strategy,
};
use rollgrasp_geometry::Hand;
use rollgrasp_sim::{Measurements, Scene};
use std::path::{Path, PathBuf};

/// How the minimum is searched for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum StrategyName {
    /// Levenberg-Marquardt from one guess (`--guess`, or a seeded random one), as in the paper.
    Single,
    /// The best of `--starts` seeded random guesses.
    Multi,
    /// A grid search that cannot miss the answer's basin, then Levenberg-Marquardt.
    Global,
    /// As `global`, with the measured finger offsets as two more equations per sample (needs
    /// an `offset` in every sample).
    Fused,
}

/// Search settings shared by `localize` and `track`.
#[derive(Debug, Clone, clap::Args)]
pub struct SearchArgs {
    /// Search strategy; default `fused` when every sample has an offset, else `global`.
    #[arg(long, value_enum)]
    pub strategy: Option<StrategyName>,
    /// `multi`: number of random starts.
    #[arg(long, default_value_t = 20, value_parser = super::at_most(MultiStartOptions::MAX_STARTS),
          value_name = "N")]
    pub starts: usize,
    /// `single` / `multi`: seed of the random starts.
    #[arg(long, default_value_t = 0, value_name = "S")]
    pub seed: u64,
    /// `single`: the initial guess `S0,S0_BAR` (random when absent).
    #[arg(long, value_name = "S0,S0_BAR", value_parser = parse_pair)]
    pub guess: Option<(f64, f64)>,
    /// Standard deviation of the tactile readings (arc length), for the uncertainty; 0 =
    /// estimate it from the residuals.
    #[arg(long, default_value_t = 0.0, value_name = "SIGMA")]
    pub noise_u: f64,
    /// Standard deviation of the finger rotations (radians).
    #[arg(long, default_value_t = 0.0, value_name = "SIGMA")]
    pub noise_theta: f64,
    /// Standard deviation of each offset coordinate (length), for `fused`; 0 = estimate it
    /// from the residuals.
    #[arg(long, default_value_t = 0.0, value_name = "SIGMA")]
    pub noise_offset: f64,
}

/// Arguments of `localize`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The scene file (RON): only its shapes are used.
    pub scene: PathBuf,
    /// The measurements file (RON, as `simulate` writes it).
    pub measurements: PathBuf,
    #[command(flatten)]
    pub search: SearchArgs,
}

fn parse_pair(text: &str) -> Result<(f64, f64), String> {
    let (a, b) = text
        .split_once(',')
        .ok_or_else(|| format!("expected two numbers `S0,S0_BAR`, got `{text}`"))?;
    let num = |s: &str| {
        s.trim()
            .parse::<f64>()
            .map_err(|e| format!("`{s}` is not a number: {e}"))
    };
    Ok((num(a)?, num(b)?))
}

/// Parses `path` as a scene without validating anything but its shapes, and builds them.
pub fn load_shapes(path: &Path) -> anyhow::Result<Hand> {
    let scene = Scene::load(path)?;
    let origin = path.display();
    let build = |field: &str, spec: &rollgrasp_geometry::ShapeSpec| {
        spec.build()
            .with_context(|| format!("{origin}: field {field}"))
    };
    Ok(Hand {
        object: build("object", &scene.object)?,
        finger: build("fingers.0", &scene.fingers.0)?,
        finger_bar: build("fingers.1", &scene.fingers.1)?,
    })
}

/// The strategy named on the command line; by default [`Strategy::for_samples`]: `fused`
/// when every sample has an offset, else `global`.
pub fn strategy(search: &SearchArgs, samples: &[Sample]) -> Strategy {
    match search.strategy {
        None => Strategy::for_samples(samples),
        Some(StrategyName::Single) => {
            Strategy::SingleStart(SingleStartOptions::new(search.guess, search.seed))
        }
        Some(StrategyName::Multi) => {
            Strategy::MultiStart(MultiStartOptions::new(search.starts, search.seed))
        }
        Some(StrategyName::Global) => Strategy::Global(GridOptions::default()),
        Some(StrategyName::Fused) => Strategy::Fused(FusedOptions::default()),
    }
}

/// The strategy's name as the flag spells it.
pub fn strategy_name(strategy: &Strategy) -> &'static str {
    match strategy {
        Strategy::SingleStart { .. } => "single",
        Strategy::MultiStart { .. } => "multi",
        Strategy::Fused(_) => "fused",
        _ => "global",
    }
}

/// The localization options of the command-line flags, with `strategy` (whose offset noise,
/// when it is fused, is the flag's).
pub fn options(search: &SearchArgs, mut strategy: Strategy) -> LocalizeOptions {
    if let Strategy::Fused(fused) = &mut strategy {
        fused.offset_noise = search.noise_offset;
    }
    LocalizeOptions::new(strategy).with_noise(NoiseModel::new(search.noise_u, search.noise_theta))
}

/// Localizes `samples` as the flags say; a sample without an offset under `--strategy fused`
/// is an error that names it.
pub fn localize_samples(
    shapes: &Hand,
    samples: &[Sample],
    search: &SearchArgs,
) -> anyhow::Result<(Localization, &'static str)> {
    let strategy = strategy(search, samples);
    let found = Localizer::new(options(search, strategy))?.localize(shapes, samples)?;
    Ok((found, strategy_name(&strategy)))
}

/// The measurements file's samples as the estimation layer's (offsets included).
pub fn samples_of(m: &Measurements) -> Vec<Sample> {
    m.estimation_samples()
}

/// What `localize --format json` prints: the estimate, its cost, every local minimum found,
/// the 1-sigma and the strategy (keys in alphabetical order, as [`crate::json`] says).
#[derive(Debug, Clone, serde::Serialize)]
pub struct LocalizeJson {
    /// The cost (12) at the estimate.
    pub cost: f64,
    /// How many of the solutions are as good as the best.
    pub equivalent: usize,
    /// The object's perimeter `L`.
    pub perimeter: f64,
    /// Finger 1's contact at `t_0`, in `[0, L)`.
    pub s0: f64,
    /// Finger 2's contact at `t_0`, in `[0, L)`.
    pub s0_bar: f64,
    /// Every local minimum found, best first.
    pub solutions: Vec<Solution>,
    /// 1-sigma of `[s0, s0_bar]`, when known.
    pub std: Option<[f64; 2]>,
    /// The strategy as the flag names it ([`strategy_name`]).
    pub strategy: &'static str,
    /// The localization's warnings.
    pub warnings: Vec<String>,
}

impl LocalizeJson {
    /// The document of `found`, searched with `strategy`.
    pub fn new(found: &Localization, strategy: &'static str) -> LocalizeJson {
        LocalizeJson {
            cost: found.cost,
            equivalent: found.equivalent,
            perimeter: found.perimeter,
            s0: found.s0,
            s0_bar: found.s0_bar,
            solutions: found.solutions.iter().map(Solution::from).collect(),
            std: found.std.map(|(a, b)| [a, b]),
            strategy,
            warnings: messages(&found.warnings),
        }
    }
}

fn to_text(found: &Localization, strategy: &str) -> String {
    let mut out = format!(
        "s0 = {:.9}, s0_bar = {:.9} (perimeter {:.9}, cost {:.3e}, strategy {strategy})\n",
        found.s0, found.s0_bar, found.perimeter, found.cost
    );
    if let Some((a, b)) = found.std {
        out += &format!("1-sigma: {a:.3e}, {b:.3e}\n");
    }
    out += &format!(
        "{} solution(s), the first {} equally good:\n",
        found.solutions.len(),
        found.equivalent
    );
    for (i, p) in found.solutions.iter().enumerate() {
        out += &format!(
            "  {:>3}  s0 = {:.9}  s0_bar = {:.9}  cost = {:.3e}\n",
            i + 1,
            p.s0,
            p.s0_bar,
            p.cost
        );
    }
    out
}

/// Runs `localize`.
pub fn run(args: &Args, ctx: &Context) -> anyhow::Result<Status> {
    let shapes = load_shapes(&args.scene)?;
    let measurements = Measurements::load(&args.measurements)?;
    let samples = samples_of(&measurements);
    let (found, strategy) = localize_samples(&shapes, &samples, &args.search)
        .with_context(|| format!("localizing {}", args.measurements.display()))?;
    for w in &found.warnings {
        ctx.warn(w);
    }
    ctx.result(
        || to_text(&found, strategy),
        &LocalizeJson::new(&found, strategy),
    )?;
    Ok(Status::Success)
}
