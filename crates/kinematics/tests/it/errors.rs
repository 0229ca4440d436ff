//! Contact loss and collisions stop the motion with an error naming the time and the finger,
//! at the start and in mid-motion, on both paths.

use crate::{initial, prescribed};
use rollgrasp_geometry::{Finger, Hand, Shape, ShapeSpec};
use rollgrasp_kinematics::{KinematicsError, Rolling, RollingOptions};
use rollgrasp_test_support::hands::{self, FIGURE6_START, disk, figure6_object};

/// The ellipse with semi-axes 2 and 1.
fn ellipse_2_1() -> Shape {
    hands::shape(ShapeSpec::Ellipse { a: 2.0, b: 1.0 })
}

/// A disk of radius 1.2 cannot stay in contact in the object's concave spot (curvature down to
/// -1.0047 < -1/1.2): rolling finger 1 into it must fail there.
fn big_finger_into_the_dent() -> Rolling {
    let hand = Hand {
        object: figure6_object(),
        finger: disk(1.2),
        finger_bar: disk(0.4),
    };
    // s decreases from 3.4 towards the dent at 2.78 (du/dt > 0 when omega_object > omega).
    Rolling::new(
        hand,
        initial(3.4, 6.41),
        prescribed(-0.5, 0.0, 0.0),
        RollingOptions::default(),
    )
    .expect("valid at the start")
}

fn failure_time(e: &KinematicsError) -> (f64, Option<Finger>) {
    match e.cause() {
        KinematicsError::ContactLost { t, finger, .. }
        | KinematicsError::FingerObjectCollision { t, finger, .. } => (*t, Some(*finger)),
        KinematicsError::FingerFingerCollision { t, .. } | KinematicsError::Singular { t, .. } => {
            (*t, None)
        }
        other => panic!("not a motion failure: {other}"),
    }
}

#[test]
fn contact_loss_in_a_concave_spot_names_time_and_finger() {
    let rolling = big_finger_into_the_dent();
    let err = rolling.exact(&[0.0, 5.0]).expect_err("must fail");
    let (t, finger) = failure_time(&err);
    assert_eq!(finger, Some(Finger::First), "{err}");
    assert!(t > 0.0 && t < 5.0, "{err}");
    assert!(err.to_string().contains("finger 1"), "{err}");
    // Up to just before the reported time everything is valid; just after it is not.
    let before = rolling
        .exact(&[t * (1.0 - 1e-9)])
        .expect("valid before the failure");
    assert!(rolling.exact(&[t * (1.0 + 1e-6)]).is_err());
    // The error says where on the object: finger 1 at the dent, near s = 2.78 (the disk of
    // radius 1.2 cannot follow curvature below -1/1.2 there).
    let place = err.place().expect("a located failure");
    assert!(
        (place.s - 2.78).abs() < 0.3,
        "finger 1 fails at s = {}, not near the dent: {err}",
        place.s
    );
    assert!(
        (place.s - before[0].s).abs() < 1e-3,
        "{place:?} vs {:?}",
        before[0]
    );
    assert!(
        err.to_string().contains("F1 touches the object at s = "),
        "{err}"
    );
    // And the failure is real where it is reported.
    match err.cause() {
        KinematicsError::ContactLost { .. } => {
            let k = rolling.relative_curvatures(&before[0])[0];
            assert!(
                k.abs() < 1e-3,
                "relative curvature {k} just before the loss"
            );
        }
        KinematicsError::FingerObjectCollision { .. } => {
            let c = rolling.object_clearances(&before[0])[0];
            assert!(c < 0.0, "clearance {c} just before the collision");
        }
        _ => unreachable!(),
    }
    // The ODE path stops at the same place.
    let err_ode = rolling
        .integrate(&[5.0], 1e-11, 1e-11)
        .expect_err("must fail");
    let (t_ode, finger_ode) = failure_time(&err_ode);
    assert_eq!(finger_ode, Some(Finger::First));
    assert!((t_ode - t).abs() < 1e-6, "{t_ode} vs {t}");
}

#[test]
fn fingers_rolling_into_each_other_collide() {
    let hand = hands::disk_hand(ellipse_2_1());
    // Finger 1 on the upper right, finger 2 on the upper left; finger 1's contact moves
    // counter-clockwise towards finger 2 (ds/dt > 0 when omega > omega_object).
    let rolling = Rolling::new(
        hand,
        initial(1.0, 2.6),
        prescribed(1.0, 0.0, 0.0),
        RollingOptions::default(),
    )
    .expect("apart at the start");
    let err = rolling.exact(&[10.0]).expect_err("must collide");
    let &KinematicsError::FingerFingerCollision { t, gap } = err.cause() else {
        panic!("unexpected {err}");
    };
    assert!(t > 0.0 && t < 10.0);
    assert!(gap.abs() < 1e-9, "gap {gap} at the reported time {t}");
    let before = rolling
        .exact(&[t * (1.0 - 1e-9)])
        .expect("apart just before");
    assert!(rolling.finger_gap(&before[0]) > 0.0);
    let &KinematicsError::FingerFingerCollision { t: t_ode, .. } = rolling
        .integrate(&[10.0], 1e-11, 1e-11)
        .expect_err("must collide")
        .cause()
    else {
        panic!("the ODE path reports another failure");
    };
    assert!((t_ode - t).abs() < 1e-6);
}

#[test]
fn invalid_starts_are_refused_at_t_0() {
    // Overlapping fingers.
    let hand = hands::disk_hand(ellipse_2_1());
    let err = Rolling::new(
        hand.clone(),
        initial(1.0, 1.3),
        prescribed(0.0, 0.0, 0.0),
        RollingOptions::default(),
    )
    .expect_err("overlap");
    assert!(
        matches!(err.cause(), &KinematicsError::FingerFingerCollision { t, .. } if t == 0.0),
        "{err}"
    );
    // A contact that is not valid: the big disk in the object's dent.
    let hand = Hand {
        object: figure6_object(),
        finger: disk(0.4),
        finger_bar: disk(1.2),
    };
    let err = Rolling::new(
        hand,
        initial(6.41, 2.78),
        prescribed(0.0, 0.0, 0.0),
        RollingOptions::default(),
    )
    .expect_err("lost contact");
    // At the start the place is the initial contacts.
    let place = err.place().expect("a located failure");
    assert!(
        (place.s - 6.41).abs() < 1e-12 && (place.s_bar - 2.78).abs() < 1e-12,
        "{place:?}"
    );
    match err.cause() {
        &KinematicsError::ContactLost { t, finger, .. }
        | &KinematicsError::FingerObjectCollision { t, finger, .. } => {
            assert_eq!(t, 0.0);
            assert_eq!(finger, Finger::Second);
        }
        other => panic!("unexpected {other}"),
    }
    // Non-finite input names the field.
    let hand = hands::figure6();
    let err = Rolling::new(
        hand,
        initial(f64::NAN, 6.41),
        prescribed(0.0, 0.0, 0.0),
        RollingOptions::default(),
    )
    .expect_err("nan");
    assert!(err.to_string().contains("initial.s "), "{err}");
}

#[test]
fn times_must_not_decrease() {
    let rolling = big_finger_into_the_dent();
    assert!(matches!(
        rolling.exact(&[0.2, 0.1]),
        Err(KinematicsError::InvalidRequest(_))
    ));
    assert!(rolling.exact(&[f64::NAN]).is_err());
    assert!(rolling.integrate(&[0.1], 0.0, 1e-9).is_err());
}

#[test]
fn absurd_rates_are_an_error_not_a_hang() {
    let (s, s_bar) = FIGURE6_START;
    // Beyond the cap the profile is refused before anything runs, naming it.
    let err = Rolling::new(
        hands::figure6(),
        initial(s, s_bar),
        prescribed(0.7, 4.7, 1e12),
        Default::default(),
    )
    .expect_err("beyond the cap");
    assert!(
        err.to_string()
            .contains("motion.omega_object = 1.000e12: at most 1e4 rad/s is supported"),
        "{err}"
    );
    // At the cap the motion is followed, or refused while it runs by its step budget or its
    // contacts: never a hang.
    let rolling = Rolling::new(
        hands::figure6(),
        initial(s, s_bar),
        prescribed(0.7, 4.7, 1e4),
        Default::default(),
    )
    .expect("valid start");
    if let Err(err) = rolling.exact(&[0.0, 0.5, 1.0]) {
        assert!(
            matches!(
                err.cause(),
                KinematicsError::TooManySteps { .. }
                    | KinematicsError::ContactLost { .. }
                    | KinematicsError::FingerObjectCollision { .. }
                    | KinematicsError::FingerFingerCollision { .. }
            ),
            "{err}"
        );
    }
}
