//! Input validation, the residuals and their Jacobian, and the observability warnings.

use crate::common::scenes as common;
use rollgrasp_estimation::{
    GridOptions, LeastSquaresProblem, LocalizationError, LocalizationProblem, LocalizationWarning,
    LocalizeOptions, Localizer, MultiStartOptions, NoiseModel, Sample, SingleStartOptions,
    Strategy, check_jacobian,
};
use rollgrasp_geometry::{Curve, ShapeSpec};
use rollgrasp_test_support::hands::{disk, shape};

fn run(
    scene: &common::Scene,
    samples: &[Sample],
    strategy: Strategy,
) -> Result<rollgrasp_estimation::Localization, LocalizationError> {
    Localizer::new(LocalizeOptions::new(strategy))?.localize(&scene.hand, samples)
}

/// [`Strategy::Global`] with its default settings.
fn global() -> Strategy {
    Strategy::Global(GridOptions::default())
}

#[test]
fn too_few_samples_is_an_error() {
    let scene = common::figure6();
    let samples = common::samples(&scene).expect("valid");
    let err = run(&scene, &samples[..2], global()).expect_err("two samples");
    assert_eq!(err, LocalizationError::TooFewSamples { count: 2 });
    assert!(err.to_string().contains("at least 3 samples"), "{err}");
}

#[test]
fn non_finite_values_name_the_sample_and_field() {
    let scene = common::figure6();
    let clean = common::samples(&scene).expect("valid");
    type Spoil = fn(&mut Sample);
    let cases: [(&str, Spoil); 5] = [
        ("t", |s| s.t = f64::NAN),
        ("u", |s| s.u = f64::INFINITY),
        ("u_bar", |s| s.u_bar = f64::NAN),
        ("theta", |s| s.theta = f64::NEG_INFINITY),
        ("theta_bar", |s| s.theta_bar = f64::NAN),
    ];
    for (field, spoil) in cases {
        let mut samples = clean.clone();
        spoil(&mut samples[5]);
        let err = run(&scene, &samples, global()).expect_err("non-finite");
        match &err {
            LocalizationError::NonFinite {
                index, field: f, ..
            } => {
                assert_eq!((*index, *f), (5, field));
            }
            other => panic!("unexpected error {other:?}"),
        }
        assert!(
            err.to_string().starts_with(&format!("sample 5: {field} ")),
            "{err}"
        );
    }
}

#[test]
fn times_must_strictly_increase() {
    let scene = common::figure6();
    let mut samples = common::samples(&scene).expect("valid");
    samples[7].t = samples[6].t;
    let err = run(&scene, &samples, global()).expect_err("repeated time");
    assert!(
        matches!(err, LocalizationError::TimeNotIncreasing { index: 7, .. }),
        "{err:?}"
    );
    assert!(err.to_string().contains("sample 7"), "{err}");
}

#[test]
fn a_disk_cannot_be_localized() {
    let mut scene = common::figure6();
    scene.hand.object = disk(1.5);
    let samples = common::samples(&scene).expect("valid on a disk");
    let err = run(&scene, &samples, global()).expect_err("disk");
    assert!(
        matches!(err, LocalizationError::ConstantCurvature { .. }),
        "{err:?}"
    );
    assert!(err.to_string().contains("cannot be localized"), "{err}");
}

#[test]
fn no_rolling_at_all_is_an_error() {
    let scene = common::figure6();
    let samples: Vec<Sample> = (0..5)
        .map(|k| Sample {
            t: k as f64,
            u: 0.3,
            u_bar: 1.2,
            theta: 0.0,
            theta_bar: 0.0,
            offset: None,
        })
        .collect();
    let err = run(&scene, &samples, global()).expect_err("no rolling");
    assert_eq!(err, LocalizationError::NoRolling);
}

#[test]
fn noise_levels_at_the_ends_of_their_range_give_a_finite_uncertainty() {
    // The equations are weighted by inverse variances and the information matrix multiplies
    // them again: at the ends of the range every number stays finite.
    let scene = common::figure6();
    let samples = common::samples(&scene).expect("valid");
    for level in [
        *rollgrasp_estimation::NOISE_LEVELS.start(),
        *rollgrasp_estimation::NOISE_LEVELS.end(),
    ] {
        let options = LocalizeOptions::new(global()).with_noise(NoiseModel::new(level, level));
        let found = Localizer::new(options)
            .and_then(|mut localizer| localizer.localize(&scene.hand, &samples))
            .expect("a noise level inside the range");
        let (a, b) = found.std.expect("an uncertainty");
        assert!(
            a.is_finite() && b.is_finite() && a > 0.0 && b > 0.0,
            "{a} {b}"
        );
    }
}

#[test]
fn invalid_options_are_errors() {
    let scene = common::figure6();
    let samples = common::samples(&scene).expect("valid");
    let bad = |options: LocalizeOptions| {
        Localizer::new(options)
            .and_then(|mut localizer| localizer.localize(&scene.hand, &samples))
            .expect_err("invalid option")
    };
    let grid = GridOptions::default();
    let base = LocalizeOptions::new(global());
    let cases = [
        (base.with_noise(NoiseModel::new(-1.0, 0.0)), "noise.u"),
        (base.with_noise(NoiseModel::new(1e-300, 0.0)), "noise.u"),
        (base.with_noise(NoiseModel::new(0.01, 1e60)), "noise.theta"),
        (
            base.with_noise(NoiseModel::new(0.0, f64::NAN)),
            "noise.theta",
        ),
        (
            base.with_strategy(Strategy::Global(grid.with_size(2))),
            "grid_size",
        ),
        (
            base.with_strategy(Strategy::Global(grid.with_resolution(0.0))),
            "grid_resolution",
        ),
        (
            base.with_strategy(Strategy::Global(grid.with_max_refine(0))),
            "max_refine",
        ),
        (
            base.with_strategy(Strategy::MultiStart(MultiStartOptions::new(0, 1))),
            "starts",
        ),
        (
            base.with_strategy(Strategy::SingleStart(SingleStartOptions::new(
                Some((f64::NAN, 1.0)),
                1,
            ))),
            "guess.s0",
        ),
    ];
    for (options, name) in cases {
        match bad(options) {
            LocalizationError::InvalidOption { option, .. } => assert_eq!(option, name),
            other => panic!("{name}: unexpected {other:?}"),
        }
    }
    // A strategy changed on a localizer is checked the same way, and a refused one leaves the
    // localizer as it was.
    let mut localizer = Localizer::new(base).expect("options");
    let e = localizer
        .set_strategy(Strategy::MultiStart(MultiStartOptions::new(0, 1)))
        .expect_err("zero starts");
    assert!(
        matches!(
            e,
            LocalizationError::InvalidOption {
                option: "starts",
                ..
            }
        ),
        "{e:?}"
    );
    assert_eq!(localizer.options().strategy, global());
}

#[test]
fn residuals_vanish_at_the_truth_and_the_jacobian_matches_differences() {
    let mut scene = common::figure6();
    // Non-disk fingers, so that the finger curvature terms are exercised too.
    scene.hand.finger = shape(ShapeSpec::Ellipse { a: 0.5, b: 0.35 });
    scene.hand.finger_bar = shape(ShapeSpec::Ellipse { a: 0.45, b: 0.4 });
    scene.u0 = 0.3;
    scene.u0_bar = 1.1;
    let samples = common::samples(&scene).expect("valid");
    let mut problem = LocalizationProblem::new(&scene.hand, &samples).expect("problem");
    assert_eq!(problem.num_equations(), samples.len() - 1);
    let mut r = vec![0.0; problem.num_residuals()];
    problem.residuals(&[scene.s0, scene.s0_bar], &mut r);
    let worst = r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(worst < 1e-11, "largest residual at the truth {worst}");
    // Positions are periodic: one lap later gives the same residuals.
    let l = scene.hand.object.perimeter();
    let mut r2 = vec![0.0; r.len()];
    problem.residuals(&[scene.s0 + l, scene.s0_bar - 2.0 * l], &mut r2);
    for (a, b) in r.iter().zip(&r2) {
        assert!((a - b).abs() < 1e-11);
    }
    let mut rng = common::rng(11);
    for _ in 0..20 {
        use rand::Rng;
        let x = [rng.random_range(0.0..l), rng.random_range(0.0..l)];
        let check = check_jacobian(&mut problem, &x, 1e-6).expect("check");
        assert!(check.passes(1e-6), "at {x:?}: {check:?}");
        assert!(
            (problem.cost(x[0], x[1]) - {
                problem.residuals(&x, &mut r);
                r.iter().map(|v| v * v).sum::<f64>()
            })
            .abs()
                < 1e-12
        );
    }
}

#[test]
fn wrapped_and_unwrapped_readings_give_the_same_answer() {
    let scene = common::figure6();
    let wrapped = common::samples(&scene).expect("valid");
    let lf = scene.hand.finger.perimeter();
    // The second finger turns fast: its readings wrap past 0 several times.
    let wraps = wrapped
        .windows(2)
        .filter(|w| (w[1].u_bar - w[0].u_bar).abs() > 0.5 * lf)
        .count();
    assert!(wraps >= 1, "the fixture should exercise wrapping");
    // Unwrap by hand and shift by whole laps: the same measurement.
    let mut unwrapped = wrapped.clone();
    for k in 1..unwrapped.len() {
        let step = rollgrasp_geometry::shortest_step(wrapped[k - 1].u, wrapped[k].u, lf);
        unwrapped[k].u = unwrapped[k - 1].u + step;
        let step = rollgrasp_geometry::shortest_step(wrapped[k - 1].u_bar, wrapped[k].u_bar, lf);
        unwrapped[k].u_bar = unwrapped[k - 1].u_bar + step;
    }
    for s in unwrapped.iter_mut() {
        s.u += 3.0 * lf;
    }
    let a = run(&scene, &wrapped, global()).expect("wrapped");
    let b = run(&scene, &unwrapped, global()).expect("unwrapped");
    let l = a.perimeter;
    assert!(common::placement_error((a.s0, a.s0_bar), (b.s0, b.s0_bar), l) < 1e-9 * l);
    assert!(common::error_to_truth(&scene, a.s0, a.s0_bar) < 1e-9 * l);
}

#[test]
fn single_start_near_the_truth_converges_to_it() {
    let scene = common::figure6();
    let samples = common::samples(&scene).expect("valid");
    let guess = (scene.s0 + 0.1, scene.s0_bar - 0.1);
    let found = run(
        &scene,
        &samples,
        Strategy::SingleStart(SingleStartOptions::new(Some(guess), 0)),
    )
    .expect("localizes");
    assert_eq!(found.reports.len(), 1);
    assert!(found.reports[0].termination.is_converged());
    assert!(common::error_to_truth(&scene, found.s0, found.s0_bar) < 1e-9 * found.perimeter);
    assert_eq!(Strategy::default(), global());
    // The warm start is the same solve, whatever the localizer's strategy.
    let mut localizer = Localizer::new(LocalizeOptions::new(global())).expect("options");
    let near = localizer
        .localize_near(&scene.hand, &samples, guess)
        .expect("localizes");
    assert_eq!(near, found);
    let e = localizer
        .localize_near(&scene.hand, &samples, (f64::NAN, 1.0))
        .expect_err("a NaN guess");
    assert!(
        matches!(
            e,
            LocalizationError::InvalidOption {
                option: "guess.s0",
                ..
            }
        ),
        "{e:?}"
    );
}

#[test]
fn nearly_disk_objects_and_little_rolling_are_flagged() {
    let mut scene = common::figure6();
    scene.hand.object = shape(ShapeSpec::Ellipse { a: 1.5, b: 1.48 });
    let samples = common::samples(&scene).expect("valid");
    let found = run(&scene, &samples, global()).expect("localizes");
    assert!(
        found
            .warnings
            .iter()
            .any(|w| matches!(w, LocalizationWarning::NearlyConstantCurvature { .. })),
        "{:?}",
        found.warnings
    );

    // Figure 6 with the first finger barely rolling: it turns with the object.
    let mut scene = common::figure6();
    scene.omega = scene.omega_object - 0.01;
    let samples = common::samples(&scene).expect("valid");
    let found = run(&scene, &samples, global()).expect("localizes");
    assert!(
        found
            .warnings
            .iter()
            .any(|w| matches!(w, LocalizationWarning::LittleRolling { finger: 1, .. })),
        "{:?}",
        found.warnings
    );
    for w in &found.warnings {
        assert!(!w.to_string().is_empty());
    }

    // The plain Figure 6 scene is well observed: no warning at all.
    let scene = common::figure6();
    let samples = common::samples(&scene).expect("valid");
    let found = run(&scene, &samples, global()).expect("localizes");
    assert!(found.warnings.is_empty(), "{:?}", found.warnings);
    let (a, b) = found.std.expect("an uncertainty");
    assert!(a.is_finite() && b.is_finite());
}

#[test]
fn same_answer_as_the_minpack_port() {
    use crate::common::lm as lm_common;
    use rollgrasp_estimation::{LevenbergMarquardt, Workspace};

    let scene = common::figure6();
    let samples = common::samples(&scene).expect("valid");
    let mut problem = LocalizationProblem::new(&scene.hand, &samples).expect("problem");
    for start in [(2.54, 6.31), (2.3, 6.6), (2.6, 6.2)] {
        let mut x = [start.0, start.1];
        let report = LevenbergMarquardt::new()
            .minimize_in_place(&mut problem, &mut x, &mut Workspace::new())
            .expect("solves");
        assert!(report.termination.is_converged());
        let (xm, cost, ok) = lm_common::Minpack::solve(problem.clone(), &[start.0, start.1]);
        assert!(ok, "the MINPACK port failed from {start:?}");
        assert!(cost < 1e-20 && report.final_cost < 1e-20);
        for (a, b) in x.iter().zip(&xm) {
            assert!((a - b).abs() < 1e-9, "from {start:?}: {x:?} vs {xm:?}");
        }
        assert!((x[0] - scene.s0).abs() < 1e-9 && (x[1] - scene.s0_bar).abs() < 1e-9);
    }
}

#[test]
fn a_finite_but_absurd_reading_is_an_error_naming_it_never_an_infinite_answer() {
    let scene = common::figure6();
    let mut samples = common::samples(&scene).expect("valid");
    samples[4].theta = 1e300;
    for strategy in [
        global(),
        Strategy::SingleStart(SingleStartOptions::new(Some((1.0, 4.0)), 1)),
        Strategy::MultiStart(MultiStartOptions::new(3, 1)),
    ] {
        match run(&scene, &samples, strategy) {
            Err(e @ LocalizationError::NonFiniteResult { .. }) => {
                assert_eq!(e.code(), "non_finite_result");
                let text = e.to_string();
                assert!(
                    text.contains("the largest is sample 4's theta = 1.000e300"),
                    "{text}"
                );
            }
            other => panic!("{strategy:?}: {other:?}"),
        }
    }
}

#[test]
fn absurd_noise_levels_are_an_error_naming_the_setting() {
    let scene = common::figure6();
    let samples = common::samples(&scene).expect("valid");
    let options = LocalizeOptions::new(global()).with_noise(NoiseModel::new(1e300, 1e300));
    match Localizer::new(options).and_then(|mut l| l.localize(&scene.hand, &samples)) {
        // Either refused up front or caught at the answer; never an infinite 1-sigma.
        Ok(found) => {
            assert!(found.cost.is_finite());
            if let Some((a, b)) = found.std {
                assert!(a.is_finite() && b.is_finite(), "{a} {b}");
            }
        }
        Err(e) => assert!(e.to_string().contains("noise"), "{e}"),
    }
}

#[test]
fn the_number_of_random_starts_is_capped() {
    let max = MultiStartOptions::MAX_STARTS;
    assert_eq!(max, 10_000);
    assert!(
        Localizer::new(LocalizeOptions::new(Strategy::MultiStart(
            MultiStartOptions::new(max, 1)
        )))
        .is_ok()
    );
    let err = Localizer::new(LocalizeOptions::new(Strategy::MultiStart(
        MultiStartOptions::new(max + 1, 1),
    )))
    .expect_err("above the cap");
    assert!(
        err.to_string().contains("starts") && err.to_string().contains("at most 10000"),
        "{err}"
    );
}

#[test]
fn only_the_rotation_since_the_first_sample_counts() {
    // A log may hold an encoder's absolute angle: adding a constant to every rotation of a
    // finger changes nothing.
    let scene = common::figure6();
    let samples = common::samples(&scene).expect("valid");
    let shifted: Vec<Sample> = samples
        .iter()
        .map(|s| Sample {
            theta: s.theta + 1.3,
            theta_bar: s.theta_bar - 40.0,
            ..*s
        })
        .collect();
    let a = run(&scene, &samples, global()).expect("localizes");
    let b = run(&scene, &shifted, global()).expect("localizes");
    let l = a.perimeter;
    assert!((a.s0 - b.s0).abs() < 1e-9 * l && (a.s0_bar - b.s0_bar).abs() < 1e-9 * l);
    assert!(
        (a.cost - b.cost).abs() <= 1e-12 + 1e-9 * a.cost,
        "{} {}",
        a.cost,
        b.cost
    );
}
