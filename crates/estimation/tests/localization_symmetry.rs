//! `Global` on ellipses, which it searches up to their half-turn symmetry (one refinement per
//! symmetric family of answers, shifted to the others): the answers must be those of a search
//! that knows nothing of the symmetry.

#[path = "localization_common/mod.rs"]
mod common;

use rollgrasp_estimation::{Localization, LocalizeOptions, Localizer, Placement, Strategy};
use rollgrasp_geometry::{Curve, Shape, periodic_distance, wrap};

/// Costs equal up to the rounding of the residuals (noise-free answers cost about 1e-28).
fn same_cost(a: &Placement, b: &Placement) -> bool {
    (a.cost - b.cost).abs() <= 1e-6 * a.cost.max(b.cost) + 1e-18
}

/// Every solution's copies shifted by half the perimeter, in either coordinate or both, are
/// reported too, with the same cost (the residuals are the same there).
fn check_orbits(found: &Localization, description: &str) {
    let l = found.perimeter;
    for p in &found.solutions {
        for (i, j) in [(1.0, 0.0), (0.0, 1.0), (1.0, 1.0)] {
            let image = (wrap(p.s0 + 0.5 * i * l, l), wrap(p.s0_bar + 0.5 * j * l, l));
            let twin = found.solutions.iter().find(|q| {
                periodic_distance(q.s0, image.0, l) < 1e-6 * l
                    && periodic_distance(q.s0_bar, image.1, l) < 1e-6 * l
            });
            let Some(twin) = twin else {
                panic!(
                    "{description}: copy {image:?} of {p:?} missing from {:?}",
                    found.solutions
                );
            };
            assert!(
                same_cost(p, twin),
                "{description}: {p:?} and its copy {twin:?} differ in cost"
            );
        }
    }
}

#[test]
fn global_on_ellipses_finds_what_a_symmetry_blind_search_finds() {
    let mut rng = common::rng(77);
    let mut localizer = Localizer::new(LocalizeOptions::default()).expect("options");
    let mut ellipses = 0;
    let mut index = 0;
    while ellipses < 24 {
        let (scene, samples) = common::random_scene(&mut rng, index);
        index += 1;
        if !matches!(scene.object, Shape::Ellipse(_)) {
            continue;
        }
        ellipses += 1;
        let l = scene.object.perimeter();
        let run = |localizer: &mut Localizer, strategy: Strategy| {
            localizer
                .localize(
                    &scene.object,
                    &scene.finger,
                    &scene.finger_bar,
                    &samples,
                    &strategy,
                )
                .expect("localizes")
        };
        let global = run(&mut localizer, Strategy::Global);
        // Noise-free: the estimate is the truth or one of its copies, and exactly the four
        // copies are the equally good answers.
        assert!(
            common::error_to_truth(&scene, global.s0, global.s0_bar) <= 1e-9 * l,
            "{}: estimate ({}, {}) is not the truth; {:?}",
            scene.description,
            global.s0,
            global.s0_bar,
            global.solutions
        );
        assert_eq!(
            global.equivalent, 4,
            "{}: {:?}",
            scene.description, global.solutions
        );
        for truth in common::equivalents(&scene) {
            assert!(
                global.equivalents().iter().any(|p| common::placement_error(
                    truth,
                    (p.s0, p.s0_bar),
                    l
                ) <= 1e-9 * l),
                "{}: {truth:?} missing from {:?}",
                scene.description,
                global.equivalents()
            );
        }
        check_orbits(&global, &scene.description);
        // Random starts refine every copy on its own: each minimum they find is one that
        // Global reports, at the same cost.
        let multi = run(
            &mut localizer,
            Strategy::MultiStart {
                starts: 12,
                seed: index as u64,
            },
        );
        for p in &multi.solutions {
            let reported = global.solutions.iter().find(|q| {
                common::placement_error((q.s0, q.s0_bar), (p.s0, p.s0_bar), l) < 1e-6 * l
            });
            match reported {
                // Screened answers (the worse local minima) stop at a relative cost change
                // of 1e-6, so their costs agree to about that.
                Some(q) => assert!(
                    (q.cost - p.cost).abs() <= 1e-3 * p.cost + 1e-18,
                    "{}: {p:?} found by random starts, {q:?} by Global",
                    scene.description
                ),
                // Global refines only the grid minima that may be as good as the best (and
                // the cheapest few): a minimum it does not report must not be as good.
                None => assert!(
                    p.cost > global.cost + 1e-12,
                    "{}: random starts found {p:?}, not reported by Global {:?}",
                    scene.description,
                    global.solutions
                ),
            }
        }
    }
}
