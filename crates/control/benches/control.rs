//! Speed of the pieces the grasp procedure runs: planner set-up, one plan, one control step.

use criterion::{Criterion, criterion_group, criterion_main};
use rollgrasp_control::{
    ContactEstimate, ControlLaw, ControlOptions, ControlStart, Feedback, GraspPlanner,
    ObjectMotion, Observation, PlanOptions,
};
use rollgrasp_test_support::hands::figure6;
use std::hint::black_box;

/// Contacts on the Figure 6 hand away from every antipodal pair, so that a plan from them has
/// somewhere to roll (the integration tests' `FIGURE6_CONTACTS`).
const CONTACTS: ContactEstimate = ContactEstimate {
    u: 1.9,
    u_bar: 0.7,
    s: 3.1,
    s_bar: 8.0,
};

fn benches(c: &mut Criterion) {
    let hand = figure6();
    let contacts = CONTACTS;
    c.bench_function("planner_new_figure6", |b| {
        b.iter(|| GraspPlanner::new(black_box(&hand), PlanOptions::default()))
    });
    let planner =
        GraspPlanner::new(&hand, PlanOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    c.bench_function("plan_figure6", |b| {
        b.iter(|| planner.plan(black_box(&contacts)))
    });
    let plan = planner.plan(&contacts).unwrap_or_else(|e| panic!("{e}"));
    let start = ControlStart {
        contacts,
        omega_object: Some(-0.4),
    };
    c.bench_function("feedback_command", |b| {
        let mut law = Feedback::new(
            &hand,
            &plan,
            &start,
            ObjectMotion::Prescribed,
            &ControlOptions::default(),
        )
        .unwrap_or_else(|e| panic!("{e}"));
        let mut t = 0.0;
        b.iter(|| {
            t += 1e-3;
            law.command(black_box(&Observation {
                t,
                u: CONTACTS.u,
                u_bar: CONTACTS.u_bar,
                theta: 0.0,
                theta_bar: 0.0,
            }))
        })
    });
}

criterion_group!(control, benches);
criterion_main!(control);
