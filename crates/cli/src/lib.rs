//! # rollgrasp-cli: the `rollgrasp` command line
//!
//! The edge of rollgrasp: the one crate that parses flags, prints for people and scripts, draws
//! figures and writes files. Everything it computes comes from the library layers through the
//! layer crates; this crate adds only what a command line needs:
//!
//! * `commands`: one module per subcommand (`demo`, `run`, `simulate`, `localize`,
//!   `antipodal`, `track`, `study`), with the output conventions and exit codes of [`run`].
//! * [`report`]: `report.json` and the text report of a whole procedure.
//! * [`json`]: what the JSON documents share, and how the tool writes one.
//! * [`log`]: reading a hand's recorded samples (RON, CSV, JSON lines).
//! * [`figures`]: plotters with a bundled font (no system font needed).
//! * [`output`]: atomic file output, through which every file the tool writes goes.
//! * [`strategy`]: the localization strategy and noise model as every command names them.
//! * [`trajectory`]: `trajectory.csv`, the whole motion of a run.
//!
//! Exit codes: 0 success, 1 error (bad input, failed procedure), 2 bad usage, 3 grasp check
//! failed.
//!
//! ## Example
//!
//! The binary is a call of [`run`] on the process's arguments; the same call runs any command
//! in-process:
//!
//! ```
//! let code = rollgrasp_cli::run(["rollgrasp", "antipodal", "../../fixtures/ellipse.ron"]);
//! assert_eq!(code, std::process::ExitCode::SUCCESS);
//! ```

#![deny(missing_docs)]

mod commands;
pub mod figures;
pub mod html;
pub mod json;
pub mod log;
pub mod output;
pub mod report;
pub mod strategy;
pub mod trajectory;

pub use commands::{Context, Format, Status, main, run};
