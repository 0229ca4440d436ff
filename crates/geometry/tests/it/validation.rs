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
fn points_on_a_line_are_refused_in_words() {
    // Back and forth along a line, points in order along it, and a sliver a ten-millionth as
    // high as it is long: none goes around an area.
    for pts in [
        vec![(1.0, 0.0), (0.0, 0.0), (-1.0, 0.0), (0.0, 0.0)],
        vec![(0.0, 0.0), (1.0, 0.0), (2.0, 0.0), (3.0, 0.0)],
        vec![(0.0, 0.0), (1.0, 1e-7), (2.0, 0.0)],
    ] {
        match ClosedSpline::new(&pts) {
            Err(e @ GeometryError::Collinear { .. }) => {
                assert!(e.to_string().contains("lie on one line"), "{e}")
            }
            other => panic!("expected Collinear for {pts:?}, got {other:?}"),
        }
    }
}

#[test]
fn a_thin_sliver_bends_too_sharply_between_named_points() {
    // Ten times the collinearity threshold: an area, but the outline turns almost back at
    // the ends, at its first two points.
    match ClosedSpline::new(&[(0.0, 0.0), (2.0, 0.0), (1.0, 1e-5)]) {
        Err(e @ GeometryError::SharpBend { from, .. }) => {
            assert!(from < 3, "{e}");
            assert!(e.to_string().contains("bends too sharply"), "{e}");
        }
        other => panic!("expected SharpBend, got {other:?}"),
    }
}

#[test]
fn an_outline_far_from_the_origin_is_the_same_outline() {
    // Regularity is judged against the points' extent, not their distance from the origin.
    let near = [(2.0, 0.0), (0.0, 1.2), (-1.6, 0.0), (0.0, -1.1)];
    let far: Vec<(f64, f64)> = near.iter().map(|&(x, y)| (x + 1e8, y - 1e8)).collect();
    let (near, far) = (
        ClosedSpline::new(&near).expect("an oval"),
        ClosedSpline::new(&far).expect("the oval moved far away"),
    );
    let relative = (near.perimeter() - far.perimeter()).abs() / near.perimeter();
    assert!(relative < 1e-6, "perimeters differ by {relative:e}");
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

#[test]
fn a_figure_eight_is_called_self_intersecting_never_clockwise() {
    // Both orientations of the figure eight: its loops' areas cancel, so the sign of the
    // area says nothing; the crossing is what is wrong.
    for reversed in [false, true] {
        let mut pts: Vec<(f64, f64)> = (0..16)
            .map(|i| {
                let t = std::f64::consts::TAU * i as f64 / 16.0;
                (t.sin(), (2.0 * t).sin() * 0.5 + 0.001 * t.cos())
            })
            .collect();
        if reversed {
            pts.reverse();
        }
        match ClosedSpline::new(&pts) {
            Err(e @ GeometryError::SelfIntersecting { .. }) => {
                assert!(e.to_string().contains("intersects itself"), "{e}");
            }
            other => panic!("reversed {reversed}: expected SelfIntersecting, got {other:?}"),
        }
    }
}

/// A smooth counter-clockwise closed curve through `n` points (a wavy ellipse), scaled by
/// `scale`.
fn wavy(n: usize, scale: f64) -> Vec<(f64, f64)> {
    (0..n)
        .map(|i| {
            let t = std::f64::consts::TAU * i as f64 / n as f64;
            let r = 1.0 + 0.1 * (5.0 * t).cos();
            (scale * 2.0 * r * t.cos(), scale * 1.2 * r * t.sin())
        })
        .collect()
}

#[test]
fn splines_build_up_to_the_documented_point_cap() {
    for n in [1_000, 3_000, ClosedSpline::MAX_POINTS] {
        let spline = ClosedSpline::new(&wavy(n, 1.0)).unwrap_or_else(|e| panic!("{n} points: {e}"));
        assert_eq!(spline.points().len(), n);
        // The perimeter of the interpolated curve is the polyline's to the interpolation error.
        let pts = wavy(n, 1.0);
        let polyline: f64 = (0..n)
            .map(|i| {
                let (a, b) = (pts[i], pts[(i + 1) % n]);
                ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt()
            })
            .sum();
        let l = spline.perimeter();
        assert!(
            l >= polyline && l - polyline < 1e-4 * l,
            "{n}: {l} vs {polyline}"
        );
    }
    match ClosedSpline::new(&wavy(ClosedSpline::MAX_POINTS + 1, 1.0)) {
        Err(e @ GeometryError::TooManyPoints { .. }) => {
            assert!(e.to_string().contains("at most 10000"), "{e}");
        }
        other => panic!("expected TooManyPoints, got {other:?}"),
    }
}

#[test]
fn extreme_numbers_in_messages_are_short() {
    let e = Ellipse::new(-1e-300, 1.0)
        .expect_err("negative")
        .to_string();
    assert!(e.ends_with("got -1.000e-300"), "{e}");
    let e = Disk::new(-1e300).expect_err("negative").to_string();
    assert!(e.ends_with("got -1.000e300"), "{e}");
    // Values people write keep their plain form.
    let e = Disk::new(-0.4).expect_err("negative").to_string();
    assert!(e.ends_with("got -0.4"), "{e}");
    let mut pts = wavy(8, 1e-300);
    pts.reverse();
    let e = ClosedSpline::new(&pts)
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
    assert!(e.len() < 200, "{e}");
}

#[test]
fn extreme_sizes_and_proportions_are_refused_in_the_users_terms() {
    for (a, b, says) in [
        (
            1e6,
            1e-6,
            "Ellipse axis ratio max(a, b) / min(a, b) is 1.000e12; at most 1000 is supported",
        ),
        (
            1e4,
            1.0,
            "Ellipse axis ratio max(a, b) / min(a, b) is 10000; at most 1000 is supported",
        ),
        (
            1e-300,
            1e-300,
            "Ellipse semi-axis a is 1.000e-300; sizes from 1e-100 to 1e100 are supported",
        ),
        (
            1e308,
            1e308,
            "Ellipse semi-axis a is 1.000e308; sizes from 1e-100 to 1e100 are supported",
        ),
    ] {
        match Ellipse::new(a, b) {
            Err(e @ GeometryError::OutOfRange { .. }) => {
                assert_eq!(e.to_string(), says);
                assert_eq!(e.code(), "out_of_range");
            }
            other => panic!("{a} x {b}: {other:?}"),
        }
    }
    // The limits themselves build.
    for (a, b) in [(1000.0, 1.0), (1e-100, 1e-100), (1e100, 1e100)] {
        Ellipse::new(a, b).unwrap_or_else(|e| panic!("{a} x {b}: {e}"));
    }
    assert!(matches!(
        Disk::new(1e-101),
        Err(GeometryError::OutOfRange { .. })
    ));
    // A spline at 1e-300 is refused (its points are closer than can be told apart), with
    // the numbers in short notation.
    let e = ClosedSpline::new(&wavy(8, 1e-300))
        .expect_err("tiny")
        .to_string();
    assert!(e.contains("2.200e-300") && e.len() < 200, "{e}");
}

#[test]
fn an_outline_too_far_from_the_origin_for_its_digits_is_refused_in_words() {
    // 1e15 from the origin, a few units across: a coordinate keeps about 16 digits, so the
    // points are barely told apart.
    let points: Vec<(f64, f64)> = [(2.0, 0.0), (0.0, 1.2), (-1.6, 0.0), (0.0, -1.1)]
        .iter()
        .map(|&(x, y)| (x + 1e15, y))
        .collect();
    match ClosedSpline::new(&points) {
        Err(e @ GeometryError::OutOfRange { .. }) => {
            assert!(e.to_string().contains("nearer the origin"), "{e}")
        }
        other => panic!("expected OutOfRange, got {other:?}"),
    }
    // Coordinates below the supported sizes are refused as such, not as coinciding points
    // (their squares vanish).
    let tiny: Vec<(f64, f64)> = [(2.0, 0.0), (0.0, 1.2), (-1.6, 0.0), (0.0, -1.1)]
        .iter()
        .map(|&(x, y)| (x * 1e-300, y * 1e-300))
        .collect();
    match ClosedSpline::new(&tiny) {
        Err(e @ GeometryError::OutOfRange { .. }) => {
            assert!(e.to_string().contains("largest coordinate"), "{e}")
        }
        other => panic!("expected OutOfRange, got {other:?}"),
    }
}
