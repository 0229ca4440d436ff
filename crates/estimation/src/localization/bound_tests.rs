//! The grid's bound on the basins that the global search leaves unrefined
//! ([`Localizer::unrefined_bound`]): every local minimum cheaper than it must be one that the
//! search reports. Checked by Levenberg-Marquardt from random placements, each minimum it
//! reaches below the bound held to the reported ones, on random noise-free and noisy scenes
//! (the integration tests' own, included by the symmetry tests). The helpers serve the
//! certificate's tests too, which hold its claims to the same minima.

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rollgrasp_geometry::periodic_distance;

use super::symmetry_tests::common;
use crate::{Localization, LocalizationProblem, Localizer, NoiseModel, Placement, Sample};

/// Scene `index` of `rng`'s stream with its samples: exact for an even index, with noise of
/// 1e-3 on the readings and rotations for an odd one.
pub(super) fn scene_with_samples(
    rng: &mut ChaCha8Rng,
    index: usize,
) -> (common::Scene, Vec<Sample>) {
    let (scene, clean) = common::random_scene(rng, index);
    let samples = if index.is_multiple_of(2) {
        clean
    } else {
        common::noisy(&clean, &scene, 1e-3, 1e-3, rng)
    };
    (scene, samples)
}

/// The minimum that `localizer`'s solver reaches on `problem` from a random placement.
pub(super) fn random_minimum(
    localizer: &mut Localizer,
    problem: &mut LocalizationProblem<'_>,
    rng: &mut ChaCha8Rng,
) -> Placement {
    let l = problem.perimeter();
    let start = (rng.random::<f64>() * l, rng.random::<f64>() * l);
    let solver = localizer.options.solver;
    localizer.refine(solver, problem, start).expect("solves").0
}

/// Whether `p` is among `found`'s solutions. Screened minima stop at looser tolerances: the
/// same minimum to 1e-3 L.
pub(super) fn reported(found: &Localization, p: &Placement) -> bool {
    let l = found.perimeter;
    found.solutions.iter().any(|q| {
        periodic_distance(q.s0, p.s0, l) <= 1e-3 * l
            && periodic_distance(q.s0_bar, p.s0_bar, l) <= 1e-3 * l
    })
}

/// `found`'s solutions as `(s0, s0_bar, cost)`, for messages.
pub(super) fn listed(found: &Localization) -> Vec<(f64, f64, f64)> {
    found
        .solutions
        .iter()
        .map(|p| (p.s0, p.s0_bar, p.cost))
        .collect()
}

#[test]
fn no_minimum_below_the_bound_is_left_out() {
    let mut rng = common::rng(91);
    let mut probed = 0;
    let mut finite = 0;
    for index in 0..24 {
        let (scene, samples) = scene_with_samples(&mut rng, index);
        // The search keeps the physically impossible answers here, which it otherwise drops
        // (they are minima below the bound too).
        let mut localizer = Localizer::new(common::global())
            .expect("options")
            .keeping_impossible();
        let found = localizer
            .localize(&scene.hand, &samples)
            .expect("localizes");
        let bound = localizer.unrefined_bound;
        finite += usize::from(bound.is_finite());
        let mut problem = LocalizationProblem::new(&scene.hand, &samples).expect("problem");
        let mut probe =
            Localizer::new(common::global().with_noise(NoiseModel::default())).expect("options");
        for _ in 0..300 {
            let reached = random_minimum(&mut probe, &mut problem, &mut rng);
            if reached.cost >= bound {
                continue;
            }
            probed += 1;
            assert!(
                reported(&found, &reached),
                "{}: a minimum at ({}, {}) costs {:e}, below the bound {bound:e}, but the \
                 search reports only {:?}",
                scene.description,
                reached.s0,
                reached.s0_bar,
                reached.cost,
                listed(&found)
            );
        }
    }
    assert!(
        finite >= 12,
        "only {finite} of 24 searches left a finite bound"
    );
    assert!(
        probed >= 100,
        "only {probed} minima below a bound were reached"
    );
}
