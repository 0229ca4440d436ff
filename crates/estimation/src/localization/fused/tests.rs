//! The fused problem's derivatives and the fused search against brute force, which need the
//! problem itself (not public).

use rollgrasp_geometry::{Hand, ShapeSpec};
use rollgrasp_test_support::hands::{disk, shape};

use super::FusedProblem;
use crate::lm::LeastSquaresProblem;
use crate::{
    FusedOptions, LevenbergMarquardt, LocalizeOptions, Localizer, NoiseModel, Sample, Strategy,
    check_jacobian,
};

#[path = "../../../tests/it/common/rolled.rs"]
mod rolled;

/// Arbitrary (not physical) samples with offsets: the sensitivities are a property of the
/// residual functions, whatever the data.
fn samples() -> Vec<Sample> {
    (0..9)
        .map(|k| {
            let t = k as f64;
            Sample {
                t,
                u: 0.21 * t + 0.05 * (1.3 * t).sin(),
                u_bar: 0.4 - 0.13 * t,
                theta: 0.3 * t,
                theta_bar: -0.1 * t + 0.02 * t * t,
                offset: Some((2.0 + 0.1 * t.cos(), -1.0 + 0.05 * t)),
            }
        })
        .collect()
}

#[test]
fn analytic_sensitivities_match_rebuilt_problems() {
    let hand = Hand {
        object: shape(ShapeSpec::Ellipse { a: 2.0, b: 1.2 }),
        finger: shape(ShapeSpec::Ellipse { a: 0.5, b: 0.35 }),
        finger_bar: disk(0.4),
    };
    let (noise, offset_noise) = (NoiseModel::new(0.01, 0.02), 0.03);
    let data = samples();
    let x = [1.3, 5.2];
    let at = Some((x[0], x[1]));
    let mut problem = FusedProblem::new(&hand, &data, noise, offset_noise, at).expect("ok");
    let mid = problem.sandwich_middle(x);
    let rows = {
        let mut j = faer::Mat::<f64>::zeros(problem.num_residuals(), 2);
        problem.jacobian(&x, j.as_mut());
        j
    };
    // The same sum by central differences of problems rebuilt on perturbed data, with the
    // weight held at this problem's.
    let residuals = |data: &[Sample]| {
        let mut p = FusedProblem::new(&hand, data, noise, offset_noise, at).expect("perturbed");
        p.weight = problem.weight;
        p.variance = problem.variance;
        let mut r = vec![0.0; p.num_residuals()];
        p.residuals(&x, &mut r);
        r
    };
    let eps = 1e-6;
    let mut expected = [[0.0; 2]; 2];
    let (su, st, so) = (0.01f64, 0.02f64, 0.03f64);
    for k in 0..data.len() {
        for field in 0..6 {
            let sigma = match field {
                0 | 1 => su,
                2 | 3 if k == 0 => continue,
                2 | 3 => st,
                _ => so,
            };
            let shifted = |d: f64| {
                let mut s = data.clone();
                let x = &mut s[k];
                let (ox, oy) = x.offset.expect("offset");
                match field {
                    0 => x.u += d,
                    1 => x.u_bar += d,
                    2 => x.theta += d,
                    3 => x.theta_bar += d,
                    4 => x.offset = Some((ox + d, oy)),
                    _ => x.offset = Some((ox, oy + d)),
                }
                residuals(&s)
            };
            let (plus, minus) = (shifted(eps), shifted(-eps));
            let mut v = [0.0; 2];
            for i in 0..plus.len() {
                let g = (plus[i] - minus[i]) / (2.0 * eps);
                v[0] += rows[(i, 0)] * g;
                v[1] += rows[(i, 1)] * g;
            }
            for a in 0..2 {
                for b in 0..2 {
                    expected[a][b] += sigma * sigma * v[a] * v[b];
                }
            }
        }
    }
    for a in 0..2 {
        for b in 0..2 {
            let scale = expected[a][a].abs().max(expected[b][b].abs());
            assert!(
                (mid[a][b] - expected[a][b]).abs() <= 1e-6 * scale,
                "{a}{b}: analytic {mid:?} vs differences {expected:?}"
            );
        }
    }
}

#[test]
fn fused_jacobian_matches_central_differences() {
    let d = rolled::ellipse();
    let samples = d.with_offsets();
    let noise = NoiseModel::new(0.01, 0.01);
    let mut problem =
        FusedProblem::new(&d.hand, &samples, noise, 0.01, Some(d.truth)).expect("problem");
    assert_eq!(problem.num_residuals(), 16 + 2 * 17);
    for x in [[1.3, 5.1], [7.0, 0.2], [d.truth.0, d.truth.1]] {
        let check = check_jacobian(&mut problem, &x, 1e-6).expect("check");
        assert!(check.max_abs_error < 1e-6, "{x:?}: {check:?}");
    }
    // The predicted offsets at the truth are the measured ones.
    for k in [0, 7, 16] {
        let o = problem.predicted_offset(k, d.truth.0, d.truth.1);
        let m = d.offsets[k];
        assert!(
            (o.x - m.0).abs() < 1e-9 && (o.y - m.1).abs() < 1e-9,
            "{k}: {o:?} {m:?}"
        );
    }
}

/// The pruned search against brute force: the fused cost on a grid four times finer than the
/// search's, refined from its best nodes, finds nothing better than the search's answer.
#[test]
fn fused_search_finds_the_minimum_a_dense_scan_finds() {
    let d = rolled::ellipse();
    let samples = d.with_offsets();
    for sigma in [0.0, 0.003] {
        let noise = NoiseModel::new(sigma, sigma);
        let options = LocalizeOptions::new(Strategy::Fused(
            FusedOptions::default().with_offset_noise(sigma),
        ))
        .with_noise(noise);
        let found = Localizer::new(options)
            .expect("options")
            .localize(&d.hand, &samples)
            .expect("localizes");
        let m = 4 * found.grid_size.expect("grid");
        let l = found.perimeter;
        let problem = FusedProblem::new(
            &d.hand,
            &samples,
            noise,
            sigma,
            Some((found.s0, found.s0_bar)),
        )
        .expect("problem");
        let mut nodes: Vec<(f64, f64, f64)> = Vec::with_capacity(m * m);
        for j in 0..m {
            for k in 0..m {
                let (a, b) = (l * j as f64 / m as f64, l * k as f64 / m as f64);
                nodes.push((problem.cost(a, b), a, b));
            }
        }
        nodes.sort_by(|x, y| x.0.total_cmp(&y.0));
        let mut refine = problem.clone();
        for &(_, a, b) in nodes.iter().take(8) {
            let solved = LevenbergMarquardt::new()
                .minimize(&mut refine, &[a + l, b + l])
                .expect("refines");
            let cost = solved.report.final_cost;
            assert!(
                cost >= found.cost - 1e-9 * (1.0 + found.cost),
                "noise {sigma}: the dense scan found {cost:e} at {:?}, the search {:e}",
                solved.x,
                found.cost
            );
        }
    }
}
