//! # rollgrasp-study: a Monte Carlo study over random scenes
//!
//! A Monte Carlo study over random scenes: how often each localization strategy finds the
//! fingers, how precisely and how fast, how the noisy estimates compare with the Cramer-Rao
//! bound, and how close each control law gets to its grasp.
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
//! Every trial localizes with `SingleStart` (one seeded random guess), `MultiStart`
//! ([`StudyConfig::multistart`] seeded guesses, 20 by default, each screened by a loose
//! Levenberg-Marquardt and the best polished), `Global` and (unless [`StudyConfig::fused`] is
//! off) `Fused`, once on exact and once on noisy readings.
//!
//! [`TrialRunner::run`] simulates the sensing phase once, reads the sensors twice from the same
//! true states (exactly, and with the trial's noise), and localizes from both readings with
//! every strategy. Trials with index below [`StudyConfig::grasp_trials`] also run the whole
//! procedure ([`run_procedure`]) on the noisy scene with both control laws. A scene the
//! simulator refuses (a contact lost, a collision, readings that move too far between two
//! samples to be unwrapped) is **rejected and counted**, with the reason, never redrawn.
//!
//! # Rows, and tables from rows
//!
//! Each trial gives a few [`Row`]s (one for the scene, one per strategy and data, one per law),
//! written as CSV lines ([`Row::to_csv`], [`ROW_HEADER`]) as the study runs, so memory does not
//! grow with the number of trials. The tables are computed from rows alone by [`Summary`],
//! whose percentiles come from log-binned histograms ([`LogHistogram`], 0.5 % relative
//! resolution, exact minimum and maximum) of bounded size. Shards of a study
//! ([`Shard`]: the trials with `i % N == I`) are merged by reading their rows in trial order
//! ([`merge_rows`]), which gives the same rows, and so the same tables, as one unsharded run.
//!
//! # Definitions
//!
//! * A localization's **error** is the distance (the larger of the two fingers', the short way
//!   round) to the nearest of the truth's equally good answers ([`equivalents`]), reported as a
//!   fraction of the perimeter in the tables.
//! * A localization **succeeds** when that error is at most `1e-6 L` plus
//!   [`SIGMA_FACTOR`] times the larger 1-sigma uncertainty the localization itself reports
//!   (zero for exact data): it found the truth's basin, and within it the precision the data
//!   allow.
//! * The **Cramer-Rao** comparison uses the successful noisy localizations of each noise
//!   level: the RMSE of the two coordinates' signed errors against the root mean of the
//!   variances the estimator reports from the Jacobian and the noise model (which, for the
//!   generalized least-squares estimate, is the bound `(J^T S^-1 J)^-1`).

#![deny(missing_docs)]

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rollgrasp_control::{ControlKind, check_grasp};
use rollgrasp_estimation::{LocalizationError, LocalizeOptions, Localizer, NoiseModel, Strategy};
use rollgrasp_geometry::Hand;
use rollgrasp_geometry::{Curve, Shape, ShapeSpec, wrap};
use rollgrasp_kinematics::{Initial, Rolling, State};
use rollgrasp_kinematics::{KinematicsError, Motion, Profile};
use rollgrasp_sim::{
    Experiment, Noise, ProcedureError, ProcedureOptions, Scene, Sensing, SimError, add_offsets,
    equivalents, kind_name, roll, run_procedure, sense, symmetry_order,
};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::f64::consts::TAU;
use std::fmt::Write as _;
use std::io::BufRead;
use std::time::Instant;

/// A localization succeeds when its error is within this many of its own reported 1-sigma
/// uncertainties (plus `SUCCESS_FLOOR` of the perimeter).
pub const SIGMA_FACTOR: f64 = 5.0;
/// The error, as a fraction of the perimeter, below which a localization always succeeds: far
/// above the solver's precision on exact data, far below the width of any basin.
pub const SUCCESS_FLOOR: f64 = 1e-6;

/// What a study runs: its size, seed, noise levels and which parts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyConfig {
    /// Number of trials (indices `0..trials`).
    pub trials: u64,
    /// The study's seed; trial `i` uses [`trial_seed`]`(seed, i)`.
    pub seed: u64,
    /// Noise levels: each trial draws one, `sigma`, and uses it as the standard deviation of
    /// the tactile readings (arc length) and of the rotations (radians).
    pub noise_levels: Vec<f64>,
    /// Number of starts of the `MultiStart` strategy.
    pub multistart: usize,
    /// Also localize with the fused residuals (readings plus measured finger offsets, whose
    /// noise is the trial's `sigma`).
    pub fused: bool,
    /// Trials with index below this also run the whole procedure with both control laws.
    pub grasp_trials: u64,
}

impl Default for StudyConfig {
    fn default() -> StudyConfig {
        StudyConfig {
            trials: 10_000,
            seed: 1,
            noise_levels: vec![0.001, 0.003, 0.01],
            multistart: 20,
            fused: true,
            grasp_trials: 200,
        }
    }
}

/// Why a study cannot run or its files cannot be read.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StudyError {
    /// A setting is out of range.
    #[error("{field}: {reason}")]
    InvalidConfig {
        /// The setting (`--shard`, `noise_levels`).
        field: String,
        /// What is wrong.
        reason: String,
    },
    /// A rows file holds a line that is not a row.
    #[error("{origin}:{line}: {reason}")]
    BadRow {
        /// The file.
        origin: String,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        reason: String,
    },
    /// Reading or writing a file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
}

impl StudyConfig {
    /// Checks every setting; errors name it.
    pub fn validate(&self) -> Result<(), StudyError> {
        let invalid = |field: &str, reason: String| StudyError::InvalidConfig {
            field: field.to_string(),
            reason,
        };
        if self.trials == 0 {
            return Err(invalid("trials", "must be at least 1".into()));
        }
        if self.noise_levels.is_empty() {
            return Err(invalid("noise_levels", "at least one is needed".into()));
        }
        for &s in &self.noise_levels {
            if !(s.is_finite() && s > 0.0) {
                return Err(invalid(
                    "noise_levels",
                    format!("each must be finite and positive, got {s}"),
                ));
            }
        }
        if self.multistart == 0 {
            return Err(invalid("multistart", "must be at least 1".into()));
        }
        Ok(())
    }

    /// The strategies run on every trial, with their table names, in table order.
    pub fn strategies(&self) -> Vec<&'static str> {
        let mut v = vec![SINGLE, MULTI, GLOBAL];
        if self.fused {
            v.push(FUSED);
        }
        v
    }
}

const SINGLE: &str = "SingleStart";
const MULTI: &str = "MultiStart";
const GLOBAL: &str = "Global";
const FUSED: &str = "Fused";

/// One shard of a study: the trials whose index is `index` modulo `count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// This shard, `0..count`.
    pub index: u64,
    /// The number of shards, at least 1.
    pub count: u64,
}

impl Shard {
    /// The whole study as one shard.
    pub const WHOLE: Shard = Shard { index: 0, count: 1 };

    /// Parses `I/N` with `0 <= I < N`.
    pub fn parse(text: &str) -> Result<Shard, StudyError> {
        let invalid = |reason: String| StudyError::InvalidConfig {
            field: "--shard".into(),
            reason,
        };
        let (i, n) = text
            .split_once('/')
            .ok_or_else(|| invalid(format!("expected I/N (for example 0/4), got {text:?}")))?;
        let parse = |s: &str, what: &str| {
            s.trim()
                .parse::<u64>()
                .map_err(|_| invalid(format!("{what} in {text:?} is not a whole number")))
        };
        let (index, count) = (parse(i, "I")?, parse(n, "N")?);
        if count == 0 {
            return Err(invalid(format!("N must be at least 1 in {text:?}")));
        }
        if index >= count {
            return Err(invalid(format!(
                "I must be below N (shards are numbered 0 to N-1), got {text:?}"
            )));
        }
        Ok(Shard { index, count })
    }

    /// Whether trial `i` belongs to this shard.
    pub fn contains(&self, trial: u64) -> bool {
        trial % self.count == self.index
    }

    /// The trials of this shard among `0..trials`, in order.
    pub fn trials(&self, trials: u64) -> impl Iterator<Item = u64> + use<> {
        let (index, count) = (self.index, self.count);
        (index..trials).step_by(usize::try_from(count).unwrap_or(usize::MAX))
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// The manifest every study folder holds (`study.ron`): the configuration and the shard, so
/// that a merge can check its inputs belong together.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// The study.
    pub config: StudyConfig,
    /// Which shard this folder holds.
    pub shard: Shard,
}

impl Manifest {
    /// The manifest as RON text.
    pub fn to_ron_string(&self) -> Result<String, StudyError> {
        ron::ser::to_string_pretty(self, ron::ser::PrettyConfig::default()).map_err(|e| {
            StudyError::InvalidConfig {
                field: "manifest".into(),
                reason: e.to_string(),
            }
        })
    }

    /// Parses a manifest; `origin` names it in messages.
    pub fn from_ron_str(text: &str, origin: &str) -> Result<Manifest, StudyError> {
        ron::from_str(text).map_err(|e| StudyError::BadRow {
            origin: origin.to_string(),
            line: e.span.start.line,
            reason: e.code.to_string(),
        })
    }
}

/// The seed of trial `index` of a study seeded `seed`: a SplitMix64 mix of both, so that
/// neighbouring trials and neighbouring studies get unrelated streams.
pub fn trial_seed(seed: u64, index: u64) -> u64 {
    fn mix(mut z: u64) -> u64 {
        z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    mix(mix(seed) ^ index)
}

/// The kind of object a trial drew.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum ObjectKind {
    /// An ellipse (2-fold symmetric: four equally good answers).
    Ellipse,
    /// A star-shaped closed spline.
    Spline,
}

impl ObjectKind {
    /// The name in rows and tables.
    pub fn as_str(self) -> &'static str {
        match self {
            ObjectKind::Ellipse => "ellipse",
            ObjectKind::Spline => "spline",
        }
    }

    fn parse(s: &str) -> Option<ObjectKind> {
        match s {
            "ellipse" => Some(ObjectKind::Ellipse),
            "spline" => Some(ObjectKind::Spline),
            _ => None,
        }
    }
}

/// One trial's scene, as drawn.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialScene {
    /// The trial's index.
    pub index: u64,
    /// Its seed ([`trial_seed`]); also the scene's sensing seed.
    pub seed: u64,
    /// What kind of object it drew.
    pub object: ObjectKind,
    /// The noise level `sigma` it drew.
    pub noise: f64,
    /// The scene, with the noise level in `sensing.noise`.
    pub scene: Scene,
}

/// Draws trial `index` of the study (see the [module documentation](self)).
pub fn trial_scene(config: &StudyConfig, index: u64) -> TrialScene {
    draw_trial(config, index).0
}

/// The least and most a contact travels along the object over the sensing phase, as fractions
/// of the perimeter. Both contacts travel the same way round, so the gap between them changes
/// by at most the width of `TRAVEL`: with starting contacts at least `MIN_APART` apart the
/// fingers stay 0.15 L apart, more than two fingers of at most `FINGER.end` times the object's
/// mean radius need. (Contacts travelling either way, 7 to 37 % of L, with fingers as large as
/// the object, made 30 % of the scenes collide.) The least travel gives the readings enough
/// rolling to tell the contacts apart.
const TRAVEL: std::ops::Range<f64> = 0.1..0.35;
/// Starting contacts are `MIN_APART..1 - MIN_APART` of the perimeter apart (roughly opposite).
const MIN_APART: f64 = 0.4;
/// A finger's mean radius as a fraction of the object's mean radius `L / 2 pi`.
const FINGER: std::ops::Range<f64> = 0.15..0.45;

/// [`trial_scene`], with the three shapes built (to know their perimeters), so that a runner
/// does not build them again; `None` when a shape cannot be built.
fn draw_trial(config: &StudyConfig, index: u64) -> (TrialScene, Option<Hand>) {
    let seed = trial_seed(config.seed, index);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let kind = if rng.random_bool(0.4) {
        ObjectKind::Ellipse
    } else {
        ObjectKind::Spline
    };
    let object = match kind {
        ObjectKind::Ellipse => {
            let a = rng.random_range(1.0..2.5);
            let b = a * rng.random_range(0.35..0.8);
            ShapeSpec::Ellipse { a, b }
        }
        ObjectKind::Spline => random_star(&mut rng),
    };
    let object_shape = object.build().ok();
    // Sizes relative to the object: absolute sizes gave fingers as large as the object, which
    // collided with each other on most small objects.
    let radius = object_shape.as_ref().map_or(1.0, |o| o.perimeter() / TAU);
    let fingers = [(); 2].map(|()| random_finger(&mut rng, radius));
    let finger_shapes = fingers.clone().map(|f| f.build().ok());
    let l = object_shape.as_ref().map_or(1.0, Shape::perimeter);
    let omega_object: f64 = rng.random_range(-1.0..1.0);
    // Each finger's rate relative to the object sets how far its contact travels: a contact
    // rolls at `s' = (omega_object - omega) / (k_object + k_finger)`, which with mean
    // curvatures `2 pi / L` and `2 pi / L_finger` moves it `travel L` in the sensing phase.
    let duration = 3.0;
    let direction = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
    let relative = finger_shapes.clone().map(|f| {
        let lf = f.as_ref().map_or(1.0, Shape::perimeter);
        let travel = rng.random_range(TRAVEL);
        direction * travel * TAU * (1.0 + l / lf) / duration
    });
    let s_frac: f64 = rng.random();
    let apart: f64 = rng.random_range(MIN_APART..1.0 - MIN_APART);
    let (u_frac, u_bar_frac): (f64, f64) = (rng.random(), rng.random());
    let intervals = rng.random_range(9..=24u32);
    let noise = config.noise_levels[rng.random_range(0..config.noise_levels.len())];
    let finger_perimeter = |i: usize| finger_shapes[i].as_ref().map_or(1.0, Shape::perimeter);
    let [finger, finger_bar] = fingers;
    let scene = Scene::new(
        format!("study trial {index}"),
        object,
        (finger, finger_bar),
        Initial {
            s: s_frac * l,
            s_bar: wrap((s_frac + apart) * l, l),
            u: u_frac * finger_perimeter(0),
            u_bar: u_bar_frac * finger_perimeter(1),
            theta_object: 0.0,
        },
        Motion::Prescribed {
            omega: Profile::Constant(omega_object - relative[0]),
            omega_bar: Profile::Constant(omega_object - relative[1]),
            omega_object: Profile::Constant(omega_object),
        },
        Sensing {
            duration,
            interval: duration / f64::from(intervals),
            // One sigma for everything the hand measures: readings, rotations, offsets.
            noise: Noise {
                offset: noise,
                ..Noise::new(noise, noise)
            },
            seed,
        },
    );
    let [f, f_bar] = finger_shapes;
    let hand = match (object_shape, f, f_bar) {
        (Some(object), Some(finger), Some(finger_bar)) => Some(Hand {
            object,
            finger,
            finger_bar,
        }),
        _ => None,
    };
    (
        TrialScene {
            index,
            seed,
            object: kind,
            noise,
            scene,
        },
        hand,
    )
}

/// A star-shaped spline: 7 to 14 points at equal angles, radius `r (1 + a few random
/// harmonics)` with a little jitter, so that no spline is symmetric by accident. The harmonics
/// make it mildly concave in places.
fn random_star(rng: &mut ChaCha8Rng) -> ShapeSpec {
    let n = rng.random_range(7..=14);
    let r = rng.random_range(0.8..2.0);
    let harmonics: Vec<(f64, f64, f64)> = (0..3)
        .map(|_| {
            (
                rng.random_range(2.0..5.0f64).floor(),
                rng.random_range(0.0..0.12),
                rng.random_range(0.0..TAU),
            )
        })
        .collect();
    let theta0: f64 = rng.random_range(0.0..TAU);
    let points = (0..n)
        .map(|i| {
            let th = theta0 + TAU * f64::from(i) / f64::from(n);
            let mut rad = 1.0;
            for &(f, a, p) in &harmonics {
                rad += a * (f * th + p).sin();
            }
            rad *= 1.0 + rng.random_range(-0.06..0.06);
            (r * rad * th.cos(), r * rad * th.sin())
        })
        .collect();
    ShapeSpec::ClosedSpline { points }
}

/// A finger whose mean radius is `FINGER` times `object_radius`: a disk, or
/// (one in five) an ellipse.
fn random_finger(rng: &mut ChaCha8Rng, object_radius: f64) -> ShapeSpec {
    let r = object_radius * rng.random_range(FINGER);
    if rng.random_bool(0.2) {
        // Semi-axes around r (their geometric mean is r).
        let ratio: f64 = rng.random_range(0.6..0.95);
        ShapeSpec::Ellipse {
            a: r / ratio.sqrt(),
            b: r * ratio.sqrt(),
        }
    } else {
        ShapeSpec::Disk { radius: r }
    }
}

/// What a row describes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Record {
    /// The trial's scene: `ok` when the simulator accepted it, else `detail` says why not.
    Scene,
    /// One localization: `label` is the strategy, `noise` 0 for exact data.
    Localization,
    /// One controlled rolling to the grasp: `label` is the law, `ok` whether the grasp holds.
    Grasp,
}

impl Record {
    fn as_str(self) -> &'static str {
        match self {
            Record::Scene => "scene",
            Record::Localization => "localization",
            Record::Grasp => "grasp",
        }
    }

    fn parse(s: &str) -> Option<Record> {
        match s {
            "scene" => Some(Record::Scene),
            "localization" => Some(Record::Localization),
            "grasp" => Some(Record::Grasp),
            _ => None,
        }
    }
}

/// The header line of a rows file.
pub const ROW_HEADER: &str =
    "trial,record,object,perimeter,noise,label,ok,error,e0,e1,var0,var1,time_us,detail";

/// One result of one trial: a line of the rows file.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// The trial's index.
    pub trial: u64,
    /// What the row describes.
    pub record: Record,
    /// The trial's object kind.
    pub object: ObjectKind,
    /// The object's perimeter `L` (NaN when the object could not be built).
    pub perimeter: f64,
    /// The noise level of the data (0 for a localization from exact data).
    pub noise: f64,
    /// The strategy or the law; empty for a scene row.
    pub label: String,
    /// Scene accepted / localization succeeded / grasp holds.
    pub ok: bool,
    /// Localization or grasp error, arc length (NaN when the step failed).
    pub error: f64,
    /// Localization: signed error of `s0` to the nearest equivalent of the truth; grasp: the
    /// localization error of that run.
    pub e0: f64,
    /// Localization: signed error of `s0_bar`.
    pub e1: f64,
    /// Localization: reported variance of `s0` (NaN when none).
    pub var0: f64,
    /// Localization: reported variance of `s0_bar`.
    pub var1: f64,
    /// Wall-clock time of the step, microseconds (the only column that differs between runs).
    pub time_us: f64,
    /// Why a step failed or a scene was rejected (a short name without commas); else empty.
    pub detail: String,
}

impl Row {
    fn new(trial: &TrialScene, record: Record, perimeter: f64) -> Row {
        Row {
            trial: trial.index,
            record,
            object: trial.object,
            perimeter,
            noise: 0.0,
            label: String::new(),
            ok: false,
            error: f64::NAN,
            e0: f64::NAN,
            e1: f64::NAN,
            var0: f64::NAN,
            var1: f64::NAN,
            time_us: 0.0,
            detail: String::new(),
        }
    }

    /// The row as one CSV line (without the newline). Numbers are written in the shortest
    /// form that reads back to the same value, so tables from re-read rows are exact.
    pub fn to_csv(&self) -> String {
        format!(
            "{},{},{},{:e},{:e},{},{},{:e},{:e},{:e},{:e},{:e},{:.2},{}",
            self.trial,
            self.record.as_str(),
            self.object.as_str(),
            self.perimeter,
            self.noise,
            self.label,
            u8::from(self.ok),
            self.error,
            self.e0,
            self.e1,
            self.var0,
            self.var1,
            self.time_us,
            self.detail
        )
    }

    /// The CSV line without its timing column: what must agree between two runs of a study.
    pub fn to_csv_untimed(&self) -> String {
        let mut r = self.clone();
        r.time_us = 0.0;
        r.to_csv()
    }

    /// Parses a line written by [`to_csv`](Self::to_csv); the error says which field.
    pub fn parse_csv(line: &str) -> Result<Row, String> {
        let f: Vec<&str> = line.trim_end_matches(['\r', '\n']).split(',').collect();
        if f.len() != 14 {
            return Err(format!("expected 14 fields, found {}", f.len()));
        }
        let num = |i: usize, name: &str| {
            f[i].parse::<f64>()
                .map_err(|_| format!("field {name} = {:?} is not a number", f[i]))
        };
        Ok(Row {
            trial: f[0]
                .parse()
                .map_err(|_| format!("field trial = {:?} is not a whole number", f[0]))?,
            record: Record::parse(f[1]).ok_or_else(|| format!("unknown record {:?}", f[1]))?,
            object: ObjectKind::parse(f[2]).ok_or_else(|| format!("unknown object {:?}", f[2]))?,
            perimeter: num(3, "perimeter")?,
            noise: num(4, "noise")?,
            label: f[5].to_string(),
            ok: match f[6] {
                "1" => true,
                "0" => false,
                other => return Err(format!("field ok = {other:?} is not 0 or 1")),
            },
            error: num(7, "error")?,
            e0: num(8, "e0")?,
            e1: num(9, "e1")?,
            var0: num(10, "var0")?,
            var1: num(11, "var1")?,
            time_us: num(12, "time_us")?,
            detail: f[13].to_string(),
        })
    }
}

/// A short name for an error: its variant, which is all a table needs and has no commas.
fn variant_name(e: &dyn std::fmt::Debug) -> String {
    let s = format!("{e:?}");
    s.split(|c: char| !c.is_ascii_alphanumeric())
        .next()
        .unwrap_or("Error")
        .to_string()
}

fn kinematics_reason(e: &KinematicsError) -> String {
    variant_name(e)
}

fn procedure_reason(e: &ProcedureError) -> String {
    match e {
        ProcedureError::Sim(SimError::Motion { error, .. }) => {
            format!("sensing-{}", variant_name(error))
        }
        ProcedureError::Motion { error, .. } => format!("rolling-{}", variant_name(error)),
        ProcedureError::RateEstimate { error, .. }
        | ProcedureError::Planning { error, .. }
        | ProcedureError::Law { error, .. }
        | ProcedureError::Check { error, .. } => format!("control-{}", variant_name(error)),
        ProcedureError::Localization { error, .. } => {
            format!("localization-{}", variant_name(error))
        }
        other => variant_name(other),
    }
}

/// Runs trials, keeping the localizers' buffers between them (one runner per thread).
#[derive(Debug)]
pub struct TrialRunner {
    config: StudyConfig,
    /// One localizer per noise level (index 0: exact data, then `config.noise_levels`).
    localizers: Vec<Localizer>,
}

impl TrialRunner {
    /// A runner for `config` (validated).
    pub fn new(config: &StudyConfig) -> Result<TrialRunner, StudyError> {
        config.validate()?;
        let localizers = std::iter::once(0.0)
            .chain(config.noise_levels.iter().copied())
            .map(|sigma| {
                Localizer::new(localize_options(sigma)).map_err(|e| StudyError::InvalidConfig {
                    field: "noise_levels".into(),
                    reason: e.to_string(),
                })
            })
            .collect::<Result<_, _>>()?;
        Ok(TrialRunner {
            config: config.clone(),
            localizers,
        })
    }

    /// The study's configuration.
    pub fn config(&self) -> &StudyConfig {
        &self.config
    }

    /// Runs trial `index`: draws its scene, simulates the sensing, localizes from exact and
    /// noisy data with every strategy, and (for the first `grasp_trials`) runs the whole
    /// procedure with both laws. A scene the simulator refuses gives one rejected scene row.
    pub fn run(&mut self, index: u64) -> Vec<Row> {
        let (trial, hand) = draw_trial(&self.config, index);
        let mut rows = Vec::new();
        let mut scene_row = Row::new(&trial, Record::Scene, f64::NAN);
        scene_row.noise = trial.noise;
        let sim = match simulate_states(&trial.scene, hand) {
            Ok(sim) => sim,
            Err(reason) => {
                scene_row.detail = reason;
                rows.push(scene_row);
                return rows;
            }
        };
        let hand = sim.rolling.hand();
        let l = hand.object.perimeter();
        scene_row.perimeter = l;
        let perimeters = (hand.finger.perimeter(), hand.finger_bar.perimeter());
        let (mut clean, warnings) =
            sense(&sim.states, perimeters, &Noise::new(0.0, 0.0), trial.seed);
        if !warnings.is_empty() {
            // Readings that jump by half a finger between samples cannot be unwrapped: no
            // hand could localize from them, so the scene is not a fair trial.
            scene_row.detail = "Unwrappable".into();
            rows.push(scene_row);
            return rows;
        }
        scene_row.ok = true;
        rows.push(scene_row);
        let (mut noisy, _) = sense(
            &sim.states,
            perimeters,
            &trial.scene.sensing.noise,
            trial.seed,
        );
        let symmetry = symmetry_order(&hand.object);
        let truths = equivalents(
            trial.scene.initial.s,
            trial.scene.initial.s_bar,
            symmetry,
            l,
        );
        let level = self
            .config
            .noise_levels
            .iter()
            .position(|&s| s == trial.noise)
            .map_or(0, |p| p + 1);
        let strategies = self.config.strategies();
        for (data, sigma, slot) in [(&mut clean, 0.0, 0), (&mut noisy, trial.noise, level)] {
            if self.config.fused {
                // The scene's offset noise for the noisy data, none for the exact.
                add_offsets(data, &sim.rolling, &sim.states, sigma, trial.seed);
            }
            let samples = data.estimation_samples();
            for &name in &strategies {
                let mut row = Row::new(&trial, Record::Localization, l);
                row.noise = sigma;
                row.label = name.to_string();
                let strategy = match name {
                    SINGLE => Strategy::SingleStart {
                        guess: None,
                        seed: trial.seed,
                    },
                    MULTI => Strategy::MultiStart {
                        starts: self.config.multistart,
                        seed: trial.seed,
                    },
                    FUSED => Strategy::Fused,
                    _ => Strategy::Global,
                };
                let clock = Instant::now();
                let result = self.localizers[slot].localize(
                    &hand.object,
                    &hand.finger,
                    &hand.finger_bar,
                    &samples,
                    &strategy,
                );
                row.time_us = clock.elapsed().as_secs_f64() * 1e6;
                fill_localization(&mut row, result, &truths, symmetry, l);
                rows.push(row);
            }
        }
        if index < self.config.grasp_trials {
            rows.extend(grasp_rows(&trial, &sim.experiment, l));
        }
        rows
    }
}

fn localize_options(sigma: f64) -> LocalizeOptions {
    LocalizeOptions {
        noise: NoiseModel {
            u: sigma,
            theta: sigma,
        },
        offset_noise: sigma,
        ..LocalizeOptions::default()
    }
}

struct Simulated {
    experiment: Experiment,
    rolling: Rolling,
    states: Vec<State>,
}

/// The scene built and its sensing phase's true states, or why the simulator refuses the
/// scene. `hand` is `None` when one of the scene's shapes could not be built when it was drawn.
fn simulate_states(scene: &Scene, hand: Option<Hand>) -> Result<Simulated, String> {
    hand.ok_or_else(|| "InvalidShape".to_string())?;
    let reason = |e: SimError| match e {
        SimError::Motion { error, .. } => kinematics_reason(&error),
        other => variant_name(&other),
    };
    let experiment = scene.clone().build("study trial").map_err(reason)?;
    let rolled = roll(&experiment).map_err(reason)?;
    Ok(Simulated {
        experiment,
        rolling: rolled.rolling,
        states: rolled.states,
    })
}

/// Signed `a - b` the short way round, in `(-L/2, L/2]`.
fn signed_difference(a: f64, b: f64, l: f64) -> f64 {
    let d = wrap(a - b, l);
    if d > 0.5 * l { d - l } else { d }
}

fn fill_localization(
    row: &mut Row,
    result: Result<rollgrasp_estimation::Localization, LocalizationError>,
    truths: &[(f64, f64)],
    symmetry: usize,
    l: f64,
) {
    let found = match result {
        Ok(found) => found,
        Err(e) => {
            row.detail = variant_name(&e);
            return;
        }
    };
    let (e0, e1) = nearest_truth(found.s0, found.s0_bar, truths, l);
    row.e0 = e0;
    row.e1 = e1;
    row.error = e0.abs().max(e1.abs());
    if let Some(c) = found.covariance {
        row.var0 = c[0][0];
        row.var1 = c[1][1];
    }
    let sigma = if row.noise > 0.0 {
        row.var0.max(row.var1).sqrt()
    } else {
        0.0
    };
    let sigma = if sigma.is_finite() { sigma } else { 0.0 };
    let tolerance = SUCCESS_FLOOR * l + SIGMA_FACTOR * sigma;
    row.ok = row.error <= tolerance;
    // Beyond the object's own symmetry (k-fold: k^2 answers of equation 12, each contact moved
    // by its own multiple of L/k) the estimator may say that other answers fit as well. When
    // the truth is among them the data could not tell, which is not the same failure as
    // missing the truth: such rows are marked, still counted as failures.
    if !row.ok && found.equivalent > symmetry * symmetry {
        let among = found.equivalents().iter().any(|p| {
            let (a, b) = nearest_truth(p.s0, p.s0_bar, truths, l);
            a.abs().max(b.abs()) <= tolerance
        });
        if among {
            row.detail = AMBIGUOUS.into();
        }
    }
}

/// `detail` of a failed localization whose reported equally good answers include the truth.
const AMBIGUOUS: &str = "ambiguous";

/// The signed errors `(s0, s0_bar)` of an answer to the nearest of `truths` (short way round).
fn nearest_truth(s0: f64, s0_bar: f64, truths: &[(f64, f64)], l: f64) -> (f64, f64) {
    truths
        .iter()
        .map(|t| {
            (
                signed_difference(s0, t.0, l),
                signed_difference(s0_bar, t.1, l),
            )
        })
        .fold((f64::INFINITY, f64::INFINITY), |best, e| {
            if e.0.abs().max(e.1.abs()) < best.0.abs().max(best.1.abs()) {
                e
            } else {
                best
            }
        })
}

/// The whole procedure on the trial's noisy scene with the feedback law, the open-loop law
/// compared from the same start: one row per law.
fn grasp_rows(trial: &TrialScene, experiment: &Experiment, l: f64) -> Vec<Row> {
    let options = ProcedureOptions {
        // The library's default: fused, since the study's scenes measure the offsets.
        strategy: None,
        controller: Some(ControlKind::Feedback),
        compare_control: true,
        ..ProcedureOptions::default()
    };
    let laws = [ControlKind::Feedback, ControlKind::OpenLoop];
    let base = |kind: ControlKind| {
        let mut row = Row::new(trial, Record::Grasp, l);
        row.noise = trial.noise;
        row.label = kind_name(kind).to_string();
        row
    };
    match run_procedure(experiment, &options, &mut |_| {}) {
        Err(e) => {
            let reason = procedure_reason(&e);
            laws.iter()
                .map(|&k| {
                    let mut row = base(k);
                    row.detail = reason.clone();
                    row
                })
                .collect()
        }
        Ok(out) => {
            let check = trial.scene.grasp.check_options();
            let object = &out.rolling.hand().object;
            let mut rows = Vec::new();
            let runs = std::iter::once((&out.control, out.timings.control))
                .chain(out.comparison.as_ref().map(|c| (c, out.timings.comparison)));
            for (run, time) in runs {
                let mut row = base(run.kind);
                row.error = run.error;
                row.e0 = out.localization_error;
                row.time_us = time * 1e6;
                match check_grasp(object, run.final_state.s, run.final_state.s_bar, &check) {
                    Ok(c) => row.ok = c.holds,
                    Err(e) => row.detail = format!("check-{}", variant_name(&e)),
                }
                rows.push(row);
            }
            rows
        }
    }
}

/// A histogram of positive values in logarithmic bins of 0.5 % relative width, with the exact
/// count, minimum and maximum: percentiles to 0.5 % in memory that does not grow with the
/// number of values (at most a few thousand bins are ever occupied between `1e-18` and `1e6`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LogHistogram {
    bins: BTreeMap<i32, u64>,
    /// Values at or below [`LogHistogram::FLOOR`] (zero included).
    low: u64,
    count: u64,
    min: f64,
    max: f64,
}

impl LogHistogram {
    /// Values at or below this share one bin (reported as the exact minimum).
    pub const FLOOR: f64 = 1e-18;
    const RATIO: f64 = 1.005;

    /// Adds a value; NaN is ignored (the caller counts failures separately), negative values
    /// count as zero.
    pub fn add(&mut self, v: f64) {
        if v.is_nan() {
            return;
        }
        let v = v.max(0.0);
        if self.count == 0 {
            self.min = v;
            self.max = v;
        } else {
            self.min = self.min.min(v);
            self.max = self.max.max(v);
        }
        self.count += 1;
        if v <= Self::FLOOR {
            self.low += 1;
        } else {
            let b = ((v / Self::FLOOR).ln() / Self::RATIO.ln()).floor();
            // Finite values stay far inside i32 (ln(1e308 / 1e-18) / ln(1.005) < 1.6e5).
            let b = if b.is_finite() { b as i32 } else { i32::MAX };
            *self.bins.entry(b).or_insert(0) += 1;
        }
    }

    /// Adds every value of `other` (exactly: the bins are the same).
    pub fn merge(&mut self, other: &LogHistogram) {
        if other.count == 0 {
            return;
        }
        if self.count == 0 {
            self.min = other.min;
            self.max = other.max;
        } else {
            self.min = self.min.min(other.min);
            self.max = self.max.max(other.max);
        }
        self.count += other.count;
        self.low += other.low;
        for (&b, &c) in &other.bins {
            *self.bins.entry(b).or_insert(0) += c;
        }
    }

    /// Number of values added.
    pub fn count(&self) -> u64 {
        self.count
    }

    /// The largest value (NaN when empty).
    pub fn max(&self) -> f64 {
        if self.count == 0 { f64::NAN } else { self.max }
    }

    /// The `q`-quantile by the nearest-rank rule (the smallest value with at least `q n`
    /// values at or below it), to the bin's 0.5 %; NaN when empty.
    pub fn quantile(&self, q: f64) -> f64 {
        if self.count == 0 {
            return f64::NAN;
        }
        let rank = ((q.clamp(0.0, 1.0) * self.count as f64).ceil() as u64).max(1);
        if rank >= self.count {
            return self.max;
        }
        let mut seen = self.low;
        if seen >= rank {
            return self.min;
        }
        for (&b, &c) in &self.bins {
            seen += c;
            if seen >= rank {
                // The bin's geometric middle, inside the exact range of the data.
                let mid = Self::FLOOR * Self::RATIO.powf(f64::from(b) + 0.5);
                return mid.clamp(self.min, self.max);
            }
        }
        self.max
    }

    /// Fraction of values at or below `v` (bin resolution), for cumulative plots.
    pub fn fraction_below(&self, v: f64) -> f64 {
        if self.count == 0 {
            return f64::NAN;
        }
        let mut seen = self.low;
        if v > Self::FLOOR {
            let top = ((v / Self::FLOOR).ln() / Self::RATIO.ln()).floor();
            for (&b, &c) in &self.bins {
                if f64::from(b) > top {
                    break;
                }
                seen += c;
            }
        }
        seen as f64 / self.count as f64
    }
}

/// One strategy on one kind of data (exact or noisy).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LocalizationGroup {
    /// Localizations attempted.
    pub trials: u64,
    /// Localizations that succeeded.
    pub successes: u64,
    /// Localizations that returned an error (counted as failures).
    pub errors: u64,
    /// Failures whose reported equally good answers include the truth: the data could not
    /// tell them apart, and the estimator said so.
    pub ambiguous: u64,
    /// Error as a fraction of the perimeter (localizations that ran).
    pub error: LogHistogram,
    /// Time per localization, microseconds.
    pub time_us: LogHistogram,
}

/// One strategy at one noise level, against the Cramer-Rao bound.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CrbGroup {
    /// Localizations attempted.
    pub trials: u64,
    /// Successful localizations with a reported covariance (the ones compared).
    pub compared: u64,
    /// Sum over compared of `(e0^2 + e1^2) / 2`.
    pub sum_sq: f64,
    /// Sum over compared of `(var0 + var1) / 2`.
    pub sum_var: f64,
    /// Sum over compared of `(e0^2 / var0 + e1^2 / var1) / 2`.
    pub sum_normalized: f64,
}

impl CrbGroup {
    /// Root mean square error of the compared localizations, arc length.
    pub fn rmse(&self) -> f64 {
        (self.sum_sq / self.compared as f64).sqrt()
    }
    /// Root mean of the reported variances (the bound), arc length.
    pub fn bound(&self) -> f64 {
        (self.sum_var / self.compared as f64).sqrt()
    }
    /// Root mean square of the errors in units of their own reported sigma (1 for an
    /// efficient estimator whose covariance is right).
    pub fn normalized(&self) -> f64 {
        (self.sum_normalized / self.compared as f64).sqrt()
    }
}

/// One control law at one noise level.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct GraspGroup {
    /// Procedures attempted.
    pub trials: u64,
    /// Procedures that completed (a grasp error exists).
    pub completed: u64,
    /// Completed with a grasp that holds.
    pub holds: u64,
    /// Grasp error as a fraction of the perimeter.
    pub error: LogHistogram,
    /// Failures by reason.
    pub failures: BTreeMap<String, u64>,
}

/// The tables of a study, accumulated row by row in memory independent of the number of
/// trials.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Summary {
    /// Trials seen.
    pub trials: u64,
    /// Trials per object kind: (seen, accepted).
    pub objects: BTreeMap<&'static str, (u64, u64)>,
    /// Rejected scenes by reason.
    pub rejected: BTreeMap<String, u64>,
    /// Localization by (strategy, exact or noisy); strategies in the order first seen.
    pub localization: Vec<((String, bool), LocalizationGroup)>,
    /// Noisy localization against the bound, by (strategy, noise level).
    pub crb: Vec<((String, f64), CrbGroup)>,
    /// Grasp by (law, noise level).
    pub grasp: Vec<((String, f64), GraspGroup)>,
}

fn entry<'a, K: PartialEq + Clone, V: Default>(v: &'a mut Vec<(K, V)>, key: &K) -> &'a mut V {
    let i = match v.iter().position(|(k, _)| k == key) {
        Some(i) => i,
        None => {
            v.push((key.clone(), V::default()));
            v.len() - 1
        }
    };
    &mut v[i].1
}

impl Summary {
    /// Adds one row.
    pub fn add(&mut self, row: &Row) {
        match row.record {
            Record::Scene => {
                self.trials += 1;
                let o = self.objects.entry(row.object.as_str()).or_insert((0, 0));
                o.0 += 1;
                if row.ok {
                    o.1 += 1;
                } else {
                    *self.rejected.entry(row.detail.clone()).or_insert(0) += 1;
                }
            }
            Record::Localization => {
                let noisy = row.noise > 0.0;
                let g = entry(&mut self.localization, &(row.label.clone(), noisy));
                g.trials += 1;
                g.successes += u64::from(row.ok);
                g.ambiguous += u64::from(row.detail == AMBIGUOUS);
                if row.error.is_nan() {
                    g.errors += 1;
                } else {
                    g.error.add(row.error / row.perimeter);
                }
                g.time_us.add(row.time_us);
                if noisy {
                    let c = entry(&mut self.crb, &(row.label.clone(), row.noise));
                    c.trials += 1;
                    if row.ok && row.var0 > 0.0 && row.var1 > 0.0 {
                        c.compared += 1;
                        c.sum_sq += 0.5 * (row.e0 * row.e0 + row.e1 * row.e1);
                        c.sum_var += 0.5 * (row.var0 + row.var1);
                        c.sum_normalized +=
                            0.5 * (row.e0 * row.e0 / row.var0 + row.e1 * row.e1 / row.var1);
                    }
                }
            }
            Record::Grasp => {
                let g = entry(&mut self.grasp, &(row.label.clone(), row.noise));
                g.trials += 1;
                if row.error.is_nan() {
                    *g.failures.entry(row.detail.clone()).or_insert(0) += 1;
                } else {
                    g.completed += 1;
                    g.holds += u64::from(row.ok);
                    g.error.add(row.error / row.perimeter);
                }
            }
        }
    }

    /// Accepted trials.
    pub fn accepted(&self) -> u64 {
        self.objects.values().map(|o| o.1).sum()
    }

    fn sorted_crb(&self) -> Vec<&((String, f64), CrbGroup)> {
        let mut v: Vec<_> = self.crb.iter().collect();
        v.sort_by(|a, b| {
            order(&self.localization, &a.0.0)
                .cmp(&order(&self.localization, &b.0.0))
                .then(a.0.1.total_cmp(&b.0.1))
        });
        v
    }

    fn sorted_grasp(&self) -> Vec<&((String, f64), GraspGroup)> {
        let mut v: Vec<_> = self.grasp.iter().collect();
        v.sort_by(|a, b| a.0.0.cmp(&b.0.0).then(a.0.1.total_cmp(&b.0.1)));
        v
    }

    fn sorted_localization(&self) -> Vec<&((String, bool), LocalizationGroup)> {
        let mut v: Vec<_> = self.localization.iter().collect();
        v.sort_by_key(|e| e.0.1);
        v
    }

    /// Every table as CSV, `(file stem, text)`: `scenes`, `localization`, `crb`, `grasp` (which
    /// depend only on the rows' results) and `timing` (which also depends on the machine).
    pub fn csv_tables(&self) -> Vec<(&'static str, String)> {
        let mut scenes = self.scenes_table().csv();
        scenes.push('\n');
        scenes.push_str(&self.rejected_table().csv());
        vec![
            ("scenes", scenes),
            ("localization", self.localization_table(Format::Csv).csv()),
            ("timing", self.timing_table(Format::Csv).csv()),
            ("crb", self.crb_table(Format::Csv).csv()),
            ("grasp", self.grasp_table(Format::Csv).csv()),
        ]
    }

    /// Every table as Markdown, under level-3 headings, with a line explaining each.
    pub fn markdown(&self) -> String {
        let md = Format::Markdown;
        let accepted = self.accepted();
        let mut out = format!(
            "### Scenes\n\n{} trials, {} accepted by the simulator, {} rejected (and counted, not \
             redrawn).\n\n{}",
            self.trials,
            accepted,
            self.trials - accepted,
            self.scenes_table().markdown()
        );
        if !self.rejected.is_empty() {
            let _ = write!(out, "\n{}", self.rejected_table().markdown());
        }
        let _ = write!(
            out,
            "\n### Localization\n\nSuccess: error at most {SUCCESS_FLOOR:e} L plus {SIGMA_FACTOR} \
             times the reported 1-sigma. Errors as fractions of the perimeter L, to the nearest of \
             the truth's equally good answers; failed calls (`errors`) count as failures. `truth among \
             equals` counts the failures where the truth is among the answers the estimator \
             reported as fitting equally well (beyond the object's symmetry): the data could not \
             tell, and the estimator said so.\n\n{}",
            self.localization_table(md).markdown()
        );
        let _ = write!(
            out,
            "\n### Time per localization (microseconds of wall-clock time, one core)\n\n{}",
            self.timing_table(md).markdown()
        );
        let _ = write!(
            out,
            "\n### RMSE against the Cramer-Rao bound\n\nSuccessful noisy localizations with a \
             reported covariance; RMSE and bound per coordinate in arc length; normalized: RMS of \
             each error over its own reported sigma (1 when the estimator is efficient and its \
             covariance right).\n\n{}",
            self.crb_table(md).markdown()
        );
        if !self.grasp.is_empty() {
            let _ = write!(
                out,
                "\n### Grasp error per control law\n\nThe whole procedure on the noisy scene \
                 (the library's default localization, fused with the measured offsets); error: the larger distance from a true final contact to \
                 its target, as a fraction of L.\n\n{}",
                self.grasp_table(md).markdown()
            );
        }
        out
    }

    fn scenes_table(&self) -> Table {
        Table::new(
            "object,trials,accepted,rejected",
            self.objects
                .iter()
                .map(|(k, (n, a))| {
                    vec![
                        k.to_string(),
                        n.to_string(),
                        a.to_string(),
                        (n - a).to_string(),
                    ]
                })
                .collect(),
        )
    }

    fn rejected_table(&self) -> Table {
        Table::new(
            "rejected because,trials",
            self.rejected
                .iter()
                .map(|(r, n)| vec![r.clone(), n.to_string()])
                .collect(),
        )
    }

    fn localization_table(&self, f: Format) -> Table {
        let rows = self
            .sorted_localization()
            .into_iter()
            .map(|((name, noisy), g)| {
                let rate = g.successes as f64 / g.trials as f64;
                vec![
                    name.clone(),
                    data_name(*noisy).into(),
                    g.trials.to_string(),
                    g.successes.to_string(),
                    match f {
                        Format::Csv => sig(rate),
                        Format::Markdown => format!("{:.1} %", 100.0 * rate),
                    },
                    g.errors.to_string(),
                    g.ambiguous.to_string(),
                    sig(g.error.quantile(0.5)),
                    sig(g.error.quantile(0.9)),
                    sig(g.error.quantile(0.99)),
                    sig(g.error.max()),
                ]
            })
            .collect();
        let head = match f {
            Format::Csv => {
                "strategy,data,trials,successes,success_rate,errors,ambiguous,error_p50,error_p90,error_p99,error_max"
            }
            Format::Markdown => {
                "strategy,data,trials,successes,success rate,errors,truth among equals,error p50,p90,p99,max"
            }
        };
        Table::new(head, rows)
    }

    fn timing_table(&self, f: Format) -> Table {
        let rows = self
            .sorted_localization()
            .into_iter()
            .map(|((name, noisy), g)| {
                let mut row = vec![name.clone(), data_name(*noisy).into(), g.trials.to_string()];
                row.extend([0.5, 0.9, 0.99].map(|q| f.number(g.time_us.quantile(q))));
                row.push(f.number(g.time_us.max()));
                row
            })
            .collect();
        let head = match f {
            Format::Csv => "strategy,data,trials,time_p50_us,time_p90_us,time_p99_us,time_max_us",
            Format::Markdown => "strategy,data,trials,p50,p90,p99,max",
        };
        Table::new(head, rows)
    }

    fn crb_table(&self, f: Format) -> Table {
        let rows = self
            .sorted_crb()
            .into_iter()
            .map(|((name, noise), c)| {
                vec![
                    name.clone(),
                    noise.to_string(),
                    c.trials.to_string(),
                    c.compared.to_string(),
                    sig(c.rmse()),
                    sig(c.bound()),
                    f.number(c.rmse() / c.bound()),
                    f.number(c.normalized()),
                ]
            })
            .collect();
        let head = match f {
            Format::Csv => "strategy,noise,trials,compared,rmse,crb,ratio,normalized_rms",
            Format::Markdown => {
                "strategy,noise sigma,trials,compared,RMSE,CRB,RMSE / CRB,normalized RMS"
            }
        };
        Table::new(head, rows)
    }

    fn grasp_table(&self, f: Format) -> Table {
        let rows = self
            .sorted_grasp()
            .into_iter()
            .map(|((law, noise), g)| {
                let failures = failures(&g.failures);
                vec![
                    law.clone(),
                    noise.to_string(),
                    g.trials.to_string(),
                    g.completed.to_string(),
                    g.holds.to_string(),
                    sig(g.error.quantile(0.5)),
                    sig(g.error.quantile(0.9)),
                    sig(g.error.quantile(0.99)),
                    sig(g.error.max()),
                    match f {
                        Format::Csv => failures,
                        Format::Markdown => failures.replace(';', ", "),
                    },
                ]
            })
            .collect();
        let head = match f {
            Format::Csv => {
                "law,noise,trials,completed,holds,error_p50,error_p90,error_p99,error_max,failures"
            }
            Format::Markdown => {
                "law,noise sigma,trials,completed,grasp holds,error p50,p90,p99,max,failures"
            }
        };
        Table::new(head, rows)
    }
}

/// How a table's cells are written: CSV for programs (two significant digits throughout),
/// Markdown for people (three significant digits, plain for moderate values).
#[derive(Debug, Clone, Copy)]
enum Format {
    Csv,
    Markdown,
}

impl Format {
    fn number(self, v: f64) -> String {
        match self {
            Format::Csv => sig(v),
            Format::Markdown => sig3(v),
        }
    }
}

/// A table's header and cells, written as CSV or Markdown from the same cells.
struct Table {
    head: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Table {
    /// `head`: the column names, separated by commas.
    fn new(head: &str, rows: Vec<Vec<String>>) -> Table {
        Table {
            head: head.split(',').map(str::to_string).collect(),
            rows,
        }
    }

    fn csv(&self) -> String {
        let mut out = self.head.join(",");
        out.push('\n');
        for r in &self.rows {
            out.push_str(&r.join(","));
            out.push('\n');
        }
        out
    }

    /// Text columns (the first ones, whose cells are not numbers) left-aligned, numbers right.
    fn markdown(&self) -> String {
        let numeric = |c: usize| {
            !self.rows.is_empty()
                && self.rows.iter().all(|r| {
                    r.get(c).is_some_and(|v| {
                        v == "-" || v.trim_end_matches(" %").parse::<f64>().is_ok()
                    })
                })
        };
        let align: Vec<&str> = (0..self.head.len())
            .map(|c| if numeric(c) { "---:" } else { "---" })
            .collect();
        let line = |cells: &[String]| format!("| {} |\n", cells.join(" | "));
        let mut out = line(&self.head);
        out.push_str(&format!("|{}|\n", align.join("|")));
        for r in &self.rows {
            out.push_str(&line(r));
        }
        out
    }
}

fn order(loc: &[((String, bool), LocalizationGroup)], name: &str) -> usize {
    loc.iter().position(|e| e.0.0 == name).unwrap_or(usize::MAX)
}

fn data_name(noisy: bool) -> &'static str {
    if noisy { "noisy" } else { "exact" }
}

fn failures(f: &BTreeMap<String, u64>) -> String {
    f.iter()
        .map(|(k, v)| format!("{k} {v}"))
        .collect::<Vec<_>>()
        .join(";")
}

/// Two significant digits in scientific notation (`-` for NaN).
fn sig(v: f64) -> String {
    if v.is_nan() {
        "-".into()
    } else if v == 0.0 {
        "0".into()
    } else {
        format!("{v:.1e}")
    }
}

/// Three significant digits, plain for moderate values.
fn sig3(v: f64) -> String {
    if v.is_nan() {
        "-".into()
    } else if (0.01..1e5).contains(&v.abs()) {
        let digits = (2 - v.abs().log10().floor() as i32).max(0) as usize;
        format!("{v:.digits$}")
    } else {
        format!("{v:.2e}")
    }
}

/// Reads a rows file line by line.
#[derive(Debug)]
pub struct RowReader<R> {
    lines: std::io::Lines<R>,
    origin: String,
    line: usize,
}

impl<R: BufRead> RowReader<R> {
    /// A reader of `input` (whose first line must be [`ROW_HEADER`]); `origin` names it in
    /// messages.
    pub fn new(input: R, origin: &str) -> Result<RowReader<R>, StudyError> {
        let mut lines = input.lines();
        let io = |source| StudyError::Io {
            path: origin.to_string(),
            source,
        };
        match lines.next() {
            Some(Ok(h)) if h.trim_end() == ROW_HEADER => {}
            Some(Ok(h)) => {
                return Err(StudyError::BadRow {
                    origin: origin.into(),
                    line: 1,
                    reason: format!("expected the header {ROW_HEADER:?}, found {h:?}"),
                });
            }
            Some(Err(e)) => return Err(io(e)),
            None => {
                return Err(StudyError::BadRow {
                    origin: origin.into(),
                    line: 1,
                    reason: "empty file (no header)".into(),
                });
            }
        }
        Ok(RowReader {
            lines,
            origin: origin.to_string(),
            line: 1,
        })
    }
}

impl<R: BufRead> Iterator for RowReader<R> {
    type Item = Result<Row, StudyError>;

    fn next(&mut self) -> Option<Self::Item> {
        let line = self.lines.next()?;
        self.line += 1;
        Some(match line {
            Err(source) => Err(StudyError::Io {
                path: self.origin.clone(),
                source,
            }),
            Ok(text) => Row::parse_csv(&text).map_err(|reason| StudyError::BadRow {
                origin: self.origin.clone(),
                line: self.line,
                reason,
            }),
        })
    }
}

/// Merges rows files, each in trial order (as one shard writes them), into one stream in trial
/// order, calling `sink` on every row: the same rows in the same order as one unsharded run.
/// A trial present in two inputs, or an input out of order, is an error.
pub fn merge_rows<R: BufRead>(
    mut inputs: Vec<RowReader<R>>,
    sink: &mut dyn FnMut(&Row) -> Result<(), StudyError>,
) -> Result<(), StudyError> {
    let mut heads: Vec<Option<Row>> = Vec::with_capacity(inputs.len());
    for r in &mut inputs {
        heads.push(r.next().transpose()?);
    }
    let mut last: Option<(u64, usize)> = None;
    loop {
        let Some(k) = heads
            .iter()
            .enumerate()
            .filter_map(|(k, h)| h.as_ref().map(|h| (h.trial, k)))
            .min()
            .map(|(_, k)| k)
        else {
            return Ok(());
        };
        // Take every row of this trial from input k (a trial's rows are contiguous).
        let trial = heads[k].as_ref().map_or(0, |h| h.trial);
        if let Some((t, from)) = last {
            if trial < t || (trial == t && from != k) {
                return Err(StudyError::BadRow {
                    origin: inputs[k].origin.clone(),
                    line: inputs[k].line,
                    reason: format!(
                        "trial {trial} is out of order or also in {}",
                        inputs[from].origin
                    ),
                });
            }
        }
        while let Some(row) = heads[k].take() {
            if row.trial != trial {
                heads[k] = Some(row);
                break;
            }
            sink(&row)?;
            heads[k] = inputs[k].next().transpose()?;
        }
        last = Some((trial, k));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_parse_and_partition() {
        let s = Shard::parse("1/3").expect("valid");
        assert_eq!(s, Shard { index: 1, count: 3 });
        assert_eq!(s.trials(8).collect::<Vec<_>>(), vec![1, 4, 7]);
        assert!(s.trials(8).all(|i| s.contains(i)));
        for bad in ["3/3", "1", "a/2", "0/0", "-1/2", "1/2/3"] {
            let e = Shard::parse(bad).expect_err(bad);
            assert!(e.to_string().contains("--shard"), "{e}");
        }
        // Together the shards hold every trial exactly once.
        let mut all: Vec<u64> = (0..3)
            .flat_map(|i| Shard { index: i, count: 3 }.trials(10))
            .collect();
        all.sort_unstable();
        assert_eq!(all, (0..10).collect::<Vec<_>>());
    }

    #[test]
    fn trial_seeds_differ_and_scenes_are_reproducible() {
        let c = StudyConfig::default();
        assert_ne!(trial_seed(1, 0), trial_seed(1, 1));
        assert_ne!(trial_seed(1, 0), trial_seed(2, 0));
        assert_eq!(trial_scene(&c, 5), trial_scene(&c, 5));
        assert_ne!(trial_scene(&c, 5).scene, trial_scene(&c, 6).scene);
    }

    #[test]
    fn histogram_quantiles_match_sorted_values_to_half_a_percent() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut h = LogHistogram::default();
        let mut v: Vec<f64> = (0..5000)
            .map(|_| 10f64.powf(rng.random_range(-15.0..2.0)))
            .collect();
        v.push(0.0);
        for &x in &v {
            h.add(x);
        }
        h.add(f64::NAN);
        assert_eq!(h.count(), v.len() as u64);
        v.sort_by(f64::total_cmp);
        for q in [0.0, 0.1, 0.5, 0.9, 0.99, 1.0] {
            let rank = ((q * v.len() as f64).ceil() as usize).max(1);
            let exact = v[rank - 1];
            let got = h.quantile(q);
            assert!(
                (got - exact).abs() <= 0.006 * exact,
                "q {q}: {got} vs {exact}"
            );
        }
        assert_eq!(h.quantile(1.0), v[v.len() - 1]);
        assert_eq!(h.quantile(0.0), 0.0);
        assert!((h.fraction_below(v[2500]) - 2501.0 / v.len() as f64).abs() < 0.01);
        assert!(LogHistogram::default().quantile(0.5).is_nan());
    }

    fn row(trial: u64, record: Record, label: &str, noise: f64, ok: bool, error: f64) -> Row {
        Row {
            trial,
            record,
            object: ObjectKind::Spline,
            perimeter: 10.0,
            noise,
            label: label.into(),
            ok,
            error,
            e0: error,
            e1: -0.5 * error,
            var0: 0.01,
            var1: 0.04,
            time_us: 12.5,
            detail: if ok {
                String::new()
            } else {
                "ContactLost".into()
            },
        }
    }

    #[test]
    fn rows_round_trip_through_csv() {
        let r = row(
            7,
            Record::Localization,
            GLOBAL,
            0.003,
            true,
            1.234_567_890_123e-13,
        );
        assert_eq!(Row::parse_csv(&r.to_csv()), Ok(r.clone()));
        let mut f = r;
        f.error = f64::NAN;
        let back = Row::parse_csv(&f.to_csv()).expect("parses");
        assert!(back.error.is_nan());
        assert!(
            Row::parse_csv("1,scene,spline,1,0")
                .expect_err("short")
                .contains("14 fields")
        );
        assert!(
            Row::parse_csv(&f.to_csv().replace(",localization,", ",nope,"))
                .expect_err("record")
                .contains("nope")
        );
    }

    fn placement(s0: f64, s0_bar: f64) -> rollgrasp_estimation::Placement {
        rollgrasp_estimation::Placement {
            s0,
            s0_bar,
            cost: 1e-6,
        }
    }

    fn found(
        solutions: Vec<rollgrasp_estimation::Placement>,
        equivalent: usize,
    ) -> rollgrasp_estimation::Localization {
        rollgrasp_estimation::Localization {
            s0: solutions[0].s0,
            s0_bar: solutions[0].s0_bar,
            cost: solutions[0].cost,
            perimeter: 10.0,
            solutions,
            equivalent,
            std: Some((1e-3, 1e-3)),
            covariance: Some([[1e-6, 0.0], [0.0, 1e-6]]),
            residual_variance: 1e-6,
            warnings: Vec::new(),
            grid_size: None,
            reports: Vec::new(),
        }
    }

    #[test]
    fn a_missed_truth_among_the_reported_equals_is_marked_ambiguous() {
        let truths = [(2.0, 7.0)];
        let best_wrong = placement(4.0, 7.0);
        let truth_like = placement(2.0 + 1e-4, 7.0 - 1e-4);
        let mut marked = row(0, Record::Localization, GLOBAL, 0.01, false, f64::NAN);
        marked.detail.clear();
        let mut unmarked = marked.clone();
        let mut only_best = marked.clone();
        // Truth reported as equally good: a failure, but marked.
        fill_localization(
            &mut marked,
            Ok(found(vec![best_wrong, truth_like], 2)),
            &truths,
            1,
            10.0,
        );
        assert!(!marked.ok);
        assert_eq!(marked.detail, AMBIGUOUS);
        assert!((marked.error - 2.0).abs() < 1e-12, "{}", marked.error);
        // The truth is a solution but not among the equals: a plain miss.
        fill_localization(
            &mut unmarked,
            Ok(found(vec![best_wrong, truth_like], 1)),
            &truths,
            1,
            10.0,
        );
        assert!(!unmarked.ok);
        assert!(unmarked.detail.is_empty());
        // Two equals, but a 2-fold symmetric object has four by itself (k^2): not marked.
        fill_localization(
            &mut only_best,
            Ok(found(vec![best_wrong, truth_like], 2)),
            &truths,
            2,
            10.0,
        );
        assert!(only_best.detail.is_empty());
        let mut s = Summary::default();
        s.add(&marked);
        s.add(&unmarked);
        let g = &s.localization[0].1;
        assert_eq!((g.trials, g.successes, g.ambiguous), (2, 0, 1));
    }

    #[test]
    fn summary_counts_successes_rejections_and_the_bound() {
        let mut s = Summary::default();
        s.add(&row(0, Record::Scene, "", 0.01, true, f64::NAN));
        s.add(&row(1, Record::Scene, "", 0.01, false, f64::NAN));
        s.add(&row(0, Record::Localization, GLOBAL, 0.0, true, 1e-12));
        s.add(&row(0, Record::Localization, GLOBAL, 0.01, true, 0.2));
        s.add(&row(2, Record::Localization, GLOBAL, 0.01, false, 3.0));
        s.add(&row(3, Record::Localization, GLOBAL, 0.01, false, f64::NAN));
        assert_eq!((s.trials, s.accepted()), (2, 1));
        assert_eq!(s.rejected.get("ContactLost"), Some(&1));
        let noisy = &s
            .localization
            .iter()
            .find(|e| e.0 == (GLOBAL.to_string(), true))
            .expect("noisy group")
            .1;
        assert_eq!((noisy.trials, noisy.successes, noisy.errors), (3, 1, 1));
        // Errors are fractions of the perimeter; the failed call has none.
        assert_eq!(noisy.error.count(), 2);
        assert!((noisy.error.max() - 0.3).abs() < 1e-15);
        // Only the success enters the bound: e = (0.2, -0.1), var = (0.01, 0.04).
        let c = &s.crb[0].1;
        assert_eq!((c.trials, c.compared), (3, 1));
        assert!((c.rmse() - (0.5f64 * (0.04 + 0.01)).sqrt()).abs() < 1e-15);
        assert!((c.bound() - (0.5f64 * 0.05).sqrt()).abs() < 1e-15);
        assert!((c.normalized() - (0.5f64 * (4.0 + 0.25)).sqrt()).abs() < 1e-12);
        let md = s.markdown();
        assert!(
            md.contains("| Global | noisy | 3 | 1 | 33.3 % | 1 |"),
            "{md}"
        );
        let csv = s.csv_tables();
        assert!(
            csv.iter()
                .any(|(n, t)| *n == "crb" && t.contains("Global,0.01,3,1,"))
        );
    }

    #[test]
    fn merge_restores_trial_order_and_refuses_duplicates() {
        let file = |trials: &[u64]| {
            let mut s = format!("{ROW_HEADER}\n");
            for &t in trials {
                s.push_str(&row(t, Record::Scene, "", 0.01, true, f64::NAN).to_csv());
                s.push('\n');
                s.push_str(&row(t, Record::Localization, GLOBAL, 0.0, true, 1e-9).to_csv());
                s.push('\n');
            }
            s
        };
        let (a, b) = (file(&[0, 2, 4]), file(&[1, 3]));
        let readers = vec![
            RowReader::new(a.as_bytes(), "a").expect("header"),
            RowReader::new(b.as_bytes(), "b").expect("header"),
        ];
        let mut seen = Vec::new();
        merge_rows(readers, &mut |r| {
            seen.push((r.trial, r.record));
            Ok(())
        })
        .expect("merges");
        let trials: Vec<u64> = seen.iter().map(|s| s.0).collect();
        assert_eq!(trials, vec![0, 0, 1, 1, 2, 2, 3, 3, 4, 4]);
        assert_eq!(seen[0].1, Record::Scene);

        let dup = vec![
            RowReader::new(a.as_bytes(), "a").expect("header"),
            RowReader::new(a.as_bytes(), "a2").expect("header"),
        ];
        let e = merge_rows(dup, &mut |_| Ok(())).expect_err("duplicate trials");
        assert!(e.to_string().contains("trial 0"), "{e}");
        assert!(RowReader::new("x,y\n".as_bytes(), "bad").is_err());
    }

    #[test]
    fn most_drawn_scenes_can_be_rolled() {
        // The generator keeps fingers apart and contacts on the object: a scene the simulator
        // refuses is the exception (each one is still counted by the study).
        let config = StudyConfig::default();
        let n = 60;
        let accepted = (0..n)
            .filter(|&i| {
                let (trial, hand) = draw_trial(&config, i);
                simulate_states(&trial.scene, hand).is_ok()
            })
            .count();
        assert!(accepted * 100 >= 95 * n as usize, "{accepted} of {n}");
    }

    #[test]
    fn a_few_trials_run_and_give_rows_for_every_strategy() {
        let config = StudyConfig {
            trials: 6,
            grasp_trials: 1,
            ..StudyConfig::default()
        };
        let mut runner = TrialRunner::new(&config).expect("valid config");
        let mut summary = Summary::default();
        for i in 0..config.trials {
            let rows = runner.run(i);
            assert_eq!(rows[0].record, Record::Scene);
            if rows[0].ok {
                let strategies = config.strategies().len();
                let loc = rows
                    .iter()
                    .filter(|r| r.record == Record::Localization)
                    .count();
                assert_eq!(loc, 2 * strategies);
            }
            for r in &rows {
                summary.add(r);
            }
        }
        assert_eq!(summary.trials, config.trials);
        assert!(summary.accepted() > 0);
        // Global on exact data finds the truth on every accepted scene.
        let exact_global = &summary
            .localization
            .iter()
            .find(|e| e.0 == (GLOBAL.to_string(), false))
            .expect("exact Global")
            .1;
        assert_eq!(exact_global.successes, summary.accepted());
    }
}
