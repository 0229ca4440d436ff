//! `rollgrasp track SCENE`: the online localizer for a real hand's sensor stream.
//!
//! Reads one JSON object per line on stdin with the fields of a measurements sample (`t`, `u`,
//! `u_bar`, `theta`, `theta_bar`, optionally `offset` as `[x, y]` or `null`) and prints one
//! JSON line per accepted sample on stdout, flushed at once: `samples`, `t`, `s0`, `s0_bar`,
//! `std`, `certain`, and `alternatives`, `fused`, `global`, `update_us`. Before three samples
//! (or while no finger has rolled) the estimate fields are `null`. A malformed line, or a
//! sample the localizer refuses (a time that does not increase, a non-finite value), is
//! reported on stderr with its line number and skipped. The output is JSON lines whatever
//! `--format` says.

use super::{Context, Format, Status};
use crate::json::InitialContacts;
use crate::strategy::NoiseArgs;
use anyhow::Context as _;
use rollgrasp_estimation::{
    FusedOptions, GridOptions, OnlineLocalizer, OnlineOptions, Sample, Strategy, Update,
};
use rollgrasp_sim::Scene;
use serde::{Deserialize, Serialize};
use std::io::{BufRead, Write};
use std::path::PathBuf;

/// Arguments of `track`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The scene file (RON): its shapes, and its sensing noise as the default noise model.
    pub scene: PathBuf,
    /// The 1-sigma uncertainty (arc length) below which the answer counts as certain.
    #[arg(long, default_value_t = 0.01, value_name = "TOL", value_parser = super::positive)]
    pub tol: f64,
    /// Also repeat the global search every N updates (N at least 1); by default it runs when
    /// the data call for it and whenever the samples have doubled.
    #[arg(long, value_name = "N", value_parser = super::at_least_one)]
    pub recheck: Option<usize>,
    #[command(flatten)]
    pub noise: NoiseArgs,
    /// Ignore the offsets even when every sample has one.
    #[arg(long)]
    pub no_offsets: bool,
}

/// The longest input line read, in bytes (a sample's line is about 150): a longer one is
/// skipped with a warning, read no further than its end, so memory stays bounded whatever
/// the stream holds.
pub const MAX_LINE_BYTES: usize = 64 * 1024;

/// What [`read_bounded_line`] found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum LineRead {
    /// A line (its bytes in the buffer, without the line end).
    Line,
    /// A line longer than the cap, this many bytes long: it was consumed up to its end and
    /// dropped.
    TooLong(usize),
    /// The end of the input.
    End,
}

/// Reads one line of `input` into `buffer` (without its `\n` or `\r\n`), keeping at most
/// `max` bytes: a longer line is consumed to its end but not kept.
fn read_bounded_line(
    input: &mut impl BufRead,
    buffer: &mut Vec<u8>,
    max: usize,
) -> std::io::Result<LineRead> {
    buffer.clear();
    let mut length = 0usize;
    let mut any = false;
    loop {
        let available = match input.fill_buf() {
            Ok(bytes) => bytes,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(e),
        };
        if available.is_empty() {
            break;
        }
        any = true;
        let (chunk, found_end) = match available.iter().position(|&b| b == b'\n') {
            Some(i) => (&available[..i], true),
            None => (available, false),
        };
        if length + chunk.len() <= max {
            buffer.extend_from_slice(chunk);
        }
        length = length.saturating_add(chunk.len());
        let used = chunk.len() + usize::from(found_end);
        input.consume(used);
        if found_end {
            break;
        }
    }
    if !any {
        return Ok(LineRead::End);
    }
    if length > max {
        buffer.clear();
        return Ok(LineRead::TooLong(length));
    }
    if buffer.last() == Some(&b'\r') {
        buffer.pop();
    }
    Ok(LineRead::Line)
}

/// One input line; an unknown field (a misspelt `offset`) is an error, never ignored.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Line {
    t: f64,
    u: f64,
    u_bar: f64,
    theta: f64,
    theta_bar: f64,
    #[serde(default)]
    offset: Option<[f64; 2]>,
}

/// One output line of `track` (written compact, one line per accepted sample).
#[derive(Debug, Clone, Copy, Serialize)]
pub struct TrackLine {
    /// How many distinct minima are as good as the best; `null` before an estimate.
    pub alternatives: Option<usize>,
    /// Whether the answer is unique and both 1-sigma are below `--tol`.
    pub certain: bool,
    /// Whether the estimate used the finger offsets; `null` before an estimate.
    pub fused: Option<bool>,
    /// Whether this update ran the global search.
    pub global: bool,
    /// Finger 1's contact at `t_0`; `null` before an estimate.
    pub s0: Option<f64>,
    /// Finger 2's contact at `t_0`; `null` before an estimate.
    pub s0_bar: Option<f64>,
    /// Samples accepted so far.
    pub samples: usize,
    /// 1-sigma of the estimate, `{"s0", "s0_bar"}`, when known.
    pub std: Option<InitialContacts>,
    /// The sample's time.
    pub t: f64,
    /// How long the update took, microseconds.
    pub update_us: f64,
}

impl TrackLine {
    /// The line in words, for `--format text`: time, estimate, 1-sigma, whether it is certain.
    pub fn to_text(self) -> String {
        let mut text = format!("t = {:.4} s, {} sample(s): ", self.t, self.samples);
        match (self.s0, self.s0_bar) {
            (Some(a), Some(b)) => text += &format!("s0 = {a:.6}, s0_bar = {b:.6}"),
            _ => text += "no estimate yet",
        }
        if let Some(std) = self.std {
            text += &format!(", 1-sigma {:.2e}, {:.2e}", std.s0, std.s0_bar);
        }
        if let Some(n) = self.alternatives.filter(|&n| n > 1) {
            text += &format!(", {n} equally good answers");
        }
        if self.fused == Some(true) {
            text += ", with the finger offsets";
        }
        text += if self.certain {
            ", certain"
        } else {
            ", not yet certain"
        };
        text += &format!(
            " ({:.0} us{})",
            self.update_us,
            if self.global { ", global search" } else { "" }
        );
        text
    }

    /// The line for `update`, the localizer's answer after the sample at time `t`.
    pub fn new(update: &Update, t: f64) -> TrackLine {
        let e = update.estimate;
        TrackLine {
            alternatives: e.map(|e| e.alternatives),
            certain: update.certain,
            fused: e.map(|e| e.fused),
            global: update.global,
            s0: e.map(|e| e.s0),
            s0_bar: e.map(|e| e.s0_bar),
            samples: update.samples,
            std: e.and_then(|e| e.std).map(InitialContacts::from),
            t,
            update_us: update.elapsed.as_secs_f64() * 1e6,
        }
    }
}

/// Runs `track`.
pub fn run(args: &Args, ctx: &Context) -> anyhow::Result<Status> {
    let scene = Scene::load(&args.scene)?;
    let shapes = super::localize::load_shapes(&args.scene)?;
    let noise = args.noise.resolve(&scene.sensing.noise);
    let strategy = if args.no_offsets {
        Strategy::Global(GridOptions::default())
    } else {
        Strategy::Fused(FusedOptions::default())
    };
    let mut options = OnlineOptions::default()
        .with_tolerance(args.tol)
        .with_localize(super::localize::options(strategy, &noise));
    if let Some(every) = args.recheck {
        options = options.with_recheck_every(every);
    }
    let mut online = OnlineLocalizer::new(&shapes, options)
        .with_context(|| format!("{}: cannot track this object", args.scene.display()))?;
    ctx.note(format_args!(
        "tracking {}: noise model {}",
        args.scene.display(),
        noise.describe(!args.no_offsets)
    ));
    let stdin = std::io::stdin();
    let mut input = stdin.lock();
    let mut stdout = super::stdout_file()?;
    let mut buffer = Vec::new();
    let mut number = 0usize;
    loop {
        let read = read_bounded_line(&mut input, &mut buffer, MAX_LINE_BYTES)
            .with_context(|| format!("reading stdin line {}", number + 1))?;
        number += 1;
        let line = match read {
            LineRead::End => break,
            LineRead::TooLong(length) => {
                ctx.warn(format_args!(
                    "stdin line {number}: skipped: {length} bytes; a line is at most {MAX_LINE_BYTES} bytes"
                ));
                continue;
            }
            LineRead::Line => match std::str::from_utf8(&buffer) {
                Ok(text) => text,
                Err(e) => {
                    ctx.warn(format_args!(
                        "stdin line {number}: skipped: not valid UTF-8 ({e})"
                    ));
                    continue;
                }
            },
        };
        if line.trim().is_empty() {
            continue;
        }
        let parsed: Line = match serde_json::from_str(line) {
            Ok(p) => p,
            Err(_) if !line.trim_start().starts_with('{') => {
                ctx.warn(format_args!(
                    "stdin line {number}: skipped: a line must be one JSON object such as \
                     {{\"t\": 0.0, \"u\": 0.0, \"u_bar\": 0.3, \"theta\": 0.0, \"theta_bar\": 0.0}}"
                ));
                continue;
            }
            Err(e) => {
                ctx.warn(format_args!("stdin line {number}: skipped: {e}"));
                continue;
            }
        };
        let sample = Sample {
            t: parsed.t,
            u: parsed.u,
            u_bar: parsed.u_bar,
            theta: parsed.theta,
            theta_bar: parsed.theta_bar,
            offset: parsed.offset.map(|[x, y]| (x, y)),
        };
        let update = match online.push(sample) {
            Ok(u) => u,
            Err(e) => {
                ctx.warn(format_args!("stdin line {number}: skipped: {e}"));
                continue;
            }
        };
        let json = TrackLine::new(&update, sample.t);
        let mut text = match ctx.format {
            Format::Json => crate::json::line(&json).context("formatting JSON")?,
            Format::Text => json.to_text(),
        };
        text.push('\n');
        match stdout.write_all(text.as_bytes()) {
            // The reader went away: nothing more to say.
            Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => return Ok(Status::Success),
            other => other.context("writing to stdout")?,
        }
    }
    Ok(Status::Success)
}
