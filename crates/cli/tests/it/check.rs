//! `rollgrasp check`: a valid scene's report agrees with `antipodal` and the library, a scene
//! whose sensing motion fails says when, where, which finger and what to change and exits as
//! `simulate` does, a scene whose fingers overlap at `t = 0` is refused, and `--out` writes the
//! picture and `check.json` (the document `--format json` prints), nothing on failure.

use crate::common::{code, json, rollgrasp, root, stderr, stdout_json};
use rollgrasp_geometry::Curve;
use serde_json::Value;

fn check_json(scene: &str) -> Value {
    json(&rollgrasp(&["--format", "json", "check", scene]))
}

#[test]
fn a_valid_scene_reports_what_antipodal_and_the_library_say() {
    let v = check_json("fixtures/figure6.ron");
    let experiment =
        rollgrasp_sim::Experiment::load(root().join("fixtures/figure6.ron")).expect("scene");
    let object = &experiment.hand().object;
    let l = v["perimeter"].as_f64().expect("perimeter");
    assert!((l - object.perimeter()).abs() <= 1e-12 * l, "{l}");
    let (k_min, k_max) = object.curvature_range();
    assert_eq!(v["curvature"]["min"].as_f64(), Some(k_min));
    assert_eq!(v["curvature"]["max"].as_f64(), Some(k_max));
    assert!(k_min < 0.0, "the Figure 6 object has a dent");
    // The pairs are antipodal's, exactly.
    let antipodal = json(&rollgrasp(&[
        "--format",
        "json",
        "antipodal",
        "fixtures/figure6.ron",
    ]));
    assert_eq!(v["pairs"], antipodal["pairs"]);
    assert!(!v["pairs"].as_array().expect("pairs").is_empty());
    assert_eq!(v["feasible"], true);
    assert_eq!(v["failure"], Value::Null);
    assert_eq!(v["fit"]["ok"], true);
    assert!(v["fit"]["finger_gap"].as_f64().expect("gap") > 0.0);
    for key in ["s", "s_bar"] {
        assert!(
            v["fit"]["object_clearance"][key]
                .as_f64()
                .expect("clearance")
                >= 0.0
        );
    }
    assert_eq!(v["s0"].as_f64(), Some(experiment.initial().s));
    assert_eq!(v["s0_bar"].as_f64(), Some(experiment.initial().s_bar));
    assert_eq!(
        v["samples"].as_u64(),
        Some(experiment.sample_times().len() as u64)
    );
    assert_eq!(v["symmetry"], 1);
    // The ellipse has the half turn.
    let e = check_json("fixtures/ellipse.ron");
    assert_eq!(e["symmetry"], 2, "{e}");
    // Text mode says the same.
    let out = rollgrasp(&["check", "fixtures/figure6.ron"]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains(&format!("perimeter L = {l:.9}")), "{text}");
    assert!(text.contains("sensing motion: feasible"), "{text}");
    assert!(text.contains(": fit;"), "{text}");
    // The command is in the help.
    let help = rollgrasp(&["--help"]);
    assert!(
        String::from_utf8_lossy(&help.stdout).contains("Check a scene before running it"),
        "{}",
        String::from_utf8_lossy(&help.stdout)
    );
}

#[test]
fn a_failing_motion_names_time_place_finger_and_fix_and_exits_as_simulate() {
    let scene = "crates/cli/tests/bad_inputs/contact_lost.ron";
    let out = rollgrasp(&["--format", "json", "check", scene]);
    let dir = tempfile::tempdir().expect("tempdir");
    let sim_out = dir.path().join("sim");
    let simulate = rollgrasp(&["simulate", scene, "--out", sim_out.to_str().expect("utf-8")]);
    assert_eq!(code(&simulate), 1);
    assert_eq!(code(&out), code(&simulate), "{}", stderr(&out));
    // The same message as simulate's.
    assert_eq!(stderr(&out), stderr(&simulate));
    let message = stderr(&out);
    for part in [
        "finger 1 loses contact at t = 0.906",
        "F1 touches the object at s = ",
        " L) and F2 at s_bar = ",
        "shorten sensing.duration to below 0.906 s",
        "move initial.s away from the concave part near s = ",
    ] {
        assert!(message.contains(part), "{part:?} missing: {message}");
    }
    // The report is still printed, with the failure in it.
    let v = stdout_json(&out);
    assert_eq!(v["feasible"], false);
    assert_eq!(v["fit"]["ok"], true, "the fingers fit at t = 0");
    let f = &v["failure"];
    assert_eq!(f["code"], "contact_lost");
    assert_eq!(f["finger"], 1);
    let t = f["t"].as_f64().expect("t");
    assert!((t - 0.906).abs() < 1e-3, "{t}");
    let l = v["perimeter"].as_f64().expect("perimeter");
    let s = f["position"]["s"].as_f64().expect("s");
    let fraction = f["position_fraction"]["s"].as_f64().expect("fraction");
    assert!((fraction - s / l).abs() < 1e-12);
    // Finger 1 (a disk of radius 1.2) fails where the object's curvature drops below -1/1.2.
    let experiment = rollgrasp_sim::Experiment::load(root().join(scene)).expect("scene");
    let k = experiment.hand().object.curvature(s);
    assert!((k + 1.0 / 1.2).abs() < 0.05, "curvature {k} at s = {s}");
    assert!(
        message.contains(&format!("s = {s:.4} ({fraction:.4} L)")),
        "{message}"
    );
    assert!(
        f["advice"]
            .as_str()
            .expect("advice")
            .starts_with("to keep F1 in contact: shorten sensing.duration to below 0.906 s")
    );
    // Text mode names it too.
    let text = rollgrasp(&["check", scene]);
    assert_eq!(code(&text), 1);
    let stdout = String::from_utf8_lossy(&text.stdout);
    assert!(
        stdout.contains("sensing motion: FAILS at t = 0.906"),
        "{stdout}"
    );
    assert!(stdout.contains("contact_lost, F1, F1 at s = "), "{stdout}");
}

#[test]
fn overlapping_fingers_at_the_start_do_not_fit() {
    let scene = "crates/cli/tests/bad_inputs/fingers_collide.ron";
    let out = rollgrasp(&["--format", "json", "check", scene]);
    assert_eq!(code(&out), 1, "{}", stderr(&out));
    let message = stderr(&out);
    assert!(
        message.contains("fingers_collide.ron: the two fingers collide at t = 0.000000 s"),
        "{message}"
    );
    assert!(
        message.contains("start the fingers further apart"),
        "{message}"
    );
    assert!(!message.contains("sensing.duration"), "{message}");
    let v = stdout_json(&out);
    assert_eq!(v["fit"]["ok"], false);
    assert_eq!(v["fit"]["finger_gap"], Value::Null);
    assert_eq!(v["feasible"], false);
    assert_eq!(v["failure"]["t"].as_f64(), Some(0.0));
    assert_eq!(v["failure"]["finger"], Value::Null);
    assert_eq!(v["failure"]["code"], "finger_finger_collision");
}

#[test]
fn out_writes_the_picture_and_check_json_and_nothing_on_failure() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out_dir = dir.path().join("out");
    let out_str = out_dir.to_str().expect("utf-8");
    let out = rollgrasp(&[
        "--format",
        "json",
        "check",
        "fixtures/figure6.ron",
        "--out",
        out_str,
    ]);
    let printed = json(&out);
    let mut names: Vec<String> = std::fs::read_dir(&out_dir)
        .expect("out dir")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["check.json", "check.png", "check.svg"]);
    let written: Value =
        serde_json::from_slice(&std::fs::read(out_dir.join("check.json")).expect("check.json"))
            .expect("JSON");
    assert_eq!(written, printed);
    assert_eq!(written["schema"], printed["schema"]);
    let svg = std::fs::read_to_string(out_dir.join("check.svg")).expect("svg");
    // Twelve ticks, labelled: s = 0 and the others with their arc length.
    let l = printed["perimeter"].as_f64().expect("perimeter");
    assert!(svg.contains("s = 0"), "the first tick is labelled");
    for k in [1, 6, 11] {
        let label = format!("{:.2}", l * k as f64 / 12.0);
        assert!(svg.contains(&label), "tick {k} ({label}) missing");
    }
    assert!(
        svg.contains("F1") && svg.contains("F2"),
        "both fingers drawn"
    );
    assert!(svg.contains("sensed contacts"), "the contact paths drawn");
    assert!(
        std::fs::metadata(out_dir.join("check.png"))
            .expect("png")
            .len()
            > 1000
    );

    // A failing scene writes nothing.
    let failed_dir = dir.path().join("failed");
    let failed = rollgrasp(&[
        "check",
        "crates/cli/tests/bad_inputs/contact_lost.ron",
        "--out",
        failed_dir.to_str().expect("utf-8"),
    ]);
    assert_eq!(code(&failed), 1);
    let left: Vec<_> = std::fs::read_dir(&failed_dir)
        .map(|d| d.collect())
        .unwrap_or_default();
    assert!(left.is_empty(), "files left behind: {left:?}");
}

/// The Figure 6 scene sensed for 6 s instead of 3: the fingers meet at t = 4.255 s. The
/// message says so with both positions, `check` exits as `simulate` does, and following the
/// advice (a duration below the failure time) gives a scene that checks.
#[test]
fn a_longer_figure6_fails_where_the_fingers_meet_and_the_advice_fixes_it() {
    let dir = tempfile::tempdir().expect("tempdir");
    let text = std::fs::read_to_string(root().join("fixtures/figure6.ron")).expect("fixture");
    assert!(
        text.contains("duration: 3.0"),
        "the fixture's duration moved"
    );
    let long = dir.path().join("long.ron");
    std::fs::write(&long, text.replace("duration: 3.0", "duration: 6.0")).expect("write");
    let long = long.to_str().expect("utf-8");
    let out = rollgrasp(&["--format", "json", "check", long]);
    let sim_dir = dir.path().join("sim");
    let simulate = rollgrasp(&["simulate", long, "--out", sim_dir.to_str().expect("utf-8")]);
    assert_eq!(code(&out), 1, "{}", stderr(&out));
    assert_eq!(code(&simulate), code(&out));
    let message = stderr(&out);
    assert!(
        message.contains("the two fingers collide at t = 4.255"),
        "{message}"
    );
    let v = stdout_json(&out);
    let f = &v["failure"];
    assert_eq!(f["code"], "finger_finger_collision");
    assert_eq!(f["finger"], Value::Null);
    let (s, s_bar) = (
        f["position"]["s"].as_f64().expect("s"),
        f["position"]["s_bar"].as_f64().expect("s_bar"),
    );
    assert!(
        message.contains(&format!("F1 touches the object at s = {s:.4}"))
            && message.contains(&format!("F2 at s_bar = {s_bar:.4}")),
        "{message}"
    );
    // The contacts are where the simulator puts them at that time.
    let experiment = rollgrasp_sim::Experiment::load(long).expect("scene");
    let rolled = rollgrasp_sim::roll(&experiment).expect_err("fails");
    let rollgrasp_sim::SimError::Motion { error, .. } = rolled else {
        panic!("not a motion failure: {rolled}");
    };
    let t = error.time().expect("a time");
    assert_eq!(f["t"].as_f64(), Some(t));
    let short = rollgrasp_kinematics::Rolling::new(
        experiment.hand().clone(),
        *experiment.initial(),
        experiment.motion().clone(),
        Default::default(),
    )
    .expect("fits at t = 0")
    .exact(&[t * (1.0 - 1e-9)])
    .expect("valid just before");
    let l = v["perimeter"].as_f64().expect("perimeter");
    assert!(
        (short[0].s.rem_euclid(l) - s).abs() < 1e-6,
        "{:?} vs {s}",
        short[0]
    );
    assert!((short[0].s_bar.rem_euclid(l) - s_bar).abs() < 1e-6);
    assert!(
        message.contains("shorten sensing.duration to below 4.255 s"),
        "{message}"
    );
    // The advice works.
    let fixed = dir.path().join("fixed.ron");
    std::fs::write(&fixed, text.replace("duration: 3.0", "duration: 4.2")).expect("write");
    let ok = check_json(fixed.to_str().expect("utf-8"));
    assert_eq!(ok["feasible"], true, "{ok}");
}

/// Fingers much larger than the object: nothing of the object comes near them away from
/// their contacts, so the clearance is `unbounded` in the text and `null` per finger in the
/// JSON, never `inf`.
#[test]
fn fingers_larger_than_the_object_have_unbounded_clearance() {
    let dir = tempfile::tempdir().expect("tempdir");
    let scene = dir.path().join("big_fingers.ron");
    std::fs::write(
        &scene,
        r#"Scene(
    name: "big fingers",
    object: Ellipse(a: 2.0, b: 1.2),
    fingers: (Disk(radius: 20.0), Disk(radius: 20.0)),
    initial: (s: 1.0, s_bar: 6.0, u: 0.0, u_bar: 0.3, theta_object: 0.3),
    motion: Prescribed(omega: Constant(0.05), omega_bar: Constant(-0.05), omega_object: Constant(0.0)),
    sensing: (duration: 2.0, interval: 0.125, noise: (u: 0.0, theta: 0.0), seed: 1),
)"#,
    )
    .expect("scene");
    let scene = scene.to_str().expect("utf-8");
    let text = rollgrasp(&["check", scene]);
    assert_eq!(code(&text), 0, "{}", stderr(&text));
    let printed = String::from_utf8_lossy(&text.stdout);
    assert!(
        printed.contains("clearance from the object F1 unbounded, F2 unbounded"),
        "{printed}"
    );
    assert!(!printed.contains("inf"), "{printed}");
    let v = check_json(scene);
    assert_eq!(v["fit"]["ok"], true);
    assert_eq!(v["fit"]["object_clearance"]["s"], Value::Null);
    assert_eq!(v["fit"]["object_clearance"]["s_bar"], Value::Null);
}
