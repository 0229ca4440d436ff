//! The `Gripper` motion model: finger 1 pinned at the origin, finger 2 on the positive x-axis.

use crate::eq10_residuals;
use rollgrasp_geometry::{Curve, Hand, ShapeSpec};
use rollgrasp_kinematics::{
    Initial, KinematicsError, Motion, Profile, Rolling, RollingOptions, gripper_terms,
};
use rollgrasp_test_support::hands;
use std::f64::consts::PI;

/// The `ellipse` hand (semi-axes 2 and 1.2, disks of radius 0.4) with finger 1 an ellipse of
/// semi-axes `a` and `b`.
fn ellipse_hand(a: f64, b: f64) -> Hand {
    Hand {
        finger: hands::shape(ShapeSpec::Ellipse { a, b }),
        ..hands::ellipse()
    }
}

fn gripper(hand: Hand, initial: Initial) -> Rolling {
    let motion = Motion::Gripper {
        omega: Profile::Sine {
            mean: 0.3,
            amplitude: 0.2,
            frequency: 0.5,
            phase: 0.1,
        },
        omega_bar: Profile::Steps(vec![(0.7, -0.4), (1.0, 0.5)].into()),
    };
    Rolling::new(hand, initial, motion, RollingOptions::default()).expect("valid gripper scene")
}

fn initial() -> Initial {
    // Roughly opposite contacts, not quite antipodal; theta_object is ignored by Gripper.
    let l = hands::ellipse().object.perimeter();
    Initial {
        s: 0.3,
        s_bar: 0.5 * l + 0.4,
        u: 0.2,
        u_bar: 1.0,
        theta_object: 123.0,
    }
}

fn times() -> Vec<f64> {
    (0..=20).map(|k| 0.1 * k as f64).collect()
}

#[test]
fn initial_orientation_puts_finger_2_on_the_positive_x_axis() {
    let hand = ellipse_hand(0.5, 0.3);
    let init = initial();
    let terms = gripper_terms(
        &hand.object,
        &hand.finger,
        &hand.finger_bar,
        (init.u, init.s),
        (init.u_bar, init.s_bar),
    )
    .expect("distinct origins");
    let rolling = gripper(hand, init);
    let st = rolling.initial_state();
    let expected = -terms.g.y.atan2(terms.g.x);
    assert!((st.theta_object - expected).abs() < 1e-15);
    assert!(st.theta_object > -PI && st.theta_object <= PI);
    let poses = rolling.poses(&st);
    assert!(poses.finger.translation.vector.norm() < 1e-12);
    assert!(poses.finger_bar.translation.vector.y.abs() < 1e-12);
    assert!(poses.finger_bar.translation.vector.x > 0.0);
}

#[test]
fn finger_1_stays_pinned_and_finger_2_on_the_axis() {
    let rolling = gripper(ellipse_hand(0.5, 0.3), initial());
    let states = rolling.exact(&times()).expect("rolls");
    let p0 = rolling.poses(&states[0]);
    for st in &states {
        let p = rolling.poses(st);
        assert!(p.finger.translation.vector.norm() < 1e-12, "t = {}", st.t);
        let y = p.finger_bar.translation.vector.y;
        assert!(y.abs() < 1e-12, "t = {}: finger 2 at y = {y:e}", st.t);
        assert!(p.finger_bar.translation.vector.x > 0.0);
        // The fingers turn by exactly their prescribed rotations in the world.
        let turned = p.finger.rotation.angle() - p0.finger.rotation.angle();
        let d = (turned - st.theta).rem_euclid(2.0 * PI);
        assert!(d.min(2.0 * PI - d) < 1e-12, "t = {}", st.t);
        let turned = p.finger_bar.rotation.angle() - p0.finger_bar.rotation.angle();
        let d = (turned - st.theta_bar).rem_euclid(2.0 * PI);
        assert!(d.min(2.0 * PI - d) < 1e-12, "t = {}", st.t);
        // The contact points coincide in the world.
        let h = rolling.hand();
        let c = p.object * h.object.point(st.s) - p.finger * h.finger.point(st.u);
        assert!(c.norm() < 1e-12);
    }
}

#[test]
fn ode_path_agrees_with_the_exact_path() {
    let rolling = gripper(ellipse_hand(0.5, 0.3), initial());
    let t = times();
    let exact = rolling.exact(&t).expect("exact");
    let ode = rolling.integrate(&t, 1e-12, 1e-12).expect("ode");
    let l = rolling.hand().object.perimeter();
    let mut moved: f64 = 0.0;
    for (a, b) in exact.iter().zip(&ode) {
        assert_eq!(a.t, b.t);
        assert!(
            (a.u - b.u).abs() < 1e-8 * l,
            "t = {}: u {} vs {}",
            a.t,
            a.u,
            b.u
        );
        assert!((a.u_bar - b.u_bar).abs() < 1e-8 * l, "t = {}", a.t);
        assert!(
            (a.theta_object - b.theta_object).abs() < 1e-8,
            "t = {}",
            a.t
        );
        for r in eq10_residuals(&rolling, &exact[0], a) {
            assert!(r.abs() < 1e-12, "exact t = {}: {r:e}", a.t);
        }
        for r in eq10_residuals(&rolling, &ode[0], b) {
            assert!(r.abs() < 1e-8, "ode t = {}: {r:e}", b.t);
        }
        moved = moved.max((a.theta_object - exact[0].theta_object).abs());
    }
    // The object really turns (the model is exercised, not a standstill).
    assert!(moved > 0.05, "object turned only {moved}");
}

#[test]
fn object_rate_follows_the_closed_form() {
    // Finite differences of the exact orientation against the contract's formula.
    let rolling = gripper(ellipse_hand(0.5, 0.3), initial());
    let (t0, h) = (0.35, 1e-5);
    let st = rolling.exact(&[t0 - h, t0, t0 + h]).expect("rolls");
    let fd = (st[2].theta_object - st[0].theta_object) / (2.0 * h);
    let Motion::Gripper { omega, omega_bar } = rolling.motion().clone() else {
        unreachable!("built as a gripper")
    };
    let w = rolling
        .gripper_omega_object(&st[1], omega.rate(t0), omega_bar.rate(t0))
        .expect("regular");
    assert!(
        (fd - w).abs() < 1e-7,
        "finite difference {fd} vs formula {w}"
    );
}

#[test]
fn advance_matches_exact_for_constant_rates() {
    let hand = ellipse_hand(0.5, 0.3);
    let motion = Motion::Gripper {
        omega: Profile::Constant(0.3),
        omega_bar: Profile::Constant(-0.2),
    };
    let rolling =
        Rolling::new(hand, initial(), motion, RollingOptions::default()).expect("valid scene");
    let exact = rolling.exact(&[0.5]).expect("exact")[0];
    let mut st = rolling.initial_state();
    for _ in 0..10 {
        st = rolling.advance(&st, 0.05, 0.3, -0.2, 99.0).expect("step");
    }
    assert!((st.t - 0.5).abs() < 1e-12);
    assert!((st.u - exact.u).abs() < 1e-10, "{} vs {}", st.u, exact.u);
    assert!((st.u_bar - exact.u_bar).abs() < 1e-10);
    assert!((st.theta_object - exact.theta_object).abs() < 1e-10);
}

/// `1 + A + B = 0` is refused by the closed form, never divided by.
#[test]
fn singular_denominator_is_an_error() {
    use rollgrasp_kinematics::GripperTerms;
    let terms = GripperTerms {
        g: nalgebra::Vector2::new(1.0, 0.0),
        a: -0.6,
        b: -0.4,
    };
    assert_eq!(terms.denominator(), 0.0);
    let err = terms
        .omega_object(0.3, 0.1, 1e-9, 2.5)
        .expect_err("singular");
    match err {
        KinematicsError::Singular { t, denominator } => {
            assert_eq!(t, 2.5);
            assert_eq!(denominator, 0.0);
        }
        other => panic!("unexpected {other}"),
    }
    let ok = GripperTerms {
        a: -0.6,
        b: -0.3,
        ..terms
    };
    let w = ok.omega_object(0.3, 0.1, 1e-9, 0.0).expect("regular");
    assert!((w - (-0.6 * 0.3 - 0.3 * 0.1) / 0.1).abs() < 1e-12);
}
