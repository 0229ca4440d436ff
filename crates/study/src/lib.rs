//! # rollgrasp-study: a Monte Carlo study over random scenes
//!
//! A Monte Carlo study over random scenes: how often each localization strategy finds the
//! fingers, how precisely and how fast, how the noisy estimates compare with the Cramer-Rao
//! bound, and how close each control law gets to its grasp. It sits on top of the simulation
//! layer ([`rollgrasp_sim`]) and writes no files: the command line streams its rows to disk.
//!
//! # Trials
//!
//! Trial `i` of a study with seed `S` is drawn from its own generator, seeded by
//! [`trial_seed`]`(S, i)`, so a trial is the same whichever machine, thread or shard runs it
//! ([`trial_scene`]): a random object (an ellipse, or a smooth star-shaped spline whose radius
//! carries a few random harmonics, mildly concave in places), two random fingers (disks, some
//! ellipses) of 0.15 to 0.45 times the object's mean radius, random starting contacts on
//! roughly opposite sides (0.4 to 0.6 of the perimeter apart), random constant angular
//! velocities that roll both contacts the same way round by 10 to 35 % of the perimeter each,
//! a random number of samples (10 to 25) over 3 s, and one of the study's noise levels.
//!
//! A study of one given scene ([`StudyConfig::scene`]) runs that scene in every trial instead,
//! with the trial's seed as its sensing seed: a Monte Carlo over noise seeds (and the random
//! guesses of `SingleStart` and `MultiStart`, seeded per trial). The noise is the scene's own
//! model when it has one, else a drawn noise level ([`NoiseSource`]); rows name the object
//! kind `scene`. Every trial rolls the same motion, so [`check_scene`] refuses a scene the
//! simulator refuses once, before any trial runs.
//!
//! Every trial localizes with `SingleStart` (one seeded random guess), `MultiStart`
//! ([`StudyConfig::multistart`] seeded guesses, 20 by default, each screened by a loose
//! Levenberg-Marquardt and the best polished), `Global` and (unless [`StudyConfig::fused`] is
//! off) `Fused`, once on exact and once on noisy readings.
//!
//! [`TrialRunner::run`] builds the scene, simulates the sensing phase once, reads the sensors
//! twice from the same true states (exactly, and with the trial's noise), and localizes from
//! both readings with every strategy. Trials with index below [`StudyConfig::grasp_trials`]
//! also run the whole procedure ([`run_procedure`](rollgrasp_sim::run_procedure)) on the noisy
//! scene with both control laws. A scene the simulator refuses (a contact lost, a collision,
//! readings that move too far between two samples to be unwrapped) is **rejected and
//! counted**, with the reason's error code, never redrawn. [`run_trials`] runs a study's
//! trials on a pool of threads and hands over the rows in trial order.
//!
//! # Rows, and tables from rows
//!
//! Each trial gives a few [`Row`]s (one for the scene, one per strategy and data, one per law),
//! written as CSV lines ([`RowWriter`], [`ROW_HEADER`]) as the study runs, so memory does not
//! grow with the number of trials. The tables are computed from rows alone by [`Summary`],
//! whose percentiles come from log-binned histograms ([`LogHistogram`], 0.5 % relative
//! resolution, exact minimum and maximum) of bounded size. Shards of a study
//! ([`Shard`]: the trials with `i % N == I`) are merged by reading their rows in trial order
//! ([`RowReader`], [`merge_rows`]), which gives the same rows, and so the same tables, as one
//! unsharded run.
//!
//! # Definitions
//!
//! * A localization's **error** is the distance (the larger of the two fingers', the short way
//!   round) to the nearest of the truth's equally good answers
//!   ([`equivalents`](rollgrasp_sim::equivalents)), reported as a fraction of the perimeter in
//!   the tables.
//! * A localization **succeeds** when that error is at most `1e-6 L` plus
//!   [`SIGMA_FACTOR`] times the larger 1-sigma uncertainty the localization itself reports
//!   (zero for exact data): it found the truth's basin, and within it the precision the data
//!   allow.
//! * The **Cramer-Rao** comparison uses the successful noisy localizations of each noise
//!   level: the RMSE of the two coordinates' signed errors against the root mean of the
//!   variances the estimator reports from the Jacobian and the noise model (which, for the
//!   generalized least-squares estimate, is the bound `(J^T S^-1 J)^-1`).
//!
//! # Example
//!
//! ```
//! use rollgrasp_study::{Shard, StudyConfig, StudyError, Summary, run_trials};
//!
//! let config = StudyConfig {
//!     trials: 2,
//!     grasp_trials: 0,
//!     ..StudyConfig::default()
//! };
//! let mut summary = Summary::default();
//! let run = run_trials(
//!     &config,
//!     Shard::WHOLE,
//!     Some(1),
//!     |row| {
//!         summary.add(row);
//!         Ok::<(), StudyError>(())
//!     },
//!     || {},
//! )?;
//! assert_eq!((run.trials, run.threads), (2, 1));
//! assert_eq!(summary.trials, 2);
//! assert!(summary.markdown().starts_with("### Scenes"));
//! # Ok::<(), StudyError>(())
//! ```

#![deny(missing_docs)]

mod config;
mod draw;
mod error;
mod histogram;
mod merge;
mod reason;
mod rows;
mod schedule;
mod summary;
mod tables;
mod trial;

pub use config::{Manifest, NoiseSource, Shard, StudyConfig};
pub use draw::{ObjectKind, TrialScene, trial_scene, trial_seed};
pub use error::StudyError;
pub use histogram::LogHistogram;
pub use merge::merge_rows;
pub use rows::{ROW_COLUMNS, ROW_HEADER, Record, Row, RowReader, RowWriter};
pub use schedule::{TrialsRun, run_trials};
pub use summary::{CrbGroup, GraspGroup, LocalizationGroup, Summary};
pub use trial::{SIGMA_FACTOR, SUCCESS_FLOOR, TrialRunner, check_scene};
