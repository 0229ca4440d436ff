//! `rollgrasp study`: a Monte Carlo study over random scenes (or, with `--scene`, over noise
//! seeds and random guesses on one given scene), on all cores, writing its rows
//! as they come (`DIR/rows.csv`), then tables (`DIR/study.md`, `DIR/*.csv`) and figures
//! (`DIR/study_*.png` and `.svg`) computed from the rows alone; `rollgrasp study merge`
//! combines shards (`--shard I/N`) into the same tables as one unsharded run.
//!
//! The trials themselves, their scheduling on a pool of threads ([`run_trials`], in batches,
//! so memory holds one batch of rows whatever the number of trials), the rows and the tables
//! are the library's ([`rollgrasp_study`]); this module writes the rows in trial order as they
//! come, shows a progress bar on a terminal, writes the tables and draws the figures.

use super::{Context, Status};
use crate::figures::{BarChart, Line, LinePlot};
use anyhow::{Context as _, bail};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rollgrasp_sim::Scene;
use rollgrasp_study::{
    LogHistogram, Manifest, NoiseSource, ROW_HEADER, Row, RowReader, Shard, StudyConfig, Summary,
    check_scene, merge_rows, run_trials,
};
use std::fs::File;
use std::io::{BufReader, IsTerminal};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Condvar, Mutex};
use std::time::{Duration, Instant};

/// Arguments of `study`.
#[derive(Debug, clap::Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct Args {
    /// Combine shard outputs instead of running trials.
    #[command(subcommand)]
    pub action: Option<Action>,
    /// Study this scene file (RON) instead of random scenes: every trial runs it with its own
    /// noise seed (and random guesses), with the scene's noise model, or a drawn noise level
    /// when its sensors are exact.
    #[arg(long, value_name = "SCENE")]
    pub scene: Option<PathBuf>,
    /// Number of trials (the whole study's, also when running one shard), at most 10^7.
    #[arg(long, default_value_t = StudyConfig::default().trials,
          value_parser = super::between(1, StudyConfig::MAX_TRIALS))]
    pub trials: u64,
    /// The study's seed: trial i's scene comes from a seed derived from (seed, i).
    #[arg(long, default_value_t = StudyConfig::default().seed)]
    pub seed: u64,
    /// Trials with index below this also run the whole procedure (grasp) with both laws.
    #[arg(long, default_value_t = StudyConfig::default().grasp_trials,
          value_parser = super::between(0, StudyConfig::MAX_TRIALS))]
    pub grasp_trials: u64,
    /// Leave out the fused strategy (readings plus measured finger offsets).
    #[arg(long)]
    pub no_fused: bool,
    /// The folder to write rows, tables and figures into (created if needed).
    #[arg(long, value_name = "DIR", default_value = "study")]
    pub out: PathBuf,
    /// Run only shard I of N: the trials whose index is I modulo N.
    #[arg(long, value_name = "I/N", value_parser = super::shard)]
    pub shard: Option<String>,
    /// Worker threads (default: every core), at most 256.
    #[arg(long, value_name = "K", value_parser = super::between(1, StudyConfig::MAX_THREADS))]
    pub threads: Option<usize>,
}

/// The `study` sub-actions.
#[derive(Debug, clap::Subcommand)]
pub enum Action {
    /// Merge shard folders (each written by `study --shard I/N`) into one study's tables.
    Merge(MergeArgs),
}

/// Arguments of `study merge`.
#[derive(Debug, clap::Args)]
pub struct MergeArgs {
    /// The folder for the merged rows, tables and figures.
    #[arg(long, value_name = "OUT")]
    pub out: PathBuf,
    /// The shard folders, every shard of one study exactly once.
    #[arg(required = true, value_name = "SHARD_DIR")]
    pub shards: Vec<PathBuf>,
}

/// Runs the study (or the merge).
pub fn run(args: &Args, ctx: &Context) -> anyhow::Result<Status> {
    if let Some(Action::Merge(m)) = &args.action {
        return merge(m, ctx);
    }
    let shard = match &args.shard {
        Some(s) => Shard::parse(s)?,
        None => Shard::WHOLE,
    };
    let scene = args.scene.as_ref().map(Scene::load).transpose()?;
    let config = StudyConfig {
        trials: args.trials,
        seed: args.seed,
        grasp_trials: args.grasp_trials,
        fused: !args.no_fused,
        scene,
        ..StudyConfig::default()
    };
    config.validate()?;
    if let Some(path) = &args.scene {
        // A scene the simulator refuses is refused once, here, not once per trial.
        check_scene(&config, &path.display().to_string())?;
    }
    if args.threads == Some(0) {
        bail!("--threads: must be at least 1");
    }
    let _out_dir = crate::output::create_output_dir(&args.out)?;
    let manifest = Manifest {
        config: config.clone(),
        shard,
    };

    let progress = Progress::new(shard.trial_count(config.trials));
    let rows_path = args.out.join("rows.csv");
    let mut rows = crate::output::StreamingFile::create(&rows_path, ROW_HEADER)?;
    let mut summary = Summary::default();
    let clock = Instant::now();
    let cpu_start = process_cpu_seconds();
    let ran = std::thread::scope(|scope| {
        // Between trials that end, the log still gets a line every 30 s.
        scope.spawn(|| progress.tick_every(LOG_INTERVAL));
        let ran = run_trials(
            &config,
            shard,
            args.threads,
            |row: &Row| -> anyhow::Result<()> {
                rows.line(&row.to_csv()?)?;
                summary.add(row);
                Ok(())
            },
            || progress.trial_done(),
        );
        progress.finish();
        ran
    })?;
    let threads = ran.threads;
    let elapsed = clock.elapsed().as_secs_f64();
    let cpu = cpu_start.and_then(|a| process_cpu_seconds().map(|b| b - a));
    rows.commit()?;
    let manifest_path = args.out.join("study.ron");
    crate::output::write_atomic(&manifest_path, manifest.to_ron_string()?.as_bytes())?;
    let written = write_outputs(&summary, &config, &args.out)?;
    let grasp_trials = shard.trial_count(config.grasp_trials.min(config.trials));
    let per_minute = ran.trials as f64 / elapsed * 60.0;
    // On a shared machine the wall clock also counts other programs' turns: the CPU time the
    // trials took says what the same threads would do with the cores to themselves.
    let per_minute_cpu = cpu
        .filter(|&c| c > 0.0)
        .map(|c| ran.trials as f64 / (c / threads as f64) * 60.0);
    ctx.result(
        || {
            let cpu_text = match (cpu, per_minute_cpu) {
                (Some(c), Some(r)) => {
                    format!("; {c:.1} s of CPU time, {r:.0} trials/minute on {threads} free cores")
                }
                _ => String::new(),
            };
            format!(
                "{} seed {} shard {shard}: {} trials ({} accepted, {} rejected; {grasp_trials} \
                 grasp trials) in {elapsed:.1} s on {threads} threads ({per_minute:.0} \
                 trials/minute{cpu_text}); {}; wrote {} and {} more files in {}\n",
                subject(&config),
                config.seed,
                summary.trials,
                summary.accepted(),
                summary.trials - summary.accepted(),
                noise_text(&config),
                rows_path.display(),
                written.len(),
                args.out.display()
            )
        },
        &StudyJson {
            accepted: summary.accepted(),
            cpu_s: cpu,
            elapsed_s: elapsed,
            files: every_file(&rows_path, &manifest_path, &written),
            grasp_trials,
            localization: results(&summary),
            noise: config.noise_source().as_str(),
            out: args.out.display().to_string(),
            rejected: summary.trials - summary.accepted(),
            scene: config.scene.as_ref().map(|s| s.name.clone()),
            seed: config.seed,
            shard: shard.to_string(),
            threads,
            trials: summary.trials,
            trials_per_minute: per_minute,
            trials_per_minute_cpu: per_minute_cpu,
        },
    )?;
    Ok(Status::Success)
}

/// This process's user plus system CPU time so far, all threads, from `/proc/self/stat`
/// (Linux; `None` elsewhere). The kernel reports it in ticks of 1/100 s (`USER_HZ`).
fn process_cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // The command name, in parentheses, may hold spaces: count the fields after it.
    let rest = stat.get(stat.rfind(')')? + 1..)?;
    let mut fields = rest.split_whitespace().skip(11);
    let utime: f64 = fields.next()?.parse().ok()?;
    let stime: f64 = fields.next()?.parse().ok()?;
    Some((utime + stime) / 100.0)
}

/// The longest a log goes without a progress line.
const LOG_INTERVAL: Duration = Duration::from_secs(30);

/// When the last progress line was printed, and how far the trials were then.
struct LastLine {
    at: Instant,
    done: u64,
    /// Tenths of the trials done.
    tenths: u64,
}

/// The trials' progress on stderr: a bar on a terminal; elsewhere (a batch job's log) a line
/// each time another tenth of the trials is done, and at least every [`LOG_INTERVAL`], with
/// the trials done, the rate and the time left.
struct Progress {
    total: u64,
    done: AtomicU64,
    start: Instant,
    /// The bar, on a terminal.
    bar: Option<ProgressBar>,
    /// Off a terminal: the last line.
    log: Mutex<LastLine>,
    /// Set when the trials have ended, to stop [`Progress::tick_every`].
    finished: (Mutex<bool>, Condvar),
}

impl Progress {
    fn new(total: u64) -> Progress {
        // Only on a terminal: logs and pipes get no control characters.
        Progress::with_bar(total, std::io::stderr().is_terminal())
    }

    /// Progress as a bar (`bar`) or as log lines.
    fn with_bar(total: u64, bar: bool) -> Progress {
        let bar = bar.then(|| {
            let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
            if let Ok(style) = ProgressStyle::with_template(
                "{elapsed_precise} [{bar:40}] {pos}/{len} trials ({per_sec}, eta {eta})",
            ) {
                bar.set_style(style.progress_chars("=> "));
            }
            bar
        });
        let start = Instant::now();
        Progress {
            total,
            done: AtomicU64::new(0),
            start,
            bar,
            log: Mutex::new(LastLine {
                at: start,
                done: 0,
                tenths: 0,
            }),
            finished: (Mutex::new(false), Condvar::new()),
        }
    }

    /// One trial ended (called from the worker threads).
    fn trial_done(&self) {
        let done = self.done.fetch_add(1, Ordering::Relaxed) + 1;
        match &self.bar {
            Some(bar) => bar.inc(1),
            None => {
                let tenths = done * 10 / self.total.max(1);
                if let Ok(mut log) = self.log.lock()
                    && tenths > log.tenths
                {
                    log.tenths = tenths;
                    self.line(&mut log, done);
                }
            }
        }
    }

    /// Prints a line whenever `every` passes without one, until [`Progress::finish`].
    fn tick_every(&self, every: Duration) {
        if self.bar.is_some() {
            return;
        }
        let (lock, ended) = &self.finished;
        let Ok(mut finished) = lock.lock() else {
            return;
        };
        while !*finished {
            let since = self.log.lock().map_or(Duration::ZERO, |l| l.at.elapsed());
            let wait = every.saturating_sub(since).max(Duration::from_millis(10));
            finished = match ended.wait_timeout(finished, wait) {
                Ok((guard, _)) => guard,
                Err(_) => return,
            };
            if *finished {
                break;
            }
            if let Ok(mut log) = self.log.lock()
                && log.at.elapsed() >= every
            {
                self.line(&mut log, self.done.load(Ordering::Relaxed));
            }
        }
    }

    /// Prints `study: 40/100 trials (40 %), 12.5 trials/s, about 4 s left` and makes it the
    /// last line. The rate is that of the trials since the last line (at least a tenth of
    /// them, or 30 s), not of the whole run: the first trials also run the whole procedure
    /// (`--grasp-trials`) and take longer, so the time left follows the trials now running.
    fn line(&self, last: &mut LastLine, done: u64) {
        let now = Instant::now();
        let recent = now.duration_since(last.at).as_secs_f64();
        let rate = if done > last.done && recent > 0.0 {
            (done - last.done) as f64 / recent
        } else {
            done as f64 / self.start.elapsed().as_secs_f64().max(1e-9)
        };
        last.at = now;
        last.done = done;
        let left = if done == 0 {
            "time left not known yet".to_string()
        } else {
            format!(
                "about {} left",
                duration_text(self.total.saturating_sub(done) as f64 / rate)
            )
        };
        eprintln!(
            "study: {done}/{} trials ({} %), {rate:.3} trials/s, {left}",
            self.total,
            done * 100 / self.total.max(1),
        );
    }

    /// The trials have ended: the bar is cleared and the ticker stops.
    fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
        let (lock, ended) = &self.finished;
        if let Ok(mut finished) = lock.lock() {
            *finished = true;
        }
        ended.notify_all();
    }
}

/// `42 s`, `3 min 12 s`, `2 h 05 min`.
fn duration_text(seconds: f64) -> String {
    if !seconds.is_finite() {
        return "an unknown time".into();
    }
    let s = seconds.round() as u64;
    match s {
        0..60 => format!("{s} s"),
        60..3600 => format!("{} min {:02} s", s / 60, s % 60),
        _ => format!("{} h {:02} min", s / 3600, s % 3600 / 60),
    }
}

/// `study merge`: checks that the shards belong to one study and cover it exactly once, then
/// streams their rows in trial order into the merged rows file and tables.
fn merge(args: &MergeArgs, ctx: &Context) -> anyhow::Result<Status> {
    let mut manifests = Vec::new();
    for dir in &args.shards {
        let path = dir.join("study.ron");
        let text = rollgrasp_sim::read_text(&path)?;
        manifests.push((
            dir,
            Manifest::from_ron_str(&text, &path.display().to_string())?,
        ));
    }
    let (first_dir, first) = &manifests[0];
    let count = first.shard.count;
    let mut seen = vec![None; usize::try_from(count).unwrap_or(usize::MAX).min(1 << 20)];
    if seen.len() as u64 != count {
        bail!(
            "{}: {count} shards is more than a merge supports",
            first_dir.display()
        );
    }
    for (dir, m) in &manifests {
        if m.config.scene != first.config.scene {
            bail!(
                "{} is from a different study than {}: {} against {}",
                dir.display(),
                first_dir.display(),
                scene_name(&m.config),
                scene_name(&first.config)
            );
        }
        if m.config != first.config || m.shard.count != count {
            bail!(
                "{} is from a different study than {} (the configurations or shard counts differ)",
                dir.display(),
                first_dir.display()
            );
        }
        let slot = &mut seen[m.shard.index as usize];
        if let Some(other) = slot.replace(*dir) {
            bail!(
                "shard {} is given twice: {} and {}",
                m.shard,
                other.display(),
                dir.display()
            );
        }
    }
    let missing: Vec<String> = seen
        .iter()
        .enumerate()
        .filter(|(_, d)| d.is_none())
        .map(|(i, _)| format!("{i}/{count}"))
        .collect();
    if !missing.is_empty() {
        bail!("shards missing from the merge: {}", missing.join(", "));
    }

    // The merged files must not replace an input's.
    let out = std::fs::canonicalize(&args.out).ok();
    for (dir, _) in &manifests {
        if out.is_some() && std::fs::canonicalize(dir).ok() == out {
            bail!(
                "--out {} is one of the shard folders being merged; choose another folder",
                args.out.display()
            );
        }
    }
    let mut readers = Vec::new();
    for (dir, m) in &manifests {
        let path = dir.join("rows.csv");
        let file = File::open(&path).with_context(|| format!("cannot read {}", path.display()))?;
        readers.push(
            RowReader::new(BufReader::new(file), &path.display().to_string())?
                .of_shard(m.shard, m.config.trials),
        );
    }
    let _out_dir = crate::output::create_output_dir(&args.out)?;
    let rows_path = args.out.join("rows.csv");
    let mut rows = crate::output::StreamingFile::create(&rows_path, ROW_HEADER)?;
    let mut summary = Summary::default();
    let mut io_error = None;
    merge_rows(readers, &mut |row| {
        summary.add(row);
        if let Err(e) = rows.line(&row.to_csv()?) {
            io_error.get_or_insert(e);
        }
        Ok(())
    })?;
    if let Some(e) = io_error {
        return Err(e.into());
    }
    if summary.trials != first.config.trials {
        bail!(
            "the shards hold {} trials, the study has {}: a shard folder is incomplete",
            summary.trials,
            first.config.trials
        );
    }
    rows.commit()?;
    let manifest = Manifest {
        config: first.config.clone(),
        shard: Shard::WHOLE,
    };
    crate::output::write_atomic(
        &args.out.join("study.ron"),
        manifest.to_ron_string()?.as_bytes(),
    )?;
    let written = write_outputs(&summary, &first.config, &args.out)?;
    let grasp_trials = first.config.grasp_trials.min(first.config.trials);
    ctx.result(
        || {
            format!(
                "merged {} shards of the {}: {} trials ({grasp_trials} grasp trials); wrote {} and \
                 {} more files in {}\n",
                manifests.len(),
                subject(&first.config),
                summary.trials,
                rows_path.display(),
                written.len(),
                args.out.display()
            )
        },
        &MergeJson {
            files: every_file(&rows_path, &args.out.join("study.ron"), &written),
            grasp_trials,
            localization: results(&summary),
            out: args.out.display().to_string(),
            scene: first.config.scene.as_ref().map(|s| s.name.clone()),
            shards: manifests.len(),
            trials: summary.trials,
        },
    )?;
    Ok(Status::Success)
}

/// What `study --format json` prints.
#[derive(Debug, Clone, serde::Serialize)]
pub struct StudyJson {
    /// Trials whose scene was accepted.
    pub accepted: u64,
    /// CPU time the trials took, all threads, seconds (Linux only; else `null`).
    pub cpu_s: Option<f64>,
    /// Wall-clock time of the trials, seconds.
    pub elapsed_s: f64,
    /// Every file written: the rows, the manifest, the tables and the figures.
    pub files: Vec<String>,
    /// Trials of this run that also ran the whole procedure with both laws.
    pub grasp_trials: u64,
    /// The localization results, per strategy and data.
    pub localization: Vec<StudyResultJson>,
    /// Where the noisy readings' noise came from: `scene` (the given scene's own noise model)
    /// or `levels` (each trial drew one of the study's noise levels).
    pub noise: &'static str,
    /// The output folder.
    pub out: String,
    /// Trials whose scene was rejected.
    pub rejected: u64,
    /// The given scene's name (`--scene`); `null` for random scenes.
    pub scene: Option<String>,
    /// The study's seed.
    pub seed: u64,
    /// The shard run, `I/N`.
    pub shard: String,
    /// Worker threads.
    pub threads: usize,
    /// Trials run.
    pub trials: u64,
    /// Trials per minute of wall-clock time.
    pub trials_per_minute: f64,
    /// Trials per minute of CPU time per thread, when the CPU time is known.
    pub trials_per_minute_cpu: Option<f64>,
}

/// What `study merge --format json` prints.
#[derive(Debug, Clone, serde::Serialize)]
pub struct MergeJson {
    /// Every file written: the rows, the manifest, the tables and the figures.
    pub files: Vec<String>,
    /// Trials of the merged study that also ran the whole procedure with both laws.
    pub grasp_trials: u64,
    /// The localization results of the merged study, per strategy and data.
    pub localization: Vec<StudyResultJson>,
    /// The output folder.
    pub out: String,
    /// The given scene's name; `null` for random scenes.
    pub scene: Option<String>,
    /// How many shards were merged.
    pub shards: usize,
    /// Trials in the merged study.
    pub trials: u64,
}

/// One strategy on one kind of data, in `study --format json`.
#[derive(Debug, Clone, serde::Serialize)]
pub struct StudyResultJson {
    /// `exact` or `noisy` readings.
    pub data: &'static str,
    /// Localizations that returned an error (counted as failures).
    pub errors: u64,
    /// The strategy, as the study's tables name it.
    pub strategy: String,
    /// `successes / trials`.
    pub success_rate: f64,
    /// Localizations that found the truth (see the study's definitions).
    pub successes: u64,
    /// Localizations attempted.
    pub trials: u64,
}

/// The summary's localization table as JSON.
fn results(summary: &Summary) -> Vec<StudyResultJson> {
    summary
        .localization
        .iter()
        .map(|((strategy, noisy), g)| StudyResultJson {
            data: if *noisy { "noisy" } else { "exact" },
            errors: g.errors,
            strategy: strategy.clone(),
            success_rate: g.successes as f64 / g.trials.max(1) as f64,
            successes: g.successes,
            trials: g.trials,
        })
        .collect()
}

/// Every file a study wrote, as the JSON documents list them: the rows, the manifest, then
/// `written` (the tables and the figures).
fn every_file(rows: &Path, manifest: &Path, written: &[PathBuf]) -> Vec<String> {
    [rows, manifest]
        .into_iter()
        .chain(written.iter().map(PathBuf::as_path))
        .map(|p| p.display().to_string())
        .collect()
}

/// What the study ran on: `study of random scenes` or `study of scene NAME`.
fn subject(config: &StudyConfig) -> String {
    format!("study of {}", scene_name(config))
}

/// `random scenes` or `scene "NAME"`.
fn scene_name(config: &StudyConfig) -> String {
    match &config.scene {
        Some(s) => format!("scene {:?}", s.name),
        None => "random scenes".into(),
    }
}

/// Where the noise came from, and what it left out, in words.
fn noise_text(config: &StudyConfig) -> String {
    let levels = || {
        config
            .noise_levels
            .iter()
            .map(f64::to_string)
            .collect::<Vec<_>>()
            .join(", ")
    };
    match (&config.scene, config.noise_source()) {
        (Some(scene), NoiseSource::Scene) => {
            let n = &scene.sensing.noise;
            let offsets = match n.offset {
                Some(o) => format!("offsets {o}"),
                None if config.fused => "no offsets measured, so no fused strategy".into(),
                None => "no offsets measured".into(),
            };
            format!(
                "noise: the scene's own model (readings {}, rotations {}, {offsets})",
                n.u, n.theta
            )
        }
        (Some(_), NoiseSource::Levels) => format!(
            "noise: the scene's sensors are exact, so each trial drew a level from {}",
            levels()
        ),
        (None, _) => format!("noise: each trial drew a level from {}", levels()),
    }
}

/// Writes the tables (Markdown and CSV) and the figures; returns every path written.
/// Every figure a study can draw (some only when it has the data for them).
const STUDY_FIGURES: [&str; 5] = [
    "study_success",
    "study_errors_exact",
    "study_errors_noisy",
    "study_crb",
    "study_grasp",
];

fn write_outputs(
    summary: &Summary,
    config: &StudyConfig,
    dir: &Path,
) -> anyhow::Result<Vec<PathBuf>> {
    let mut written = Vec::new();
    let md = dir.join("study.md");
    let mut subject = subject(config);
    if let Some(first) = subject.get_mut(..1) {
        first.make_ascii_uppercase();
    }
    crate::output::write_atomic(
        &md,
        format!(
            "## Study\n\n{subject}, {} trials, seed {}; {}.\n\n{}",
            config.trials,
            config.seed,
            noise_text(config),
            summary.markdown()
        )
        .as_bytes(),
    )?;
    written.push(md);
    for (stem, text) in summary.csv_tables() {
        let path = dir.join(format!("{stem}.csv"));
        crate::output::write_atomic(&path, text.as_bytes())?;
        written.push(path);
    }
    // A figure with nothing to draw (no completed grasp in a small shard) is left out.
    let drawable = |fig: &Figure| match fig {
        Figure::Bars(_) => true,
        Figure::Lines(l) => l.lines.iter().any(|l| !l.points.is_empty()),
    };
    let all = figures(summary, config);
    if summary.accepted() > 0 {
        for w in all
            .into_iter()
            .filter(|(_, fig)| drawable(fig))
            .map(|(stem, fig)| fig.write(dir, stem))
        {
            let w = w?;
            written.push(w.png);
            written.push(w.svg);
        }
    }
    // A figure an earlier run into this folder drew, and this one did not, would sit beside
    // tables it does not belong to: it goes.
    for stem in STUDY_FIGURES {
        for ext in ["png", "svg"] {
            let path = dir.join(format!("{stem}.{ext}"));
            if !written.contains(&path) && path.is_file() {
                std::fs::remove_file(&path)
                    .with_context(|| format!("removing the stale {}", path.display()))?;
            }
        }
    }
    Ok(written)
}

enum Figure {
    Bars(BarChart),
    Lines(LinePlot),
}

impl Figure {
    fn write(
        &self,
        dir: &Path,
        stem: &str,
    ) -> Result<crate::figures::Written, crate::figures::FigureError> {
        match self {
            Figure::Bars(b) => b.write(dir, stem),
            Figure::Lines(l) => l.write(dir, stem),
        }
    }
}

/// Error levels at which the cumulative curves are evaluated: 8 per decade from 1e-16 to 1,
/// from the last level below every error on (so that the axis spans the errors there are).
fn cdf_points(h: &LogHistogram) -> Vec<(f64, f64)> {
    let points: Vec<(f64, f64)> = (0..=128)
        .map(|k| {
            let x = 10f64.powf(-16.0 + f64::from(k) / 8.0);
            (x, h.fraction_below(x))
        })
        .filter(|p| p.1.is_finite())
        .collect();
    let first = points.iter().position(|p| p.1 > 0.0).unwrap_or(0);
    points[first.saturating_sub(1)..].to_vec()
}

fn figures(summary: &Summary, config: &StudyConfig) -> Vec<(&'static str, Figure)> {
    let mut out = Vec::new();
    let mut names: Vec<String> = Vec::new();
    for ((name, _), _) in &summary.localization {
        if !names.contains(name) {
            names.push(name.clone());
        }
    }
    let rate = |name: &str, noisy: bool| {
        summary
            .localization
            .iter()
            .find(|e| e.0.0 == name && e.0.1 == noisy)
            .map_or(f64::NAN, |e| e.1.successes as f64 / e.1.trials as f64)
    };
    out.push((
        "study_success",
        Figure::Bars(BarChart {
            title: match &config.scene {
                Some(s) => format!("Localization success over {} trials of {}", summary.accepted(), s.name),
                None => format!("Localization success over {} random scenes", summary.accepted()),
            },
            y_desc: "success rate (%)".into(),
            categories: names.clone(),
            series: vec![
                ("exact data".into(), names.iter().map(|n| rate(n, false)).collect()),
                ("noisy data".into(), names.iter().map(|n| rate(n, true)).collect()),
            ],
            caption: vec![
                "success: error within 1e-6 L plus 5 reported sigma of the nearest equally good answer"
                    .into(),
            ],
        }),
    ));
    let cdf = |noisy: bool| -> Vec<Line> {
        summary
            .localization
            .iter()
            .filter(|e| e.0.1 == noisy)
            .map(|((name, _), g)| Line {
                label: name.clone(),
                points: cdf_points(&g.error),
                dashed: false,
                markers: false,
            })
            .collect()
    };
    for (stem, noisy, what) in [
        ("study_errors_exact", false, "exact data"),
        ("study_errors_noisy", true, "noisy data"),
    ] {
        out.push((
            stem,
            Figure::Lines(LinePlot {
                title: format!("Cumulative localization error, {what}"),
                x_desc: "error / perimeter".into(),
                y_desc: "fraction of trials with at most this error".into(),
                log_y: false,
                lines: cdf(noisy),
                caption: vec![
                    "a curve that stays below 1 at large errors: trials in a wrong basin".into(),
                ],
            }),
        ));
    }
    let mut crb_lines = Vec::new();
    for name in &names {
        let pts = |f: &dyn Fn(&rollgrasp_study::CrbGroup) -> f64| -> Vec<(f64, f64)> {
            let mut v: Vec<(f64, f64)> = summary
                .crb
                .iter()
                .filter(|e| &e.0.0 == name && e.1.compared > 0)
                .map(|e| (e.0.1, f(&e.1)))
                .filter(|p| p.1 > 0.0 && p.1.is_finite())
                .collect();
            v.sort_by(|a, b| a.0.total_cmp(&b.0));
            v
        };
        crb_lines.push(Line {
            label: format!("{name}: RMSE"),
            points: pts(&|c| c.rmse()),
            dashed: false,
            markers: true,
        });
        crb_lines.push(Line {
            label: format!("{name}: Cramer-Rao bound"),
            points: pts(&|c| c.bound()),
            dashed: true,
            markers: false,
        });
    }
    if crb_lines.iter().any(|l| !l.points.is_empty()) {
        out.push((
            "study_crb",
            Figure::Lines(LinePlot {
                title: "Noisy localization: RMSE against the Cramer-Rao bound".into(),
                x_desc: "noise sigma (readings and rotations)".into(),
                y_desc: "RMS error per coordinate (arc length)".into(),
                log_y: true,
                lines: crb_lines,
                caption: vec![
                    "successful localizations only; bound from the Jacobian and the noise model"
                        .into(),
                ],
            }),
        ));
    }
    if !summary.grasp.is_empty() {
        let mut laws: Vec<(String, LogHistogram)> = Vec::new();
        for ((law, _), g) in &summary.grasp {
            match laws.iter_mut().find(|l| &l.0 == law) {
                Some(l) => l.1.merge(&g.error),
                None => laws.push((law.clone(), g.error.clone())),
            }
        }
        out.push((
            "study_grasp",
            Figure::Lines(LinePlot {
                title: "Grasp error per control law (all noise levels)".into(),
                x_desc: "grasp error / perimeter".into(),
                y_desc: "fraction of completed runs with at most this error".into(),
                log_y: false,
                lines: laws
                    .into_iter()
                    .map(|(law, h)| Line {
                        label: law,
                        points: cdf_points(&h),
                        dashed: false,
                        markers: false,
                    })
                    .collect(),
                caption: vec![],
            }),
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::{Duration, Instant, LogHistogram, Progress, cdf_points, duration_text};

    #[test]
    fn the_error_curve_starts_just_below_the_smallest_error() {
        let mut h = LogHistogram::default();
        for v in [2e-4, 5e-4, 3e-3, 0.2] {
            h.add(v);
        }
        let points = cdf_points(&h);
        // The first level holds no error, the next one does: the axis starts a step below.
        assert_eq!(points[0].1, 0.0);
        assert!(points[1].1 > 0.0, "{points:?}");
        assert!(points[0].0 < 2e-4 && points[1].0 >= 2e-4, "{points:?}");
        assert_eq!(points.last().map(|p| p.1), Some(1.0));
        // Errors at the floor keep the whole range.
        let mut exact = LogHistogram::default();
        exact.add(0.0);
        assert!(cdf_points(&exact)[0].0 <= 1e-16);
    }

    #[test]
    fn a_log_gets_a_line_when_the_interval_passes_without_a_trial() {
        let progress = Progress::with_bar(1000, false);
        let every = Duration::from_millis(40);
        let start = Instant::now();
        std::thread::scope(|scope| {
            scope.spawn(|| progress.tick_every(every));
            std::thread::sleep(Duration::from_millis(200));
            progress.finish();
        });
        let last = progress.log.lock().expect("not poisoned");
        // No trial ended, so no tenth passed: only the ticker printed.
        assert_eq!((last.done, last.tenths), (0, 0));
        assert!(last.at > start, "the ticker printed a line");
        assert!(
            start.elapsed() < Duration::from_secs(5),
            "finish stops the ticker"
        );
    }

    #[test]
    fn the_time_left_reads_in_seconds_minutes_or_hours() {
        assert_eq!(duration_text(0.4), "0 s");
        assert_eq!(duration_text(59.4), "59 s");
        assert_eq!(duration_text(192.0), "3 min 12 s");
        assert_eq!(
            duration_text(2.0 * 3600.0 + 5.0 * 60.0 + 10.0),
            "2 h 05 min"
        );
        assert_eq!(duration_text(f64::INFINITY), "an unknown time");
    }
}
