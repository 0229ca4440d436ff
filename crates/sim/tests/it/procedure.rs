//! The whole procedure on the Figure 6 scene, and each of its stages run alone (the command
//! line has its own end-to-end tests).

use crate::fixture;
use rollgrasp_control::ControlKind;
use rollgrasp_estimation::{GridOptions, Strategy};
use rollgrasp_geometry::{Curve, periodic_distance, wrap};
use rollgrasp_sim::procedure::{
    Sensed, check, control, localize, plan, random_guess, score, sense,
};
use rollgrasp_sim::{
    Experiment, ProcedureOptions, Scene, equivalents, pair_distance, run_procedure, simulate,
    symmetry_order,
};
use rollgrasp_test_support::{hands, tolerance};
use std::f64::consts::PI;

fn figure6() -> Experiment {
    Scene::figure6()
        .build("figure6")
        .unwrap_or_else(|e| panic!("{e}"))
}

fn sensed(experiment: &Experiment) -> Sensed {
    sense(experiment, None).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn figure6_builder_is_the_fixture() {
    assert_eq!(&Scene::figure6(), fixture("figure6.ron").scene());
}

#[test]
fn figure6_noise_free_feedback_reaches_the_target() {
    let experiment = figure6();
    let options = ProcedureOptions {
        compare_control: true,
        ..Default::default()
    };
    let mut stages = Vec::new();
    let out = run_procedure(&experiment, &options, &mut |stage| stages.push(stage))
        .unwrap_or_else(|e| panic!("{e}"));
    let l = out.perimeter;
    assert_eq!(stages.len(), 6, "{stages:?}");
    assert_eq!(out.control.kind, ControlKind::Feedback);
    assert!(
        out.localization_error < 1e-9 * l,
        "{}",
        out.localization_error
    );
    assert!(out.control.error <= 1e-6 * l, "{}", out.control.error);
    assert!(out.check.holds, "{}", out.check.reason);
    let open = out.comparison.expect("compared");
    assert_eq!(open.kind, ControlKind::OpenLoop);
    assert!(open.error.is_finite());
}

#[test]
fn the_sensing_stage_reads_what_simulate_reads() {
    let experiment = figure6();
    let sensed = sensed(&experiment);
    let simulated = simulate(&experiment).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(sensed.sensing.measurements, simulated.measurements);
    assert_eq!(sensed.sensing.states.len(), 19);
    assert_eq!(Some(&sensed.end), sensed.sensing.states.last());
    assert!(sensed.sensing.stop.is_none());
    for (state, truth) in sensed.sensing.states.iter().zip(&simulated.truth.samples) {
        assert_eq!((state.s, state.s_bar), (truth.s, truth.s_bar));
    }
}

#[test]
fn the_sensing_stage_stops_when_certain() {
    let experiment = figure6();
    let sensed = sense(&experiment, Some(1e-3)).unwrap_or_else(|e| panic!("{e}"));
    let stop = sensed.sensing.stop.expect("asked to stop");
    assert!(stop.certain, "{stop:?}");
    assert_eq!(stop.full_samples, 19);
    assert!((2..19).contains(&stop.samples), "{stop:?}");
    assert_eq!(sensed.sensing.states.len(), stop.samples);
    assert_eq!(sensed.sensing.measurements.samples.len(), stop.samples);
    assert_eq!(sensed.end.t, stop.seconds);
    assert_eq!(stop.duration, 3.0);
}

#[test]
fn the_localization_stage_finds_the_truth_and_scores_it() {
    let paper = figure6();
    let measurements = simulate(&paper)
        .unwrap_or_else(|e| panic!("{e}"))
        .measurements;
    // The paper's hand measures no offsets: the default is the global search on (12).
    assert!(measurements.samples.iter().all(|s| s.offset.is_none()));
    let global = localize(&paper, &measurements, None).unwrap_or_else(|e| panic!("{e}"));
    assert!(matches!(global.strategy, Strategy::Global(_)));
    // A hand that measures them: every sample carries one, and the default is fused.
    let mut scene = Scene::figure6();
    scene.sensing.noise = scene.sensing.noise.clone().with_offsets(0.0);
    let experiment = scene.build("figure6").unwrap_or_else(|e| panic!("{e}"));
    let measurements = simulate(&experiment)
        .unwrap_or_else(|e| panic!("{e}"))
        .measurements;
    assert!(measurements.samples.iter().all(|s| s.offset.is_some()));
    let l = experiment.perimeter();
    let fused = localize(&experiment, &measurements, None).unwrap_or_else(|e| panic!("{e}"));
    assert!(matches!(fused.strategy, Strategy::Fused(_)));
    let forced = localize(
        &experiment,
        &measurements,
        Some(Strategy::Global(GridOptions::default())),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    assert!(matches!(forced.strategy, Strategy::Global(_)));
    for found in [&fused, &global, &forced] {
        let scored = score(&experiment, &found.localization);
        assert!(
            scored.error < tolerance::LOCALIZED_RELATIVE * l,
            "{}",
            scored.error
        );
        assert_eq!(scored.symmetry, 1);
        assert_eq!(scored.truth_equivalents, [hands::FIGURE6_START]);
        assert_eq!(scored.symmetry_shift, (0.0, 0.0));
    }
    // The paper's single random start: reproducible, its guess on the object.
    let guess = random_guess(&experiment, &measurements, &fused.options);
    assert_eq!(
        guess,
        random_guess(&experiment, &measurements, &fused.options)
    );
    assert!((0.0..l).contains(&guess.guess.0) && (0.0..l).contains(&guess.guess.1));
}

#[test]
fn the_planning_stage_knows_the_contacts_at_the_end_of_sensing() {
    let experiment = figure6();
    let sensed = sensed(&experiment);
    let found =
        localize(&experiment, &sensed.sensing.measurements, None).unwrap_or_else(|e| panic!("{e}"));
    let planned = plan(&experiment, &sensed, &found.localization).unwrap_or_else(|e| panic!("{e}"));
    let l = experiment.perimeter();
    // The hand carries its estimate along the readings to the true contacts at the end.
    for (known, truth) in [
        (planned.contacts.s, sensed.end.s),
        (planned.contacts.s_bar, sensed.end.s_bar),
    ] {
        assert!(
            periodic_distance(known, truth, l) < 1e-8 * l,
            "{known} {truth}"
        );
    }
    // The object turns at -0.4 rad/s, measured over the sensing phase.
    let rate = planned.omega_object_estimate.expect("a prescribed motion");
    assert!((rate + 0.4).abs() < 1e-6, "{rate}");
    assert!(planned.plan.tau > 0.0);
    assert_eq!(planned.start().contacts, planned.contacts);
}

#[test]
fn the_control_stage_rolls_to_its_target_and_the_check_stage_judges_it() {
    let experiment = figure6();
    let l = experiment.perimeter();
    let sensed = sensed(&experiment);
    let found =
        localize(&experiment, &sensed.sensing.measurements, None).unwrap_or_else(|e| panic!("{e}"));
    let planned = plan(&experiment, &sensed, &found.localization).unwrap_or_else(|e| panic!("{e}"));
    let target = score(&experiment, &found.localization).grasp_target(&planned.plan, l);
    let run = control(
        &experiment,
        &sensed,
        &planned,
        ControlKind::Feedback,
        target,
    )
    .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(run.kind, ControlKind::Feedback);
    assert_eq!(run.steps.len(), (run.tau / run.period).round() as usize);
    assert_eq!(run.steps.last().map(|s| s.state), Some(run.final_state));
    assert!((run.steps[0].state.t - (sensed.end.t + run.period)).abs() < tolerance::ROUNDING);
    assert!(run.error <= 1e-6 * l, "{}", run.error);
    // The same inputs give the same run: the control noise has a seeded stream of its own.
    let again = control(
        &experiment,
        &sensed,
        &planned,
        ControlKind::Feedback,
        target,
    )
    .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(again.steps, run.steps);

    let holds = check(&experiment, &run).unwrap_or_else(|e| panic!("{e}"));
    assert!(holds.holds, "{}", holds.reason);
    // Contacts a quarter of the perimeter apart are no grasp.
    let mut apart = run.clone();
    apart.final_state.s_bar = apart.final_state.s + 0.25 * l;
    let fails = check(&experiment, &apart).unwrap_or_else(|e| panic!("{e}"));
    assert!(!fails.holds);
}

#[test]
fn symmetry_orders_of_known_shapes() {
    use rollgrasp_geometry::ShapeSpec;
    assert_eq!(
        symmetry_order(&hands::shape(ShapeSpec::Ellipse { a: 2.0, b: 1.0 })),
        2
    );
    assert_eq!(symmetry_order(&hands::figure6_object()), 1);
    // A spline through the vertices of a rounded triangle: 3-fold.
    let tri: Vec<(f64, f64)> = (0..9)
        .map(|i| {
            let a = 2.0 * PI * i as f64 / 9.0;
            let r = if i % 3 == 0 { 2.0 } else { 1.5 };
            (r * a.cos(), r * a.sin())
        })
        .collect();
    assert_eq!(
        symmetry_order(&hands::shape(ShapeSpec::ClosedSpline { points: tri })),
        3
    );
    assert!(hands::figure6_object().perimeter() > 0.0);
}

#[test]
fn equivalents_cover_each_coordinate_independently() {
    let v = equivalents(1.0, 9.0, 2, 10.0);
    assert_eq!(v.len(), 4);
    assert_eq!(v[0], (1.0, 9.0));
    assert!(v.contains(&(6.0, 4.0)) && v.contains(&(1.0, 4.0)) && v.contains(&(6.0, 9.0)));
    assert_eq!(equivalents(1.0, 2.0, 1, 10.0), vec![(1.0, 2.0)]);
    // Distances are taken the short way round, the larger coordinate counting.
    assert!((pair_distance((0.1, 5.0), (9.9, 5.5), 10.0) - 0.5).abs() < 1e-12);
    assert_eq!(wrap(-0.5, 10.0), 9.5);
}
