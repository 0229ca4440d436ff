//! Fused localization (equation 12 plus the measured finger offsets) on data from the exact
//! kinematics: the symmetries it keeps, its Jacobian, and its uncertainty.

use rollgrasp_estimation::{
    FusedOptions, FusedProblem, LeastSquaresProblem, LocalizationError, LocalizationProblem,
    LocalizeOptions, Localizer, NoiseModel, Sample, Strategy, check_jacobian, localize,
    localize_fused,
};
use rollgrasp_geometry::{Curve, Hand, ShapeSpec, periodic_distance, wrap};
use rollgrasp_kinematics::{Initial, Motion, Profile, Rolling, RollingOptions};
use rollgrasp_test_support::hands::{self, shape};

struct Data {
    hand: Hand,
    /// The samples without their offsets.
    samples: Vec<Sample>,
    offsets: Vec<(f64, f64)>,
    truth: (f64, f64),
}

impl Data {
    /// The samples with their offsets, as a measurements file with offsets gives them.
    fn with_offsets(&self) -> Vec<Sample> {
        self.samples
            .iter()
            .zip(&self.offsets)
            .map(|(s, &o)| Sample {
                offset: Some(o),
                ..*s
            })
            .collect()
    }
}

/// The ellipse fixture's scene: exact samples every 1/8 s for 2 s, with exact offsets.
fn ellipse() -> Data {
    let hand = Hand {
        finger_bar: shape(ShapeSpec::Ellipse { a: 0.5, b: 0.35 }),
        ..hands::ellipse()
    };
    let initial = Initial {
        s: 1.0,
        s_bar: 6.0,
        u: 0.0,
        u_bar: 0.3,
        theta_object: 0.3,
    };
    let motion = Motion::Prescribed {
        omega: Profile::Constant(0.6),
        omega_bar: Profile::Constant(1.1),
        omega_object: Profile::Constant(-0.3),
    };
    let rolling = Rolling::new(hand.clone(), initial, motion, RollingOptions::default())
        .expect("valid scene");
    let times: Vec<f64> = (0..=16).map(|k| k as f64 * 0.125).collect();
    let states = rolling.exact(&times).expect("rolls");
    let (l1, l2) = (hand.finger.perimeter(), hand.finger_bar.perimeter());
    let samples = states
        .iter()
        .map(|s| Sample {
            t: s.t,
            u: wrap(s.u, l1),
            u_bar: wrap(s.u_bar, l2),
            theta: s.theta - states[0].theta,
            theta_bar: s.theta_bar - states[0].theta_bar,
            offset: None,
        })
        .collect();
    let offsets = states
        .iter()
        .map(|s| {
            let o = rolling.offset(s);
            (o.x, o.y)
        })
        .collect();
    Data {
        hand,
        samples,
        offsets,
        truth: (initial.s, initial.s_bar),
    }
}

fn close(a: (f64, f64), b: (f64, f64), l: f64) -> bool {
    periodic_distance(a.0, b.0, l) < 1e-8 * l && periodic_distance(a.1, b.1, l) < 1e-8 * l
}

#[test]
fn fused_keeps_only_the_true_symmetries_of_an_ellipse() {
    let d = ellipse();
    let options = LocalizeOptions::default();
    let plain = localize(
        &d.hand.object,
        &d.hand.finger,
        &d.hand.finger_bar,
        &d.samples,
        &Strategy::Global,
        &options,
    )
    .expect("localizes");
    let l = plain.perimeter;
    assert_eq!(plain.equivalent, 4, "{:?}", plain.solutions);
    let fused = localize_fused(
        &d.hand.object,
        &d.hand.finger,
        &d.hand.finger_bar,
        &d.samples,
        &d.offsets,
        &FusedOptions::default(),
        &options,
    )
    .expect("localizes");
    assert_eq!(fused.equivalent, 2, "{:?}", fused.solutions);
    let (s, sb) = d.truth;
    let images = [(s, sb), (s + 0.5 * l, sb + 0.5 * l)];
    for image in images {
        assert!(
            fused
                .equivalents()
                .iter()
                .any(|p| close((p.s0, p.s0_bar), image, l)),
            "{image:?} missing from {:?}",
            fused.equivalents()
        );
    }
    // The two placements eq. (12) cannot tell apart but the offsets can: one finger moved by
    // half the perimeter. Their fused cost is far above the best.
    for bad in [(s + 0.5 * l, sb), (s, sb + 0.5 * l)] {
        if let Some(p) = fused
            .solutions
            .iter()
            .find(|p| close((p.s0, p.s0_bar), bad, l))
        {
            assert!(p.cost > 1e3 * (fused.cost + 1e-12), "{p:?}");
        }
    }
}

#[test]
fn fused_jacobian_matches_central_differences() {
    let d = ellipse();
    let mut problem = FusedProblem::new(
        &d.hand.object,
        &d.hand.finger,
        &d.hand.finger_bar,
        &d.with_offsets(),
        &LocalizeOptions {
            noise: NoiseModel {
                u: 0.01,
                theta: 0.01,
            },
            offset_noise: 0.01,
            ..LocalizeOptions::default()
        },
        Some(d.truth),
    )
    .expect("problem");
    assert_eq!(problem.num_residuals(), 16 + 2 * 17);
    for x in [[1.3, 5.1], [7.0, 0.2], [d.truth.0, d.truth.1]] {
        let check = check_jacobian(&mut problem, &x, 1e-6).expect("check");
        assert!(check.max_abs_error < 1e-6, "{x:?}: {check:?}");
    }
    // The predicted offsets at the truth are the measured ones.
    for k in [0, 7, 16] {
        let o = problem.predicted_offset(k, d.truth.0, d.truth.1);
        let m = d.offsets[k];
        assert!(
            (o.x - m.0).abs() < 1e-9 && (o.y - m.1).abs() < 1e-9,
            "{k}: {o:?} {m:?}"
        );
    }
}

#[test]
fn offsets_shrink_the_uncertainty() {
    let d = ellipse();
    let noise = NoiseModel {
        u: 0.002,
        theta: 0.001,
    };
    let options = LocalizeOptions {
        noise,
        ..LocalizeOptions::default()
    };
    let plain = localize(
        &d.hand.object,
        &d.hand.finger,
        &d.hand.finger_bar,
        &d.samples,
        &Strategy::Global,
        &options,
    )
    .expect("localizes");
    let fused = localize_fused(
        &d.hand.object,
        &d.hand.finger,
        &d.hand.finger_bar,
        &d.samples,
        &d.offsets,
        &FusedOptions {
            offset_noise: 0.002,
        },
        &options,
    )
    .expect("localizes");
    let (a, b) = plain.std.expect("plain std");
    let (fa, fb) = fused.std.expect("fused std");
    // More independent equations about the same two unknowns: never less certain.
    assert!(fa < a && fb < b, "plain {a:e} {b:e}, fused {fa:e} {fb:e}");
}

#[test]
fn fused_refuses_a_mismatched_offset_list() {
    let d = ellipse();
    let e = localize_fused(
        &d.hand.object,
        &d.hand.finger,
        &d.hand.finger_bar,
        &d.samples,
        &d.offsets[1..],
        &FusedOptions::default(),
        &LocalizeOptions::default(),
    )
    .expect_err("one offset short");
    assert!(e.to_string().contains("offsets"), "{e}");
}

#[test]
fn fused_runs_through_localize_and_solve_with_the_samples_offsets() {
    let d = ellipse();
    let samples = d.with_offsets();
    let options = LocalizeOptions {
        noise: NoiseModel {
            u: 0.002,
            theta: 0.001,
        },
        offset_noise: 0.002,
        ..LocalizeOptions::default()
    };
    assert_eq!(Strategy::for_samples(&samples), Strategy::Fused);
    assert_eq!(Strategy::for_samples(&d.samples), Strategy::Global);
    let through_localize = localize(
        &d.hand.object,
        &d.hand.finger,
        &d.hand.finger_bar,
        &samples,
        &Strategy::Fused,
        &options,
    )
    .expect("localizes");
    let through_fused = localize_fused(
        &d.hand.object,
        &d.hand.finger,
        &d.hand.finger_bar,
        &d.samples,
        &d.offsets,
        &FusedOptions {
            offset_noise: 0.002,
        },
        &options,
    )
    .expect("localizes");
    assert_eq!(through_localize, through_fused);
    assert_eq!(through_localize.equivalent, 2);

    let mut localizer = Localizer::new(options).expect("options");
    let mut problem = FusedProblem::new(
        &d.hand.object,
        &d.hand.finger,
        &d.hand.finger_bar,
        &samples,
        &options,
        None,
    )
    .expect("problem");
    let solved = localizer
        .solve(&mut problem, &Strategy::Fused)
        .expect("solves");
    assert_eq!(solved.s0, through_localize.s0);
    assert_eq!(solved.s0_bar, through_localize.s0_bar);
    // The other strategies on a fused problem solve equation (12) alone: four answers again.
    let plain = localizer
        .solve(&mut problem, &Strategy::Global)
        .expect("solves");
    assert_eq!(plain.equivalent, 4);
    // An equation-(12) problem has no offsets to fuse.
    let mut bare =
        LocalizationProblem::new(&d.hand.object, &d.hand.finger, &d.hand.finger_bar, &samples)
            .expect("problem");
    let e = localizer
        .solve(&mut bare, &Strategy::Fused)
        .expect_err("no offsets");
    assert!(e.to_string().contains("offsets"), "{e}");
}

#[test]
fn fused_names_the_first_sample_without_an_offset() {
    let d = ellipse();
    let mut samples = d.with_offsets();
    samples[5].offset = None;
    samples[9].offset = None;
    let e = localize(
        &d.hand.object,
        &d.hand.finger,
        &d.hand.finger_bar,
        &samples,
        &Strategy::Fused,
        &LocalizeOptions::default(),
    )
    .expect_err("sample 5 has no offset");
    assert_eq!(e, LocalizationError::MissingOffset { index: 5 });
    assert!(e.to_string().contains("sample 5"), "{e}");
    assert_eq!(Strategy::for_samples(&samples), Strategy::Global);
    samples[5].offset = Some((f64::NAN, 0.0));
    let e = localize(
        &d.hand.object,
        &d.hand.finger,
        &d.hand.finger_bar,
        &samples,
        &Strategy::Fused,
        &LocalizeOptions::default(),
    )
    .expect_err("NaN offset");
    assert!(
        e.to_string().contains("sample 5") && e.to_string().contains("offset.x"),
        "{e}"
    );
    let e = Localizer::new(LocalizeOptions {
        offset_noise: -1.0,
        ..LocalizeOptions::default()
    })
    .expect_err("negative offset noise");
    assert!(e.to_string().contains("noise.offset"), "{e}");
}

/// The pruned search against brute force: the fused cost on a grid four times finer than the
/// search's, refined from its best nodes, finds nothing better than the search's answer.
#[test]
fn fused_search_finds_the_minimum_a_dense_scan_finds() {
    let d = ellipse();
    let samples = d.with_offsets();
    for noise in [0.0, 0.003] {
        let options = LocalizeOptions {
            noise: NoiseModel {
                u: noise,
                theta: noise,
            },
            offset_noise: noise,
            ..LocalizeOptions::default()
        };
        let found = localize(
            &d.hand.object,
            &d.hand.finger,
            &d.hand.finger_bar,
            &samples,
            &Strategy::Fused,
            &options,
        )
        .expect("localizes");
        let m = 4 * found.grid_size.expect("grid");
        let l = found.perimeter;
        let problem = FusedProblem::new(
            &d.hand.object,
            &d.hand.finger,
            &d.hand.finger_bar,
            &samples,
            &options,
            Some((found.s0, found.s0_bar)),
        )
        .expect("problem");
        let mut nodes: Vec<(f64, f64, f64)> = Vec::with_capacity(m * m);
        for j in 0..m {
            for k in 0..m {
                let (a, b) = (l * j as f64 / m as f64, l * k as f64 / m as f64);
                nodes.push((problem.cost(a, b), a, b));
            }
        }
        nodes.sort_by(|x, y| x.0.total_cmp(&y.0));
        let mut refine = problem.clone();
        for &(_, a, b) in nodes.iter().take(8) {
            let solved = rollgrasp_estimation::LevenbergMarquardt::new()
                .minimize(&mut refine, &[a + l, b + l])
                .expect("refines");
            let cost = solved.report.final_cost;
            assert!(
                cost >= found.cost - 1e-9 * (1.0 + found.cost),
                "noise {noise}: the dense scan found {cost:e} at {:?}, the search {:e}",
                solved.x,
                found.cost
            );
        }
    }
}
