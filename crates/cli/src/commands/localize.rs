//! `rollgrasp localize SCENE MEASUREMENTS`: where the fingers touched the object at `t_0`, from
//! the measurements and the scene's shapes alone (both files as `docs/formats.md` describes
//! them).
//!
//! The scene is parsed but not validated: only its three shapes are built, so a scene whose
//! fingers overlap or whose motion is invalid still localizes (a real hand's data need no
//! simulated motion).

use super::{Context, Status};
use crate::json::{CertificateJson, InitialContacts, Solution, messages};
use crate::strategy::{NoiseArgs, NoiseChoice, NoiseJson, StrategyArgs, StrategyJson, describe};
use anyhow::Context as _;
use rollgrasp_estimation::{Localization, LocalizeOptions, Localizer, Sample, Strategy};
use rollgrasp_geometry::Hand;
use rollgrasp_sim::{Measurements, Scene};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `localize`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The scene file (RON): its shapes, its `sensing.seed` (the default `--seed`) and its
    /// `sensing.noise` (the default noise model).
    pub scene: PathBuf,
    /// The recorded samples: a measurements file (RON, as `simulate` writes it), a CSV log
    /// with a header row, or JSON lines (see docs/formats.md); the extension says which.
    pub measurements: PathBuf,
    /// The samples file's format, when its extension does not say it.
    #[arg(long, value_enum, value_name = "FORMAT")]
    pub input_format: Option<crate::log::InputFormat>,
    #[command(flatten)]
    pub strategy: StrategyArgs,
    #[command(flatten)]
    pub noise: NoiseArgs,
    /// Also write DIR/localize.json (the document `--format json` prints) and the figures
    /// that need no truth: the estimate with the sensed contact paths, the cost map with every
    /// minimum found, the residuals with their 1-sigma band (DIR is created if needed).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

/// Parses `path` as a scene without validating anything but its shapes, and builds them.
pub fn load_shapes(path: &Path) -> anyhow::Result<Hand> {
    build_shapes(&Scene::load(path)?, path)
}

/// Builds the three shapes of `scene`, read from `path` (named in the errors).
pub fn build_shapes(scene: &Scene, path: &Path) -> anyhow::Result<Hand> {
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

/// The localization options of `strategy` with `noise` (whose offset noise a fused strategy
/// takes).
pub fn options(strategy: Strategy, noise: &NoiseChoice) -> LocalizeOptions {
    LocalizeOptions::new(noise.apply(strategy)).with_noise(noise.model)
}

/// The measurements file's samples as the estimation layer's (offsets included).
pub fn samples_of(m: &Measurements) -> Vec<Sample> {
    m.estimation_samples()
}

/// What `localize --format json` prints: the estimate, its cost, every distinct local minimum
/// found, the 1-sigma, the strategy, the noise model and the time the solve took (keys in
/// alphabetical order, as [`crate::json`] says).
#[derive(Debug, Clone, serde::Serialize)]
pub struct LocalizeJson {
    /// What the global search's branch and bound proved (`null` for the other strategies).
    pub certificate: Option<CertificateJson>,
    /// The cost (12) at the estimate.
    pub cost: f64,
    /// How many of the solutions are as good as the best.
    pub equivalent: usize,
    /// The measurements file.
    pub measurements: String,
    /// The noise model used.
    pub noise: NoiseJson,
    /// The object's perimeter `L`.
    pub perimeter: f64,
    /// Finger 1's contact at `t_0`, in `[0, L)`.
    pub s0: f64,
    /// Finger 2's contact at `t_0`, in `[0, L)`.
    pub s0_bar: f64,
    /// How many samples were used.
    pub samples: usize,
    /// The scene file.
    pub scene: String,
    /// Every distinct local minimum found, best first.
    pub solutions: Vec<Solution>,
    /// 1-sigma of the estimate, when known.
    pub std: Option<InitialContacts>,
    /// Whether `std` describes the estimate's error (false when the answer is probably a local
    /// minimum).
    pub std_meaningful: bool,
    /// The strategy that ran.
    pub strategy: StrategyJson,
    /// Microseconds the solve took (the localization alone, not the reading of the files).
    pub timing_us: f64,
    /// The localization's warnings.
    pub warnings: Vec<String>,
}

/// One localization, with what ran on which data.
pub struct Localized<'a> {
    /// The result.
    pub found: Localization,
    /// The strategy that ran.
    pub strategy: Strategy,
    /// The noise model used.
    pub noise: NoiseChoice,
    /// Microseconds of the solve.
    pub timing_us: f64,
    /// The files.
    pub scene: &'a Path,
    /// The measurements file.
    pub measurements: &'a Path,
    /// How many samples.
    pub samples: usize,
}

impl LocalizeJson {
    /// The document of a localization.
    pub fn new(l: &Localized<'_>) -> LocalizeJson {
        let found = &l.found;
        LocalizeJson {
            certificate: found.certificate.map(CertificateJson::from),
            cost: found.cost,
            equivalent: found.equivalent,
            measurements: l.measurements.display().to_string(),
            noise: NoiseJson::from(&l.noise),
            perimeter: found.perimeter,
            s0: found.s0,
            s0_bar: found.s0_bar,
            samples: l.samples,
            scene: l.scene.display().to_string(),
            solutions: found.solutions.iter().map(Solution::from).collect(),
            std: found.std.map(InitialContacts::from),
            std_meaningful: found.std_is_meaningful(),
            strategy: StrategyJson::from(&l.strategy),
            timing_us: l.timing_us,
            warnings: messages(&found.warnings),
        }
    }
}

fn to_text(l: &Localized<'_>) -> String {
    let found = &l.found;
    let fused = matches!(l.strategy, Strategy::Fused(_));
    let mut out = format!(
        "s0 = {:.9}, s0_bar = {:.9} (perimeter {:.9}, cost {:.3e})\n",
        found.s0, found.s0_bar, found.perimeter, found.cost
    );
    out += &format!(
        "strategy: {} ({} samples, {:.0} us)\nnoise model: {}\n",
        describe(&l.strategy),
        l.samples,
        l.timing_us,
        l.noise.describe(fused)
    );
    if let Some((a, b)) = found.std {
        if found.std_is_meaningful() {
            out += &format!("1-sigma: {a:.3e}, {b:.3e}\n");
        } else {
            out +=
                &format!("1-sigma: {a:.3e}, {b:.3e} (not meaningful: probably a local minimum)\n");
        }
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
    let scene = Scene::load(&args.scene)?;
    let shapes = build_shapes(&scene, &args.scene)?;
    let (measurements, notes) = crate::log::read_samples(&args.measurements, args.input_format)?;
    for note in notes {
        ctx.warn(note);
    }
    let samples = samples_of(&measurements);
    let strategy = args.strategy.for_samples(scene.sensing.seed, &samples)?;
    // A localization that cannot write its results fails before it spends any time; the
    // folder stays locked until the results are written.
    let _out_dir = args
        .out
        .as_ref()
        .map(|out| crate::output::create_output_dir(out))
        .transpose()?;
    let noise = args.noise.resolve(&scene.sensing.noise);
    let clock = Instant::now();
    let found = Localizer::new(options(strategy, &noise))
        .and_then(|mut localizer| localizer.localize(&shapes, &samples))
        .with_context(|| format!("localizing {}", args.measurements.display()))?;
    let localized = Localized {
        found,
        strategy,
        noise,
        timing_us: clock.elapsed().as_secs_f64() * 1e6,
        scene: &args.scene,
        measurements: &args.measurements,
        samples: samples.len(),
    };
    for w in &localized.found.warnings {
        ctx.warn(w);
    }
    let json = LocalizeJson::new(&localized);
    if let Some(out) = &args.out {
        let data = crate::figures::LocalizeData {
            name: &scene.name,
            hand: &shapes,
            found: &localized.found,
            strategy: &localized.strategy,
            noise: &localized.noise.model,
            measurements: &measurements,
        };
        crate::figures::write_localize_figures(&data, out)
            .with_context(|| format!("writing the figures into {}", out.display()))?;
        let text = crate::json::pretty(&json).context("formatting localize.json")?;
        crate::output::write_all_atomic(&[(out.join("localize.json"), text.into_bytes())])?;
    }
    ctx.result(|| to_text(&localized), &json)?;
    Ok(Status::Success)
}
