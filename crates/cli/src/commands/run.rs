//! `rollgrasp run SCENE --out DIR` and `rollgrasp demo --out DIR`: the whole procedure
//! (sense, localize, plan, roll to the grasp, check it), then `DIR/report.json`
//! ([`ReportJson`](crate::report::ReportJson)), the figures, `DIR/animation.svg` (the motion)
//! and `DIR/report.html` (all of it on one page). `demo` runs the built-in
//! Figure 6 scene.

use super::{Context, Format, Status};
use crate::figures::{draw_run_figures, run_animation};
use crate::output::{create_output_dir, write_all_atomic};
use crate::report::{ANIMATION, HTML, TRAJECTORY};
use crate::report::{ExtraTimings, ReportJson, report_text};
use crate::strategy::StrategyArgs;
use anyhow::Context as _;
use indicatif::{ProgressBar, ProgressStyle};
use rollgrasp_control::ControlKind;
use rollgrasp_sim::{Experiment, ProcedureOptions, Scene, run_procedure};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// Arguments of `run`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The scene file (RON, described in docs/formats.md; the optional `grasp: (...)` block
    /// sets the controller, tau, control rate, friction and speed limit).
    pub scene: PathBuf,
    #[command(flatten)]
    pub common: Common,
}

/// Arguments of `demo`.
#[derive(Debug, clap::Args)]
pub struct DemoArgs {
    #[command(flatten)]
    pub common: Common,
}

/// What `run` and `demo` share.
#[derive(Debug, clap::Args)]
pub struct Common {
    /// The directory for report.json and the figures (created if needed).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Also run the other control law from the same start and report both final errors.
    #[arg(long)]
    pub compare_control: bool,
    /// The control law, instead of the scene's (default: feedback).
    #[arg(long, value_enum)]
    pub controller: Option<Law>,
    #[command(flatten)]
    pub strategy: StrategyArgs,
    /// End the sensing phase as soon as the online localizer is certain: the answer unique
    /// and both 1-sigma uncertainties below TOL (arc length). If that does not happen within
    /// the scene's duration, sensing takes the whole duration and a warning says so.
    #[arg(long, value_name = "TOL", value_parser = super::positive)]
    pub stop_when_certain: Option<f64>,
}

/// The control laws.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Law {
    /// Time-to-go feedback on the tactile readings.
    Feedback,
    /// The paper's open-loop law (corrected).
    OpenLoop,
}

/// `rollgrasp run`.
pub fn run(args: &Args, ctx: &Context) -> anyhow::Result<Status> {
    let started = Instant::now();
    let experiment = Experiment::load(&args.scene)?;
    procedure(&experiment, &args.common, ctx, started)
}

/// `rollgrasp demo`.
pub fn demo(args: &DemoArgs, ctx: &Context) -> anyhow::Result<Status> {
    let started = Instant::now();
    let experiment = Scene::figure6().build("the built-in Figure 6 scene")?;
    procedure(&experiment, &args.common, ctx, started)
}

fn procedure(
    experiment: &Experiment,
    common: &Common,
    ctx: &Context,
    started: Instant,
) -> anyhow::Result<Status> {
    let options = ProcedureOptions {
        strategy: common.strategy.chosen(experiment.seed())?,
        controller: common.controller.map(|c| match c {
            Law::Feedback => ControlKind::Feedback,
            Law::OpenLoop => ControlKind::OpenLoop,
        }),
        compare_control: common.compare_control,
        stop_when_certain: common.stop_when_certain,
    };
    // Create the directory first: a run that cannot write its results should fail before it
    // spends any time.
    let _out_dir = create_output_dir(&common.out)?;
    let progress = Progress::new();
    let outcome = run_procedure(experiment, &options, &mut |stage| {
        progress.stage(&stage.to_string())
    });
    let outcome = match outcome {
        Ok(o) => o,
        Err(e) => {
            progress.finish();
            return Err(e.into());
        }
    };
    for w in &outcome.sensing.warnings {
        ctx.warn(w);
    }
    if let Some(stop) = outcome.sensing.stop.filter(|s| !s.certain) {
        ctx.warn(format!(
            "--stop-when-certain {}: the online localizer was not certain within the scene's \
             {} s; sensing used all {} samples",
            stop.tolerance, stop.duration, stop.samples
        ));
    }
    for w in &outcome.localization.warnings {
        ctx.warn(w);
    }
    progress.stage("drawing the figures");
    let clock = Instant::now();
    // Every file is drawn in memory first and written at the end, all or nothing: a failure on
    // the way leaves the folder as it was.
    let drawn = draw_run_figures(&outcome, &common.out);
    let animation = run_animation(&outcome).svg();
    progress.finish();
    let drawn =
        drawn.with_context(|| format!("drawing the figures for {}", common.out.display()))?;
    let figures: Vec<_> = drawn.iter().map(|d| d.written.clone()).collect();
    let animation = animation
        .map_err(|e| anyhow::anyhow!("drawing the animation: {e}"))
        .with_context(|| format!("writing {}", common.out.join(ANIMATION).display()))?;
    let mut extra = ExtraTimings {
        figures: clock.elapsed().as_secs_f64(),
        total: 0.0,
    };
    extra.total = started.elapsed().as_secs_f64();
    let report = ReportJson::new(&outcome, &figures, &common.out, extra);
    let path = common.out.join("report.json");
    let text = crate::json::pretty(&report).context("formatting the report")?;
    let value: serde_json::Value =
        serde_json::from_str(&text).context("reading back the report")?;
    let embedded: Vec<(String, String)> = drawn
        .iter()
        .map(|d| {
            let name = d
                .written
                .svg
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            (name, d.svg.clone())
        })
        .collect();
    let html = crate::html::report_html(&value, &animation, &embedded);
    let mut files: Vec<(std::path::PathBuf, Vec<u8>)> =
        drawn.into_iter().flat_map(|d| d.files()).collect();
    files.extend([
        (
            common.out.join(TRAJECTORY),
            crate::trajectory::trajectory_csv(&outcome).into_bytes(),
        ),
        (common.out.join(ANIMATION), animation.into_bytes()),
        (common.out.join(HTML), html.into_bytes()),
        (path.clone(), text.into_bytes()),
    ]);
    write_all_atomic(&files)?;
    ctx.result(|| report_text(&outcome, &path, extra), &report)?;
    if outcome.check.holds {
        Ok(Status::Success)
    } else {
        if ctx.format == Format::Text {
            ctx.warn(format!("the grasp check failed: {}", outcome.check.reason));
        }
        Ok(Status::GraspCheckFailed)
    }
}

/// A spinner with the current phase on stderr, only when stderr is a terminal (pipes and
/// tests stay clean).
struct Progress(Option<ProgressBar>);

impl Progress {
    fn new() -> Progress {
        if !std::io::stderr().is_terminal() {
            return Progress(None);
        }
        let bar = ProgressBar::new_spinner();
        if let Ok(style) = ProgressStyle::with_template("{spinner} {elapsed_precise} {msg}") {
            bar.set_style(style);
        }
        bar.enable_steady_tick(Duration::from_millis(100));
        Progress(Some(bar))
    }

    fn stage(&self, what: &str) {
        if let Some(bar) = &self.0 {
            bar.set_message(what.to_string());
        }
    }

    fn finish(&self) {
        if let Some(bar) = &self.0 {
            bar.finish_and_clear();
        }
    }
}
