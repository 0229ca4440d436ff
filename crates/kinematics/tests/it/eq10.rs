//! The property suite of equation (10): random objects (ellipses and smooth splines
//! with mild concave parts), random disk and ellipse fingers, random `Constant`, `Sine` and
//! `Steps` profiles, both motion models. For every case the simulator accepts:
//!
//! * along the integrated (ODE) path, for each finger,
//!   `Phi_alpha(u0, u1) - Phi_beta(s0, s1) + (theta(t1) - theta(t0)) = theta_object(t1) - theta_object(t0)`
//!   within 1e-8 rad (and within 1e-11 along the exact path);
//! * the integrated path agrees with the exact configurations within 1e-8 of the perimeter;
//! * `s(t) = s0 - (u(t) - u0)`;
//! * integrating back in time from the integrated end returns to the start within 1e-9;
//! * an accepted motion is valid at every point of a denser time grid (contact condition,
//!   penetration within the collision tolerance, fingers apart): the checks along the motion
//!   miss nothing between their own check points.
//!
//! Both ODE runs use rtol = atol = 1e-13, since the round trip adds the two runs' errors. The
//! spline objects' curvature has corners at the knots (a C2 cubic's third derivative jumps);
//! the ODE path stops and restarts wherever a contact crosses one, since a Dop853 step across
//! a corner is only second-order accurate and its error estimate can miss it (without the
//! stops, the knot-crossing case below is off by 2.4e-8).
//!
//! Cases that break the contact condition or collide are rejected by the simulator with an
//! error; they are counted and printed (`cargo test -- --nocapture`), and the ODE path must
//! reject them too. The case count comes from `PROPTEST_CASES` (default 48 here);
//! `cargo xtask proptest --cases N` sets it and runs this module alone
//! (`cargo test -p rollgrasp-kinematics --test it -- eq10::`).

use crate::eq10_residuals;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestCaseError, TestRng, TestRunner};
use rollgrasp_geometry::{Curve, Finger, Hand, Shape, ShapeSpec};
use rollgrasp_kinematics::{Initial, KinematicsError, Motion, Profile, Rolling, RollingOptions};
use rollgrasp_test_support::hands::{disk, shape};
use std::cell::Cell;
use std::f64::consts::TAU;

#[derive(Debug, Clone)]
enum ObjectSpec {
    Ellipse(f64, f64),
    /// Radii of a star-shaped spline at evenly spaced angles.
    Spline(Vec<f64>),
}

#[derive(Debug, Clone)]
enum FingerSpec {
    Disk(f64),
    Ellipse(f64, f64),
}

#[derive(Debug, Clone)]
struct Case {
    object: ObjectSpec,
    fingers: (FingerSpec, FingerSpec),
    s: f64,
    s_bar_offset: f64,
    u: f64,
    u_bar: f64,
    theta_object: f64,
    gripper: bool,
    profiles: (Profile, Profile, Profile),
    duration: f64,
    samples: usize,
}

fn object_strategy() -> impl Strategy<Value = ObjectSpec> {
    prop_oneof![
        (1.0..2.5f64, 0.7..1.6f64).prop_map(|(a, b)| ObjectSpec::Ellipse(a, b)),
        // A circle of radius 1.5 with a few harmonics: mild bumps and dents, some concave.
        (
            8usize..13,
            0.0..0.2f64,
            2usize..5,
            0.0..TAU,
            0.0..0.06f64,
            5usize..7,
        )
            .prop_map(|(n, a1, k1, p1, a2, k2)| {
                let radii = (0..n)
                    .map(|i| {
                        let th = TAU * i as f64 / n as f64;
                        1.5 * (1.0 + a1 * (k1 as f64 * th + p1).cos() + a2 * (k2 as f64 * th).sin())
                    })
                    .collect();
                ObjectSpec::Spline(radii)
            }),
    ]
}

fn finger_strategy() -> impl Strategy<Value = FingerSpec> {
    prop_oneof![
        (0.2..1.0f64).prop_map(FingerSpec::Disk),
        (0.2..0.6f64, 0.15..0.5f64).prop_map(|(a, b)| FingerSpec::Ellipse(a, b)),
    ]
}

fn profile_strategy() -> impl Strategy<Value = Profile> {
    prop_oneof![
        (-1.0..1.0f64).prop_map(Profile::Constant),
        (-0.8..0.8f64, 0.0..0.5f64, 0.1..1.0f64, 0.0..TAU).prop_map(|(m, a, f, p)| Profile::Sine {
            mean: m,
            amplitude: a,
            frequency: f,
            phase: p,
        }),
        prop::collection::vec((0.15..0.9f64, -1.0..1.0f64), 1..4)
            .prop_map(|steps| Profile::Steps(steps.into())),
    ]
}

fn case_strategy() -> impl Strategy<Value = Case> {
    (
        object_strategy(),
        (finger_strategy(), finger_strategy()),
        (
            0.0..1.0f64,
            0.35..0.65f64,
            0.0..1.0f64,
            0.0..1.0f64,
            -3.0..3.0f64,
        ),
        any::<bool>(),
        (profile_strategy(), profile_strategy(), profile_strategy()),
        (0.5..2.0f64, 4usize..10),
    )
        .prop_map(
            |(object, fingers, (s, off, u, ub, th), gripper, profiles, (d, n))| Case {
                object,
                fingers,
                s,
                s_bar_offset: off,
                u,
                u_bar: ub,
                theta_object: th,
                gripper,
                profiles,
                duration: d,
                samples: n,
            },
        )
}

fn build_finger(f: &FingerSpec) -> Shape {
    match f {
        FingerSpec::Disk(r) => disk(*r),
        FingerSpec::Ellipse(a, b) => shape(ShapeSpec::Ellipse { a: *a, b: *b }),
    }
}

fn build(case: &Case) -> Result<Rolling, KinematicsError> {
    let object = match &case.object {
        ObjectSpec::Ellipse(a, b) => shape(ShapeSpec::Ellipse { a: *a, b: *b }),
        ObjectSpec::Spline(radii) => {
            let n = radii.len();
            // A star-shaped counter-clockwise spline.
            let points: Vec<(f64, f64)> = radii
                .iter()
                .enumerate()
                .map(|(i, r)| {
                    let th = TAU * i as f64 / n as f64;
                    (r * th.cos(), r * th.sin())
                })
                .collect();
            shape(ShapeSpec::ClosedSpline { points })
        }
    };
    let finger = build_finger(&case.fingers.0);
    let finger_bar = build_finger(&case.fingers.1);
    let l = object.perimeter();
    let initial = Initial {
        s: case.s * l,
        s_bar: (case.s + case.s_bar_offset) * l,
        u: case.u * finger.perimeter(),
        u_bar: case.u_bar * finger_bar.perimeter(),
        theta_object: case.theta_object,
    };
    let (w, wb, wo) = case.profiles.clone();
    let motion = if case.gripper {
        Motion::Gripper {
            omega: w,
            omega_bar: wb,
        }
    } else {
        Motion::Prescribed {
            omega: w,
            omega_bar: wb,
            omega_object: wo,
        }
    };
    Rolling::new(
        Hand {
            object,
            finger,
            finger_bar,
        },
        initial,
        motion,
        RollingOptions::default(),
    )
}

fn is_motion_failure(e: &KinematicsError) -> bool {
    matches!(
        e.cause(),
        KinematicsError::ContactLost { .. }
            | KinematicsError::FingerObjectCollision { .. }
            | KinematicsError::FingerFingerCollision { .. }
            | KinematicsError::Singular { .. }
    )
}

fn failure_time(e: &KinematicsError) -> f64 {
    match e.cause() {
        KinematicsError::ContactLost { t, .. }
        | KinematicsError::FingerObjectCollision { t, .. }
        | KinematicsError::FingerFingerCollision { t, .. }
        | KinematicsError::Singular { t, .. } => *t,
        _ => f64::NAN,
    }
}

/// ODE tolerances of the suite (see the module docs).
const TOL: f64 = 1e-13;
/// Intervals of the dense validity pass over each accepted motion.
const DENSE: usize = 60;

#[derive(Default)]
struct Counts {
    accepted: Cell<usize>,
    rejected_at_start: Cell<usize>,
    rejected_in_motion: Cell<usize>,
}

fn bump(c: &Cell<usize>) {
    c.set(c.get() + 1);
}

fn check_case(case: &Case, counts: &Counts) -> Result<(), TestCaseError> {
    let rolling = match build(case) {
        Ok(r) => r,
        Err(e) => {
            prop_assert!(is_motion_failure(&e), "unexpected error at the start: {e}");
            prop_assert_eq!(failure_time(&e), 0.0);
            bump(&counts.rejected_at_start);
            return Ok(());
        }
    };
    let n = case.samples;
    let times: Vec<f64> = (0..=n)
        .map(|k| case.duration * k as f64 / n as f64)
        .collect();
    let exact = match rolling.exact(&times) {
        Ok(x) => x,
        Err(e) => {
            prop_assert!(is_motion_failure(&e), "unexpected error in motion: {e}");
            let t = failure_time(&e);
            prop_assert!(t > 0.0 && t <= case.duration, "failure time {t}");
            // The ODE path must refuse the same motion (unless the failure is at the very end,
            // where tolerances may decide).
            let ode = rolling.integrate(&times, TOL, TOL);
            if t < case.duration - 1e-6 {
                let eo = ode.err();
                prop_assert!(
                    eo.is_some(),
                    "exact path failed at {t} ({e}), ODE path did not"
                );
                if let Some(eo) = eo {
                    prop_assert!(is_motion_failure(&eo), "ODE error {eo}");
                }
            }
            bump(&counts.rejected_in_motion);
            return Ok(());
        }
    };
    // An accepted motion is valid all along, not only where the simulator checked it: an
    // independent, denser pass in time finds no contact loss, penetration or finger contact.
    let opts = rolling.options();
    let depth_tol = opts.collision_tolerance * rolling.hand().object.perimeter();
    let dense: Vec<f64> = (0..=DENSE)
        .map(|k| case.duration * k as f64 / DENSE as f64)
        .collect();
    let dense_states = rolling.exact(&dense);
    prop_assert!(
        dense_states.is_ok(),
        "the same motion fails on a denser grid: {:?}",
        dense_states.as_ref().err()
    );
    for st in dense_states.unwrap_or_default() {
        for k in rolling.relative_curvatures(&st) {
            prop_assert!(
                k > opts.contact_margin,
                "t = {}: relative curvature {k}",
                st.t
            );
        }
        for c in rolling.object_clearances(&st) {
            prop_assert!(
                c >= -depth_tol,
                "t = {}: penetration {} unreported",
                st.t,
                -c
            );
        }
        let gap = rolling.finger_gap(&st);
        prop_assert!(gap > opts.min_finger_gap, "t = {}: finger gap {gap}", st.t);
    }
    let ode = rolling.integrate(&times, TOL, TOL);
    prop_assert!(
        ode.is_ok(),
        "exact path valid, ODE path failed: {:?}",
        ode.as_ref().err()
    );
    let ode = ode.unwrap_or_default();
    let l = rolling.hand().object.perimeter();
    let initial_state = exact[0];
    for (a, b) in exact.iter().zip(&ode) {
        prop_assert_eq!(a.t, b.t);
        prop_assert!(
            (a.u - b.u).abs() <= 1e-8 * l,
            "t = {}: u {} vs {}",
            a.t,
            a.u,
            b.u
        );
        prop_assert!(
            (a.u_bar - b.u_bar).abs() <= 1e-8 * l,
            "t = {}: u_bar {} vs {}",
            a.t,
            a.u_bar,
            b.u_bar
        );
        for st in [a, b] {
            prop_assert!(
                (st.s - (initial_state.s - (st.u - initial_state.u))).abs()
                    <= 1e-12 * (1.0 + st.s.abs())
            );
            prop_assert!(
                (st.s_bar - (initial_state.s_bar - (st.u_bar - initial_state.u_bar))).abs()
                    <= 1e-12 * (1.0 + st.s_bar.abs())
            );
        }
        for r in eq10_residuals(&rolling, &ode[0], b) {
            prop_assert!(
                r.abs() <= 1e-8,
                "ODE path, t = {}: eq. (10) residual {r:e}",
                b.t
            );
        }
        for r in eq10_residuals(&rolling, &exact[0], a) {
            prop_assert!(
                r.abs() <= 1e-11,
                "exact path, t = {}: eq. (10) residual {r:e}",
                a.t
            );
        }
    }
    for w in ode.windows(2) {
        for r in eq10_residuals(&rolling, &w[0], &w[1]) {
            prop_assert!(
                r.abs() <= 1e-8,
                "ODE path, [{}, {}]: residual {r:e}",
                w[0].t,
                w[1].t
            );
        }
    }
    // Back in time from the integrated end to t = 0.
    let end = ode[ode.len() - 1];
    let back_times: Vec<f64> = times.iter().rev().skip(1).copied().collect();
    let back = rolling.integrate_from(&end, &back_times, TOL, TOL);
    prop_assert!(
        back.is_ok(),
        "backward integration failed: {:?}",
        back.as_ref().err()
    );
    let back = back.unwrap_or_default();
    let start = back[back.len() - 1];
    prop_assert_eq!(start.t, 0.0);
    prop_assert!(
        (start.u - initial_state.u).abs() <= 1e-9,
        "back to u {} from {}",
        start.u,
        initial_state.u
    );
    prop_assert!(
        (start.u_bar - initial_state.u_bar).abs() <= 1e-9,
        "back to u_bar {} from {}",
        start.u_bar,
        initial_state.u_bar
    );
    prop_assert!((start.theta_object - initial_state.theta_object).abs() <= 1e-9);
    bump(&counts.accepted);
    Ok(())
}

#[test]
fn equation_10_property_suite() {
    let cases = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(48);
    let config = Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    };
    // Seeded: the same cases on every run and machine.
    let rng = TestRng::deterministic_rng(RngAlgorithm::ChaCha);
    let mut runner = TestRunner::new_with_rng(config, rng);
    let counts = Counts::default();
    let result = runner.run(&case_strategy(), |case| check_case(&case, &counts));
    eprintln!(
        "equation (10) suite: {} cases accepted and checked, {} rejected at the start, {} rejected in motion",
        counts.accepted.get(),
        counts.rejected_at_start.get(),
        counts.rejected_in_motion.get()
    );
    if let Err(e) = result {
        panic!("{e}");
    }
    // The generator is tuned so that most motions are valid: a suite that only ever rejects
    // would test nothing.
    assert!(
        counts.accepted.get() * 4 >= cases as usize,
        "too few valid cases: {}",
        counts.accepted.get()
    );
}

/// A case of the suite where finger 2's object contact crosses a knot of the spline inside one
/// long Dop853 step: the ODE path must stop at the knot to stay within the suite's bounds.
#[test]
fn knot_crossing_inside_one_ode_step() {
    let case = Case {
        object: ObjectSpec::Spline(vec![
            1.7478051364080303,
            1.5426223634536609,
            1.2258527942967559,
            1.626809927591753,
            1.6957743603406275,
            1.2521948635919695,
            1.4573776365463391,
            1.7741472057032441,
            1.373190072408247,
            1.3042256396593723,
        ]),
        fingers: (
            FingerSpec::Ellipse(0.509258997786088, 0.1721273434008477),
            FingerSpec::Disk(0.893328073880485),
        ),
        s: 0.022322414411283558,
        s_bar_offset: 0.537454123549217,
        u: 0.3090354877300969,
        u_bar: 0.8800867916774121,
        theta_object: 0.0,
        gripper: false,
        profiles: (
            Profile::Sine {
                mean: 0.0,
                amplitude: 0.0,
                frequency: 0.1,
                phase: 0.0,
            },
            Profile::Sine {
                mean: -0.6576772837389547,
                amplitude: 0.4703894797100079,
                frequency: 0.637229987900322,
                phase: 6.227396058866382,
            },
            Profile::Steps(vec![(0.15, 0.8498439459817652)].into()),
        ),
        duration: 1.5038831747584185,
        samples: 7,
    };
    let counts = Counts::default();
    if let Err(e) = check_case(&case, &counts) {
        panic!("{e}");
    }
    assert_eq!(counts.accepted.get(), 1, "the case must be a valid motion");
}

/// A case of the suite (one in 6,000): a disk rolls into a tightening dent and dips into
/// the object right beside its contact (depth 10 times the tolerance at the end), inside the
/// contact's basin, while the clearance of the boundary outside the basin is 1.8. Watching the
/// basin's points catches it: both paths must stop it.
#[test]
fn dip_beside_the_contact_is_a_collision() {
    let case = Case {
        object: ObjectSpec::Spline(vec![
            1.2627679715642501,
            1.5450232002567597,
            1.6729928369348146,
            1.2385199939792413,
            1.6553327347286189,
            1.5750570018427177,
            1.2278435058030803,
            1.7999121940722143,
            1.3623354419761948,
            1.3945304385853396,
            1.765684680256768,
        ]),
        fingers: (FingerSpec::Disk(0.2), FingerSpec::Disk(0.9050959918631504)),
        s: 0.1196837456113064,
        s_bar_offset: 0.47246723870216967,
        u: 0.0,
        u_bar: 0.0,
        theta_object: 0.0,
        gripper: false,
        profiles: (
            Profile::Constant(0.0),
            Profile::Steps(
                vec![
                    (0.8959423259973115, 0.7558350766660203),
                    (0.15, -0.3096132835256637),
                ]
                .into(),
            ),
            Profile::Constant(0.6505627028978956),
        ),
        duration: 1.4670523621189457,
        samples: 4,
    };
    let counts = Counts::default();
    if let Err(e) = check_case(&case, &counts) {
        panic!("{e}");
    }
    assert_eq!(
        counts.rejected_in_motion.get(),
        1,
        "the motion must be refused"
    );
    let rolling = build(&case).expect("valid at the start");
    let err = rolling.exact(&[case.duration]).expect_err("a collision");
    let &KinematicsError::FingerObjectCollision { t, finger, .. } = err.cause() else {
        panic!("unexpected error {err}");
    };
    assert_eq!(finger, Finger::Second);
    let tol = rolling.options().collision_tolerance * rolling.hand().object.perimeter();
    let before = rolling
        .exact(&[t * (1.0 - 1e-9)])
        .expect("valid just before");
    let c = rolling.object_clearances(&before[0])[1];
    assert!(
        c < 0.0 && c > -tol * (1.0 + 1e-6),
        "clearance {c} just before t = {t}"
    );
}
