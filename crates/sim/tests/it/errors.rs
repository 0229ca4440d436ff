//! Every error has a stable code: snake case, documented, and one per kind.

use crate::{GOOD, build, replace};
use rollgrasp_control::{ControlError, ControlKind};
use rollgrasp_estimation::LocalizationError;
use rollgrasp_sim::{OnlineError, ProcedureError, Scene, SimError};
use std::collections::BTreeSet;

fn is_snake_case(code: &str) -> bool {
    !code.is_empty()
        && code
            .chars()
            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
        && !code.starts_with('_')
        && !code.ends_with('_')
}

/// One error of every kind of [`SimError`], most of them from real bad input.
fn sim_errors() -> Vec<SimError> {
    let fail = |text: &str| build(text, "s.ron").expect_err("an invalid scene");
    vec![
        Scene::load("no/such/scene.ron").expect_err("missing"),
        Scene::parse("Scene(", "s.ron").expect_err("truncated"),
        fail(&replace(GOOD, "interval: 0.25", "interval: -0.25")),
        fail(&replace(GOOD, "radius: 0.4", "radius: -0.4")),
        fail(&replace(
            GOOD,
            "Steps([(1.0, 0.5), (2.0, -0.3)])",
            "Steps([])",
        )),
        SimError::Format {
            what: "scene",
            message: "a serializer's reason".into(),
        },
    ]
}

#[test]
fn simulation_errors_have_distinct_snake_case_codes() {
    let errors = sim_errors();
    let codes: Vec<&str> = errors.iter().map(SimError::code).collect();
    assert_eq!(
        codes,
        [
            "read",
            "parse",
            "invalid_scene",
            "invalid_shape",
            "motion",
            "format"
        ]
    );
    assert!(codes.iter().all(|c| is_snake_case(c)), "{codes:?}");
}

#[test]
fn procedure_errors_have_distinct_snake_case_codes() {
    let kinematics = match sim_errors().swap_remove(4) {
        SimError::Motion { error, .. } => error,
        other => panic!("not a motion error: {other}"),
    };
    let origin = || "s.ron".to_string();
    let mut errors: Vec<ProcedureError> = sim_errors().into_iter().map(Into::into).collect();
    errors.extend([
        ProcedureError::Localization {
            origin: origin(),
            error: LocalizationError::NoRolling,
        },
        ProcedureError::RateEstimate {
            origin: origin(),
            error: ControlError::NoAntipodalPairs,
        },
        ProcedureError::Planning {
            origin: origin(),
            error: ControlError::NoAntipodalPairs,
        },
        ProcedureError::Law {
            origin: origin(),
            law: ControlKind::Feedback,
            error: ControlError::NoAntipodalPairs,
        },
        ProcedureError::Motion {
            origin: origin(),
            law: ControlKind::OpenLoop,
            error: kinematics,
        },
        ProcedureError::Check {
            origin: origin(),
            error: ControlError::NoAntipodalPairs,
        },
    ]);
    let codes: Vec<&str> = errors.iter().map(ProcedureError::code).collect();
    assert!(codes.iter().all(|c| is_snake_case(c)), "{codes:?}");
    let distinct: BTreeSet<&str> = codes.iter().copied().collect();
    assert_eq!(distinct.len(), codes.len(), "{codes:?}");
    // The sensing motion is told apart from the controlled one.
    assert_eq!(codes[4], "sensing");
    assert_eq!(codes.last(), Some(&"grasp_check"));
    assert!(codes.contains(&"rolling") && codes.contains(&"control_law"));
    // Every message still names the scene, and a law's failure names the law.
    for e in &errors[6..] {
        assert!(e.to_string().starts_with("s.ron: "), "{e}");
    }
    assert!(
        errors[9].to_string().contains("(feedback law)"),
        "{}",
        errors[9]
    );
    assert!(
        errors[10].to_string().contains("(open-loop law)"),
        "{}",
        errors[10]
    );
}

#[test]
fn online_errors_reuse_the_simulation_codes() {
    let sim = OnlineError::Sim(sim_errors().swap_remove(4));
    assert_eq!(sim.code(), "motion");
    let localization = OnlineError::Localization {
        origin: "s.ron".into(),
        error: LocalizationError::NoRolling,
    };
    assert_eq!(localization.code(), "localization");
}
