//! The planner on ellipses, a bean and Figure 6: choices, times and rejections.

use super::*;
use nalgebra::Point2;
use rollgrasp_geometry::{ShapeQuery, ShapeSpec, periodic_distance};
use rollgrasp_test_support::hands::{FIGURE6_START, disk, disk_hand, figure6, shape};

fn ellipse_hand() -> Hand {
    disk_hand(shape(ShapeSpec::Ellipse { a: 2.0, b: 1.0 }))
}

/// The planner on [`ellipse_hand`] with the ellipse's four axis pairs, and its plan from
/// contacts `s`, `s_bar` (the finger positions do not matter on disks).
fn ellipse_plan(s: f64, s_bar: f64) -> (Hand, GraspPlan) {
    let hand = ellipse_hand();
    let l = hand.object.perimeter();
    let planner = GraspPlanner::with_pairs(&hand, ellipse_pairs(l), PlanOptions::default())
        .unwrap_or_else(|e| panic!("{e}"));
    let contacts = ContactEstimate {
        u: 0.0,
        u_bar: 0.0,
        s,
        s_bar,
    };
    let plan = planner.plan(&contacts).unwrap_or_else(|e| panic!("{e}"));
    (hand, plan)
}

fn ellipse_pairs(l: f64) -> Vec<PairTarget> {
    vec![
        PairTarget {
            s: 0.0,
            s_bar: 0.5 * l,
            width: 4.0,
        },
        PairTarget {
            s: 0.25 * l,
            s_bar: 0.75 * l,
            width: 2.0,
        },
    ]
}

#[test]
fn nearest_pair_is_chosen_with_the_time_the_speed_limit_allows() {
    let l = ellipse_hand().object.perimeter();
    let (_, plan) = ellipse_plan(0.3, 0.5 * l + 0.2);
    assert!(periodic_distance(plan.target.0, 0.0, l) < 1e-12, "{plan:?}");
    assert!(periodic_distance(plan.target.1, 0.5 * l, l) < 1e-12);
    assert!((plan.delta.0 + 0.3).abs() < 1e-12 && (plan.delta.1 + 0.2).abs() < 1e-12);
    // The largest relative curvature on finger 1's path is at the major axis' end, where
    // the ellipse's curvature is a / b^2 = 2 and the disk's 1 / 0.4.
    let expected = 0.3 * (2.0 + 2.5) / 2.0;
    assert!((plan.tau - expected).abs() < 1e-9, "tau {}", plan.tau);
    assert_eq!(plan.candidates.len(), 16);
    assert!(plan.candidates.windows(2).all(|w| w[0].tau <= w[1].tau));
    assert!(plan.reason.contains("soonest"), "{}", plan.reason);
    let g = plan.goal();
    assert!((g.0 - 0.0).abs() < 1e-12 && (g.1 - 0.5 * l).abs() < 1e-12);
}

#[test]
fn paths_that_make_the_fingers_cross_are_rejected() {
    let (hand, plan) = ellipse_plan(0.3, 1.2);
    let l = hand.object.perimeter();
    let crossing = plan
        .candidates
        .iter()
        .find(|candidate| {
            periodic_distance(candidate.target.0, 0.25 * l, l) < 1e-9
                && candidate.delta.0 > 0.0
                && candidate.delta.1 < 0.0
        })
        .unwrap_or_else(|| panic!("candidate missing"));
    assert!(!crossing.feasible);
    let why = crossing
        .rejection
        .unwrap_or_else(|| panic!("{crossing:?} is feasible"));
    assert_eq!(why.kind(), RejectionKind::FingersTooClose, "{why}");
    assert!(why.to_string().starts_with("the fingers"), "{why}");
    // The chosen plan keeps the fingers apart: finger 1 ahead of finger 2 never swaps.
    let chosen = plan
        .candidates
        .iter()
        .find(|candidate| candidate.feasible)
        .unwrap_or_else(|| panic!("no feasible"));
    assert_eq!(chosen.tau, plan.tau);
}

#[test]
fn a_pair_whose_chord_leaves_a_non_convex_object_is_never_chosen() {
    // A bean: the dent at (0, 0.4) sits below the chord between the two top bumps.
    let points = vec![
        (2.0, 0.0),
        (1.5, 1.0),
        (0.0, 0.4),
        (-1.5, 1.0),
        (-2.0, 0.0),
        (-1.5, -1.0),
        (0.0, -1.1),
        (1.5, -1.0),
    ];
    let hand = Hand {
        object: shape(ShapeSpec::ClosedSpline { points }),
        finger: disk(0.3),
        finger_bar: disk(0.3),
    };
    let query = ShapeQuery::new(&hand.object, 1e-4).unwrap_or_else(|e| panic!("{e}"));
    let (a, _) = query.closest_position(&Point2::new(1.5, 1.0));
    let (b, _) = query.closest_position(&Point2::new(-1.5, 1.0));
    let mut pairs: Vec<PairTarget> = rollgrasp_geometry::antipodal_pairs(&hand.object)
        .unwrap_or_else(|e| panic!("{e}"))
        .into_iter()
        .map(PairTarget::from)
        .collect();
    let bridge = pairs.len();
    pairs.push(PairTarget {
        s: a.min(b),
        s_bar: a.max(b),
        width: 3.0,
    });
    let planner = GraspPlanner::with_pairs(&hand, pairs, PlanOptions::default())
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(planner.chord_rejections[bridge].is_some());
    // Start right at the bridging pair: it would cost nothing, yet must lose.
    let contacts = ContactEstimate {
        u: 0.0,
        u_bar: 0.0,
        s: a,
        s_bar: b,
    };
    match planner.plan(&contacts) {
        Ok(plan) => {
            assert_ne!(plan.pair_index, bridge);
            for candidate in plan.candidates.iter().filter(|c| c.pair_index == bridge) {
                let why = candidate
                    .rejection
                    .unwrap_or_else(|| panic!("{candidate:?} is feasible"));
                assert_eq!(why.kind(), RejectionKind::ChordLeavesObject, "{why}");
                assert!(why.to_string().starts_with("the chord leaves"), "{why}");
            }
        }
        Err(ControlError::NoFeasibleGrasp { rejections, .. }) => {
            assert!(rejections.get(RejectionKind::ChordLeavesObject) > 0);
            let summary = rejections.to_string();
            assert!(summary.contains("chord leaves the object"), "{summary}");
        }
        Err(e) => panic!("{e}"),
    }
}

#[test]
fn disk_objects_have_no_finite_target_list() {
    let hand = disk_hand(disk(1.0));
    let contacts = ContactEstimate {
        u: 0.0,
        u_bar: 0.0,
        s: 0.0,
        s_bar: 3.0,
    };
    let err = plan_grasp(&hand, &contacts, &PlanOptions::default());
    assert!(matches!(err, Err(ControlError::Geometry(_))), "{err:?}");
}

#[test]
fn figure6_rejects_chords_that_leave_the_object_and_plans_a_holding_grasp() {
    let hand = figure6();
    let planner =
        GraspPlanner::new(&hand, PlanOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    let query = ShapeQuery::new(&hand.object, 1e-4).unwrap_or_else(|e| panic!("{e}"));
    let mut leaving = 0;
    for (i, p) in planner.pairs().iter().enumerate() {
        let a = hand.object.point(p.s);
        let b = hand.object.point(p.s_bar);
        let outside =
            (1..50).any(|j| query.signed_distance(&(a + (b - a) * (j as f64 / 50.0))) > 0.0);
        assert_eq!(planner.chord_rejections[i].is_some(), outside, "pair {p:?}");
        leaving += usize::from(outside);
    }
    eprintln!(
        "figure 6: {} pairs, {leaving} with chords leaving",
        planner.pairs().len()
    );
    let (s0, s0_bar) = FIGURE6_START;
    let contacts = ContactEstimate {
        u: 0.0,
        u_bar: 0.0,
        s: s0,
        s_bar: s0_bar,
    };
    let plan = planner.plan(&contacts).unwrap_or_else(|e| panic!("{e}"));
    eprintln!("{}", plan.reason);
    assert!(planner.chord_rejections[plan.pair_index].is_none());
    let check = crate::check_grasp(
        &hand.object,
        plan.target.0,
        plan.target.1,
        &crate::GraspCheckOptions::default(),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    assert!(
        check.holds && check.normal_angle_error < 1e-6,
        "{}",
        check.reason
    );
}
