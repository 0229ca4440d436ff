//! The command line: parsing, the shared output conventions, exit codes, one module per
//! subcommand.
//!
//! Adding a subcommand takes one variant of [`Command`] (its doc comment is the help text, its
//! payload the module's `Args`), one arm in [`dispatch`], and one module with
//! `pub fn run(args: &Args, ctx: &Context) -> anyhow::Result<Status>`. The module prints
//! results through [`Context::result`] (text or JSON, to stdout) and messages through
//! [`Context::note`] / [`Context::warn`] (stderr), and returns an error for bad input or a
//! procedure that cannot complete; the error's message must name the file and the place (line
//! and column, or time and finger) -- the library errors already do.
//!
//! Exit codes: 0 success, 1 error (bad input, failed procedure), 2 bad usage (clap's own
//! code), 3 grasp check failed ([`Status::GraspCheckFailed`]).

use anyhow::Context as _;
use clap::{Parser, Subcommand, ValueEnum};
use std::io::Write;
use std::process::ExitCode;

mod antipodal;
mod check;
mod localize;
mod run;
mod simulate;
mod study;
mod track;

/// Find and grasp a planar curved object by rolling two fingers on it.
#[derive(Debug, Parser)]
#[command(name = "rollgrasp", version, about, long_about = None)]
struct Cli {
    /// How results are printed on stdout; messages always go to stderr.
    #[arg(long, global = true, value_enum, default_value_t = Format::Text)]
    format: Format,
    #[command(subcommand)]
    command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
enum Command {
    /// Simulate a scene's sensing phase; writes DIR/measurements.ron and DIR/truth.ron.
    Simulate(simulate::Args),
    /// Localize the fingers at t_0 from a measurements file and the scene's shapes alone.
    Localize(localize::Args),
    /// List every antipodal pair of the scene's object.
    Antipodal(antipodal::Args),
    /// Check a scene before running it: perimeter, curvature, symmetry, antipodal pairs,
    /// whether the fingers fit at t = 0 and where the sensing motion fails, if it does (exit 1,
    /// as simulate); with --out DIR, a picture and DIR/check.json.
    Check(check::Args),
    /// Localize online from samples streamed as JSON lines on stdin, one JSON line out per sample.
    Track(track::Args),
    /// A Monte Carlo study over random scenes (tables and figures in DIR); `study merge`
    /// combines the shards of one.
    Study(study::Args),
    /// The whole procedure on a scene: sense, localize, roll to an antipodal grasp, check it;
    /// writes DIR/report.json and the figures. Exit 3 when the grasp check fails.
    Run(run::Args),
    /// `run` on the built-in scene of the paper's Figure 6.
    Demo(run::DemoArgs),
}

/// Runs the subcommand.
fn dispatch(command: &Command, ctx: &Context) -> anyhow::Result<Status> {
    match command {
        Command::Simulate(args) => simulate::run(args, ctx),
        Command::Localize(args) => localize::run(args, ctx),
        Command::Antipodal(args) => antipodal::run(args, ctx),
        Command::Check(args) => check::run(args, ctx),
        Command::Track(args) => track::run(args, ctx),
        Command::Study(args) => study::run(args, ctx),
        Command::Run(args) => run::run(args, ctx),
        Command::Demo(args) => run::demo(args, ctx),
    }
}

/// How printed results look.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// Lines for people.
    Text,
    /// One JSON document on stdout, nothing else there.
    Json,
}

/// How a subcommand that did not fail ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// Everything worked: exit 0.
    Success,
    /// `run` / `demo` finished and wrote the report, but the grasp check failed: exit 3.
    GraspCheckFailed,
}

impl Status {
    fn exit_code(self) -> ExitCode {
        match self {
            Status::Success => ExitCode::SUCCESS,
            Status::GraspCheckFailed => ExitCode::from(3),
        }
    }
}

/// What every subcommand gets: the output format and the printing conventions.
#[derive(Debug)]
pub struct Context {
    /// The `--format` flag.
    pub format: Format,
}

impl Context {
    /// Prints the result: `text` in text mode, `json` (pretty, one document) in JSON mode, on
    /// stdout. `text` is built lazily, and may be empty to print nothing.
    pub fn result(
        &self,
        text: impl FnOnce() -> String,
        json: &impl serde::Serialize,
    ) -> anyhow::Result<()> {
        let out = match self.format {
            Format::Text => text(),
            Format::Json => crate::json::pretty(json).context("formatting JSON")?,
        };
        if out.is_empty() {
            return Ok(());
        }
        let mut stdout = stdout_file()?;
        match stdout.write_all(out.as_bytes()) {
            // The result is lost: a non-zero exit says so, as for a full disk.
            Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Err(e).context(
                "writing to stdout: the reader closed the pipe before the result was written",
            ),
            other => other.context("writing to stdout"),
        }
    }

    #[allow(dead_code)] // for the progress messages of the subcommands still to come
    /// A progress or information message (stderr), in text mode only so that scripts reading
    /// JSON get a quiet stderr unless something is wrong.
    pub fn note(&self, message: impl std::fmt::Display) {
        if self.format == Format::Text {
            eprintln_safe(format_args!("{message}"));
        }
    }

    /// A warning (stderr), in every format.
    pub fn warn(&self, message: impl std::fmt::Display) {
        eprintln_safe(format_args!("warning: {message}"));
    }
}

/// Standard output as a file of its own (a duplicate of descriptor 1), unbuffered: writes to
/// it report every failure, where `std::io::stdout` treats a closed descriptor as a sink that
/// accepts everything. A result that cannot be written (stdout closed, a full disk as with
/// `> /dev/full`) is then an error and a non-zero exit, never a silent loss.
pub(crate) fn stdout_file() -> anyhow::Result<std::fs::File> {
    use std::os::fd::AsFd as _;
    if stdout_was_closed() {
        anyhow::bail!(
            "writing to stdout: standard output is closed, so the result would be lost; \
             redirect it to a file, or to `> /dev/null` to discard it"
        );
    }
    let stdout = std::io::stdout();
    let fd = stdout
        .as_fd()
        .try_clone_to_owned()
        .context("writing to stdout: standard output is closed")?;
    Ok(std::fs::File::from(fd))
}

/// Whether the process started with descriptor 1 closed. Rust's runtime then opens
/// `/dev/null` in its place before `main`, for reading and writing; a shell's `> /dev/null`
/// opens it for writing only. So descriptor 1 on `/dev/null` with read-write access means the
/// caller closed standard output (`>&-`), and a result written there would be lost silently.
/// Linux only (it reads `/proc/self`); elsewhere always `false`.
pub(crate) fn stdout_was_closed() -> bool {
    #[cfg(target_os = "linux")]
    {
        let on_null = std::fs::read_link("/proc/self/fd/1")
            .is_ok_and(|target| target == std::path::Path::new("/dev/null"));
        if !on_null {
            return false;
        }
        let Ok(info) = std::fs::read_to_string("/proc/self/fdinfo/1") else {
            return false;
        };
        info.lines()
            .find_map(|l| l.strip_prefix("flags:"))
            .and_then(|flags| u32::from_str_radix(flags.trim(), 8).ok())
            // O_ACCMODE is 3 and O_RDWR 2 on Linux.
            .is_some_and(|flags| flags & 3 == 2)
    }
    #[cfg(not(target_os = "linux"))]
    {
        false
    }
}

/// A clap value parser for a finite positive number.
pub(crate) fn positive(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        Ok(v) => Err(format!("must be a finite positive number, got {v}")),
        Err(e) => Err(format!("`{text}` is not a number: {e}")),
    }
}

/// A clap value parser for a whole number of at least 1.
pub(crate) fn at_least_one(text: &str) -> Result<usize, String> {
    match text.parse::<usize>() {
        Ok(v) if v >= 1 => Ok(v),
        Ok(v) => Err(format!("must be at least 1, got {v}")),
        Err(e) => Err(format!("`{text}` is not a whole number of at least 1: {e}")),
    }
}

/// A flag's value parser: a whole number from `min` to `max` (a value outside is bad usage,
/// exit 2, as clap reports it). Every count a flag gives is capped, so that no flag can make
/// the program loop or allocate without bound.
pub(crate) fn between<T>(
    min: T,
    max: T,
) -> impl Fn(&str) -> Result<T, String> + Clone + Send + Sync + 'static
where
    T: std::str::FromStr + PartialOrd + std::fmt::Display + Copy + Send + Sync + 'static,
    T::Err: std::fmt::Display,
{
    move |text: &str| match text.parse::<T>() {
        Ok(v) if v >= min && v <= max => Ok(v),
        Ok(v) if v < min => Err(format!("must be at least {min}, got {v}")),
        Ok(v) => Err(format!("at most {max} is supported, got {v}")),
        Err(e) => Err(format!(
            "`{text}` is not a whole number in {min}..={max}: {e}"
        )),
    }
}

/// A flag's value parser for `--shard I/N`: checked as [`Shard::parse`] checks it, so that a
/// bad shard is bad usage (exit 2).
///
/// [`Shard::parse`]: rollgrasp_study::Shard::parse
pub(crate) fn shard(text: &str) -> Result<String, String> {
    rollgrasp_study::Shard::parse(text)
        .map(|_| text.to_string())
        .map_err(|e| e.to_string())
}

/// `eprintln!` panics when stderr is gone; a message we cannot show is not worth a panic.
fn eprintln_safe(args: std::fmt::Arguments<'_>) {
    let mut stderr = std::io::stderr().lock();
    let _ = stderr
        .write_fmt(args)
        .and_then(|()| stderr.write_all(b"\n"));
}

/// Parses the process's command line, runs the subcommand and turns the outcome into the exit
/// code.
pub fn main() -> ExitCode {
    crate::output::remove_temporaries_on_interrupt();
    run(std::env::args_os())
}

/// Parses `args` (the program name first, as in `std::env::args_os`), runs the subcommand and
/// turns the outcome into the exit code: what the `rollgrasp` binary does with its arguments.
pub fn run<I, T>(args: I) -> ExitCode
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    let cli = match Cli::try_parse_from(args) {
        Ok(cli) => cli,
        Err(e) => {
            // Help and version exit 0, usage errors 2 (clap's codes).
            let _ = e.print();
            return ExitCode::from(u8::try_from(e.exit_code()).unwrap_or(2));
        }
    };
    let ctx = Context { format: cli.format };
    match dispatch(&cli.command, &ctx) {
        Ok(status) => status.exit_code(),
        Err(e) => {
            eprintln_safe(format_args!("error: {e:#}"));
            if e.downcast_ref::<crate::strategy::UsageError>().is_some() {
                // A flag combination that means nothing: a usage error, like clap's.
                ExitCode::from(2)
            } else {
                ExitCode::from(1)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn the_command_line_definition_is_consistent() {
        Cli::command().debug_assert();
    }

    #[test]
    fn format_is_global_and_text_by_default() {
        let cli =
            Cli::try_parse_from(["rollgrasp", "simulate", "s.ron", "--out", "d"]).expect("parses");
        assert_eq!(cli.format, Format::Text);
        let cli = Cli::try_parse_from([
            "rollgrasp",
            "--format",
            "json",
            "simulate",
            "s.ron",
            "--out",
            "d",
        ])
        .expect("parses");
        assert_eq!(cli.format, Format::Json);
        let e = Cli::try_parse_from(["rollgrasp", "simulate", "s.ron"]).expect_err("no --out");
        assert_eq!(e.exit_code(), 2);
    }
}
