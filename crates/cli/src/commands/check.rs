//! `rollgrasp check SCENE [--out DIR]`: what a scene is before anything is estimated from it.
//! The scene is loaded and validated as `run` and `simulate` do; then the object's perimeter,
//! curvature range, rotational symmetry and antipodal pairs (the ones `antipodal` prints),
//! whether the fingers fit at `t = 0`, and whether the sensing motion (the simulator's own
//! sensing stage) stays feasible for the scene's whole duration, and if not when, where and
//! for which finger it fails and what to change.
//!
//! A scene whose motion fails exits 1 with the simulator's message, as `simulate` does; the
//! report is printed first. With `--out DIR`, a valid scene's picture (`check.svg`,
//! `check.png`) and `check.json` are written into DIR; a failing scene writes nothing there.

use super::antipodal::{PairJson, pairs, pairs_text};
use super::{Context, Status};
use crate::figures::{CHECK_STEM, check_picture};
use crate::json::Contacts;
use crate::output::{create_output_dir, write_all_atomic};
use anyhow::Context as _;
use rollgrasp_estimation::symmetry_order;
use rollgrasp_geometry::{Curve, wrap};
use rollgrasp_kinematics::{KinematicsError, Rolling, RollingOptions, State};
use rollgrasp_sim::{Experiment, SimError, roll, sensing_advice};
use std::path::PathBuf;

/// Arguments of `check`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The scene file (RON, described in docs/formats.md).
    pub scene: PathBuf,
    /// Also write the picture (check.svg, check.png) and check.json into DIR (created if
    /// needed); nothing is written there for a scene whose motion fails.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

/// What `check --format json` prints and `check.json` holds.
#[derive(Debug, Clone, serde::Serialize)]
pub struct CheckJson {
    /// The object's curvature range.
    pub curvature: CurvatureJson,
    /// The scene's `sensing.duration`, seconds.
    pub duration: f64,
    /// Why and where the sensing motion fails; `null` when it is feasible.
    pub failure: Option<FailureJson>,
    /// Whether the sensing motion stays feasible over the whole duration.
    pub feasible: bool,
    /// The fingers at `t = 0`.
    pub fit: FitJson,
    /// The scene's name.
    pub name: String,
    /// Every antipodal pair of the object, as `antipodal` prints them; `null` for a disk (a
    /// continuum of pairs).
    pub pairs: Option<Vec<PairJson>>,
    /// The object's perimeter `L`.
    pub perimeter: f64,
    /// Finger 1's contact on the object at `t = 0` (`initial.s`, in `[0, L)`).
    pub s0: f64,
    /// Finger 2's contact on the object at `t = 0` (`initial.s_bar`, in `[0, L)`).
    pub s0_bar: f64,
    /// How many samples the sensing phase takes.
    pub samples: usize,
    /// The scene file.
    pub scene: String,
    /// The object's rotational symmetry order `k` (the curvature repeats every `L / k`; 1 when
    /// it has none, 0 for a disk, where every rotation is one).
    pub symmetry: usize,
}

/// The object's curvature range.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct CurvatureJson {
    /// The largest curvature.
    pub max: f64,
    /// The smallest curvature (negative where the object is concave).
    pub min: f64,
}

/// Whether the fingers fit at `t = 0`: both contacts valid, no finger in the object away from
/// its contact, the fingers apart.
#[derive(Debug, Clone, serde::Serialize)]
pub struct FitJson {
    /// The gap between the fingers at `t = 0` (`null` when they do not fit).
    pub finger_gap: Option<f64>,
    /// Each finger's clearance from the object away from its contact, `{"s": F1's, "s_bar":
    /// F2's}` (`null` when they do not fit).
    pub object_clearance: Option<Contacts>,
    /// Whether they fit.
    pub ok: bool,
}

/// Where and why a motion fails.
#[derive(Debug, Clone, serde::Serialize)]
pub struct FailureJson {
    /// What to change in the scene.
    pub advice: String,
    /// The kinematics layer's code (`contact_lost`, `finger_object_collision`, ...).
    pub code: String,
    /// The finger (1 or 2), `null` when the failure concerns both.
    pub finger: Option<u8>,
    /// The whole message, as `simulate` prints it.
    pub message: String,
    /// Both contacts on the object then, `{"s", "s_bar"}` in `[0, L)`.
    pub position: Option<Contacts>,
    /// The same as fractions of the perimeter.
    pub position_fraction: Option<Contacts>,
    /// When, seconds.
    pub t: f64,
}

impl FailureJson {
    fn new(error: &SimError, motion: &KinematicsError) -> FailureJson {
        let place = motion.place();
        FailureJson {
            advice: sensing_advice(motion).trim_start_matches("; ").to_string(),
            code: motion.code().to_string(),
            finger: motion.finger().map(|f| f.number()),
            message: error.to_string(),
            position: place.map(|p| Contacts {
                s: p.s,
                s_bar: p.s_bar,
            }),
            position_fraction: place.map(|p| Contacts {
                s: p.s / p.perimeter,
                s_bar: p.s_bar / p.perimeter,
            }),
            t: motion.time().unwrap_or(0.0),
        }
    }
}

/// Runs `check`.
pub fn run(args: &Args, ctx: &Context) -> anyhow::Result<Status> {
    let experiment = Experiment::load(&args.scene)?;
    // A check that cannot write its results fails before it spends any time; the folder
    // stays locked until the results are written.
    let _out_dir = args
        .out
        .as_ref()
        .map(|out| create_output_dir(out))
        .transpose()?;
    let hand = experiment.hand();
    let object = &hand.object;
    let l = object.perimeter();
    let (k_min, k_max) = object.curvature_range();
    let disk = object.is_constant_curvature();
    let initial = experiment.initial();
    // The fingers at t = 0: the simulator's own start checks.
    let start = Rolling::new(
        hand.clone(),
        *initial,
        experiment.motion().clone(),
        RollingOptions::default(),
    );
    let fit = match &start {
        Ok(rolling) => {
            let s = rolling.initial_state();
            let c = rolling.object_clearances(&s);
            FitJson {
                finger_gap: Some(rolling.finger_gap(&s)),
                object_clearance: Some(Contacts {
                    s: c[0],
                    s_bar: c[1],
                }),
                ok: true,
            }
        }
        Err(_) => FitJson {
            finger_gap: None,
            object_clearance: None,
            ok: false,
        },
    };
    // The sensing stage, as simulate and run roll it.
    let rolled = roll(&experiment);
    let failure = match &rolled {
        Ok(_) => None,
        Err(e @ SimError::Motion { error, .. }) => Some(FailureJson::new(e, error)),
        Err(_) => None,
    };
    let json = CheckJson {
        curvature: CurvatureJson {
            max: k_max,
            min: k_min,
        },
        duration: experiment.sensing().duration,
        feasible: rolled.is_ok(),
        failure,
        fit,
        name: experiment.name().to_string(),
        pairs: if disk {
            None
        } else {
            Some(pairs(object).with_context(|| format!("{}: the object", args.scene.display()))?)
        },
        perimeter: l,
        s0: wrap(initial.s, l),
        s0_bar: wrap(initial.s_bar, l),
        samples: experiment.sample_times().len(),
        scene: args.scene.display().to_string(),
        symmetry: if disk { 0 } else { symmetry_order(object) },
    };
    let rolled = match rolled {
        Ok(rolled) => rolled,
        Err(e) => {
            // The report says what was found; the error, as simulate gives it, ends the run.
            ctx.result(|| to_text(&json), &json)?;
            return Err(e.into());
        }
    };
    if let Some(out) = &args.out {
        write_outputs(&json, &rolled.rolling, &rolled.states, out)?;
    }
    ctx.result(|| to_text(&json), &json)?;
    Ok(Status::Success)
}

/// The picture, then `check.json`.
fn write_outputs(
    json: &CheckJson,
    rolling: &Rolling,
    states: &[State],
    out: &std::path::Path,
) -> anyhow::Result<()> {
    let picture = check_picture(
        rolling,
        states,
        format!(
            "Scene \"{}\": the object with arc length s (ticks every L/12), the fingers at t = 0",
            json.name
        ),
        format!(
            "perimeter L = {:.4}; dots: the contacts over the {} samples of the sensing motion ({} s)",
            json.perimeter, json.samples, json.duration
        ),
        vec![format!(
            "Curvature from {:.4} to {:.4}; {}; {}.",
            json.curvature.min,
            json.curvature.max,
            symmetry_words(json.symmetry),
            match &json.pairs {
                Some(p) => format!("{} antipodal pair(s)", p.len()),
                None => "a continuum of antipodal pairs".into(),
            }
        )],
    );
    picture
        .write(out, CHECK_STEM)
        .with_context(|| format!("writing the figure into {}", out.display()))?;
    let text = crate::json::pretty(json).context("formatting check.json")?;
    write_all_atomic(&[(out.join("check.json"), text.into_bytes())])?;
    Ok(())
}

fn symmetry_words(order: usize) -> String {
    match order {
        0 => "every rotation is a symmetry (a disk)".into(),
        1 => "no rotational symmetry".into(),
        k => format!("rotational symmetry of order {k} (the curvature repeats every L/{k})"),
    }
}

fn to_text(json: &CheckJson) -> String {
    let mut out = format!("scene {} ({})\n", json.name, json.scene);
    out += &format!("perimeter L = {:.9}\n", json.perimeter);
    out += &format!(
        "curvature from {:.6} to {:.6}{}\n",
        json.curvature.min,
        json.curvature.max,
        if json.curvature.min < 0.0 {
            " (concave in places)"
        } else {
            " (convex)"
        }
    );
    out += &format!("symmetry: {}\n", symmetry_words(json.symmetry));
    match &json.pairs {
        Some(p) => out += &pairs_text(p),
        None => out += "antipodal pairs: a continuum (a disk)\n",
    }
    let fit = &json.fit;
    match (fit.ok, fit.finger_gap, fit.object_clearance) {
        (true, Some(gap), Some(c)) => {
            // No point of the object comes near a finger outside its contact's neighbourhood
            // (a finger much larger than the object): nothing to measure.
            let clearance = |v: f64| {
                if v.is_finite() {
                    format!("{v:.4}")
                } else {
                    "unbounded".to_string()
                }
            };
            out += &format!(
                "fingers at t = 0 (s0 = {:.6}, s0_bar = {:.6}): fit; gap between them {gap:.4}, clearance from the object F1 {}, F2 {}\n",
                json.s0,
                json.s0_bar,
                clearance(c.s),
                clearance(c.s_bar)
            );
        }
        _ => {
            out += &format!(
                "fingers at t = 0 (s0 = {:.6}, s0_bar = {:.6}): do NOT fit\n",
                json.s0, json.s0_bar
            );
        }
    }
    match &json.failure {
        None => {
            out += &format!(
                "sensing motion: feasible for the whole {} s ({} samples)\n",
                rollgrasp_geometry::Short(json.duration),
                json.samples
            );
        }
        Some(f) => {
            let at = match (&f.position, &f.position_fraction) {
                (Some(p), Some(q)) => format!(
                    ", F1 at s = {:.4} ({:.4} L), F2 at s_bar = {:.4} ({:.4} L)",
                    p.s, q.s, p.s_bar, q.s_bar
                ),
                _ => String::new(),
            };
            let who = match f.finger {
                Some(n) => format!("F{n}"),
                None => "both fingers".into(),
            };
            out += &format!(
                "sensing motion: FAILS at t = {:.6} s of {} s ({}, {who}{at})\n  change: {}\n",
                f.t, json.duration, f.code, f.advice
            );
        }
    }
    out
}
