//! What the random-start strategies report: one entry per distinct minimum, and a warning when
//! the best of them costs far more than the noise explains.

use crate::common::scenes as common;
use rollgrasp_estimation::{
    GridOptions, LocalizationWarning, LocalizeOptions, Localizer, MultiStartOptions, NoiseModel,
    SingleStartOptions, Strategy,
};
use rollgrasp_geometry::{Curve, periodic_distance};

fn noisy_figure6() -> (common::Scene, Vec<rollgrasp_estimation::Sample>, NoiseModel) {
    let scene = common::figure6();
    let clean = common::samples(&scene).expect("figure 6 is valid");
    let noise = NoiseModel::new(2e-3, 1e-3);
    let mut rng = common::rng(11);
    let samples = common::noisy(&clean, &scene, noise.u, noise.theta, &mut rng);
    (scene, samples, noise)
}

#[test]
fn multistart_lists_each_minimum_once() {
    let (scene, samples, noise) = noisy_figure6();
    let l = scene.hand.object.perimeter();
    for seed in [1, 7, 42] {
        let options = LocalizeOptions::new(Strategy::MultiStart(MultiStartOptions::new(40, seed)))
            .with_noise(noise);
        let found = Localizer::new(options)
            .expect("options")
            .localize(&scene.hand, &samples)
            .expect("localizes");
        // 40 starts on a 12-point spline reach far fewer distinct minima than 40.
        assert!(
            found.solutions.len() < 40,
            "seed {seed}: {}",
            found.solutions.len()
        );
        for (i, p) in found.solutions.iter().enumerate() {
            for q in &found.solutions[..i] {
                let apart =
                    periodic_distance(p.s0, q.s0, l).max(periodic_distance(p.s0_bar, q.s0_bar, l));
                assert!(
                    apart > 1e-3 * l,
                    "seed {seed}: ({}, {}) and ({}, {}) are one minimum listed twice",
                    p.s0,
                    p.s0_bar,
                    q.s0,
                    q.s0_bar
                );
            }
        }
    }
}

#[test]
fn a_random_start_stuck_in_a_local_minimum_is_flagged() {
    let (scene, samples, noise) = noisy_figure6();
    let l = scene.hand.object.perimeter();
    let truth = Localizer::new(
        LocalizeOptions::new(Strategy::Global(GridOptions::default())).with_noise(noise),
    )
    .expect("options")
    .localize(&scene.hand, &samples)
    .expect("localizes");
    assert!(truth.std_is_meaningful());
    let mut flagged = 0;
    let mut near_truth = 0;
    for seed in 0..12 {
        let options =
            LocalizeOptions::new(Strategy::SingleStart(SingleStartOptions::new(None, seed)))
                .with_noise(noise);
        let found = Localizer::new(options)
            .expect("options")
            .localize(&scene.hand, &samples)
            .expect("localizes");
        let at_truth = periodic_distance(found.s0, truth.s0, l) < 1e-3 * l
            && periodic_distance(found.s0_bar, truth.s0_bar, l) < 1e-3 * l;
        let warned = found
            .warnings
            .iter()
            .any(|w| matches!(w, LocalizationWarning::ProbablyLocalMinimum { .. }));
        assert_eq!(warned, !found.std_is_meaningful());
        if at_truth {
            near_truth += 1;
            assert!(
                !warned,
                "seed {seed}: the truth's basin is flagged: {:?}",
                found.warnings
            );
        } else if found.cost > 100.0 * truth.cost {
            // Far above the truth's cost: the noise cannot explain it.
            assert!(warned, "seed {seed}: cost {} not flagged", found.cost);
            flagged += 1;
        }
    }
    // One random start finds the truth about a quarter of the time: both cases occur.
    assert!(
        flagged > 0 && near_truth > 0,
        "flagged {flagged}, near the truth {near_truth}"
    );
}

#[test]
fn without_a_noise_model_nothing_is_claimed() {
    let (scene, samples, _) = noisy_figure6();
    for seed in 0..6 {
        let options =
            LocalizeOptions::new(Strategy::SingleStart(SingleStartOptions::new(None, seed)));
        let found = Localizer::new(options)
            .expect("options")
            .localize(&scene.hand, &samples)
            .expect("localizes");
        assert!(
            found.std_is_meaningful(),
            "seed {seed}: {:?}",
            found.warnings
        );
    }
}
