//! The report of one run of the procedure: `DIR/report.json`, and what `run --format json`
//! prints (the same document, [`ReportJson`]), and its few lines of text ([`report_text`]).
//!
//! The report leads with where the fingers were found and where the grasp ended:
//!
//! ```json
//! {"localization": {"s0", "s0_bar", "error"},
//!  "grasp": {"target": {"s", "s_bar"}, "final": {"s", "s_bar"}, "error"}}
//! ```
//!
//! and around them: the localization's cost, uncertainty, every solution and the solver's
//! reports; the plan (the chosen pair and why); the grasp check (`grasp.holds` and its
//! numbers); both control laws' errors when compared; the sensing phase (samples, seconds,
//! whether the samples carry the finger offsets, and with `--stop-when-certain` when and
//! whether the online localizer became certain: `sensing.stop_when_certain`); the time each
//! phase took; the figures written. Positions are in `[0, L)`; errors are arc-length distances
//! the short way round, the larger of the two fingers'. `grasp.target` is where the **true**
//! contacts had to go: the plan's targets, moved back by the object's symmetry when the
//! localization found a symmetric image of the truth (`plan.target` keeps the plan's own).
//! `docs/formats.md` lists every field.

use crate::figures::Written;
use crate::json::{Contacts, InitialContacts, Solution, messages};
use crate::strategy::{NoiseChoice, NoiseJson, StrategyJson, describe};
use rollgrasp_estimation::{Report, Strategy, Termination};
use rollgrasp_geometry::{Short, periodic_distance, wrap};
use rollgrasp_sim::{ControlRun, Outcome, SensingStop, kind_name};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::Path;

/// The ends `(a, b)` of an antipodal pair in the fingers' assignment: finger 1's first, the end
/// nearer to finger 1's target `target` (mod `l`).
fn assigned(a: f64, b: f64, target: f64, l: f64) -> (f64, f64) {
    if periodic_distance(a, target, l) <= periodic_distance(b, target, l) {
        (a, b)
    } else {
        (b, a)
    }
}

/// The name of `run`'s trajectory file in its output folder.
pub const TRAJECTORY: &str = "trajectory.csv";

/// The name of `run`'s animation in its output folder.
pub const ANIMATION: &str = "animation.svg";

/// The name of `run`'s one-page report in its output folder.
pub const HTML: &str = "report.html";

/// Seconds taken outside the procedure proper, for the report's `timings`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ExtraTimings {
    /// Writing the figures.
    pub figures: f64,
    /// The whole command, start to report.
    pub total: f64,
}

/// Why a Levenberg-Marquardt run stopped, as the report names it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum TerminationJson {
    /// Every residual is exactly zero.
    ResidualsZero,
    /// The relative cost reduction fell below `ftol`.
    CostConverged,
    /// The relative step fell below `xtol`.
    StepConverged,
    /// The gradient's cosine fell below `gtol`.
    GradientConverged,
    /// The evaluation budget ran out.
    MaxEvaluations,
    /// No step reduced the cost.
    NoImprovement,
    /// A reason the library added after this list (its enum is non-exhaustive).
    Other,
}

impl From<Termination> for TerminationJson {
    fn from(t: Termination) -> TerminationJson {
        match t {
            Termination::ResidualsZero => TerminationJson::ResidualsZero,
            Termination::CostConverged => TerminationJson::CostConverged,
            Termination::StepConverged => TerminationJson::StepConverged,
            Termination::GradientConverged => TerminationJson::GradientConverged,
            Termination::MaxEvaluations => TerminationJson::MaxEvaluations,
            Termination::NoImprovement => TerminationJson::NoImprovement,
            _ => TerminationJson::Other,
        }
    }
}

/// `report.json`: the whole report of one run of the procedure (see the module documentation).
#[derive(Debug, Clone, Serialize)]
pub struct ReportJson {
    /// The animation of the whole run, relative to the output folder ([`ANIMATION`]).
    pub animation: &'static str,
    /// Both control laws by name (`feedback`, `open-loop`), when `--compare-control` ran the
    /// other law too; else `null`.
    pub control_comparison: Option<BTreeMap<&'static str, ControlRunJson>>,
    /// The figure files written, relative to the output folder.
    pub figures: Vec<String>,
    /// The controlled rolling and the grasp check.
    pub grasp: GraspJson,
    /// The one-page report with the tables, figures and animation, relative to the output
    /// folder ([`HTML`]).
    pub html: &'static str,
    /// The localization.
    pub localization: LocalizationJson,
    /// The object's perimeter `L`.
    pub perimeter: f64,
    /// The grasp plan.
    pub plan: PlanJson,
    /// The scene's name.
    pub scene: String,
    /// The scene that ran, as a scene file (RON): `rollgrasp run` on it gives this report
    /// again (timings aside).
    pub scene_ron: Option<String>,
    /// The sensing phase.
    pub sensing: SensingJson,
    /// Seconds each phase took.
    pub timings: TimingsJson,
    /// The motion's file, relative to the output folder ([`TRAJECTORY`]).
    pub trajectory: &'static str,
}

/// The report's `localization`.
#[derive(Debug, Clone, Serialize)]
pub struct LocalizationJson {
    /// What the global search's branch and bound proved (`null` for the other strategies).
    pub certificate: Option<crate::json::CertificateJson>,
    /// The cost (12) at the estimate.
    pub cost: f64,
    /// How many of the solutions are as good as the best.
    pub equivalent: usize,
    /// Distance (arc length, the short way round, the larger of the two fingers') from the
    /// estimate to the nearest of the truth's equally good answers.
    pub error: f64,
    /// The global search's grid size, when a grid ran.
    pub grid_size: Option<usize>,
    /// The noise model used: the scene's sensor noise.
    pub noise: NoiseJson,
    /// One seeded random guess and where a single start from it ends (the paper's Figure 6 c).
    pub random_guess: RandomGuessJson,
    /// `error / L`.
    pub relative_error: f64,
    /// The estimate of finger 1's contact at `t_0`, in `[0, L)`.
    pub s0: f64,
    /// The estimate of finger 2's contact at `t_0`, in `[0, L)`.
    pub s0_bar: f64,
    /// Every local minimum found, best first.
    pub solutions: Vec<Solution>,
    /// The Levenberg-Marquardt runs.
    pub solver: SolverJson,
    /// 1-sigma of the estimate, when known.
    pub std: Option<InitialContacts>,
    /// Whether `std` describes the estimate's error (false when the answer is probably a local
    /// minimum).
    pub std_meaningful: bool,
    /// The strategy that ran.
    pub strategy: StrategyJson,
    /// The object's rotational symmetry order (1 when it has none).
    pub symmetry_order: usize,
    /// The true contacts at `t_0`.
    pub truth: InitialContacts,
    /// The truth's equally good answers, in `[0, L)`, the truth first.
    pub truth_equivalents: Vec<InitialContacts>,
    /// The localization's warnings.
    pub warnings: Vec<String>,
}

/// The report's `localization.random_guess`.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct RandomGuessJson {
    /// The guess.
    pub guess: InitialContacts,
    /// Where a single Levenberg-Marquardt start from it ended; `null` if that run failed.
    pub single_start_result: Option<Solution>,
}

/// The report's `localization.solver`.
#[derive(Debug, Clone, Serialize)]
pub struct SolverJson {
    /// Each run's report.
    pub reports: Vec<SolverReportJson>,
    /// How many runs.
    pub runs: usize,
}

/// One Levenberg-Marquardt run.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct SolverReportJson {
    /// Whether a convergence test passed.
    pub converged: bool,
    /// The cost at the end.
    pub final_cost: f64,
    /// The cost at the start.
    pub initial_cost: f64,
    /// Iterations.
    pub iterations: usize,
    /// Jacobian evaluations.
    pub jacobian_evaluations: usize,
    /// Residual evaluations.
    pub residual_evaluations: usize,
    /// Why it stopped.
    pub termination: TerminationJson,
}

impl From<&Report> for SolverReportJson {
    fn from(r: &Report) -> SolverReportJson {
        SolverReportJson {
            converged: r.termination.is_converged(),
            final_cost: r.final_cost,
            initial_cost: r.initial_cost,
            iterations: r.iterations,
            jacobian_evaluations: r.jacobian_evaluations,
            residual_evaluations: r.residual_evaluations,
            termination: r.termination.into(),
        }
    }
}

/// The report's `plan`.
#[derive(Debug, Clone, Serialize)]
pub struct PlanJson {
    /// How many antipodal pairs the object has.
    pub antipodal_pairs: usize,
    /// How many candidate targets the planner weighed.
    pub candidates: usize,
    /// The signed arc length each contact rolls.
    pub delta: Contacts,
    /// How many candidates were feasible.
    pub feasible_candidates: usize,
    /// The speed limit `|omega - omega_object|`, rad/s.
    pub omega_max: f64,
    /// The object's rate estimated over the sensing phase, when its motion is prescribed.
    pub omega_object_estimate: Option<f64>,
    /// The chosen antipodal pair.
    pub pair: PairJson,
    /// Why this plan, in words.
    pub reason: String,
    /// The contacts at the end of sensing as the hand knows them, in `[0, L)`.
    pub start: Contacts,
    /// The same, unwrapped: continuous from the estimate at `t_0` (`start` wrapped is
    /// `start_unwrapped` mod `L`).
    pub start_unwrapped: Contacts,
    /// The plan's targets, in `[0, L)`.
    pub target: Contacts,
    /// The arrival time, seconds after the control starts.
    pub tau: f64,
}

/// The report's `plan.pair`, its ends in the fingers' assignment (`s` finger 1's, as in
/// `plan.target`).
#[derive(Debug, Clone, Copy, Serialize)]
pub struct PairJson {
    /// Its index among the object's antipodal pairs.
    pub index: usize,
    /// The end finger 1 goes to.
    pub s: Option<f64>,
    /// The end finger 2 goes to.
    pub s_bar: Option<f64>,
    /// The chord's length.
    pub width: f64,
}

/// The report's `grasp`.
#[derive(Debug, Clone, Serialize)]
pub struct GraspJson {
    /// The grasp check's numbers.
    pub check: CheckJson,
    /// The larger distance (the short way round) between a true final contact and its target.
    pub error: f64,
    /// The true final contacts, in `[0, L)`.
    #[serde(rename = "final")]
    pub final_contacts: Contacts,
    /// Whether the grasp check passed.
    pub holds: bool,
    /// The control law that drove.
    pub law: &'static str,
    /// The control rate, Hz.
    pub rate_hz: f64,
    /// `error / L`.
    pub relative_error: f64,
    /// Where the true contacts had to go: the plan's targets, moved back by the object's
    /// symmetry when the localization found a symmetric image of the truth.
    pub target: Contacts,
    /// The arrival time used (whole control periods), seconds.
    pub tau: f64,
}

/// The report's `grasp.check`.
#[derive(Debug, Clone, Serialize)]
pub struct CheckJson {
    /// Each contact's angle between the chord and its normal, radians.
    pub cone_angles: [f64; 2],
    /// The friction cone's half-angle `atan(mu)`, radians.
    pub friction_limit: f64,
    /// The friction coefficient.
    pub mu: f64,
    /// How far the two normals are from opposite, radians.
    pub normal_angle_error: f64,
    /// The largest `normal_angle_error` allowed, radians.
    pub normal_tolerance: f64,
    /// The verdict in words.
    pub reason: String,
    /// The chord's length.
    pub width: f64,
}

/// One control law's run, in the report's `control_comparison`.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct ControlRunJson {
    /// As `grasp.error`.
    pub error: f64,
    /// The true final contacts, in `[0, L)`.
    #[serde(rename = "final")]
    pub final_contacts: Contacts,
    /// The law.
    pub law: &'static str,
    /// The control rate, Hz.
    pub rate_hz: f64,
    /// `error / L`.
    pub relative_error: f64,
    /// Control steps taken.
    pub steps: usize,
    /// The arrival time used, seconds.
    pub tau: f64,
}

impl ControlRunJson {
    fn new(run: &ControlRun, perimeter: f64) -> ControlRunJson {
        ControlRunJson {
            error: run.error,
            final_contacts: run.final_contacts.into(),
            law: kind_name(run.kind),
            rate_hz: 1.0 / run.period,
            relative_error: run.error / perimeter,
            steps: run.steps.len(),
            tau: run.tau,
        }
    }
}

/// The report's `sensing`.
#[derive(Debug, Clone, Serialize)]
pub struct SensingJson {
    /// The scene's sensing duration, seconds.
    pub duration: f64,
    /// The scene's sampling interval, seconds.
    pub interval: f64,
    /// Whether every sample carries the measured finger offset.
    pub offsets: bool,
    /// Samples taken.
    pub samples: usize,
    /// The time of the last sample, seconds (0 without samples).
    pub seconds: f64,
    /// With `--stop-when-certain`: when and whether the online localizer became certain.
    pub stop_when_certain: Option<StopJson>,
    /// The sensors' warnings.
    pub warnings: Vec<String>,
}

/// The report's `sensing.stop_when_certain`.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct StopJson {
    /// Whether the online localizer became certain within the scene's duration.
    pub certain: bool,
    /// The scene's full sensing duration, seconds.
    pub full_duration: f64,
    /// Samples of the full duration.
    pub full_samples: usize,
    /// Samples taken.
    pub samples: usize,
    /// Seconds of rolling: the time of the last sample taken.
    pub seconds: f64,
    /// The requested 1-sigma tolerance.
    pub tolerance: f64,
    /// The longest online update, seconds.
    pub update_max: f64,
    /// Total time of the online updates, seconds.
    pub update_total: f64,
}

impl From<SensingStop> for StopJson {
    fn from(s: SensingStop) -> StopJson {
        StopJson {
            certain: s.certain,
            full_duration: s.duration,
            full_samples: s.full_samples,
            samples: s.samples,
            seconds: s.seconds,
            tolerance: s.tolerance,
            update_max: s.update_max,
            update_total: s.update_total,
        }
    }
}

/// The report's `timings`: seconds each phase took.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct TimingsJson {
    /// The grasp check.
    pub check: f64,
    /// The other control law, when compared.
    pub comparison: f64,
    /// The controlled rolling.
    pub control: f64,
    /// Writing the figures.
    pub figures: f64,
    /// The localization.
    pub localization: f64,
    /// The grasp planning.
    pub planning: f64,
    /// The sensing phase's simulation.
    pub sensing: f64,
    /// The whole command.
    pub total: f64,
}

impl ReportJson {
    /// The report of `outcome`; `figures` are the figures written into `out_dir`.
    pub fn new(
        outcome: &Outcome,
        figures: &[Written],
        out_dir: &Path,
        extra: ExtraTimings,
    ) -> ReportJson {
        let l = outcome.perimeter;
        let loc = &outcome.localization;
        let plan = &outcome.plan;
        let run = &outcome.control;
        let check = &outcome.check;
        let t = &outcome.timings;
        let samples = &outcome.sensing.measurements.samples;
        let rel = |p: &Path| {
            p.strip_prefix(out_dir)
                .unwrap_or(p)
                .to_string_lossy()
                .into_owned()
        };
        let control_comparison = outcome.comparison.as_ref().map(|other| {
            [run, other]
                .into_iter()
                .map(|r| (kind_name(r.kind), ControlRunJson::new(r, l)))
                .collect()
        });
        let chosen = plan.pairs.get(plan.pair_index);
        ReportJson {
            control_comparison,
            figures: figures
                .iter()
                .flat_map(|w| [rel(&w.svg), rel(&w.png)])
                .collect(),
            grasp: GraspJson {
                check: CheckJson {
                    cone_angles: [check.cone_angles.0, check.cone_angles.1],
                    friction_limit: check.friction_limit,
                    mu: check.mu,
                    normal_angle_error: check.normal_angle_error,
                    normal_tolerance: check.normal_tolerance,
                    reason: check.reason.clone(),
                    width: check.width,
                },
                error: run.error,
                final_contacts: run.final_contacts.into(),
                holds: check.holds,
                law: kind_name(run.kind),
                rate_hz: 1.0 / run.period,
                relative_error: run.error / l,
                target: outcome.grasp_target.into(),
                tau: run.tau,
            },
            localization: LocalizationJson {
                certificate: loc.certificate.map(crate::json::CertificateJson::from),
                cost: loc.cost,
                equivalent: loc.equivalent,
                error: outcome.localization_error,
                grid_size: loc.grid_size,
                noise: NoiseJson::from(&NoiseChoice::of_scene(&outcome.scene.sensing.noise)),
                random_guess: RandomGuessJson {
                    guess: outcome.random_guess.guess.into(),
                    single_start_result: outcome.random_guess.result.as_ref().map(Solution::from),
                },
                relative_error: outcome.localization_error / l,
                s0: loc.s0,
                s0_bar: loc.s0_bar,
                solutions: loc.solutions.iter().map(Solution::from).collect(),
                solver: SolverJson {
                    reports: loc.reports.iter().map(SolverReportJson::from).collect(),
                    runs: loc.reports.len(),
                },
                std: loc.std.map(InitialContacts::from),
                std_meaningful: loc.std_is_meaningful(),
                strategy: StrategyJson::from(&outcome.strategy),
                symmetry_order: outcome.symmetry,
                truth: (
                    wrap(outcome.scene.initial.s, l),
                    wrap(outcome.scene.initial.s_bar, l),
                )
                    .into(),
                truth_equivalents: outcome
                    .truth_equivalents
                    .iter()
                    .map(|&e| e.into())
                    .collect(),
                warnings: messages(&loc.warnings),
            },
            perimeter: l,
            plan: PlanJson {
                antipodal_pairs: plan.pairs.len(),
                candidates: plan.candidates.len(),
                delta: plan.delta.into(),
                feasible_candidates: plan.candidates.iter().filter(|c| c.feasible).count(),
                omega_max: plan.omega_max,
                omega_object_estimate: outcome.omega_object_estimate,
                pair: PairJson {
                    index: plan.pair_index,
                    s: chosen.map(|p| assigned(p.s, p.s_bar, plan.target.0, l).0),
                    s_bar: chosen.map(|p| assigned(p.s, p.s_bar, plan.target.0, l).1),
                    width: plan.width,
                },
                reason: plan.reason.clone(),
                start: (wrap(plan.start.0, l), wrap(plan.start.1, l)).into(),
                start_unwrapped: plan.start.into(),
                target: plan.target.into(),
                tau: plan.tau,
            },
            scene: outcome.scene.name.clone(),
            scene_ron: outcome.scene.to_ron_string().ok(),
            sensing: SensingJson {
                duration: outcome.scene.sensing.duration,
                interval: outcome.scene.sensing.interval,
                offsets: samples.iter().all(|m| m.offset.is_some()),
                samples: samples.len(),
                seconds: samples.last().map_or(0.0, |m| m.t),
                stop_when_certain: outcome.sensing.stop.map(StopJson::from),
                warnings: messages(&outcome.sensing.warnings),
            },
            timings: TimingsJson {
                check: t.check,
                comparison: t.comparison,
                control: t.control,
                figures: extra.figures,
                localization: t.localization,
                planning: t.planning,
                sensing: t.sensing,
                total: extra.total,
            },
            trajectory: TRAJECTORY,
            animation: ANIMATION,
            html: HTML,
        }
    }
}

/// The report in a few lines for people (`--format text`).
pub fn report_text(outcome: &Outcome, report_path: &Path, extra: ExtraTimings) -> String {
    let l = outcome.perimeter;
    let loc = &outcome.localization;
    let run = &outcome.control;
    let mut s = String::new();
    let mut line = |x: String| {
        s.push_str(&x);
        s.push('\n');
    };
    line(format!(
        "scene {:?}: perimeter L = {l:.6}",
        outcome.scene.name
    ));
    line(format!(
        "localization: s0 = {:.6}, s0_bar = {:.6}, error {:.3e} ({:.1e} L), cost {:.3e}, {} solution(s), {} as good as the best",
        loc.s0,
        loc.s0_bar,
        outcome.localization_error,
        outcome.localization_error / l,
        loc.cost,
        loc.solutions.len(),
        loc.equivalent
    ));
    let noise = NoiseChoice::of_scene(&outcome.scene.sensing.noise);
    line(format!(
        "localization strategy: {}; noise model: {}",
        describe(&outcome.strategy),
        noise.describe(matches!(outcome.strategy, Strategy::Fused(_)))
    ));
    if let Some(stop) = outcome.sensing.stop {
        line(if stop.certain {
            format!(
                "sensing: certain to {:.1e} after {} of {} samples, {:.3} s of {:.3} s",
                stop.tolerance, stop.samples, stop.full_samples, stop.seconds, stop.duration
            )
        } else {
            format!(
                "sensing: not certain to {:.1e} within {:.3} s; used all {} samples",
                stop.tolerance, stop.duration, stop.samples
            )
        });
    }
    line(format!("plan: {}", outcome.plan.reason));
    line(match outcome.scene.grasp.tau {
        Some(tau) => format!(
            "tau in use: {:.3} s (the scene's grasp.tau = {}, instead of the plan's)",
            Short(run.tau),
            Short(tau)
        ),
        None => format!(
            "tau in use: {:.3} s (the plan's, rounded up to whole control periods)",
            run.tau
        ),
    });
    line(format!(
        "grasp ({} law, tau {:.3} s): target s = {:.6}, s_bar = {:.6}; final s = {:.6}, s_bar = {:.6}; error {:.3e} ({:.1e} L)",
        kind_name(run.kind),
        run.tau,
        outcome.grasp_target.0,
        outcome.grasp_target.1,
        run.final_contacts.0,
        run.final_contacts.1,
        run.error,
        run.error / l
    ));
    if let Some(other) = &outcome.comparison {
        line(format!(
            "comparison: {} law error {:.3e} ({:.1e} L)",
            kind_name(other.kind),
            other.error,
            other.error / l
        ));
    }
    line(format!(
        "grasp check: {} ({})",
        if outcome.check.holds {
            "holds"
        } else {
            "FAILS"
        },
        outcome.check.reason
    ));
    line(format!(
        "took {:.3} s ({:.3} s for the figures); report {}",
        extra.total,
        extra.figures,
        report_path.display()
    ));
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::json::tests::assert_keys_sorted;
    use rollgrasp_sim::{ProcedureOptions, Scene, run_procedure};

    #[test]
    fn terminations_are_written_as_their_names() {
        let text = serde_json::to_string(&TerminationJson::from(Termination::StepConverged))
            .expect("serializes");
        assert_eq!(text, "\"StepConverged\"");
        assert_eq!(
            TerminationJson::from(Termination::NoImprovement),
            TerminationJson::NoImprovement
        );
    }

    #[test]
    fn the_report_keeps_its_keys_sorted_with_every_optional_part_present() {
        let options = ProcedureOptions {
            compare_control: true,
            stop_when_certain: Some(0.01),
            ..ProcedureOptions::default()
        };
        let experiment = Scene::figure6().build("figure6").expect("builds");
        let outcome = run_procedure(&experiment, &options, &mut |_| {}).expect("runs");
        let report = ReportJson::new(&outcome, &[], Path::new("out"), ExtraTimings::default());
        assert!(
            report
                .control_comparison
                .as_ref()
                .is_some_and(|c| c.len() == 2)
        );
        assert!(report.sensing.stop_when_certain.is_some());
        assert_keys_sorted(&report);
        let value = serde_json::to_value(&report).expect("serializes");
        assert_eq!(value["localization"]["s0"], outcome.localization.s0);
        assert_eq!(
            value["grasp"]["final"]["s"],
            outcome.control.final_contacts.0
        );
    }
}
