//! Every size a scene gives has a bound that holds up to the bound: the control steps of the
//! grasp, the random starts, the sample count (accepted at a million even when nothing moves),
//! and a byte-order mark at the start of a file.

use crate::{GOOD, build, replace};
use rollgrasp_sim::{Measurements, Scene};

/// The test scene with a `grasp` block.
fn with_grasp(grasp: &str) -> String {
    replace(
        GOOD,
        "seed: 7),\n",
        &format!("seed: 7),\n    grasp: {grasp},\n"),
    )
}

#[test]
fn the_grasp_time_is_capped_in_control_steps() {
    // 10^6 steps at 200 Hz are 5000 s: accepted; one period more is not.
    assert!(build(&with_grasp("(tau: Some(5000.0))"), "s.ron").is_ok());
    for grasp in [
        "(tau: Some(5000.01))",
        "(tau: Some(1e9))",
        "(tau: Some(1e308))",
    ] {
        let e = build(&with_grasp(grasp), "s.ron")
            .expect_err(grasp)
            .to_string();
        assert!(
            e.starts_with("s.ron: grasp.tau: tau * rate_hz = ")
                && e.contains("control steps; at most 1e6 are supported"),
            "{e}"
        );
    }
    let e = build(&with_grasp("(tau: Some(10.0), rate_hz: 1e6)"), "s.ron")
        .expect_err("10 s at 1 MHz")
        .to_string();
    assert!(e.contains("1.000e7 control steps"), "{e}");
}

#[test]
fn the_random_starts_of_the_grasp_strategy_are_capped() {
    assert!(
        build(
            &with_grasp("(strategy: multi(starts: 10000, seed: 1))"),
            "s"
        )
        .is_ok()
    );
    let e = build(
        &with_grasp("(strategy: multi(starts: 100000000, seed: 1))"),
        "s.ron",
    )
    .expect_err("10^8 starts")
    .to_string();
    assert_eq!(
        e,
        "s.ron: grasp.strategy.starts: must be at most 10000, got 100000000"
    );
    let e = build(
        &with_grasp("(strategy: MultiStart(starts: 0, seed: 1))"),
        "s.ron",
    )
    .expect_err("no starts")
    .to_string();
    assert!(e.contains("grasp.strategy.starts"), "{e}");
}

#[test]
fn a_byte_order_mark_at_the_start_of_a_file_is_accepted() {
    let dir = tempfile::tempdir().expect("tempdir");
    let scene = dir.path().join("bom.ron");
    std::fs::write(&scene, format!("\u{feff}{GOOD}")).expect("write");
    assert_eq!(
        Scene::load(&scene).expect("a scene with a BOM"),
        Scene::parse(GOOD, "plain").expect("plain")
    );
    let measurements = dir.path().join("bom.measurements.ron");
    std::fs::write(
        &measurements,
        "\u{feff}Measurements(samples: [(t: 0.0, u: 0.0, u_bar: 0.3, theta: 0.0, theta_bar: 0.0)])",
    )
    .expect("write");
    let read = Measurements::load(&measurements).expect("measurements with a BOM");
    assert_eq!(read.samples.len(), 1);
    // Only at the start: a mark inside the text is still an error.
    std::fs::write(&scene, GOOD.replacen("object", "\u{feff}object", 1)).expect("write");
    assert!(Scene::load(&scene).is_err());
}

/// The ellipse fixture's shapes with the given rates and sensing block.
fn ellipse_scene(rates: &str, sensing: &str) -> String {
    format!(
        r#"Scene(
    name: "many",
    object: Ellipse(a: 2.0, b: 1.2),
    fingers: (Disk(radius: 0.4), Ellipse(a: 0.5, b: 0.35)),
    initial: (s: 1.0, s_bar: 6.0, u: 0.0, u_bar: 0.3, theta_object: 0.3),
    motion: Prescribed({rates}),
    sensing: {sensing},
)"#
    )
}

#[test]
fn more_samples_than_the_old_step_budget_simulate_when_nothing_moves_or_moves_slowly() {
    // 300,001 samples: above the fixed budget of 250,000 integration steps that used to make
    // any such motion "too fast to follow", well within the cap of 10^6 intervals.
    let sensing = "(duration: 300.0, interval: 0.001, noise: (u: 0.0, theta: 0.0), seed: 1)";
    for rates in [
        "omega: Constant(0.0), omega_bar: Constant(0.0), omega_object: Constant(0.0)",
        "omega: Constant(0.002), omega_bar: Constant(0.0037), omega_object: Constant(-0.001)",
    ] {
        let experiment = build(&ellipse_scene(rates, sensing), "many.ron").expect("valid");
        let out = rollgrasp_sim::simulate(&experiment).unwrap_or_else(|e| panic!("{rates}: {e}"));
        assert_eq!(out.measurements.samples.len(), 300_001);
        assert_eq!(out.truth.samples.len(), 300_001);
    }
}

/// A rate beyond the cap (1e4 rad/s) is refused before anything runs, naming the field; one
/// at the cap is followed, or stopped by the step budget at a named time: never a hang.
#[test]
fn absurd_rates_are_refused_and_rates_at_the_cap_are_bounded() {
    let sensing = "(duration: 1.0, interval: 0.5, noise: (u: 0.0, theta: 0.0), seed: 1)";
    let rates = "omega: Constant(1e12), omega_bar: Constant(1.1), omega_object: Constant(-0.3)";
    let e = build(&ellipse_scene(rates, sensing), "fast.ron")
        .expect_err("1e12 rad/s")
        .to_string();
    assert!(
        e.contains("fast.ron") && e.contains("motion.omega = 1.000e12: at most 1e4 rad/s"),
        "{e}"
    );
    let rates = "omega: Constant(1e4), omega_bar: Constant(1.1), omega_object: Constant(-0.3)";
    let experiment = build(&ellipse_scene(rates, sensing), "fast.ron").expect("at the cap");
    match rollgrasp_sim::simulate(&experiment) {
        Ok(out) => assert_eq!(out.measurements.samples.len(), 3),
        Err(e) => {
            let e = e.to_string();
            assert!(e.contains("fast.ron") && e.contains("t = "), "{e}");
        }
    }
}
