//! Closed-loop tests: the control laws drive the kinematics layer's simulator
//! (`Rolling::advance`, rates held over each control period), seeing only sampled readings.

use rand_distr::{Distribution, Normal};
use rollgrasp_control::{
    ContactEstimate, ControlKind, ControlLaw, ControlOptions, ControlStart, GraspCheckOptions,
    GraspPlan, GraspPlanner, ObjectMotion, ObjectRateEstimator, Observation, PlanOptions,
    check_grasp, control_law,
};
use rollgrasp_geometry::{Curve, Hand, periodic_distance, shortest_step, wrap};
use rollgrasp_kinematics::{Initial, Motion, Profile, Rolling, RollingOptions, State};
use rollgrasp_test_support::{hands, random};
use std::f64::consts::PI;

/// What the sensors report in `x`, at control time `t`.
fn observe(hand: &Hand, x: &State, t: f64) -> Observation {
    Observation {
        t,
        u: wrap(x.u, hand.finger.perimeter()),
        u_bar: wrap(x.u_bar, hand.finger_bar.perimeter()),
        theta: x.theta,
        theta_bar: x.theta_bar,
    }
}

/// Runs a law from `start_state` until `tau` plus the settling time; the true object rate is
/// `omega_object` (ignored by the simulator under `Gripper`).
fn run(
    rolling: &Rolling,
    hand: &Hand,
    law: &mut dyn ControlLaw,
    start_state: State,
    omega_object: f64,
) -> State {
    run_noisy(rolling, hand, law, start_state, omega_object, &mut |o| o)
}

/// As [`run`], with every observation passed through `sensor` (e.g. to add noise).
fn run_noisy(
    rolling: &Rolling,
    hand: &Hand,
    law: &mut dyn ControlLaw,
    start_state: State,
    omega_object: f64,
    sensor: &mut dyn FnMut(Observation) -> Observation,
) -> State {
    let dt = law.period();
    let steps = ((law.tau() + 0.1) / dt).round() as usize;
    let mut x = start_state;
    for k in 0..steps {
        let command = law
            .command(&sensor(observe(hand, &x, k as f64 * dt)))
            .unwrap_or_else(|e| panic!("control step {k}: {e}"));
        x = rolling
            .advance(&x, dt, command.omega, command.omega_bar, omega_object)
            .unwrap_or_else(|e| panic!("control step {k} ({:?}): {e}", law.kind()));
    }
    x
}

fn grasp_error(hand: &Hand, plan: &GraspPlan, x: &State) -> f64 {
    let l = hand.object.perimeter();
    periodic_distance(x.s, plan.target.0, l).max(periodic_distance(x.s_bar, plan.target.1, l))
}

/// The Figure 6 run: the simulator and the states of its sensing phase.
struct Figure6Run {
    rolling: Rolling,
    hand: Hand,
    sensing: Vec<State>,
}

/// The paper's Figure 6 run up to the end of its 3 s sensing phase.
fn figure6() -> Figure6Run {
    let hand = hands::figure6();
    let (s, s_bar) = hands::FIGURE6_START;
    let rolling = Rolling::new(
        hand.clone(),
        Initial {
            s,
            s_bar,
            u: 0.0,
            u_bar: 0.0,
            theta_object: 0.0,
        },
        Motion::Prescribed {
            omega: Profile::Constant(PI / 4.0),
            omega_bar: Profile::Constant(1.5 * PI),
            omega_object: Profile::Constant(-0.4),
        },
        RollingOptions::default(),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let times: Vec<f64> = (0..=18).map(|k| k as f64 / 6.0).collect();
    let sensing = rolling.exact(&times).unwrap_or_else(|e| panic!("{e}"));
    Figure6Run {
        rolling,
        hand,
        sensing,
    }
}

/// The contacts the hand believes in at the end of sensing, from a localization `s0`,
/// `s0_bar` at `t = 0` off the truth by `offset`, and its object-rate estimate over the
/// sensing phase's last second (the sensing samples' readings and rotations only).
fn start_from_sensing(setup: &Figure6Run, offset: f64) -> ControlStart {
    let first = setup.sensing[0];
    let (s0, s0_bar) = (first.s + offset, first.s_bar + offset);
    let estimate = |x: &State| {
        ContactEstimate::from_localization(s0, s0_bar, first.u, first.u_bar, x.u, x.u_bar)
    };
    let mut rate = ObjectRateEstimator::new(ObjectMotion::Prescribed, 1.0, None)
        .unwrap_or_else(|e| panic!("{e}"));
    let last = setup.sensing[setup.sensing.len() - 1];
    for x in &setup.sensing[setup.sensing.len() - 7..] {
        rate.observe(
            &setup.hand,
            x.t - last.t,
            &estimate(x),
            x.theta,
            x.theta_bar,
        )
        .unwrap_or_else(|e| panic!("{e}"));
    }
    ControlStart {
        contacts: estimate(&last),
        omega_object: Some(rate.measured_rate()),
    }
}

fn plan_for(hand: &Hand, start: &ControlStart) -> GraspPlan {
    GraspPlanner::new(hand, PlanOptions::default())
        .and_then(|planner| planner.plan(&start.contacts))
        .unwrap_or_else(|e| panic!("{e}"))
}

fn errors_of_both_laws(
    setup: &Figure6Run,
    start: &ControlStart,
    plan: &GraspPlan,
) -> (f64, f64, State) {
    let start_state = setup.sensing[setup.sensing.len() - 1];
    let options = ControlOptions::default();
    let mut out = Vec::new();
    for kind in [ControlKind::Feedback, ControlKind::OpenLoop] {
        let mut law = control_law(
            kind,
            &setup.hand,
            plan,
            start,
            ObjectMotion::Prescribed,
            &options,
        )
        .unwrap_or_else(|e| panic!("{e}"));
        let x = run(&setup.rolling, &setup.hand, law.as_mut(), start_state, -0.4);
        out.push((grasp_error(&setup.hand, plan, &x), x));
    }
    (out[0].0, out[1].0, out[0].1)
}

#[test]
fn figure6_exact_localization_feedback_reaches_the_grasp() {
    let setup = figure6();
    let start = start_from_sensing(&setup, 0.0);
    let omega_estimate = start.omega_object.unwrap_or(f64::NAN);
    assert!(
        (omega_estimate + 0.4).abs() < 1e-9,
        "rate from sensing {omega_estimate}"
    );
    let plan = plan_for(&setup.hand, &start);
    let (feedback_error, open_loop_error, x) = errors_of_both_laws(&setup, &start, &plan);
    let l = setup.hand.object.perimeter();
    eprintln!(
        "figure 6, exact localization: tau {:.3} s, feedback error {feedback_error:.3e} \
         ({:.3e} L), \
         open-loop error {open_loop_error:.3e} ({:.3e} L)\n  plan: {}",
        plan.tau,
        feedback_error / l,
        open_loop_error / l,
        plan.reason
    );
    assert!(
        feedback_error <= 1e-6 * l,
        "feedback error {feedback_error}"
    );
    let check = check_grasp(
        &setup.hand.object,
        x.s,
        x.s_bar,
        &GraspCheckOptions::default(),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    assert!(check.holds, "{}", check.reason);
    assert!(open_loop_error.is_finite());
}

#[test]
fn figure6_perturbed_localization_feedback_does_not_add_to_the_error() {
    let setup = figure6();
    let delta = 1e-3;
    let start = start_from_sensing(&setup, delta);
    let plan = plan_for(&setup.hand, &start);
    let (feedback_error, open_loop_error, _) = errors_of_both_laws(&setup, &start, &plan);
    eprintln!(
        "figure 6, localization off by {delta}: feedback error {feedback_error:.3e}, \
         open-loop error {open_loop_error:.3e}"
    );
    // The true contacts end where the hand believes the target is, shifted by its belief's
    // error; a few percent more come from the object-rate estimate seen through that error.
    assert!(
        feedback_error <= 1.1 * delta,
        "feedback error {feedback_error}"
    );
    assert!(
        open_loop_error > feedback_error,
        "open loop {open_loop_error} vs feedback {feedback_error}"
    );
}

#[test]
fn gripper_feedback_reaches_the_grasp() {
    let hand = hands::ellipse();
    let l = hand.object.perimeter();
    let rolling = Rolling::new(
        hand.clone(),
        Initial {
            s: 0.15 * l,
            s_bar: 0.6 * l,
            u: 0.0,
            u_bar: 0.3,
            theta_object: 0.0,
        },
        Motion::Gripper {
            omega: Profile::Constant(0.5),
            omega_bar: Profile::Constant(-0.3),
        },
        RollingOptions::default(),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let start_state = rolling.initial_state();
    let start = ControlStart {
        contacts: ContactEstimate {
            u: start_state.u,
            u_bar: start_state.u_bar,
            s: start_state.s,
            s_bar: start_state.s_bar,
        },
        omega_object: None,
    };
    let plan = plan_for(&hand, &start);
    let options = ControlOptions::default();
    let mut errors = Vec::new();
    for kind in [ControlKind::Feedback, ControlKind::OpenLoop] {
        let mut law = control_law(kind, &hand, &plan, &start, ObjectMotion::Gripper, &options)
            .unwrap_or_else(|e| panic!("{e}"));
        let x = run(&rolling, &hand, law.as_mut(), start_state, 0.0);
        errors.push(grasp_error(&hand, &plan, &x));
    }
    eprintln!(
        "gripper ellipse: tau {:.3} s, feedback error {:.3e} ({:.3e} L), open loop {:.3e}\n  plan: {}",
        plan.tau,
        errors[0],
        errors[0] / l,
        errors[1],
        plan.reason
    );
    assert!(errors[0] <= 1e-4 * l, "feedback error {}", errors[0]);
}

#[test]
fn figure6_noisy_readings_feedback_stays_within_the_noise() {
    let setup = figure6();
    let sigma = 1e-4;
    let mut rng = random::rng(7);
    let normal = Normal::new(0.0, sigma).unwrap_or_else(|e| panic!("{e}"));
    let lf = setup.hand.finger.perimeter();
    let mut sensor = |o: Observation| Observation {
        u: wrap(o.u + normal.sample(&mut rng), lf),
        u_bar: wrap(o.u_bar + normal.sample(&mut rng), lf),
        ..o
    };
    // Exact localization, but the control starts from a noisy pair of readings.
    let mut start = start_from_sensing(&setup, 0.0);
    let first = sensor(observe(
        &setup.hand,
        &setup.sensing[setup.sensing.len() - 1],
        0.0,
    ));
    let shift = |a: f64, b: f64| shortest_step(wrap(a, lf), b, lf);
    let (du, du_bar) = (
        shift(start.contacts.u, first.u),
        shift(start.contacts.u_bar, first.u_bar),
    );
    start.contacts.u += du;
    start.contacts.s -= du;
    start.contacts.u_bar += du_bar;
    start.contacts.s_bar -= du_bar;
    let plan = plan_for(&setup.hand, &start);
    let start_state = setup.sensing[setup.sensing.len() - 1];
    let options = ControlOptions::default();
    let mut errors = Vec::new();
    for kind in [ControlKind::Feedback, ControlKind::OpenLoop] {
        let mut law = control_law(
            kind,
            &setup.hand,
            &plan,
            &start,
            ObjectMotion::Prescribed,
            &options,
        )
        .unwrap_or_else(|e| panic!("{e}"));
        let x = run_noisy(
            &setup.rolling,
            &setup.hand,
            law.as_mut(),
            start_state,
            -0.4,
            &mut sensor,
        );
        errors.push(grasp_error(&setup.hand, &plan, &x));
    }
    eprintln!(
        "figure 6, tactile noise {sigma}: feedback error {:.3e}, open loop {:.3e}",
        errors[0], errors[1]
    );
    // The final error is the difference of two readings' noise (start and last correction).
    assert!(errors[0] <= 8.0 * sigma, "feedback error {}", errors[0]);
}
