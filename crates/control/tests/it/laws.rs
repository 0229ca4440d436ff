//! The two laws against an exact stand-in for the hand under `Prescribed` (each step solved for
//! the displacement its held rate gives), from the Figure 6 contacts.

use crate::common::FIGURE6_CONTACTS;
use rollgrasp_control::{
    ContactEstimate, ControlError, ControlKind, ControlLaw, ControlOptions, ControlStart, Feedback,
    GraspPlan, GraspPlanner, ObjectMotion, Observation, OpenLoop, PlanOptions, control_law,
};
use rollgrasp_geometry::{Curve, Hand, Shape, periodic_distance, wrap};
use rollgrasp_kinematics::relative_curvature;
use rollgrasp_test_support::hands::figure6;

/// The exact effect of holding the relative rate `w` for `dt` on one contact under
/// `Prescribed`: the displacement `d` with `Phi_beta(s, s + d) + Phi_alpha(u - d, u) = w dt`,
/// found by Newton (the left side grows with `d` at rate `K > 0`). A stand-in for the
/// kinematics layer's integrator that is independent of the law's own formulas only in
/// that it solves for `d` rather than evaluating the rate.
fn roll(hand: &Hand, finger: &Shape, u: f64, s: f64, w: f64, dt: f64) -> f64 {
    let object = &hand.object;
    let mut d = w * dt / relative_curvature(object, finger, u, s);
    for _ in 0..50 {
        let excess = object.total_curvature(s, s + d) + finger.total_curvature(u - d, u) - w * dt;
        let k = relative_curvature(object, finger, u - d, s + d);
        let step = excess / k;
        d -= step;
        if step.abs() < 1e-15 {
            break;
        }
    }
    d
}

/// The hand's true state in the stand-in: contacts and cumulative finger rotations.
struct Truth {
    u: f64,
    u_bar: f64,
    s: f64,
    s_bar: f64,
    theta: f64,
    theta_bar: f64,
}

/// Runs `law` from `truth` against a constant object rate; returns the true final contacts.
fn run(hand: &Hand, law: &mut dyn ControlLaw, mut truth: Truth, omega_object: f64) -> Truth {
    let dt = law.period();
    let steps = ((law.tau() + 0.1) / dt).round() as usize;
    let lf = hand.finger.perimeter();
    for k in 0..steps {
        let observation = Observation {
            t: k as f64 * dt,
            u: wrap(truth.u, lf),
            u_bar: wrap(truth.u_bar, lf),
            theta: truth.theta,
            theta_bar: truth.theta_bar,
        };
        let command = law.command(&observation).unwrap_or_else(|e| panic!("{e}"));
        let d = roll(
            hand,
            &hand.finger,
            truth.u,
            truth.s,
            command.omega - omega_object,
            dt,
        );
        let d_bar = roll(
            hand,
            &hand.finger_bar,
            truth.u_bar,
            truth.s_bar,
            command.omega_bar - omega_object,
            dt,
        );
        truth.u -= d;
        truth.s += d;
        truth.u_bar -= d_bar;
        truth.s_bar += d_bar;
        truth.theta += command.omega * dt;
        truth.theta_bar += command.omega_bar * dt;
    }
    truth
}

/// How far the true contacts end from the plan's targets, the larger of the two.
fn error(hand: &Hand, plan: &GraspPlan, truth: &Truth) -> f64 {
    let l = hand.object.perimeter();
    periodic_distance(truth.s, plan.target.0, l).max(periodic_distance(
        truth.s_bar,
        plan.target.1,
        l,
    ))
}

/// The Figure 6 hand at [`FIGURE6_CONTACTS`], and a plan from a localization off by `offset`
/// (finger 1's contact ahead, finger 2's behind).
fn setup(offset: f64) -> (Hand, GraspPlan, ControlStart, Truth) {
    let hand = figure6();
    let truth = Truth {
        u: FIGURE6_CONTACTS.u,
        u_bar: FIGURE6_CONTACTS.u_bar,
        s: FIGURE6_CONTACTS.s,
        s_bar: FIGURE6_CONTACTS.s_bar,
        theta: 5.0,
        theta_bar: -2.0,
    };
    let estimate = ContactEstimate {
        u: truth.u,
        u_bar: truth.u_bar,
        s: truth.s + offset,
        s_bar: truth.s_bar - offset,
    };
    let planner =
        GraspPlanner::new(&hand, PlanOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    let plan = planner.plan(&estimate).unwrap_or_else(|e| panic!("{e}"));
    let start = ControlStart {
        contacts: estimate,
        omega_object: None,
    };
    (hand, plan, start, truth)
}

#[test]
fn feedback_lands_exactly_and_open_loop_close_with_exact_localization() {
    let (hand, plan, start, truth) = setup(0.0);
    let options = ControlOptions::default();
    let model = ObjectMotion::Prescribed;
    let mut feedback =
        Feedback::new(&hand, &plan, &start, model, &options).unwrap_or_else(|e| panic!("{e}"));
    let end = run(&hand, &mut feedback, truth, -0.4);
    let feedback_error = error(&hand, &plan, &end);
    let (_, _, _, truth) = setup(0.0);
    let mut open_loop =
        OpenLoop::new(&hand, &plan, &start, model, &options).unwrap_or_else(|e| panic!("{e}"));
    let end = run(&hand, &mut open_loop, truth, -0.4);
    let open_loop_error = error(&hand, &plan, &end);
    eprintln!(
        "exact localization: feedback error {feedback_error:.3e}, open loop {open_loop_error:.3e}"
    );
    assert!(feedback_error < 1e-9, "feedback error {feedback_error}");
    // Sampling K at the start of each step makes the open loop's contacts drift.
    assert!(
        open_loop_error > feedback_error && open_loop_error < 0.05,
        "open-loop error {open_loop_error}"
    );
}

#[test]
fn feedback_keeps_a_localization_error_from_growing() {
    let delta = 1e-3;
    let (hand, plan, start, truth) = setup(delta);
    let options = ControlOptions::default();
    let model = ObjectMotion::Prescribed;
    let mut feedback =
        Feedback::new(&hand, &plan, &start, model, &options).unwrap_or_else(|e| panic!("{e}"));
    let end = run(&hand, &mut feedback, truth, -0.4);
    let feedback_error = error(&hand, &plan, &end);
    eprintln!("localization off by {delta}: feedback error {feedback_error:.3e}");
    // The hand cannot see its own localization error, but it must not add to it.
    assert!(
        feedback_error < 1.01 * delta && feedback_error > 0.99 * delta,
        "feedback error {feedback_error}"
    );
}

#[test]
fn a_wrong_object_rate_prior_is_corrected_by_the_estimator_and_the_feedback() {
    let (hand, plan, mut start, truth) = setup(0.0);
    start.omega_object = Some(0.3);
    let options = ControlOptions::default();
    let mut feedback = Feedback::new(&hand, &plan, &start, ObjectMotion::Prescribed, &options)
        .unwrap_or_else(|e| panic!("{e}"));
    let end = run(&hand, &mut feedback, truth, -0.4);
    assert!(error(&hand, &plan, &end) < 1e-9);
}

#[test]
fn observations_must_be_finite_and_in_time_order() {
    let (hand, plan, start, _) = setup(0.0);
    let mut feedback = Feedback::new(
        &hand,
        &plan,
        &start,
        ObjectMotion::Prescribed,
        &ControlOptions::default(),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let observation = Observation {
        t: 0.0,
        u: FIGURE6_CONTACTS.u,
        u_bar: FIGURE6_CONTACTS.u_bar,
        theta: 0.0,
        theta_bar: 0.0,
    };
    assert!(feedback.command(&observation).is_ok());
    assert!(matches!(
        feedback.command(&observation),
        Err(ControlError::TimeNotIncreasing { .. })
    ));
    let bad = Observation {
        t: 1.0,
        u: f64::NAN,
        ..observation
    };
    assert!(matches!(
        feedback.command(&bad),
        Err(ControlError::NonFinite { .. })
    ));
    let options = ControlOptions {
        rate_hz: 0.0,
        ..ControlOptions::default()
    };
    assert!(OpenLoop::new(&hand, &plan, &start, ObjectMotion::Prescribed, &options).is_err());
}

#[test]
fn tau_is_rounded_up_to_whole_periods() {
    let (hand, plan, start, _) = setup(0.0);
    let options = ControlOptions {
        tau: Some(1.0012),
        ..ControlOptions::default()
    };
    let law = control_law(
        ControlKind::OpenLoop,
        &hand,
        &plan,
        &start,
        ObjectMotion::Prescribed,
        &options,
    )
    .unwrap_or_else(|e| panic!("{e}"));
    assert!((law.tau() - 1.005).abs() < 1e-12, "tau {}", law.tau());
    assert_eq!(law.kind(), ControlKind::OpenLoop);
    assert_eq!(ControlKind::default(), ControlKind::Feedback);
}

#[test]
fn a_run_longer_than_the_step_cap_is_refused_up_to_the_cap_accepted() {
    let (hand, plan, start, _) = setup(0.0);
    let rate_hz = 200.0;
    let at_cap = rollgrasp_control::MAX_CONTROL_STEPS as f64 / rate_hz;
    for (tau, accepted) in [
        (at_cap, true),
        (at_cap * 1.001, false),
        (1e9, false),
        (1e300, false),
    ] {
        let options = ControlOptions {
            tau: Some(tau),
            rate_hz,
            ..ControlOptions::default()
        };
        for kind in [ControlKind::Feedback, ControlKind::OpenLoop] {
            let law = control_law(
                kind,
                &hand,
                &plan,
                &start,
                ObjectMotion::Prescribed,
                &options,
            )
            .map(|law| law.tau());
            match (accepted, law) {
                (true, Ok(law_tau)) => assert!(law_tau <= at_cap * (1.0 + 1e-12), "{law_tau}"),
                (false, Err(e @ ControlError::TooManySteps { .. })) => {
                    assert_eq!(e.code(), "too_many_steps");
                    let text = e.to_string();
                    assert!(text.contains("at most 1e6 are supported"), "{text}");
                    assert!(text.contains(&format!("tau = {tau:.3e} s")), "{text}");
                }
                (accepted, other) => panic!("tau {tau}: accepted {accepted}, got {other:?}"),
            }
        }
    }
    // A tiny speed limit makes the plan's own tau astronomical: refused the same way.
    let slow = GraspPlan {
        tau: 1e300,
        ..plan.clone()
    };
    let law = control_law(
        ControlKind::Feedback,
        &hand,
        &slow,
        &start,
        ObjectMotion::Prescribed,
        &ControlOptions::default(),
    )
    .map(|law| law.tau());
    assert!(
        matches!(law, Err(ControlError::TooManySteps { .. })),
        "{law:?}"
    );
}
