//! The online localizer on long streams at a tactile sensor's rate: between its global
//! searches it follows the minima of equation (12) in constant time per sample, and its answer
//! agrees with a batch localization of the same samples.

use rollgrasp_estimation::{
    Estimate, LocalizeOptions, Localizer, NoiseModel, OnlineLocalizer, OnlineOptions, Sample,
};
use rollgrasp_geometry::{Curve, periodic_distance};

use crate::common::scenes::{self, Scene};

/// Figure 6's motion sampled at `rate` samples a second for its three seconds.
fn dense_figure6(rate: f64) -> Scene {
    let mut scene = scenes::figure6();
    scene.interval = 1.0 / rate;
    scene.count = (3.0 * rate) as usize + 1;
    scene
}

/// Feeds `samples` and returns every update's estimate with the number of global searches.
fn stream(
    scene: &Scene,
    samples: &[Sample],
    options: OnlineOptions,
) -> (Vec<Option<Estimate>>, usize) {
    let mut online = OnlineLocalizer::new(&scene.hand, options).expect("localizer");
    let mut estimates = Vec::with_capacity(samples.len());
    let mut searches = 0;
    for s in samples {
        let update = online.push(*s).expect("update");
        searches += usize::from(update.global);
        estimates.push(update.estimate);
    }
    (estimates, searches)
}

/// Checks the online answer against the batch answer on the same samples at a dozen points
/// of the stream, wherever the batch answer is precise to the online tolerance (before, the
/// online localizer may follow another local minimum until its next global search): the same
/// placement to `fraction` of its 1-sigma (or `1e-9 L` where that is smaller than the
/// rounding), the same 1-sigma to `fraction` of itself.
fn agrees_with_batch(
    scene: &Scene,
    samples: &[Sample],
    estimates: &[Option<Estimate>],
    localize: LocalizeOptions,
    fraction: f64,
) -> usize {
    let l = scene.hand.object.perimeter();
    let mut batch = Localizer::new(localize).expect("options");
    let mut checked = 0;
    for k in (20..samples.len()).step_by(samples.len() / 12) {
        let online = estimates[k].expect("an answer");
        let found = batch.localize(&scene.hand, &samples[..=k]).expect("batch");
        let (sa, sb) = found.std.expect("batch 1-sigma");
        if sa.max(sb) >= OnlineOptions::default().tolerance {
            continue;
        }
        // Where another minimum fits nearly as well, either may be followed until the data
        // tell them apart: only answers that the data pick clearly (the next minimum worse by
        // more than four times the margin of "equally good") are compared.
        let margin = 4.0 * found.residual_variance;
        if found
            .solutions
            .get(found.equivalent)
            .is_some_and(|next| next.cost <= found.cost + 4.0 * margin)
        {
            continue;
        }
        let (oa, ob) = online.std.expect("online 1-sigma");
        // Where several answers fit equally well (a symmetric object), the nearest one.
        let (da, db) = found
            .equivalents()
            .iter()
            .map(|p| {
                (
                    periodic_distance(online.s0, p.s0, l),
                    periodic_distance(online.s0_bar, p.s0_bar, l),
                )
            })
            .min_by(|a, b| a.0.max(a.1).total_cmp(&b.0.max(b.1)))
            .expect("an answer");
        assert!(
            da <= (fraction * sa).max(1e-9 * l) && db <= (fraction * sb).max(1e-9 * l),
            "after {} samples: online ({}, {}) batch ({}, {}), 1-sigma ({sa:e}, {sb:e})",
            k + 1,
            online.s0,
            online.s0_bar,
            found.s0,
            found.s0_bar
        );
        // Noise-free, the 1-sigma is rounding: only its size is meaningful.
        let same = |o: f64, b: f64| (o / b - 1.0).abs() < fraction || o.max(b) < 1e-9 * l;
        // Where several answers fit equally well the batch's 1-sigma is that of its best.
        assert!(
            found.equivalent > 1 || (same(oa, sa) && same(ob, sb)),
            "after {} samples: online 1-sigma ({oa:e}, {ob:e}), batch ({sa:e}, {sb:e})",
            k + 1
        );
        checked += 1;
    }
    checked
}

fn equation_12(noise: NoiseModel) -> OnlineOptions {
    OnlineOptions::default().with_localize(scenes::global().with_noise(noise))
}

#[test]
fn noise_free_stream_follows_the_truth_with_few_global_searches() {
    let scene = dense_figure6(300.0);
    let samples = scenes::samples(&scene).expect("valid scene");
    assert_eq!(samples.len(), 901);
    let (estimates, searches) = stream(&scene, &samples, equation_12(NoiseModel::default()));
    let l = scene.hand.object.perimeter();
    for (k, e) in estimates.iter().enumerate().skip(30) {
        let e = e.expect("an answer");
        let error =
            periodic_distance(e.s0, scene.s0, l).max(periodic_distance(e.s0_bar, scene.s0_bar, l));
        assert!(
            error <= 1e-6 * l,
            "after {} samples the answer is {error:e} off",
            k + 1
        );
    }
    // The first update with rolling, once when the answer becomes precise, and each doubling
    // of the samples from then on: about log2(901) searches, not one per update.
    assert!(searches <= 12, "{searches} global searches in 901 updates");
    let checked = agrees_with_batch(&scene, &samples, &estimates, scenes::global(), 2e-2);
    assert!(
        checked >= 8,
        "only {checked} checkpoints with a precise answer"
    );
}

#[test]
fn noisy_stream_agrees_with_the_batch_solve() {
    let scene = dense_figure6(200.0);
    let clean = scenes::samples(&scene).expect("valid scene");
    let mut rng = scenes::rng(41);
    let samples = scenes::noisy(&clean, &scene, 0.0, 2e-3, &mut rng);
    let (estimates, searches) = stream(&scene, &samples, equation_12(NoiseModel::default()));
    assert!(
        searches <= 12,
        "{searches} global searches in {} updates",
        samples.len()
    );
    let checked = agrees_with_batch(&scene, &samples, &estimates, scenes::global(), 2e-2);
    assert!(
        checked >= 6,
        "only {checked} checkpoints with a precise answer"
    );
}

#[test]
fn noisy_stream_with_a_noise_model_agrees_with_the_generalized_batch_solve() {
    let scene = dense_figure6(200.0);
    let clean = scenes::samples(&scene).expect("valid scene");
    let mut rng = scenes::rng(42);
    let noise = NoiseModel::new(2e-3, 2e-3);
    let samples = scenes::noisy(&clean, &scene, noise.u, noise.theta, &mut rng);
    let (estimates, searches) = stream(&scene, &samples, equation_12(noise));
    assert!(
        searches <= 12,
        "{searches} global searches in {} updates",
        samples.len()
    );
    let checked = agrees_with_batch(
        &scene,
        &samples,
        &estimates,
        scenes::global().with_noise(noise),
        5e-2,
    );
    assert!(
        checked >= 6,
        "only {checked} checkpoints with a precise answer"
    );
}

#[test]
fn random_scenes_agree_with_the_batch_solve() {
    let mut rng = scenes::rng(43);
    let mut checked = 0;
    for index in 0..6 {
        let (mut scene, _) = scenes::random_scene(&mut rng, index);
        // The same motion, sampled ten times as densely.
        scene.interval /= 10.0;
        scene.count = (scene.count - 1) * 10 + 1;
        let Some(clean) = scenes::samples(&scene) else {
            continue;
        };
        let samples = scenes::noisy(&clean, &scene, 1e-3, 1e-3, &mut rng);
        let (estimates, _) = stream(&scene, &samples, equation_12(NoiseModel::default()));
        if estimates.iter().skip(20).any(Option::is_none) {
            panic!("{}: an update without an answer", scene.description);
        }
        checked += agrees_with_batch(&scene, &samples, &estimates, scenes::global(), 2e-2);
    }
    assert!(
        checked >= 20,
        "only {checked} checkpoints with a precise answer"
    );
}
