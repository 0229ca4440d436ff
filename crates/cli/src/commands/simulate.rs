//! `rollgrasp simulate SCENE --out DIR`: the sensing phase of a scene, written as
//! `DIR/measurements.ron` and `DIR/truth.ron`.

use super::{Context, Status};
use rollgrasp_sim::{Experiment, simulate};
use std::path::PathBuf;

/// Arguments of `simulate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The scene file (RON, described in docs/formats.md).
    pub scene: PathBuf,
    /// The directory to write measurements.ron and truth.ron into (created if needed).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

/// What `simulate --format json` prints.
#[derive(Debug, Clone, serde::Serialize)]
pub struct SimulateJson {
    /// The measurements file written.
    pub measurements: String,
    /// How many samples it holds.
    pub samples: usize,
    /// The scene's name.
    pub scene: String,
    /// The truth file written.
    pub truth: String,
    /// The sensors' warnings.
    pub warnings: Vec<String>,
}

/// Loads and builds the scene, simulates it, then writes both files atomically: on any
/// error nothing is written.
pub fn run(args: &Args, ctx: &Context) -> anyhow::Result<Status> {
    let experiment = Experiment::load(&args.scene)?;
    let scene = experiment.scene();
    let output = simulate(&experiment)?;
    for warning in &output.warnings {
        ctx.warn(warning);
    }
    let _out_dir = crate::output::create_output_dir(&args.out)?;
    let measurements = args.out.join("measurements.ron");
    let truth = args.out.join("truth.ron");
    crate::output::write_all_atomic(&[
        (
            measurements.clone(),
            output.measurements.to_ron_string()?.into_bytes(),
        ),
        (truth.clone(), output.truth.to_ron_string()?.into_bytes()),
    ])?;
    let samples = output.measurements.samples.len();
    ctx.result(
        || {
            format!(
                "simulated {} ({samples} samples): wrote {} and {}\n",
                scene.name,
                measurements.display(),
                truth.display()
            )
        },
        &SimulateJson {
            measurements: measurements.display().to_string(),
            samples,
            scene: scene.name.clone(),
            truth: truth.display().to_string(),
            warnings: crate::json::messages(&output.warnings),
        },
    )?;
    Ok(Status::Success)
}
