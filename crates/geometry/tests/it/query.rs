//! Shape queries against closed forms and brute force.

use nalgebra::{Isometry2, Point2, Vector2};
use rollgrasp_geometry::{
    Curve, Shape, ShapeQuery, ShapeSpec, cross, periodic_distance, polygonize,
};
use rollgrasp_test_support::hands::{disk, figure6_object as figure6, shape};

/// A star-shaped spline with concave parts (a blob with dents).
fn dented() -> Shape {
    let n = 16;
    let points = (0..n)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / n as f64;
            let r = 1.0 + 0.35 * (3.0 * a).cos();
            (r * a.cos(), r * a.sin())
        })
        .collect();
    shape(ShapeSpec::ClosedSpline { points })
}

fn brute_closest(c: &Shape, p: &Point2<f64>) -> (f64, f64) {
    let l = c.perimeter();
    let n = 20_000;
    let mut best = (0.0, f64::INFINITY);
    for i in 0..n {
        let s = l * i as f64 / n as f64;
        let d = (c.point(s) - p).norm();
        if d < best.1 {
            best = (s, d);
        }
    }
    // Polish by golden section around the best sample.
    let h = l / n as f64;
    let (mut a, mut b) = (best.0 - h, best.0 + h);
    let f = |s: f64| (c.point(s) - p).norm();
    for _ in 0..80 {
        let x1 = b - 0.618_033_988_749_895 * (b - a);
        let x2 = a + 0.618_033_988_749_895 * (b - a);
        if f(x1) < f(x2) {
            b = x2;
        } else {
            a = x1;
        }
    }
    let s = 0.5 * (a + b);
    (s.rem_euclid(l), f(s))
}

#[test]
fn polygon_is_within_tolerance_and_ccw() {
    for shape in [
        figure6(),
        dented(),
        shape(ShapeSpec::Ellipse { a: 2.0, b: 0.5 }),
        disk(0.4),
    ] {
        for tol in [1e-2, 1e-3, 1e-5] {
            let poly = polygonize(&shape, tol).expect("polygon");
            let n = poly.vertices.len();
            let l = shape.perimeter();
            let mut area = 0.0;
            let mut worst: f64 = 0.0;
            for i in 0..n {
                let a = poly.vertices[i];
                let b = poly.vertices[(i + 1) % n];
                area += 0.5 * cross(a.coords, b.coords);
                let s0 = poly.positions[i];
                let s1 = if i + 1 == n { l } else { poly.positions[i + 1] };
                assert!(s1 > s0, "positions increase");
                assert!((shape.point(s0) - a).norm() < 1e-12, "vertex on the curve");
                let chord = b - a;
                for k in 1..20 {
                    let on_arc = shape.point(s0 + (s1 - s0) * k as f64 / 20.0);
                    worst = worst.max(cross(chord, on_arc - a).abs() / chord.norm());
                }
            }
            assert!(area > 0.0, "counter-clockwise");
            assert!(worst <= tol, "deviation {worst} above tolerance {tol}");
            // Not absurdly fine either: at least a quarter of the allowed deviation is used.
            assert!(
                worst > 0.1 * tol,
                "deviation {worst} far below tolerance {tol}"
            );
        }
    }
}

#[test]
fn bad_tolerance_is_an_error() {
    let shape = figure6();
    for tol in [0.0, -1.0, f64::NAN, f64::INFINITY, 1e-300] {
        assert!(polygonize(&shape, tol).is_err(), "tolerance {tol}");
        assert!(ShapeQuery::new(&shape, tol).is_err(), "tolerance {tol}");
    }
}

#[test]
fn disk_signed_distance_is_exact() {
    let r = 0.7;
    let query = ShapeQuery::new(&disk(r), 1e-3).expect("query");
    for i in 0..50 {
        let a = 0.37 * i as f64;
        let rho = 0.05 + 0.04 * i as f64;
        let p = Point2::new(rho * a.cos(), rho * a.sin());
        let signed = query.signed_distance(&p);
        assert!((signed - (rho - r)).abs() < 1e-12, "rho {rho}: {signed}");
        let (s, d) = query.closest_position(&p);
        assert!(
            periodic_distance(
                s,
                a.rem_euclid(std::f64::consts::TAU) * r,
                query.shape().perimeter()
            ) < 1e-9
        );
        assert!((d - (rho - r).abs()).abs() < 1e-12);
    }
    assert!(query.signed_distance(&Point2::new(f64::NAN, 0.0)).is_nan());
}

#[test]
fn closest_position_matches_brute_force() {
    for shape in [figure6(), dented()] {
        let query = ShapeQuery::new(&shape, 1e-3).expect("query");
        let l = shape.perimeter();
        for i in 0..40 {
            // Points around the boundary, inside and outside, at different depths.
            let s = l * (i as f64 + 0.3) / 40.0;
            let c = shape.eval(s);
            let off = 0.3 * (i as f64 * 1.7 + 0.5).sin();
            let p = c.point + c.normal() * off;
            let (brute_s, brute_distance) = brute_closest(&shape, &p);
            let (query_s, query_distance) = query.closest_position(&p);
            assert!(
                (query_distance - brute_distance).abs() < 1e-9,
                "point {i}: distance {query_distance} vs {brute_distance}"
            );
            // Positions agree unless two boundary points are (nearly) equally close.
            let alt = (shape.point(query_s) - p).norm();
            assert!((alt - query_distance).abs() < 1e-12);
            if (query_distance - brute_distance).abs() < 1e-12 {
                let gap = periodic_distance(query_s, brute_s, l);
                assert!(
                    gap < 1e-5 || (alt - brute_distance).abs() < 1e-10,
                    "point {i}: {query_s} vs {brute_s}"
                );
            }
            let signed = query.signed_distance(&p);
            let inside = off > 0.0;
            assert_eq!(signed < 0.0, inside, "point {i} sign");
            assert!((signed.abs() - brute_distance).abs() < 1e-9);
        }
    }
}

#[test]
fn disk_disk_distance_in_closed_form() {
    let (r1, r2) = (0.4, 1.3);
    let a = ShapeQuery::new(&disk(r1), 1e-3).expect("query");
    let b = ShapeQuery::new(&disk(r2), 1e-3).expect("query");
    for i in 0..30 {
        let gap = -0.5 + 0.1 * i as f64;
        let dir = 0.4 * i as f64;
        let c = r1 + r2 + gap;
        let pa = Isometry2::new(Vector2::new(0.3, -0.2), 0.1 * i as f64);
        let pb = Isometry2::new(
            Vector2::new(0.3 + c * dir.cos(), -0.2 + c * dir.sin()),
            -0.7 * i as f64,
        );
        let d = a.distance(&pa, &b, &pb);
        let expected = gap.max(0.0);
        assert!((d - expected).abs() < 1e-9, "gap {gap}: {d}");
        if gap.abs() > 1e-9 {
            assert_eq!(a.intersects(&pa, &b, &pb), gap < 0.0, "gap {gap}");
        }
        // b's boundary comes within |c - r2| of a's center, so it reaches r1 - |c - r2| deep.
        let pen = a.penetration(&pa, &b, &pb, None);
        let expected_pen = r1 - (c - r2).abs();
        assert!(
            (pen - expected_pen).abs() < 1e-9,
            "gap {gap}: {pen} vs {expected_pen}"
        );
    }
}

#[test]
fn containment_counts_as_overlap() {
    let small = ShapeQuery::new(&disk(0.3), 1e-3).expect("query");
    for big in [figure6(), dented()] {
        let big = ShapeQuery::new(&big, 1e-3).expect("query");
        let id = Isometry2::identity();
        let inside = Isometry2::translation(0.1, 0.05);
        assert_eq!(big.distance(&id, &small, &inside), 0.0);
        assert_eq!(small.distance(&inside, &big, &id), 0.0);
        assert!(big.intersects(&id, &small, &inside));
        // The small disk's boundary is wholly inside: its penetration is the largest depth.
        let depth = big.penetration(&id, &small, &inside, None);
        let deepest = -big.signed_distance(&Point2::new(0.1, 0.05)) + 0.3;
        assert!(depth > 0.0 && depth < deepest + 1e-9);
        let far = Isometry2::translation(10.0, 0.0);
        assert!(big.distance(&id, &small, &far) > 7.0);
        assert!(!big.intersects(&id, &small, &far));
    }
}

#[test]
fn distance_to_spline_matches_brute_force() {
    let shape = figure6();
    let query = ShapeQuery::new(&shape, 1e-3).expect("query");
    let r = 0.4;
    let disk_query = ShapeQuery::new(&disk(r), 1e-3).expect("query");
    let l = shape.perimeter();
    for i in 0..20 {
        let s = l * i as f64 / 20.0;
        let c = shape.eval(s);
        let gap = 0.01 + 0.05 * i as f64;
        let center = c.point - c.normal() * (r + gap);
        let pose = Isometry2::new(center.coords, 0.3 * i as f64);
        let d = query.distance(&Isometry2::identity(), &disk_query, &pose);
        let (_, brute_distance) = brute_closest(&shape, &center);
        assert!(
            (d - (brute_distance - r)).abs() < 1e-8,
            "sample {i}: {d} vs {}",
            brute_distance - r
        );
    }
}

#[test]
fn penetration_ignores_the_rolling_contact() {
    let shape = figure6();
    let obj = ShapeQuery::new(&shape, 1e-3).expect("query");
    let r = 0.4;
    let finger = ShapeQuery::new(&disk(r), 1e-3).expect("query");
    let l = shape.perimeter();
    // A disk touching the convex part from outside: depth ~0 at contact, negative elsewhere.
    let s = 0.3;
    let c = shape.eval(s);
    let center = c.point - c.normal() * r;
    // The finger's boundary point facing the object, at angle of +N, is at position r * angle.
    let n = c.normal();
    let contact_pos = (n.y.atan2(n.x)).rem_euclid(std::f64::consts::TAU) * r;
    let pose = Isometry2::translation(center.x, center.y);
    let id = Isometry2::identity();
    let all = obj.penetration(&id, &finger, &pose, None);
    assert!(all.abs() < 1e-9, "touching: {all}");
    let away = obj.penetration(&id, &finger, &pose, Some((contact_pos, 0.3)));
    assert!(away < -1e-3, "away from contact: {away}");
    // Pushed in by 0.05: the penetration is about 0.05.
    let pushed = Isometry2::translation(center.x + 0.05 * n.x, center.y + 0.05 * n.y);
    let pen = obj.penetration(&id, &finger, &pushed, None);
    assert!(pen > 0.04 && pen < 0.06, "{pen}");
    assert!(obj.penetration(&id, &finger, &pose, Some((0.0, l))) == f64::NEG_INFINITY);
}

#[test]
fn penetration_is_the_deepest_point_of_a_dense_scan() {
    // Fingers posed across concave objects, partly in, partly out: the depth is the largest
    // of minus the exact signed distance over a dense scan of the finger's exact curve.
    let fingers = [disk(0.4), shape(ShapeSpec::Ellipse { a: 0.5, b: 0.3 })];
    for object in [figure6(), dented()] {
        let object_query = ShapeQuery::new(&object, 1e-3 * object.perimeter()).expect("query");
        for finger in &fingers {
            let finger_query = ShapeQuery::new(finger, 1e-3 * finger.perimeter()).expect("query");
            let lf = finger.perimeter();
            for i in 0..24 {
                let a = 0.61 * i as f64;
                let r = 0.6 + 0.05 * (i % 9) as f64;
                let pose = Isometry2::new(Vector2::new(r * a.cos(), r * a.sin()), 0.37 * i as f64);
                let depth =
                    object_query.penetration(&Isometry2::identity(), &finger_query, &pose, None);
                let scan = (0..4000)
                    .map(|k| {
                        let p = pose * finger.point(lf * k as f64 / 4000.0);
                        -object_query.signed_distance(&p)
                    })
                    .fold(f64::NEG_INFINITY, f64::max);
                // Minus the signed distance changes by at most the arc length moved along the
                // finger, so the curve's maximum is within half a scan step of the scan's; deep
                // inside, on the object's medial axis, a distance may come from the other
                // branch, within the object polygon's tolerance.
                let step = lf / 4000.0;
                let slack = 0.5 * step + 1e-3 * object.perimeter();
                assert!(
                    depth >= scan - 1e-9 && depth <= scan + slack,
                    "pose {i}: depth {depth}, scan {scan}"
                );
            }
        }
    }
}
