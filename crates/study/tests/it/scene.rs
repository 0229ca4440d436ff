//! A study of one given scene: every trial runs that scene with its own seed, the scene's noise
//! model (or a drawn level when its sensors are exact), and a scene the simulator refuses is
//! an error before any trial runs.

use rollgrasp_sim::Scene;
use rollgrasp_study::{
    Manifest, NoiseSource, ObjectKind, Record, Shard, StudyConfig, StudyError, Summary,
    TrialRunner, check_scene, run_trials, trial_scene, trial_seed,
};
use std::path::PathBuf;

fn fixture(name: &str) -> Scene {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures")
        .join(name);
    Scene::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

fn scene_study(scene: Scene, trials: u64) -> StudyConfig {
    StudyConfig {
        trials,
        grasp_trials: 0,
        scene: Some(scene),
        ..StudyConfig::default()
    }
}

#[test]
fn each_trial_runs_the_given_scene_with_its_own_seed_and_the_scenes_noise() {
    let given = fixture("figure6_noisy.ron");
    let config = scene_study(given.clone(), 4);
    assert_eq!(config.noise_source(), NoiseSource::Scene);
    // The fixture measures no offsets: no fused strategy.
    assert_eq!(config.strategies(), ["single", "multi", "global"]);
    for i in 0..4 {
        let t = trial_scene(&config, i);
        assert_eq!(t.object, ObjectKind::Scene);
        assert_eq!(t.seed, trial_seed(config.seed, i));
        assert_eq!(t.scene.sensing.seed, t.seed);
        assert_eq!(t.noise, 0.002, "the largest of the scene's deviations");
        let mut back = t.scene.clone();
        back.sensing.seed = given.sensing.seed;
        assert_eq!(back, given, "only the seed differs");
    }
}

#[test]
fn a_scene_with_exact_sensors_draws_a_noise_level_per_trial() {
    let config = scene_study(Scene::figure6(), 40);
    assert_eq!(config.noise_source(), NoiseSource::Levels);
    assert!(config.strategies().contains(&"fused"));
    let mut drawn = Vec::new();
    for i in 0..40 {
        let t = trial_scene(&config, i);
        assert!(config.noise_levels.contains(&t.noise), "{}", t.noise);
        let n = &t.scene.sensing.noise;
        assert_eq!((n.u, n.theta, n.offset), (t.noise, t.noise, Some(t.noise)));
        if !drawn.contains(&t.noise) {
            drawn.push(t.noise);
        }
    }
    assert_eq!(drawn.len(), config.noise_levels.len(), "{drawn:?}");
}

#[test]
fn trials_of_a_scene_succeed_on_exact_data_and_differ_in_their_noisy_errors() {
    let config = scene_study(fixture("figure6_noisy.ron"), 3);
    let mut runner = TrialRunner::new(&config).expect("valid");
    let mut summary = Summary::default();
    let mut noisy_errors = Vec::new();
    for i in 0..config.trials {
        let rows = runner.run(i);
        assert!(rows[0].ok, "{:?}", rows[0]);
        for r in &rows {
            assert_eq!(r.object, ObjectKind::Scene);
            summary.add(r);
            if r.record == Record::Localization && r.label == "global" && r.noise > 0.0 {
                assert_eq!(r.noise, 0.002);
                noisy_errors.push(r.e0);
            }
        }
    }
    let global_exact = &summary
        .localization
        .iter()
        .find(|e| e.0 == ("global".to_string(), false))
        .expect("exact global")
        .1;
    assert_eq!(global_exact.successes, 3);
    assert_eq!(
        summary.objects.keys().copied().collect::<Vec<_>>(),
        ["scene"]
    );
    // Each trial reads its own noise.
    assert_eq!(noisy_errors.len(), 3);
    assert!(noisy_errors[0] != noisy_errors[1] && noisy_errors[1] != noisy_errors[2]);
    // Same study seed, same rows; another seed, other noise.
    let again = TrialRunner::new(&config).expect("valid").run(1);
    let other = TrialRunner::new(&StudyConfig {
        seed: 2,
        ..config.clone()
    })
    .expect("valid")
    .run(1);
    let global_noisy = |rows: &[rollgrasp_study::Row]| {
        rows.iter()
            .find(|r| r.label == "global" && r.noise > 0.0)
            .map(|r| r.e0)
            .expect("a noisy global row")
    };
    assert_eq!(global_noisy(&again), noisy_errors[1]);
    assert_ne!(global_noisy(&other), noisy_errors[1]);
}

#[test]
fn the_manifest_holds_the_scene_and_reads_back() {
    for scene in [fixture("figure6_noisy.ron"), fixture("figure6_fused.ron")] {
        let manifest = Manifest {
            config: scene_study(scene, 10),
            shard: Shard { index: 1, count: 2 },
        };
        let text = manifest.to_ron_string().expect("writes");
        let back = Manifest::from_ron_str(&text, "study.ron").unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(back, manifest, "{text}");
    }
    // A manifest of random scenes says nothing of a scene (and older manifests still load).
    let random = Manifest {
        config: StudyConfig::default(),
        shard: Shard::WHOLE,
    };
    let text = random.to_ron_string().expect("writes");
    assert!(!text.contains("scene"), "{text}");
    assert_eq!(Manifest::from_ron_str(&text, "m").expect("reads"), random);
}

#[test]
fn a_refused_scene_is_an_error_before_any_trial() {
    // A finger that cannot be built.
    let mut bad_shape = Scene::figure6();
    bad_shape.fingers.0 = rollgrasp_geometry::ShapeSpec::Disk { radius: -0.4 };
    // Samples so far apart that the readings cannot be unwrapped.
    let mut sparse = Scene::figure6();
    sparse.sensing.interval = 1.5;
    for (scene, needle) in [(bad_shape, "fingers.0"), (sparse, "unwrapped")] {
        let config = scene_study(scene, 50);
        let e = check_scene(&config, "my_scene.ron").expect_err("refused");
        let text = e.to_string();
        assert!(matches!(e, StudyError::Scene { .. }), "{e:?}");
        assert!(
            text.contains("my_scene.ron") && text.contains(needle),
            "{text}"
        );
        let mut rows = 0;
        let result = run_trials(
            &config,
            Shard::WHOLE,
            Some(1),
            |_| {
                rows += 1;
                Ok::<(), StudyError>(())
            },
            || {},
        );
        assert!(matches!(result, Err(StudyError::Scene { .. })));
        assert_eq!(rows, 0, "no trial ran");
    }
    // Random scenes have nothing to check.
    assert!(check_scene(&StudyConfig::default(), "x").is_ok());
}
