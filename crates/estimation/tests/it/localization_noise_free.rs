//! Noise-free localization: fixtures and random scenes from the test generator.

use crate::common::scenes as common;
use rollgrasp_estimation::{
    GridOptions, LocalizeOptions, Localizer, MultiStartOptions, SingleStartOptions, StepControl,
    Strategy,
};
use rollgrasp_geometry::{Curve, Hand, ShapeSpec};
use rollgrasp_test_support::hands::{disk, shape};

#[test]
fn figure6_global_finds_the_truth() {
    let scene = common::figure6();
    let samples = common::samples(&scene).expect("figure 6 is a valid scene");
    assert_eq!(samples.len(), 19);
    let found = Localizer::new(common::global())
        .expect("options")
        .localize(&scene.hand, &samples)
        .expect("localizes");
    let l = found.perimeter;
    eprintln!(
        "figure 6: L = {l}, k range {:?}, grid {:?}, {} refinements, solutions {:?}, warnings {:?}",
        scene.hand.object.curvature_range(),
        found.grid_size,
        found.reports.len(),
        &found.solutions,
        found.warnings
    );
    let err = common::error_to_truth(&scene, found.s0, found.s0_bar);
    assert!(err <= 1e-9 * l, "error {err}");
    assert_eq!(found.equivalent, 1);
    assert!(found.cost < 1e-20, "cost {}", found.cost);
}

/// The equally good answers: every image of the truth under the object's rotations (both
/// contacts turned together) is among them, and each of them is an image of the truth with
/// each contact turned on its own (of those, the physically impossible ones are discarded, so
/// there are between `k` and `k^2` of them).
fn check_equivalents(scene: &common::Scene, found: &rollgrasp_estimation::Localization, tol: f64) {
    let l = found.perimeter;
    let truths = common::joint_equivalents(scene);
    let images = common::equivalents(scene);
    assert!(
        (truths.len()..=images.len()).contains(&found.equivalent),
        "{}: expected {} to {} equally good answers, got {:?}",
        scene.description,
        truths.len(),
        images.len(),
        found.solutions
    );
    for p in found.equivalents() {
        let nearest = images
            .iter()
            .map(|t| common::placement_error(*t, (p.s0, p.s0_bar), l))
            .fold(f64::INFINITY, f64::min);
        assert!(
            nearest <= tol * l,
            "{}: answer {p:?} is no image of the truth",
            scene.description
        );
    }
    for t in &truths {
        let nearest = found
            .equivalents()
            .iter()
            .map(|p| common::placement_error(*t, (p.s0, p.s0_bar), l))
            .fold(f64::INFINITY, f64::min);
        assert!(
            nearest <= tol * l,
            "{}: equivalent {t:?} not reported (nearest at {nearest}); solutions {:?}",
            scene.description,
            found.solutions
        );
    }
}

#[test]
fn ellipse_reports_its_two_possible_equivalents_and_discards_two() {
    let scene = common::Scene {
        hand: Hand {
            object: shape(ShapeSpec::Ellipse { a: 2.0, b: 1.2 }),
            finger: disk(0.5),
            finger_bar: shape(ShapeSpec::Ellipse { a: 0.6, b: 0.45 }),
        },
        s0: 0.7,
        s0_bar: 5.3,
        u0: 0.2,
        u0_bar: 1.9,
        omega: 1.1,
        omega_bar: -0.9,
        omega_object: 0.3,
        interval: 0.2,
        count: 16,
        symmetry: 2,
        description: "ellipse fixture".into(),
    };
    let samples = common::samples(&scene).expect("valid scene");
    for strategy in [
        Strategy::Global(GridOptions::default()),
        Strategy::MultiStart(MultiStartOptions::new(40, 3)),
    ] {
        let found = Localizer::new(LocalizeOptions::new(strategy))
            .expect("options")
            .localize(&scene.hand, &samples)
            .expect("localizes");
        check_equivalents(&scene, &found, 1e-9);
        assert!(
            found.warnings.iter().any(|w| matches!(
                w,
                rollgrasp_estimation::LocalizationWarning::Indistinguishable {
                    count: 2,
                    symmetry: 2
                }
            )) && found.warnings.iter().any(|w| matches!(
                w,
                rollgrasp_estimation::LocalizationWarning::ImpossibleDiscarded { count: 2 }
            )),
            "{:?}",
            found.warnings
        );
        // One start from a guess next to an impossible image of the truth ends there, and
        // says that the answer is impossible; the global answer is not.
        assert!(
            !found
                .warnings
                .contains(&rollgrasp_estimation::LocalizationWarning::Impossible)
        );
    }
    let impossible = found_image(&scene, &samples);
    let single = Strategy::SingleStart(SingleStartOptions::new(Some(impossible), 0));
    let found = Localizer::new(LocalizeOptions::new(single))
        .expect("options")
        .localize(&scene.hand, &samples)
        .expect("localizes");
    assert!(
        found
            .warnings
            .contains(&rollgrasp_estimation::LocalizationWarning::Impossible),
        "{:?} at ({}, {})",
        found.warnings,
        found.s0,
        found.s0_bar
    );
}

/// The first physically impossible one of the truth's equally good images (the second
/// contact shifted by half the perimeter), by the global search that keeps nothing
/// impossible: the image it does not report.
fn found_image(scene: &common::Scene, samples: &[rollgrasp_estimation::Sample]) -> (f64, f64) {
    let l = scene.hand.object.perimeter();
    let reported = Localizer::new(LocalizeOptions::new(Strategy::Global(
        GridOptions::default(),
    )))
    .expect("options")
    .localize(&scene.hand, samples)
    .expect("localizes");
    common::equivalents(scene)
        .into_iter()
        .find(|&(a, b)| {
            !reported.equivalents().iter().any(|p| {
                rollgrasp_geometry::periodic_distance(p.s0, a, l) < 1e-6 * l
                    && rollgrasp_geometry::periodic_distance(p.s0_bar, b, l) < 1e-6 * l
            })
        })
        .expect("an impossible image")
}

#[test]
fn random_scenes_global_always_succeeds() {
    let mut rng = common::rng(20240604);
    let scenes = 300;
    let (mut global, mut single, mut multi) = (0, 0, 0);
    let mut localizer = Localizer::new(common::global()).expect("options");
    for index in 0..scenes {
        let (scene, samples) = common::random_scene(&mut rng, index);
        let l = scene.hand.object.perimeter();
        let run = |localizer: &mut Localizer, strategy: Strategy| {
            localizer.set_strategy(strategy).expect("strategy");
            localizer
                .localize(&scene.hand, &samples)
                .unwrap_or_else(|e| panic!("{}: {e}", scene.description))
        };
        let found = run(&mut localizer, Strategy::Global(GridOptions::default()));
        let err = common::error_to_truth(&scene, found.s0, found.s0_bar);
        assert!(
            err <= 1e-9 * l,
            "{}: Global missed the truth by {err} (L = {l}); solutions {:?}; truth ({}, {})",
            scene.description,
            found.solutions,
            scene.s0,
            scene.s0_bar
        );
        check_equivalents(&scene, &found, 1e-9);
        global += 1;
        let seed = index as u64;
        let found = run(
            &mut localizer,
            Strategy::SingleStart(SingleStartOptions::new(None, seed)),
        );
        if common::error_to_truth(&scene, found.s0, found.s0_bar) <= 1e-9 * l {
            single += 1;
        }
        let found = run(
            &mut localizer,
            Strategy::MultiStart(MultiStartOptions::new(20, seed)),
        );
        if common::error_to_truth(&scene, found.s0, found.s0_bar) <= 1e-9 * l {
            multi += 1;
        }
    }
    let rate = |k: usize| 100.0 * k as f64 / scenes as f64;
    eprintln!(
        "success over {scenes} random noise-free scenes: Global {:.1} %, SingleStart {:.1} %, MultiStart(20) {:.1} %",
        rate(global),
        rate(single),
        rate(multi)
    );
    // Twenty guesses can only do better than one of them (the first start of MultiStart is
    // not SingleStart's guess, so this is a statistical statement with a wide margin).
    assert!(
        multi + scenes / 20 >= single,
        "single {single}, multi {multi}"
    );
}

/// The solver inside the search: with the default trust region every refinement of the global
/// search and of twenty random starts ends converged, and all of them together take no more
/// residual evaluations than with Nielsen's damping, on the same random scenes.
#[test]
fn the_trust_region_converges_on_every_refinement_and_needs_no_more_evaluations() {
    let with_nielsen = |o: LocalizeOptions| {
        o.with_solver(o.solver.with_step_control(StepControl::Nielsen))
            .with_screening(o.screening.with_step_control(StepControl::Nielsen))
    };
    let mut rng = common::rng(5);
    let mut scenes = vec![(common::figure6(), None)];
    for index in 0..60 {
        let (scene, samples) = common::random_scene(&mut rng, index);
        scenes.push((scene, Some(samples)));
    }
    for strategy in [
        Strategy::Global(GridOptions::default()),
        Strategy::MultiStart(MultiStartOptions::new(20, 1)),
    ] {
        let options = LocalizeOptions::new(strategy);
        let mut evaluations = [0usize; 2];
        for (scene, samples) in &scenes {
            let samples = samples
                .clone()
                .or_else(|| common::samples(scene))
                .expect("valid scene");
            for (k, o) in [options, with_nielsen(options)].into_iter().enumerate() {
                let found = Localizer::new(o)
                    .expect("options")
                    .localize(&scene.hand, &samples)
                    .unwrap_or_else(|e| panic!("{}: {e}", scene.description));
                for report in &found.reports {
                    evaluations[k] += report.residual_evaluations;
                    if k == 0 {
                        assert!(
                            report.termination.is_converged(),
                            "{} {strategy:?}: {report:?}",
                            scene.description
                        );
                    }
                }
            }
        }
        eprintln!(
            "{strategy:?}: {} residual evaluations with the trust region, {} with Nielsen's damping",
            evaluations[0], evaluations[1]
        );
        assert!(evaluations[0] <= evaluations[1], "{evaluations:?}");
    }
}
