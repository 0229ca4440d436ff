//! The draw of random scenes.

use rollgrasp_study::{ObjectKind, StudyConfig, trial_scene, trial_seed};

#[test]
fn trial_seeds_differ_and_scenes_are_reproducible() {
    let c = StudyConfig::default();
    assert_ne!(trial_seed(1, 0), trial_seed(1, 1));
    assert_ne!(trial_seed(1, 0), trial_seed(2, 0));
    assert_eq!(trial_scene(&c, 5), trial_scene(&c, 5));
    assert_ne!(trial_scene(&c, 5).scene, trial_scene(&c, 6).scene);
    let trial = trial_scene(&c, 5);
    assert_eq!(trial.seed, trial_seed(c.seed, 5));
    assert_eq!(trial.scene.sensing.seed, trial.seed);
    assert!(c.noise_levels.contains(&trial.noise));
}

#[test]
fn most_drawn_scenes_can_be_rolled() {
    // The generator keeps fingers apart and contacts on the object: a scene the simulator
    // refuses is the exception (each one is still counted by the study).
    let config = StudyConfig::default();
    let n = 60;
    let mut kinds = [0; 2];
    let accepted = (0..n)
        .filter(|&i| {
            let trial = trial_scene(&config, i);
            kinds[usize::from(trial.object == ObjectKind::Spline)] += 1;
            trial
                .scene
                .build("trial")
                .and_then(|experiment| rollgrasp_sim::roll(&experiment))
                .is_ok()
        })
        .count();
    assert!(accepted * 100 >= 95 * n as usize, "{accepted} of {n}");
    // Both kinds of object are drawn.
    assert!(kinds[0] > 0 && kinds[1] > 0, "{kinds:?}");
}

#[test]
fn the_drawn_shapes_are_the_scenes_own() {
    // A trial hands the shapes its draw built to the scene's build: each must be the one its
    // scene describes.
    let config = StudyConfig::default();
    for i in 0..40 {
        let trial = trial_scene(&config, i);
        let specs = [
            &trial.scene.object,
            &trial.scene.fingers.0,
            &trial.scene.fingers.1,
        ];
        for (shape, spec) in trial.shapes.iter().zip(specs) {
            let shape = shape.as_ref().expect("random shapes build");
            assert_eq!(&shape.spec(), spec, "trial {i}");
        }
    }
}
