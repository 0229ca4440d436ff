//! The replica of the paper's Figure 6: values from an independent high-accuracy
//! computation.

use crate::{eq10_residuals, initial, prescribed};
use rollgrasp_geometry::Curve;
use rollgrasp_kinematics::{Rolling, RollingOptions};
use rollgrasp_test_support::hands::{self, FIGURE6_START};
use std::f64::consts::PI;

/// The paper's Figure 6 motion: constant rates pi/4, 3 pi/2 and -0.4 rad/s from the contacts
/// at `s = 2.44` and `s_bar = 6.41`.
fn figure6() -> Rolling {
    let (s, s_bar) = FIGURE6_START;
    Rolling::new(
        hands::figure6(),
        initial(s, s_bar),
        prescribed(PI / 4.0, 3.0 * PI / 2.0, -0.4),
        RollingOptions::default(),
    )
    .expect("valid scene")
}

fn sample_times() -> Vec<f64> {
    (0..=18).map(|k| k as f64 * (1.0 / 6.0)).collect()
}

#[test]
fn end_state_matches_the_independent_computation() {
    let rolling = figure6();
    let states = rolling
        .exact(&sample_times())
        .expect("figure 6 rolls without errors");
    assert_eq!(states.len(), 19);
    let end = states[18];
    assert_eq!(end.t, 3.0);
    assert!((end.u - -1.381661605975867).abs() < 1e-9, "u = {}", end.u);
    assert!(
        (end.u_bar - -4.86909710884172).abs() < 1e-9,
        "u_bar = {}",
        end.u_bar
    );
    assert!((end.s - 3.821661605975867).abs() < 1e-9, "s = {}", end.s);
    assert!(
        (end.s_bar - 11.27909710884172).abs() < 1e-9,
        "s_bar = {}",
        end.s_bar
    );
    assert!((end.theta - 3.0 * PI / 4.0).abs() < 1e-15);
    assert!((end.theta_object - -1.2).abs() < 1e-15);
}

#[test]
fn equation_10_holds_to_1e_12_at_every_sample() {
    let rolling = figure6();
    let states = rolling.exact(&sample_times()).expect("rolls");
    for w in states.windows(2) {
        for r in eq10_residuals(&rolling, &w[0], &w[1]) {
            assert!(r.abs() < 1e-12, "t = {}: residual {r:e}", w[1].t);
        }
    }
    for st in &states[1..] {
        for r in eq10_residuals(&rolling, &states[0], st) {
            assert!(r.abs() < 1e-12, "t = {}: residual {r:e}", st.t);
        }
        assert_eq!(st.s, 2.44 - (st.u - 0.0));
        assert_eq!(st.s_bar, 6.41 - (st.u_bar - 0.0));
    }
}

#[test]
fn smallest_relative_curvature_and_finger_gap_along_the_way() {
    let rolling = figure6();
    // A dense, independent pass over the motion (not the simulator's own check points).
    let n = 3000;
    let times: Vec<f64> = (0..=n).map(|k| 3.0 * k as f64 / n as f64).collect();
    let states = rolling.exact(&times).expect("rolls");
    let mut kmin = f64::INFINITY;
    let mut gap = f64::INFINITY;
    for st in &states {
        let k = rolling.relative_curvatures(st);
        kmin = kmin.min(k[0]).min(k[1]);
        gap = gap.min(rolling.finger_gap(st));
    }
    assert!((gap - 1.932).abs() < 5e-4, "smallest finger gap {gap}");
    // Finger 1's object contact sweeps [3.8217, 2.44] monotonically and finger 2's keeps a
    // large relative curvature, so the smallest one along the way is 1/0.4 plus the object's
    // smallest curvature on that arc, found here by a direct scan of the curve.
    let object = &rolling.hand().object;
    let (a, b) = (2.44, 3.821661605975867);
    let m = 200_000;
    let kobj = (0..=m)
        .map(|j| object.curvature(a + (b - a) * j as f64 / m as f64))
        .fold(f64::INFINITY, f64::min);
    // The minimum sits on a spline knot, where k(s) has a corner, so samples in time approach
    // it only linearly: no sample may go below it, and the densest come close.
    assert!(kmin >= 2.5 + kobj - 1e-9, "{kmin} below {}", 2.5 + kobj);
    assert!(kmin - (2.5 + kobj) < 2e-3, "{kmin} vs {}", 2.5 + kobj);
    // The replica's reference value is 1.4978, whose last digit cannot be reproduced: the
    // object's own curvature minimum (-1.00466, inside the swept arc) bounds the smallest
    // relative curvature by 2.5 - 1.0046 = 1.4954. It is held to within 3e-3.
    assert!(
        (kmin - 1.4978).abs() < 3e-3,
        "smallest relative curvature {kmin}"
    );
}

#[test]
fn ode_path_agrees_with_the_exact_path() {
    let rolling = figure6();
    let times = sample_times();
    let exact = rolling.exact(&times).expect("exact");
    let ode = rolling.integrate(&times, 1e-12, 1e-12).expect("ode");
    let l = rolling.hand().object.perimeter();
    for (a, b) in exact.iter().zip(&ode) {
        assert_eq!(a.t, b.t);
        assert!(
            (a.u - b.u).abs() < 1e-8 * l,
            "t = {}: {} vs {}",
            a.t,
            a.u,
            b.u
        );
        assert!((a.u_bar - b.u_bar).abs() < 1e-8 * l, "t = {}", a.t);
    }
}

#[test]
fn poses_put_the_contact_points_together() {
    let rolling = figure6();
    let states = rolling.exact(&sample_times()).expect("rolls");
    let h = rolling.hand();
    for st in &states {
        let p = rolling.poses(st);
        assert!(p.object.translation.vector.norm() == 0.0);
        let c_obj = p.object * h.object.point(st.s);
        let c_f = p.finger * h.finger.point(st.u);
        assert!((c_obj - c_f).norm() < 1e-12);
        let c_obj = p.object * h.object.point(st.s_bar);
        let c_f = p.finger_bar * h.finger_bar.point(st.u_bar);
        assert!((c_obj - c_f).norm() < 1e-12);
        // World orientation of finger 1 minus its start equals its rotation.
        let p0 = rolling.poses(&states[0]);
        let turned = p.finger.rotation.angle() - p0.finger.rotation.angle();
        let diff = (turned - st.theta).rem_euclid(2.0 * PI);
        assert!(diff.min(2.0 * PI - diff) < 1e-12);
    }
}

#[test]
fn both_paths_return_to_the_start_back_in_time() {
    let rolling = figure6();
    let times = sample_times();
    let back: Vec<f64> = times.iter().rev().skip(1).copied().collect();
    let exact = rolling.exact(&times).expect("exact");
    let exact_back = rolling
        .exact_from(&exact[18], &back)
        .expect("exact path back in time");
    let ode = rolling.integrate(&times, 1e-12, 1e-12).expect("ode");
    let ode_back = rolling
        .integrate_from(&ode[18], &back, 1e-12, 1e-12)
        .expect("ODE path back in time");
    for path in [&exact_back, &ode_back] {
        assert_eq!(path.len(), 18);
        let start = path[17];
        assert_eq!(start.t, 0.0);
        for (got, want) in [
            (start.u, 0.0),
            (start.u_bar, 0.0),
            (start.s, 2.44),
            (start.s_bar, 6.41),
            (start.theta, 0.0),
            (start.theta_bar, 0.0),
            (start.theta_object, 0.0),
        ] {
            assert!((got - want).abs() < 1e-9, "{got} vs {want}");
        }
    }
    // On the way back the exact path passes through the forward samples.
    for (b, f) in exact_back.iter().zip(exact.iter().rev().skip(1)) {
        assert_eq!(b.t, f.t);
        assert!((b.u - f.u).abs() < 1e-12 && (b.u_bar - f.u_bar).abs() < 1e-12);
    }
}
