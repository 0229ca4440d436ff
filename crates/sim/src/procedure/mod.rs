//! The whole procedure of the paper on one scene, `run` and `demo`: sense, localize, plan,
//! roll under control to an antipodal grasp, check the grasp.
//!
//! [`run_procedure`] is the sequence of its stages; each stage is a function of its own, with
//! its own inputs and result, that a caller (or a test) can run alone:
//!
//! 1. [`sense`] (as [`simulate`](crate::simulate), finger offsets included): the fingers roll
//!    per the scene's motion for `sensing.duration`; the sensors are read at every sample
//!    time. With a tolerance ([`ProcedureOptions::stop_when_certain`]), each sample goes to the
//!    online localizer as it is read (as in [`sense_until_certain`](crate::sense_until_certain)),
//!    and sensing ends at the first sample after which the answer is unique and both 1-sigma
//!    uncertainties are below the tolerance; if that never happens within the scene's
//!    duration, sensing takes the whole duration and [`SensingStop::certain`] is `false` (the
//!    command line warns): a hand that is not sure yet still grasps with all it has.
//! 2. [`localize`]: the object contacts at `t_0` from the readings and the shapes alone (the
//!    estimation layer; [`Strategy::for_samples`], i.e. the fused localization since the
//!    samples carry the offsets, unless the scene or the caller says otherwise). [`score`]
//!    compares the estimate with the truth, and [`random_guess`] runs the paper's single
//!    random start for Figure 6 (c).
//! 3. [`plan`]: the contacts at the end of sensing, as the hand knows them, are
//!    `s_end = s0_est - (u_end - u_0)` with the readings unwrapped by the shortest step from
//!    sample to sample; the control layer's planner chooses the antipodal pair, which finger
//!    goes to which end and each contact's direction of travel.
//! 4. [`control`]: at the control rate the simulator reads the sensors from the true state
//!    (with the scene's sensor noise, from a separate stream of the scene's seed), the
//!    [`ControlLaw`](rollgrasp_control::ControlLaw) turns the
//!    [`Observation`](rollgrasp_control::Observation) into finger rates, and the true state is
//!    advanced by [`Rolling::advance`](rollgrasp_kinematics::Rolling::advance) with those rates
//!    held for one period. Under `Prescribed` the object turns by the scene's `omega_object`
//!    profile, held at its mean over the period so that the object's orientation is exact at
//!    every step; under `Gripper` the kinematics decide. The law never sees the true state.
//!    The loop stops at the law's `tau`.
//! 5. [`check`] at the true final contacts: normals opposite within a tolerance and the chord
//!    inside both friction cones ([`check_grasp`](rollgrasp_control::check_grasp)).
//!
//! # Errors reported
//!
//! * `grasp.error`: the larger, over the two fingers, of the distance the short way round
//!   between the true final contact and its target.
//! * `localization.error`: the distance (the larger of the two fingers', the short way round)
//!   from the estimate to the **nearest of the truth's equally good answers**. Those are the
//!   truth's images under the object's rotational symmetry: if `k_beta(s + L/k) = k_beta(s)`
//!   for all `s`, moving `s0` or `s0_bar` by a multiple of `L/k`, each independently, leaves
//!   every equation unchanged. The symmetry order `k` is found from the object itself
//!   ([`symmetry_order`]), not from the localization's output, so that an answer that merely
//!   fits the noisy data as well is not mistaken for the truth.

mod check;
mod control;
mod error;
mod localize;
mod plan;
mod score;
mod sense;

pub use check::check;
pub use control::{ControlRun, ControlStep, control, kind_name};
pub use error::ProcedureError;
pub use localize::{Localized, RandomGuess, localize, random_guess};
pub use plan::{Planned, plan};
pub use score::{Score, equivalents, pair_distance, score, symmetry_order};
pub use sense::{Sensed, SensingRun, SensingStop, sense};

use crate::scene::{Experiment, Scene};
use rollgrasp_control::{ContactEstimate, ControlKind, GraspCheck, GraspPlan};
use rollgrasp_estimation::{Localization, LocalizeOptions, Strategy};
use rollgrasp_kinematics::Rolling;
use std::time::Instant;

/// What the caller may override for one run (the command line's flags).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ProcedureOptions {
    /// The localization strategy instead of the scene's.
    pub strategy: Option<Strategy>,
    /// The control law instead of the scene's.
    pub controller: Option<ControlKind>,
    /// Also run the other control law from the same start, for comparison.
    pub compare_control: bool,
    /// End the sensing phase as soon as the online localizer is certain to this 1-sigma
    /// tolerance (arc length); `None` senses for the scene's whole duration.
    pub stop_when_certain: Option<f64>,
}

/// A phase of the procedure, announced to the progress callback as it starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Stage {
    /// The sensing phase.
    Sensing,
    /// The localization.
    Localization,
    /// The grasp planning.
    Planning,
    /// The controlled rolling with the given law.
    Control(ControlKind),
    /// The grasp check.
    Check,
}

impl std::fmt::Display for Stage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Stage::Sensing => f.write_str("sensing"),
            Stage::Localization => f.write_str("localization"),
            Stage::Planning => f.write_str("planning the grasp"),
            Stage::Control(k) => write!(f, "rolling to the grasp ({})", kind_name(*k)),
            Stage::Check => f.write_str("checking the grasp"),
        }
    }
}

/// Wall-clock time each phase took, seconds.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Timings {
    /// The sensing phase's simulation.
    pub sensing: f64,
    /// The localization (the chosen strategy only).
    pub localization: f64,
    /// The grasp planning.
    pub planning: f64,
    /// The controlled rolling with the chosen law.
    pub control: f64,
    /// The controlled rolling with the other law, when compared.
    pub comparison: f64,
    /// The grasp check.
    pub check: f64,
}

/// Everything the procedure did and found.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// The scene that was run.
    pub scene: Scene,
    /// The simulator (shapes, motion model, poses of any state).
    pub rolling: Rolling,
    /// The object's perimeter `L`.
    pub perimeter: f64,
    /// The sensing phase.
    pub sensing: SensingRun,
    /// The localization result.
    pub localization: Localization,
    /// The localization options used (noise model from the scene).
    pub localize_options: LocalizeOptions,
    /// The strategy used.
    pub strategy: Strategy,
    /// The distance from the estimate to the nearest of the truth's equally good answers.
    pub localization_error: f64,
    /// The object's rotational symmetry order `k` (1 when it has none).
    pub symmetry: usize,
    /// The truth's equally good answers `(s0, s0_bar)`, in `[0, L)` (the truth first).
    pub truth_equivalents: Vec<(f64, f64)>,
    /// The symmetry shift `(i L/k, j L/k)` from the truth to the image the estimate is
    /// nearest to (`(0, 0)` for an object without symmetry).
    pub symmetry_shift: (f64, f64),
    /// The grasp targets for the true contacts, in `[0, L)`: the plan's targets moved back by
    /// [`symmetry_shift`](Self::symmetry_shift) (the plan's own when there is no symmetry).
    pub grasp_target: (f64, f64),
    /// The paper's Figure 6 (c): one random initial guess and where a single start from it
    /// goes.
    pub random_guess: RandomGuess,
    /// The contacts at the end of sensing as the hand knows them.
    pub contacts_at_plan: ContactEstimate,
    /// The object's rate estimated over the sensing phase (`Prescribed`), rad/s.
    pub omega_object_estimate: Option<f64>,
    /// The grasp plan.
    pub plan: GraspPlan,
    /// The controlled rolling with the chosen law.
    pub control: ControlRun,
    /// The other law from the same start, when compared.
    pub comparison: Option<ControlRun>,
    /// The grasp check at the true final contacts of the chosen law.
    pub check: GraspCheck,
    /// Wall-clock time per phase.
    pub timings: Timings,
}

/// Runs the whole procedure on `experiment`: its stages in order, each timed.
///
/// `progress` is called as each phase starts.
pub fn run_procedure(
    experiment: &Experiment,
    options: &ProcedureOptions,
    progress: &mut dyn FnMut(Stage),
) -> Result<Outcome, ProcedureError> {
    let mut timings = Timings::default();

    progress(Stage::Sensing);
    let sensed = timed(&mut timings.sensing, || {
        sense(experiment, options.stop_when_certain)
    })?;
    let measurements = &sensed.sensing.measurements;

    progress(Stage::Localization);
    let localized = timed(&mut timings.localization, || {
        localize(experiment, measurements, options.strategy)
    })?;
    let score = score(experiment, &localized.localization);
    let random_guess = random_guess(experiment, measurements, &localized.options);

    progress(Stage::Planning);
    let planned = timed(&mut timings.planning, || {
        plan(experiment, &sensed, &localized.localization)
    })?;
    let target = score.grasp_target(&planned.plan, experiment.perimeter());

    let law = options.controller.unwrap_or(experiment.grasp().controller);
    progress(Stage::Control(law));
    let run = timed(&mut timings.control, || {
        control(experiment, &sensed, &planned, law, target)
    })?;
    let comparison = if options.compare_control {
        let other = other_law(law);
        progress(Stage::Control(other));
        Some(timed(&mut timings.comparison, || {
            control(experiment, &sensed, &planned, other, target)
        })?)
    } else {
        None
    };

    progress(Stage::Check);
    let check = timed(&mut timings.check, || check(experiment, &run))?;

    Ok(Outcome {
        scene: experiment.scene().clone(),
        rolling: sensed.rolling,
        perimeter: experiment.perimeter(),
        sensing: sensed.sensing,
        localization: localized.localization,
        localize_options: localized.options,
        strategy: localized.strategy,
        localization_error: score.error,
        symmetry: score.symmetry,
        truth_equivalents: score.truth_equivalents,
        symmetry_shift: score.symmetry_shift,
        grasp_target: target,
        random_guess,
        contacts_at_plan: planned.contacts,
        omega_object_estimate: planned.omega_object_estimate,
        plan: planned.plan,
        control: run,
        comparison,
        check,
        timings,
    })
}

/// The law compared with `law`.
fn other_law(law: ControlKind) -> ControlKind {
    match law {
        ControlKind::Feedback => ControlKind::OpenLoop,
        ControlKind::OpenLoop => ControlKind::Feedback,
    }
}

/// Runs `stage`, writing its wall-clock time into `seconds`.
fn timed<T>(seconds: &mut f64, stage: impl FnOnce() -> T) -> T {
    let clock = Instant::now();
    let result = stage();
    *seconds = clock.elapsed().as_secs_f64();
    result
}
