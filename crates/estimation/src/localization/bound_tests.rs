//! The grid's bound on the basins that the global search leaves unrefined
//! ([`Localizer::unrefined_bound`]): every local minimum cheaper than it must be one that the
//! search reports. Checked by Levenberg-Marquardt from random placements, each minimum it
//! reaches below the bound held to the reported ones, on random noise-free and noisy scenes
//! (the integration tests' own, included by the symmetry tests).

use rand::Rng;
use rollgrasp_geometry::periodic_distance;

use super::symmetry_tests::common;
use crate::{LocalizationProblem, Localizer, NoiseModel};

#[test]
fn no_minimum_below_the_bound_is_left_out() {
    let mut rng = common::rng(91);
    let mut probed = 0;
    let mut finite = 0;
    for index in 0..24 {
        let (scene, clean) = common::random_scene(&mut rng, index);
        let samples = if index % 2 == 0 {
            clean
        } else {
            common::noisy(&clean, &scene, 1e-3, 1e-3, &mut rng)
        };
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
        let l = found.perimeter;
        let mut problem = LocalizationProblem::new(&scene.hand, &samples).expect("problem");
        let mut probe =
            Localizer::new(common::global().with_noise(NoiseModel::default())).expect("options");
        for _ in 0..300 {
            let start = (rng.random::<f64>() * l, rng.random::<f64>() * l);
            let solver = probe.options.solver;
            let (reached, _) = probe.refine(solver, &mut problem, start).expect("solves");
            if reached.cost >= bound {
                continue;
            }
            probed += 1;
            // Screened minima stop at looser tolerances: the same minimum to 1e-3 L.
            let reported = found.solutions.iter().any(|p| {
                periodic_distance(p.s0, reached.s0, l) <= 1e-3 * l
                    && periodic_distance(p.s0_bar, reached.s0_bar, l) <= 1e-3 * l
            });
            assert!(
                reported,
                "{}: a minimum at ({}, {}) costs {:e}, below the bound {bound:e}, but the \
                 search reports only {:?}",
                scene.description,
                reached.s0,
                reached.s0_bar,
                reached.cost,
                found
                    .solutions
                    .iter()
                    .map(|p| (p.s0, p.s0_bar, p.cost))
                    .collect::<Vec<_>>()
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
