//! `Global` on ellipses, which it searches up to their half-turn symmetry (one refinement per
//! symmetric family of answers, shifted to the others): the answers must be those of a search
//! that knows nothing of the symmetry, which only the crate itself can run. The scenes are the
//! integration tests' own (`tests/it/common/scenes.rs`, included).

use rollgrasp_geometry::{Curve, periodic_distance, wrap};

use crate::{
    GridOptions, Localization, LocalizeOptions, Localizer, MultiStartOptions, Placement, Strategy,
};

#[path = "../../tests/it/common/scenes.rs"]
pub(super) mod common;

/// Costs equal up to the rounding of the residuals (noise-free answers cost about 1e-28).
fn same_cost(a: &Placement, b: &Placement) -> bool {
    (a.cost - b.cost).abs() <= 1e-6 * a.cost.max(b.cost) + 1e-18
}

/// Each of `a` is at the place (mod `L`, within `place * L`) of one of `b`, at a cost equal
/// within `cost` relative.
fn all_matched(a: &[Placement], b: &[Placement], l: f64, place: f64, cost: f64) -> bool {
    a.iter().all(|p| {
        b.iter().any(|q| {
            periodic_distance(q.s0, p.s0, l) <= place * l
                && periodic_distance(q.s0_bar, p.s0_bar, l) <= place * l
                && (q.cost - p.cost).abs() <= cost * p.cost.max(q.cost) + 1e-18
        })
    })
}

/// Every minimum that `without` (a search blind to the symmetry, [`Localizer::without_symmetry`])
/// reports, `with` (the search up to it) reports too. The equally good answers are polished
/// to full precision: at the same places within 1e-9 L and at the same costs. The worse
/// minima stop at the screening tolerances (a relative cost change of 1e-6, which in a shallow
/// direction leaves the position uncertain to about its square root), so they agree to that,
/// and one of them reached from two grid minima can appear twice.
fn check_reports_all(with: &Localization, without: &Localization, description: &str) {
    let l = with.perimeter;
    let (best, worse) = with.solutions.split_at(with.equivalent);
    let (best_blind, worse_blind) = without.solutions.split_at(without.equivalent);
    assert!(
        all_matched(best_blind, best, l, 1e-9, 1e-6),
        "{description}: equally good answers {best:?} up to the symmetry, {best_blind:?} \
         without"
    );
    assert!(
        all_matched(worse_blind, worse, l, 1e-3, 1e-5),
        "{description}: other minima {worse:?} up to the symmetry, {worse_blind:?} without"
    );
}

/// `with` and `without` report the same minima: [`check_reports_all`] both ways.
fn check_same_solutions(with: &Localization, without: &Localization, description: &str) {
    assert_eq!(
        with.equivalent, without.equivalent,
        "{description}: {:?} up to the symmetry, {:?} without",
        with.solutions, without.solutions
    );
    check_reports_all(with, without, description);
    check_reports_all(without, with, description);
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
    // Both keep the physically impossible answers: the test is of the search, which finds
    // every answer the data fit.
    let mut localizer = Localizer::new(LocalizeOptions::default())
        .expect("options")
        .keeping_impossible();
    let mut blind = Localizer::new(LocalizeOptions::default())
        .expect("options")
        .without_symmetry()
        .keeping_impossible();
    for (index, scene, samples) in common::random_ellipses(77, 24) {
        let l = scene.hand.object.perimeter();
        let run = |localizer: &mut Localizer, strategy: Strategy| {
            localizer.set_strategy(strategy).expect("strategy");
            localizer
                .localize(&scene.hand, &samples)
                .expect("localizes")
        };
        let global = run(&mut localizer, Strategy::default());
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
        let blind_global = run(&mut blind, Strategy::default());
        check_same_solutions(&global, &blind_global, &scene.description);
        // Random starts refine every copy on its own: each minimum they find is one that
        // Global reports, at the same cost.
        let multi = run(
            &mut localizer,
            Strategy::MultiStart(MultiStartOptions::new(12, index as u64)),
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

/// Odd grid sides, which the half turn does not divide: the grid is no longer symmetric (a
/// shifted node is half a cell off, maybe in another thin valley), so no grid minimum may be
/// taken for a copy of another, and every minimum of the search blind to the symmetry must be
/// reported. Coarse sides (the default on these ellipses is larger) make thin valleys common:
/// taking copies on the unsymmetric grid missed a minimum on one of these 60 ellipses.
#[test]
fn global_with_an_odd_grid_on_ellipses_finds_what_a_symmetry_blind_search_finds() {
    for (_, scene, samples) in common::random_ellipses(78, 60) {
        let l = scene.hand.object.perimeter();
        for grid_size in [33, 41, 45, 63, 97, 121] {
            let options = LocalizeOptions::new(Strategy::Global(
                GridOptions::default().with_size(grid_size),
            ));
            let description = format!("{}, grid side {grid_size}", scene.description);
            let run = |symmetry: bool| {
                let localizer = Localizer::new(options)
                    .expect("options")
                    .keeping_impossible();
                let mut localizer = if symmetry {
                    localizer
                } else {
                    localizer.without_symmetry()
                };
                localizer
                    .localize(&scene.hand, &samples)
                    .expect("localizes")
            };
            let global = run(true);
            assert!(
                common::error_to_truth(&scene, global.s0, global.s0_bar) <= 1e-9 * l,
                "{description}: estimate ({}, {}) is not the truth; {:?}",
                global.s0,
                global.s0_bar,
                global.solutions
            );
            assert_eq!(
                global.equivalent, 4,
                "{description}: {:?}",
                global.solutions
            );
            check_orbits(&global, &description);
            // On a coarse grid the blind search can miss a copy of an answer in a thin valley
            // (the grid is not symmetric either), which the shifted copies then supply.
            check_reports_all(&global, &run(false), &description);
        }
    }
}
