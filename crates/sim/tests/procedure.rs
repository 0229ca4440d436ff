//! The whole procedure on the contract's scenes (the acceptance criteria of the grasp issue
//! that concern the library; the command line has its own end-to-end tests).

use rollgrasp_control::ControlKind;
use rollgrasp_sim::{ProcedureOptions, Scene, run_procedure};

fn fixture(name: &str) -> Scene {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures")
        .join(name);
    Scene::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn figure6_builder_is_the_fixture() {
    assert_eq!(Scene::figure6(), fixture("figure6.ron"));
}

#[test]
fn figure6_noise_free_feedback_reaches_the_target() {
    let scene = Scene::figure6();
    let options = ProcedureOptions {
        compare_control: true,
        ..Default::default()
    };
    let out =
        run_procedure(&scene, "figure6", &options, &mut |_| {}).unwrap_or_else(|e| panic!("{e}"));
    let l = out.perimeter;
    eprintln!("timings {:?}", out.timings);
    eprintln!(
        "loc error {:e}, grasp error {:e} ({:?}), compare {:?}",
        out.localization_error,
        out.control.error,
        out.control.kind,
        out.comparison.as_ref().map(|c| c.error)
    );
    eprintln!(
        "plan {:?} tau {} reason {}",
        out.plan.target, out.plan.tau, out.plan.reason
    );
    assert_eq!(out.control.kind, ControlKind::Feedback);
    assert!(
        out.localization_error < 1e-9 * l,
        "{}",
        out.localization_error
    );
    assert!(out.control.error <= 1e-6 * l, "{}", out.control.error);
    assert!(out.check.holds, "{}", out.check.reason);
    let open = out.comparison.expect("compared");
    assert_eq!(open.kind, ControlKind::OpenLoop);
    assert!(open.error.is_finite());
}
