//! Every invalid input gives its own error naming what is wrong; no input panics. Also the
//! RON form of shapes in the scene files' syntax.

use crate::common;

use proptest::prelude::*;
use rollgrasp_geometry::{
    ClosedSpline, Curve, Disk, Ellipse, FIGURE6_POINTS, GeometryError, ShapeQuery, ShapeSpec,
    antipodal_pairs,
};

#[test]
fn too_few_points() {
    for pts in [vec![], vec![(0.0, 0.0)], vec![(0.0, 0.0), (1.0, 0.0)]] {
        let n = pts.len();
        assert_eq!(
            ClosedSpline::new(&pts).err(),
            Some(GeometryError::TooFewPoints { count: n })
        );
    }
    // A repeated closing point does not count.
    let closed = [(0.0, 0.0), (1.0, 0.0), (0.0, 0.0)];
    assert_eq!(
        ClosedSpline::new(&closed).err(),
        Some(GeometryError::TooFewPoints { count: 2 })
    );
    let msg = GeometryError::TooFewPoints { count: 2 }.to_string();
    assert!(msg.contains("at least 3") && msg.contains('2'), "{msg}");
}

#[test]
fn closing_point_is_dropped() {
    let mut pts = FIGURE6_POINTS.to_vec();
    pts.push(pts[0]);
    let a = ClosedSpline::new(&pts).expect("valid");
    let b = ClosedSpline::new(&FIGURE6_POINTS).expect("valid");
    assert_eq!(a.points().len(), 12);
    assert!((a.perimeter() - b.perimeter()).abs() < 1e-15 * b.perimeter());
}

#[test]
fn clockwise_is_refused() {
    let mut pts = FIGURE6_POINTS.to_vec();
    pts.reverse();
    match ClosedSpline::new(&pts) {
        Err(GeometryError::Clockwise { area }) => assert!(area < 0.0),
        other => panic!("expected Clockwise, got {other:?}"),
    }
}

#[test]
fn non_finite_points_are_named() {
    for (i, bad) in [
        (0usize, f64::NAN),
        (5, f64::INFINITY),
        (11, f64::NEG_INFINITY),
    ] {
        let mut pts = FIGURE6_POINTS.to_vec();
        pts[i].1 = bad;
        match ClosedSpline::new(&pts) {
            Err(GeometryError::NonFinitePoint { index, .. }) => assert_eq!(index, i),
            other => panic!("expected NonFinitePoint, got {other:?}"),
        }
    }
}

#[test]
fn duplicate_points_are_named() {
    let mut pts = FIGURE6_POINTS.to_vec();
    pts[4] = pts[3];
    match ClosedSpline::new(&pts) {
        Err(GeometryError::DuplicatePoint { first, second, .. }) => {
            assert_eq!((first, second), (3, 4));
        }
        other => panic!("expected DuplicatePoint, got {other:?}"),
    }
}

#[test]
fn self_intersection_is_refused() {
    // A figure eight.
    let pts: Vec<(f64, f64)> = (0..16)
        .map(|i| {
            let t = std::f64::consts::TAU * i as f64 / 16.0;
            (t.sin(), (2.0 * t).sin() * 0.5 + 0.001 * t.cos())
        })
        .collect();
    let err = ClosedSpline::new(&pts).err();
    assert!(
        matches!(
            err,
            Some(GeometryError::SelfIntersecting { .. }) | Some(GeometryError::Clockwise { .. })
        ),
        "{err:?}"
    );
    // A loop on one side of an otherwise counter-clockwise curve.
    let pts = [
        (2.0, 0.0),
        (1.0, 1.5),
        (0.2, 0.8),
        (0.8, 0.6),
        (0.5, 1.6),
        (-1.0, 1.0),
        (-2.0, 0.0),
        (0.0, -1.5),
    ];
    match ClosedSpline::new(&pts) {
        Err(e @ GeometryError::SelfIntersecting { .. }) => {
            assert!(e.to_string().contains("intersects itself"), "{e}");
        }
        other => panic!("expected SelfIntersecting, got {other:?}"),
    }
}

#[test]
fn non_regular_is_refused() {
    // Back and forth along a line: the spline stops at each turn.
    let pts = [(1.0, 0.0), (0.0, 0.0), (-1.0, 0.0), (0.0, 0.0)];
    match ClosedSpline::new(&pts) {
        Err(GeometryError::NotRegular { speed, .. }) => assert!(speed < 1e-6),
        other => panic!("expected NotRegular, got {other:?}"),
    }
}

#[test]
fn non_positive_sizes_are_named() {
    for v in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        match Disk::new(v) {
            Err(GeometryError::NonPositive { what, .. }) => assert!(what.contains("radius")),
            other => panic!("expected NonPositive, got {other:?}"),
        }
        for (a, b, axis) in [(v, 1.0, "a"), (1.0, v, "b")] {
            match Ellipse::new(a, b) {
                Err(GeometryError::NonPositive { what, .. }) => {
                    assert!(what.ends_with(axis), "{what}")
                }
                other => panic!("expected NonPositive, got {other:?}"),
            }
        }
        assert!(ShapeSpec::Disk { radius: v }.build().is_err());
    }
}

#[test]
fn ron_round_trip_in_the_scene_file_syntax() {
    let texts = [
        "Disk(radius: 0.4)",
        "Ellipse(a: 2.0, b: 1.0)",
        "ClosedSpline(points: [(2.01, 0.0), (1.642, 0.948), (0.713, 1.234), (0.0, 1.095), (-0.622, 1.078), (-1.372, 0.792), (-1.65, 0.0), (-1.242, -0.717), (-0.623, -1.078), (0.0, -1.245), (0.713, -1.234), (1.512, -0.873)])",
    ];
    let expected = [
        ShapeSpec::Disk { radius: 0.4 },
        ShapeSpec::Ellipse { a: 2.0, b: 1.0 },
        ShapeSpec::ClosedSpline {
            points: FIGURE6_POINTS.to_vec(),
        },
    ];
    for (text, want) in texts.iter().zip(expected) {
        let spec: ShapeSpec = ron::from_str(text).expect("parses");
        assert_eq!(spec, want);
        let shape = spec.build().expect("valid");
        assert_eq!(shape.spec(), want);
        let written = ron::to_string(&shape.spec()).expect("serializes");
        let back: ShapeSpec = ron::from_str(&written).expect("parses back");
        assert_eq!(back, want, "{written}");
    }
    // Unknown fields and shapes are errors, not silently ignored.
    assert!(ron::from_str::<ShapeSpec>("Disk(radius: 0.4, colour: 1.0)").is_err());
    assert!(ron::from_str::<ShapeSpec>("Square(side: 1.0)").is_err());
}

proptest! {
    #![proptest_config(common::config(64))]

    /// Arbitrary point lists, including non-finite values, repeats and crossings: building
    /// returns a result, and whatever builds can be queried without panicking.
    #[test]
    fn no_input_panics(pts in prop::collection::vec(
        (prop_oneof![8 => -3.0f64..3.0, 1 => Just(f64::NAN), 1 => Just(0.0)],
         prop_oneof![8 => -3.0f64..3.0, 1 => Just(f64::INFINITY), 1 => Just(0.0)]),
        0..12,
    )) {
        if let Ok(shape) = (ShapeSpec::ClosedSpline { points: pts }).build() {
            let l = shape.perimeter();
            prop_assert!(l.is_finite() && l > 0.0);
            let _ = shape.eval(0.3 * l);
            let _ = antipodal_pairs(&shape);
            if let Ok(q) = ShapeQuery::new(&shape, 1e-2) {
                let _ = q.signed_distance(&nalgebra::Point2::new(0.1, 0.2));
            }
        }
    }
}
