//! Speed targets of the geometry layer on the Figure 6 spline: one `Phi(a, b)` and
//! one point + tangent + curvature at most 100 ns, building the curve and finding all
//! antipodal pairs at most 1 ms each; shape queries for the kinematics layer; and the
//! ellipse's evaluations (a sine and a cosine each), whole and as the localization residuals
//! ask for them (tangent angle and curvature).

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{Isometry2, Point2};
use rollgrasp_geometry::{
    ClosedSpline, Curve, FIGURE6_POINTS, ShapeQuery, ShapeSpec, antipodal_pairs,
};
use rollgrasp_test_support::hands;
use std::hint::black_box;

fn figure6() -> ClosedSpline {
    ClosedSpline::new(&FIGURE6_POINTS).expect("figure 6 spline is valid")
}

fn curve(c: &mut Criterion) {
    let spline = figure6();
    let l = spline.perimeter();
    let mut k = 0usize;
    c.bench_function("figure6/total_curvature", |b| {
        b.iter(|| {
            k = (k + 1) % 97;
            let a = l * k as f64 / 97.0;
            black_box(spline.total_curvature(black_box(a), black_box(a + 3.7)))
        })
    });
    c.bench_function("figure6/point_tangent_curvature", |b| {
        b.iter(|| {
            k = (k + 1) % 97;
            let e = spline.eval(black_box(l * k as f64 / 97.0));
            black_box((e.point, e.tangent, e.curvature))
        })
    });
    c.bench_function("figure6/build", |b| {
        b.iter(|| black_box(ClosedSpline::new(black_box(&FIGURE6_POINTS))))
    });
    c.bench_function("figure6/antipodal_pairs", |b| {
        b.iter(|| black_box(antipodal_pairs(black_box(&spline))))
    });
    // The `ellipse` fixture's object.
    let ellipse = hands::ellipse().object;
    let l = ellipse.perimeter();
    c.bench_function("ellipse/point_tangent_curvature", |b| {
        b.iter(|| {
            k = (k + 1) % 97;
            let e = ellipse.eval(black_box(l * k as f64 / 97.0));
            black_box((e.point, e.tangent, e.curvature))
        })
    });
    c.bench_function("ellipse/angle_curvature", |b| {
        b.iter(|| {
            k = (k + 1) % 97;
            // One lap up, as the localization's solver asks.
            black_box(ellipse.angle_curvature(black_box(l * (1.0 + k as f64 / 97.0))))
        })
    });
    c.bench_function("ellipse/build", |b| {
        b.iter(|| black_box(ShapeSpec::Ellipse { a: 2.0, b: 1.2 }.build()))
    });
}

fn queries(c: &mut Criterion) {
    let shape = hands::figure6_object();
    let query = ShapeQuery::new(&shape, 1e-3).expect("query");
    let finger = ShapeQuery::new(&hands::disk(0.4), 1e-3).expect("query");
    let mut k = 0usize;
    c.bench_function("figure6/signed_distance", |b| {
        b.iter(|| {
            k = (k + 1) % 101;
            let a = std::f64::consts::TAU * k as f64 / 101.0;
            let r = 1.0 + 0.01 * k as f64;
            black_box(query.signed_distance(&Point2::new(r * a.cos(), r * a.sin())))
        })
    });
    c.bench_function("figure6/query_new", |b| {
        b.iter(|| black_box(ShapeQuery::new(black_box(&shape), 1e-3)))
    });
    let id = Isometry2::identity();
    let pose = Isometry2::translation(2.6, 0.3);
    c.bench_function("figure6/distance_to_disk", |b| {
        b.iter(|| black_box(query.distance(&id, &finger, black_box(&pose))))
    });
    c.bench_function("figure6/penetration_of_disk", |b| {
        b.iter(|| black_box(query.penetration(&id, &finger, black_box(&pose), Some((3.0, 0.3)))))
    });
}

criterion_group!(benches, curve, queries);
criterion_main!(benches);
