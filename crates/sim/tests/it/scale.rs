//! The same scene at every scale gets the same answer up to scale: the tolerances and margins
//! of every layer are relative to the object's size and curvature.

use rollgrasp_sim::{ProcedureOptions, Scene, pair_distance, run_procedure};

/// The ellipse fixture with every length multiplied by `k` (rates and times unchanged).
fn ellipse_scaled(k: f64) -> Scene {
    let f = |x: f64| format!("{:?}", x * k);
    let text = format!(
        "Scene(
    name: \"ellipse x{k:e}\",
    object: Ellipse(a: {}, b: {}),
    fingers: (Disk(radius: {}), Ellipse(a: {}, b: {})),
    initial: (s: {}, s_bar: {}, u: 0.0, u_bar: {}, theta_object: 0.3),
    motion: Prescribed(omega: Constant(0.6), omega_bar: Constant(1.1), omega_object: Constant(-0.3)),
    sensing: (duration: 2.0, interval: 0.125, noise: (u: 0.0, theta: 0.0), seed: 1),
)",
        f(2.0),
        f(1.2),
        f(0.4),
        f(0.5),
        f(0.35),
        f(1.0),
        f(6.0),
        f(0.3)
    );
    Scene::parse(&text, "scaled ellipse").unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn the_ellipse_from_1e_minus_3_to_1e3_gets_the_same_grasp_up_to_scale() {
    let mut reference = None;
    for k in [1e-3, 1e-2, 0.05, 1.0, 20.0, 1e2, 1e3] {
        let experiment = ellipse_scaled(k)
            .build("scaled ellipse")
            .unwrap_or_else(|e| panic!("x{k}: {e}"));
        let out = run_procedure(&experiment, &ProcedureOptions::default(), &mut |_| {})
            .unwrap_or_else(|e| panic!("x{k}: {e}"));
        let l = out.perimeter;
        assert!(out.check.holds, "x{k}: {}", out.check.reason);
        assert!(
            out.localization_error <= 1e-9 * l,
            "x{k}: {}",
            out.localization_error
        );
        assert!(out.control.error <= 1e-6 * l, "x{k}: {}", out.control.error);
        // The plan, in fractions of the perimeter, up to the ellipse's half-turn symmetry.
        let target = (out.plan.target.0 / l, out.plan.target.1 / l);
        let tau = out.plan.tau;
        match reference {
            None => reference = Some((target, tau)),
            Some((first, first_tau)) => {
                let image = (first.0 + 0.5, first.1 + 0.5);
                let d = pair_distance(target, first, 1.0).min(pair_distance(target, image, 1.0));
                assert!(d < 1e-9, "x{k}: target {target:?} against {first:?}");
                assert!(
                    (tau - first_tau).abs() < 1e-9 * first_tau,
                    "x{k}: tau {tau} against {first_tau}"
                );
            }
        }
    }
}
