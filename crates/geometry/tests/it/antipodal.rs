//! Antipodal pairs: known cases, the two defining conditions, and an independent brute-force
//! search that must find nothing the method missed.

use crate::common;

use proptest::prelude::*;
use rollgrasp_geometry::{
    AntipodalPair, ClosedSpline, Curve, Disk, Ellipse, FIGURE6_POINTS, GeometryError, Shape,
    antipodal_pairs, periodic_distance,
};
use rollgrasp_test_support::hands::disk;
use std::f64::consts::{PI, TAU};

/// Both conditions of footnote 2, within `tol`.
fn check_conditions<C: Curve>(c: &C, p: &AntipodalPair, tol: f64) {
    let l = c.perimeter();
    assert!(
        p.s >= 0.0 && p.s < l && p.s_bar >= 0.0 && p.s_bar < l,
        "{p:?} in [0, L)"
    );
    assert!(p.s < p.s_bar, "{p:?} ordered");
    let (n, nb) = (c.normal(p.s), c.normal(p.s_bar));
    assert!(
        (n + nb).norm() <= tol,
        "{p:?}: normals not opposite, {}",
        (n + nb).norm()
    );
    let d = c.point(p.s_bar) - c.point(p.s);
    assert!((d.norm() - p.width).abs() <= tol, "{p:?}: width");
    let off_axis = rollgrasp_geometry::cross(n, d).abs() / d.norm();
    assert!(off_axis <= tol, "{p:?}: chord off the normal by {off_axis}");
    assert!(
        n.dot(&d) > 0.0,
        "{p:?}: inward normals do not face each other"
    );
}

#[test]
fn figure6_pairs() {
    let c = ClosedSpline::new(&FIGURE6_POINTS).expect("valid");
    let pairs = antipodal_pairs(&c).expect("pairs");
    let expected = [
        (0.101303, 4.976278, 3.671560),
        (2.526916, 8.169769, 2.432561),
    ];
    assert_eq!(pairs.len(), expected.len(), "{pairs:?}");
    for (p, (s, sb, w)) in pairs.iter().zip(expected) {
        assert!((p.s - s).abs() < 1e-6, "{p:?}");
        assert!((p.s_bar - sb).abs() < 1e-6, "{p:?}");
        assert!((p.width - w).abs() < 1e-6, "{p:?}");
        check_conditions(&c, p, 1e-9);
    }
}

#[test]
fn disk_is_a_continuum() {
    let d = Disk::new(0.4).expect("valid");
    assert_eq!(
        antipodal_pairs(&d),
        Err(GeometryError::ContinuumOfAntipodalPairs)
    );
    let shape: Shape = disk(2.0);
    assert_eq!(
        antipodal_pairs(&shape),
        Err(GeometryError::ContinuumOfAntipodalPairs)
    );
    let message = GeometryError::ContinuumOfAntipodalPairs.to_string();
    assert!(message.contains("continuum"), "{message}");
}

/// The two axes: (0, L/2) of width 2a and (L/4, 3L/4) of width 2b.
fn check_ellipse(a: f64, b: f64) {
    let e = Ellipse::new(a, b).expect("valid");
    let l = e.perimeter();
    let pairs = antipodal_pairs(&e).expect("pairs");
    assert_eq!(pairs.len(), 2, "a {a}, b {b}: {pairs:?}");
    let mut axes = [(0.0, 0.5 * l, 2.0 * a), (0.25 * l, 0.75 * l, 2.0 * b)];
    axes.sort_by(|x, y| x.0.total_cmp(&y.0));
    for (p, (s, sb, w)) in pairs.iter().zip(axes) {
        assert!(periodic_distance(p.s, s, l) < 1e-9 * l, "{p:?} vs {s}");
        assert!(
            periodic_distance(p.s_bar, sb, l) < 1e-9 * l,
            "{p:?} vs {sb}"
        );
        assert!((p.width - w).abs() < 1e-9 * w, "{p:?} vs {w}");
        check_conditions(&e, p, 1e-9);
    }
}

#[test]
fn ellipse_has_its_two_axes() {
    for (a, b) in [(2.0, 1.0), (1.0, 2.0), (1.001, 1.0), (5.0, 0.3)] {
        check_ellipse(a, b);
    }
}

/// An independent brute-force search: on a dense `(s, s_bar)` grid, every cell where both
/// conditions change sign seeds a 2-D Newton solve; every antipodal pair it converges to must
/// be in the method's list, and every pair in the list must be found this way too.
fn brute_force_missed<C: Curve>(c: &C, pairs: &[AntipodalPair], n: usize) -> Vec<(f64, f64)> {
    let mut seen = vec![false; pairs.len()];
    let l = c.perimeter();
    let h = l / n as f64;
    let nodes: Vec<_> = (0..=n).map(|i| c.eval(i as f64 * h)).collect();
    let wrap_angle = |x: f64| (x + PI).rem_euclid(TAU) - PI;
    let mut missed = Vec::new();
    for i in 0..n {
        for j in 0..n {
            let corners = [(i, j), (i + 1, j), (i, j + 1), (i + 1, j + 1)];
            let psi: Vec<f64> = corners
                .iter()
                .map(|&(a, b)| wrap_angle(nodes[b].angle - nodes[a].angle - PI))
                .collect();
            if psi.iter().any(|v| v.abs() > 0.5) {
                continue;
            }
            if psi.iter().all(|&v| v > 0.0) || psi.iter().all(|&v| v < 0.0) {
                continue;
            }
            let g: Vec<f64> = corners
                .iter()
                .map(|&(a, b)| nodes[a].tangent.dot(&(nodes[b].point - nodes[a].point)))
                .collect();
            if g.iter().all(|&v| v > 0.0) || g.iter().all(|&v| v < 0.0) {
                continue;
            }
            // Newton from the cell center on psi = 0, g = 0.
            let (mut s, mut sb) = ((i as f64 + 0.5) * h, (j as f64 + 0.5) * h);
            let mut ok = false;
            for _ in 0..30 {
                let e = c.eval(s);
                let eb = c.eval(sb);
                let d = eb.point - e.point;
                let f1 = wrap_angle(eb.angle - e.angle - PI);
                let f2 = e.tangent.dot(&d);
                let j11 = -e.curvature;
                let j12 = eb.curvature;
                let j21 = e.curvature * e.normal().dot(&d) - 1.0;
                let j22 = e.tangent.dot(&eb.tangent);
                let det = j11 * j22 - j12 * j21;
                if det.abs() < 1e-14 {
                    break;
                }
                let ds = -(j22 * f1 - j12 * f2) / det;
                let dsb = -(j11 * f2 - j21 * f1) / det;
                s += ds;
                sb += dsb;
                if ds.abs() + dsb.abs() < 1e-13 * l {
                    ok = true;
                    break;
                }
            }
            if !ok || periodic_distance(s, (i as f64 + 0.5) * h, l) > 4.0 * h {
                continue;
            }
            let e = c.eval(s);
            let d = c.point(sb) - e.point;
            if e.normal().dot(&d) <= 0.0 || d.norm() < 1e-9 {
                continue;
            }
            let known = pairs.iter().position(|p| {
                (periodic_distance(p.s, s, l) < 1e-6 && periodic_distance(p.s_bar, sb, l) < 1e-6)
                    || (periodic_distance(p.s, sb, l) < 1e-6
                        && periodic_distance(p.s_bar, s, l) < 1e-6)
            });
            match known {
                Some(k) => seen[k] = true,
                None => missed.push((s.rem_euclid(l), sb.rem_euclid(l))),
            }
        }
    }
    assert!(
        seen.iter().all(|&x| x),
        "brute force did not confirm every pair: {seen:?}"
    );
    missed
}

#[test]
fn figure6_brute_force_finds_nothing_more() {
    let c = ClosedSpline::new(&FIGURE6_POINTS).expect("valid");
    let pairs = antipodal_pairs(&c).expect("pairs");
    assert!(brute_force_missed(&c, &pairs, 1200).is_empty());
}

#[test]
fn dented_shape_pairs_are_all_found() {
    // A three-lobed shape with dents: pairs along the lobes and across the dents.
    let h = [(0.0, 0.0), (0.3, 0.2), (0.0, 0.0)];
    let c = common::star(&h, 18, 0.0).expect("valid");
    assert!(
        c.curvature_range().0 < 0.0,
        "the test shape must have concave parts"
    );
    let pairs = antipodal_pairs(&c).expect("pairs");
    assert!(pairs.len() >= 3, "{pairs:?}");
    for p in &pairs {
        check_conditions(&c, p, 1e-9);
    }
    let missed = brute_force_missed(&c, &pairs, 1000);
    assert!(missed.is_empty(), "missed {missed:?}");
}

proptest! {
    #![proptest_config(common::config(24))]

    #[test]
    fn random_ellipses_have_exactly_their_axes(a in 0.2f64..5.0, ratio in 0.1f64..0.98) {
        check_ellipse(a, a * ratio);
        check_ellipse(a * ratio, a);
    }

    #[test]
    fn convex_curves_have_at_least_two(h in common::harmonics(0.04), n in 8usize..20, rot in 0.0..TAU) {
        let c = common::star(&h, n, rot);
        prop_assume!(c.is_some());
        let c = c.expect("checked");
        prop_assume!(c.curvature_range().0 > 0.0);
        let pairs = antipodal_pairs(&c).expect("pairs");
        prop_assert!(pairs.len() >= 2, "{:?}", pairs);
        for p in &pairs {
            check_conditions(&c, p, 1e-9);
        }
    }
}

proptest! {
    #![proptest_config(common::config(12))]

    #[test]
    fn non_convex_curves_miss_nothing(h in common::harmonics(0.3), n in 10usize..20, rot in 0.0..TAU) {
        let c = common::star(&h, n, rot);
        prop_assume!(c.is_some());
        let c = c.expect("checked");
        prop_assume!(c.curvature_range().0 < 0.0);
        let pairs = antipodal_pairs(&c).expect("pairs");
        for p in &pairs {
            check_conditions(&c, p, 1e-9);
        }
        let missed = brute_force_missed(&c, &pairs, 700);
        prop_assert!(missed.is_empty(), "missed {:?} (found {:?})", missed, pairs);
    }
}

#[test]
fn nearly_round_ellipses_have_their_two_pairs_once() {
    // The closer to a disk, the flatter the chord function: each axis must still be listed
    // once, down to the relative curvature spread (3 times the excess) at which the ellipse
    // counts as a disk.
    for excess in [
        1e-2, 1e-4, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 3e-11, 1e-11, 3e-12, 1.5e-12,
    ] {
        let e = Ellipse::new(1.0 + excess, 1.0).expect("ellipse");
        let l = e.perimeter();
        let pairs = antipodal_pairs(&e).expect("pairs");
        assert_eq!(pairs.len(), 2, "a = 1 + {excess:e}: {pairs:?}");
        // The major axis (ends at s = 0 and L/2) and the minor one (L/4, 3L/4).
        let axis = |p: &AntipodalPair, s: f64| {
            periodic_distance(p.s, s, l) <= 1e-5 * l
                && periodic_distance(p.s_bar, s + 0.5 * l, l) <= 1e-5 * l
        };
        assert!(
            pairs.iter().any(|p| axis(p, 0.0)),
            "a = 1 + {excess:e}: {pairs:?}"
        );
        assert!(
            pairs.iter().any(|p| axis(p, 0.25 * l)),
            "a = 1 + {excess:e}: {pairs:?}"
        );
    }
}

/// An ellipse seen only through its points: the search, not the closed form.
struct Searched<'a>(&'a Ellipse);

impl Curve for Searched<'_> {
    fn perimeter(&self) -> f64 {
        self.0.perimeter()
    }
    fn eval(&self, s: f64) -> rollgrasp_geometry::CurvePoint {
        self.0.eval(s)
    }
    fn curvature_range(&self) -> (f64, f64) {
        self.0.curvature_range()
    }
}

#[test]
fn the_search_finds_an_ellipses_closed_form_axes() {
    for (a, b) in [
        (2.0, 1.0),
        (1.3, 1.0),
        (5.0, 0.5),
        (0.4, 3.0),
        (1.0 + 1e-4, 1.0),
    ] {
        let e = Ellipse::new(a, b).expect("ellipse");
        let l = e.perimeter();
        let closed = antipodal_pairs(&e).expect("pairs");
        let searched = antipodal_pairs(&Searched(&e)).expect("pairs");
        assert_eq!(closed.len(), 2);
        assert_eq!(searched.len(), closed.len(), "({a}, {b}): {searched:?}");
        for (x, y) in closed.iter().zip(&searched) {
            assert!(
                periodic_distance(x.s, y.s, l) <= 1e-6 * l
                    && periodic_distance(x.s_bar, y.s_bar, l) <= 1e-6 * l
                    && (x.width - y.width).abs() <= 1e-9 * l,
                "({a}, {b}): {x:?} against {y:?}"
            );
        }
    }
}

/// An outline with more inflection points than the search supports is refused at once,
/// saying how many and what to do, instead of searching the square of their number of
/// branches.
#[test]
fn a_too_wiggly_outline_is_refused_with_its_inflection_count() {
    let n = 2400;
    let points: Vec<(f64, f64)> = (0..n)
        .map(|i| {
            let t = TAU * i as f64 / n as f64;
            let r = 1.0 + 0.004 * (300.0 * t).cos();
            (r * t.cos(), r * t.sin())
        })
        .collect();
    let c = ClosedSpline::new(&points).expect("spline");
    let (kmin, _) = c.curvature_range();
    assert!(kmin < 0.0, "the outline must have inflections");
    match antipodal_pairs(&c) {
        Err(GeometryError::OutOfRange { what, value, .. }) => {
            assert!(what.contains("inflection"), "{what}");
            assert!(value > 400.0, "{value}");
        }
        other => panic!("expected a refusal, got {other:?}"),
    }
}
