//! The report of one run of the procedure: `DIR/report.json`, and what `run --format json`
//! prints (the same document).
//!
//! The contract's keys (CONTRACT section 5) come first:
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
//! phase took; the figures written. Positions are in `[0, L)`; errors are arc-length distances the short way round,
//! the larger of the two fingers'. `grasp.target` is where the **true** contacts had to go:
//! the plan's targets, moved back by the object's symmetry when the localization found a
//! symmetric image of the truth (`plan.target` keeps the plan's own).

use crate::figures::Written;
use rollgrasp_estimation::{Report, Strategy};
use rollgrasp_sim::{ControlRun, Outcome, kind_name};
use serde_json::{Value, json};
use std::path::Path;

/// The strategy as the report and the figures' captions name it: the variant, with the
/// settings of the random starts (`Fused`, `MultiStart { starts: 20, seed: 1 }`).
pub fn strategy_label(strategy: &Strategy) -> String {
    match strategy {
        Strategy::SingleStart(o) => {
            format!("SingleStart {{ guess: {:?}, seed: {} }}", o.guess, o.seed)
        }
        Strategy::MultiStart(o) => {
            format!("MultiStart {{ starts: {}, seed: {} }}", o.starts, o.seed)
        }
        Strategy::Fused(_) => "Fused".to_string(),
        _ => "Global".to_string(),
    }
}

/// Seconds taken outside the procedure proper, for the report's `timings`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ExtraTimings {
    /// Writing the figures.
    pub figures: f64,
    /// The whole command, start to report.
    pub total: f64,
}

fn pair(a: (f64, f64), first: &str, second: &str) -> Value {
    json!({ first: a.0, second: a.1 })
}

fn solver_report(r: &Report) -> Value {
    json!({
        "iterations": r.iterations,
        "residual_evaluations": r.residual_evaluations,
        "jacobian_evaluations": r.jacobian_evaluations,
        "initial_cost": r.initial_cost,
        "final_cost": r.final_cost,
        "termination": format!("{:?}", r.termination),
        "converged": r.termination.is_converged(),
    })
}

fn control_run(run: &ControlRun, perimeter: f64) -> Value {
    json!({
        "law": kind_name(run.kind),
        "final": pair(run.final_contacts, "s", "s_bar"),
        "error": run.error,
        "relative_error": run.error / perimeter,
        "tau": run.tau,
        "rate_hz": 1.0 / run.period,
        "steps": run.steps.len(),
    })
}

/// The whole report as JSON.
pub fn report_json(
    outcome: &Outcome,
    figures: &[Written],
    out_dir: &Path,
    extra: ExtraTimings,
) -> Value {
    let l = outcome.perimeter;
    let loc = &outcome.localization;
    let plan = &outcome.plan;
    let run = &outcome.control;
    let check = &outcome.check;
    let t = &outcome.timings;
    let rel = |p: &Path| {
        p.strip_prefix(out_dir)
            .unwrap_or(p)
            .to_string_lossy()
            .into_owned()
    };
    let mut comparison = serde_json::Map::new();
    if let Some(other) = &outcome.comparison {
        for r in [run, other] {
            comparison.insert(kind_name(r.kind).to_string(), control_run(r, l));
        }
    }
    let feasible = plan.candidates.iter().filter(|c| c.feasible).count();
    json!({
        "scene": outcome.scene.name,
        "perimeter": l,
        "localization": {
            "s0": loc.s0,
            "s0_bar": loc.s0_bar,
            "error": outcome.localization_error,
            "relative_error": outcome.localization_error / l,
            "cost": loc.cost,
            "strategy": strategy_label(&outcome.strategy),
            "std": loc.std.map(|s| pair(s, "s0", "s0_bar")),
            "truth": pair((outcome.scene.initial.s, outcome.scene.initial.s_bar), "s0", "s0_bar"),
            "symmetry_order": outcome.symmetry,
            "truth_equivalents": outcome.truth_equivalents.iter().map(|e| pair(*e, "s0", "s0_bar")).collect::<Vec<_>>(),
            "equivalent": loc.equivalent,
            "solutions": loc.solutions.iter().map(|p| json!({"s0": p.s0, "s0_bar": p.s0_bar, "cost": p.cost})).collect::<Vec<_>>(),
            "warnings": loc.warnings.iter().map(|w| w.to_string()).collect::<Vec<_>>(),
            "grid_size": loc.grid_size,
            "solver": {
                "runs": loc.reports.len(),
                "reports": loc.reports.iter().map(solver_report).collect::<Vec<_>>(),
            },
            "random_guess": {
                "guess": pair(outcome.random_guess.guess, "s0", "s0_bar"),
                "single_start_result": outcome.random_guess.result.map(|p| json!({"s0": p.s0, "s0_bar": p.s0_bar, "cost": p.cost})),
            },
        },
        "plan": {
            "start": pair(plan.start, "s", "s_bar"),
            "target": pair(plan.target, "s", "s_bar"),
            "delta": pair(plan.delta, "s", "s_bar"),
            "tau": plan.tau,
            "omega_max": plan.omega_max,
            "pair": {
                "index": plan.pair_index,
                "s": plan.pairs.get(plan.pair_index).map(|p| p.s),
                "s_bar": plan.pairs.get(plan.pair_index).map(|p| p.s_bar),
                "width": plan.width,
            },
            "reason": plan.reason,
            "antipodal_pairs": plan.pairs.len(),
            "candidates": plan.candidates.len(),
            "feasible_candidates": feasible,
            "omega_object_estimate": outcome.omega_object_estimate,
        },
        "grasp": {
            "target": pair(outcome.grasp_target, "s", "s_bar"),
            "final": pair(run.final_contacts, "s", "s_bar"),
            "error": run.error,
            "relative_error": run.error / l,
            "law": kind_name(run.kind),
            "tau": run.tau,
            "rate_hz": 1.0 / run.period,
            "holds": check.holds,
            "check": {
                "normal_angle_error": check.normal_angle_error,
                "normal_tolerance": check.normal_tolerance,
                "cone_angles": [check.cone_angles.0, check.cone_angles.1],
                "friction_limit": check.friction_limit,
                "mu": check.mu,
                "width": check.width,
                "reason": check.reason,
            },
        },
        "control_comparison": if comparison.is_empty() { Value::Null } else { Value::Object(comparison) },
        "sensing": {
            "samples": outcome.sensing.measurements.samples.len(),
            "seconds": outcome.sensing.measurements.samples.last().map_or(0.0, |m| m.t),
            "duration": outcome.scene.sensing.duration,
            "interval": outcome.scene.sensing.interval,
            "offsets": outcome.sensing.measurements.samples.iter().all(|m| m.offset.is_some()),
            "warnings": outcome.sensing.warnings.iter().map(|w| w.to_string()).collect::<Vec<_>>(),
            "stop_when_certain": outcome.sensing.stop.map(|s| json!({
                "tolerance": s.tolerance,
                "certain": s.certain,
                "samples": s.samples,
                "seconds": s.seconds,
                "full_samples": s.full_samples,
                "full_duration": s.duration,
                "update_total": s.update_total,
                "update_max": s.update_max,
            })),
        },
        "timings": {
            "sensing": t.sensing,
            "localization": t.localization,
            "planning": t.planning,
            "control": t.control,
            "comparison": t.comparison,
            "check": t.check,
            "figures": extra.figures,
            "total": extra.total,
        },
        "figures": figures.iter().flat_map(|w| [rel(&w.svg), rel(&w.png)]).collect::<Vec<_>>(),
    })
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
