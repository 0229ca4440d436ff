//! Localization from noisy data: the spread of the estimate against the Cramer-Rao bound.

use crate::common::scenes as common;
use faer::linalg::solvers::Solve;
use rollgrasp_estimation::{LocalizationProblem, Localizer, NoiseModel};
use rollgrasp_geometry::shortest_step;

/// The Cramer-Rao bound of `(s0, s0_bar)` to first order: the measurements enter the `n`
/// residual equations through `A` (the noise covariance of the residuals `S = A diag A^T`), so
/// the best unbiased estimator has covariance `(J^T S^-1 J)^-1` (the Gauss-Helmert model).
fn cramer_rao(
    problem: &LocalizationProblem<'_>,
    s0: f64,
    s0_bar: f64,
    noise: &NoiseModel,
) -> [[f64; 2]; 2] {
    let j = problem.jacobian_at(s0, s0_bar);
    let s = problem.residual_covariance(s0, s0_bar, noise);
    let llt = s
        .llt(faer::Side::Lower)
        .expect("the residual covariance is positive definite");
    let sj = llt.solve(&j);
    let info = j.transpose() * &sj;
    let det = info[(0, 0)] * info[(1, 1)] - info[(0, 1)] * info[(1, 0)];
    [
        [info[(1, 1)] / det, -info[(0, 1)] / det],
        [-info[(1, 0)] / det, info[(0, 0)] / det],
    ]
}

#[test]
fn figure6_rmse_is_near_the_cramer_rao_bound() {
    let scene = common::figure6();
    let clean = common::samples(&scene).expect("figure 6 is valid");
    let noise = NoiseModel::new(2e-3, 2e-3);
    let options = common::global().with_noise(noise);
    let truth_problem = LocalizationProblem::new(&scene.hand, &clean).expect("problem");
    let crb = cramer_rao(&truth_problem, scene.s0, scene.s0_bar, &noise);
    let l = rollgrasp_geometry::Curve::perimeter(&scene.hand.object);
    let mut localizer = Localizer::new(options).expect("options");
    let mut rng = common::rng(7);
    let trials = 200;
    let (mut sq0, mut sq1) = (0.0, 0.0);
    let (mut var0, mut var1) = (0.0, 0.0);
    for trial in 0..trials {
        let samples = common::noisy(&clean, &scene, noise.u, noise.theta, &mut rng);
        let found = localizer
            .localize(&scene.hand, &samples)
            .expect("localizes");
        let e0 = shortest_step(scene.s0, found.s0, l);
        let e1 = shortest_step(scene.s0_bar, found.s0_bar, l);
        assert!(
            e0.abs().max(e1.abs()) < 0.02 * l,
            "trial {trial}: the estimate left the truth's basin: ({}, {})",
            found.s0,
            found.s0_bar
        );
        sq0 += e0 * e0;
        sq1 += e1 * e1;
        let (d0, d1) = found.std.expect("an uncertainty for a well-posed scene");
        var0 += d0 * d0;
        var1 += d1 * d1;
    }
    let n = trials as f64;
    let rmse = ((sq0 / n).sqrt(), (sq1 / n).sqrt());
    let bound = (crb[0][0].sqrt(), crb[1][1].sqrt());
    let reported = ((var0 / n).sqrt(), (var1 / n).sqrt());
    let ratio = (rmse.0 / bound.0, rmse.1 / bound.1);
    eprintln!(
        "figure 6, noise u {} theta {}, {trials} trials: RMSE ({:.3e}, {:.3e}), Cramer-Rao ({:.3e}, {:.3e}), ratio ({:.3}, {:.3}); reported 1-sigma ({:.3e}, {:.3e})",
        noise.u,
        noise.theta,
        rmse.0,
        rmse.1,
        bound.0,
        bound.1,
        ratio.0,
        ratio.1,
        reported.0,
        reported.1
    );
    assert!(ratio.0 <= 1.5 && ratio.1 <= 1.5, "RMSE / CRB = {ratio:?}");
    // The reported uncertainty describes the estimator's actual spread.
    for (r, e) in [(reported.0, rmse.0), (reported.1, rmse.1)] {
        assert!((0.7..1.4).contains(&(r / e)), "reported {r} vs RMSE {e}");
    }

    // Without a noise model the estimate is the plain minimum of equation (12), which cannot
    // discount the error that the shared first readings put into every equation: same data,
    // larger spread.
    let mut plain = Localizer::new(common::global()).expect("options");
    let mut rng = common::rng(7);
    let (mut sq0, mut sq1) = (0.0, 0.0);
    for _ in 0..trials {
        let samples = common::noisy(&clean, &scene, noise.u, noise.theta, &mut rng);
        let found = plain.localize(&scene.hand, &samples).expect("localizes");
        let e0 = shortest_step(scene.s0, found.s0, l);
        let e1 = shortest_step(scene.s0_bar, found.s0_bar, l);
        sq0 += e0 * e0;
        sq1 += e1 * e1;
    }
    let rmse_plain = ((sq0 / n).sqrt(), (sq1 / n).sqrt());
    eprintln!(
        "without the noise model (plain equation 12): RMSE ({:.3e}, {:.3e}), ratio to Cramer-Rao ({:.3}, {:.3})",
        rmse_plain.0,
        rmse_plain.1,
        rmse_plain.0 / bound.0,
        rmse_plain.1 / bound.1
    );
    assert!(rmse_plain.0 + rmse_plain.1 >= rmse.0 + rmse.1);
}

#[test]
fn residual_std_is_the_root_of_the_covariance_diagonal() {
    let scene = common::figure6();
    let clean = common::samples(&scene).expect("figure 6 is valid");
    let problem = LocalizationProblem::new(&scene.hand, &clean).expect("problem");
    let noise = NoiseModel::new(2e-3, 5e-4);
    let (s0, s0_bar) = (scene.s0 + 0.1, scene.s0_bar - 0.2);
    let cov = problem.residual_covariance(s0, s0_bar, &noise);
    let std = problem.residual_std(s0, s0_bar, &noise);
    assert_eq!(std.len(), problem.num_equations());
    for (i, sigma) in std.iter().enumerate() {
        let want = cov[(i, i)].sqrt();
        assert!(
            (sigma - want).abs() <= 1e-14 * want,
            "residual {i}: {sigma} vs {want}"
        );
        // Never below the rotations' own noise: each residual has two of them.
        assert!(*sigma >= 2f64.sqrt() * noise.theta * (1.0 - 1e-12));
    }
}
