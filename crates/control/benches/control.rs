//! Speed of the pieces the grasp procedure runs: planner set-up, one plan, one control step.

use criterion::{Criterion, criterion_group, criterion_main};
use rollgrasp_control::{
    ControlLaw, ControlOptions, ControlStart, Feedback, GraspPlanner, ObjectMotion, Observation,
    PlanOptions,
};
use std::hint::black_box;
use test_support::{FIGURE6_CONTACTS, figure6};

#[path = "../src/test_support.rs"]
mod test_support;

fn benches(c: &mut Criterion) {
    let hand = figure6();
    let contacts = FIGURE6_CONTACTS;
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
                u: FIGURE6_CONTACTS.u,
                u_bar: FIGURE6_CONTACTS.u_bar,
                theta: 0.0,
                theta_bar: 0.0,
            }))
        })
    });
}

criterion_group!(control, benches);
criterion_main!(control);
