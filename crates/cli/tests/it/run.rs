//! End-to-end tests of `rollgrasp run` and `rollgrasp demo` on the built binary: the report's
//! keys and numbers, the figures, the exit codes.

use crate::common::{assert_exit, code, fixture, rollgrasp, root, stderr, stdout_json as json};
use serde_json::Value;
use std::io::Write;
use std::path::Path;
use std::process::Output;

/// `rollgrasp run SCENE --out OUT_DIR EXTRA...`.
fn run_scene(scene: &Path, out_dir: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "run",
        scene.to_str().expect("utf-8 path"),
        "--out",
        out_dir.to_str().expect("utf-8 path"),
    ];
    args.extend_from_slice(extra);
    rollgrasp(&args)
}

/// `rollgrasp run SCENE --out OUT_DIR --format json EXTRA...`.
fn run_json(scene: &Path, out_dir: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["--format", "json"];
    args.extend_from_slice(extra);
    run_scene(scene, out_dir, &args)
}

/// The `report.json` written into `out_dir`.
fn read_report(out_dir: &Path) -> Value {
    serde_json::from_str(
        &std::fs::read_to_string(out_dir.join("report.json")).expect("report.json"),
    )
    .expect("report.json is JSON")
}

fn num(v: &Value, path: &[&str]) -> f64 {
    let mut x = v;
    for key in path {
        x = &x[*key];
    }
    x.as_f64()
        .unwrap_or_else(|| panic!("{} is not a number: {x}", path.join(".")))
}

fn assert_valid_svg(path: &Path) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let head = text.trim_start();
    assert!(
        head.starts_with("<svg") || head.starts_with("<?xml"),
        "{} does not start like an SVG",
        path.display()
    );
    assert!(text.contains("</svg>"), "{} is not closed", path.display());
    assert!(
        text.contains("<text"),
        "{} has no text (titles, labels)",
        path.display()
    );
}

fn assert_valid_png(path: &Path) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(bytes.len() > 33, "{} is too short", path.display());
    assert_eq!(
        &bytes[..8],
        b"\x89PNG\r\n\x1a\n",
        "{}: PNG signature",
        path.display()
    );
    assert_eq!(&bytes[12..16], b"IHDR", "{}: first chunk", path.display());
    let width = u32::from_be_bytes([bytes[16], bytes[17], bytes[18], bytes[19]]);
    let height = u32::from_be_bytes([bytes[20], bytes[21], bytes[22], bytes[23]]);
    assert!(
        (400..=4000).contains(&width) && (300..=4000).contains(&height),
        "{}: {width} x {height}",
        path.display()
    );
    assert!(
        bytes.windows(4).any(|w| w == b"IEND"),
        "{}: no IEND chunk",
        path.display()
    );
}

#[test]
fn demo_reaches_the_grasp_and_writes_report_and_figures() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out_dir = dir.path().join("out");
    let out = rollgrasp(&[
        "demo",
        "--out",
        out_dir.to_str().expect("utf-8 path"),
        "--format",
        "json",
        "--compare-control",
    ]);
    assert_exit(&out, &[0]);
    let report = json(&out);
    // The file holds the same document as stdout.
    assert_eq!(read_report(&out_dir), report);

    let l = num(&report, &["perimeter"]);
    assert!(l > 0.0);
    for key in [["localization", "s0"], ["localization", "s0_bar"]] {
        let v = num(&report, &key);
        assert!((0.0..l).contains(&v), "{key:?} = {v} outside [0, L)");
    }
    assert!(num(&report, &["localization", "error"]) <= 1e-9 * l);
    for key in [
        ["grasp", "target", "s"],
        ["grasp", "target", "s_bar"],
        ["grasp", "final", "s"],
        ["grasp", "final", "s_bar"],
    ] {
        let v = num(&report, &key.map(|k| k));
        assert!((0.0..l).contains(&v), "{key:?} = {v} outside [0, L)");
    }
    let error = num(&report, &["grasp", "error"]);
    assert!(error <= 1e-6 * l, "feedback grasp error {error}");
    // The error is what the reported positions say, the short way round.
    let d = |a: f64, b: f64| {
        let x = (a - b).rem_euclid(l);
        x.min(l - x)
    };
    let recomputed = d(
        num(&report, &["grasp", "final", "s"]),
        num(&report, &["grasp", "target", "s"]),
    )
    .max(d(
        num(&report, &["grasp", "final", "s_bar"]),
        num(&report, &["grasp", "target", "s_bar"]),
    ));
    assert!((recomputed - error).abs() <= 1e-12 * l);
    assert_eq!(report["grasp"]["holds"], Value::Bool(true));
    assert_eq!(report["grasp"]["law"], "feedback");
    // Both laws' final errors are reported; the open loop's is finite.
    let cmp = &report["control_comparison"];
    assert!(num(cmp, &["feedback", "error"]) <= 1e-6 * l);
    assert!(num(cmp, &["open-loop", "error"]).is_finite());
    // The solutions are sorted by cost, the best first; the plan says why.
    let sols = report["localization"]["solutions"]
        .as_array()
        .expect("solutions");
    assert!(!sols.is_empty());
    let costs: Vec<f64> = sols.iter().map(|s| num(s, &["cost"])).collect();
    assert!(costs.windows(2).all(|w| w[0] <= w[1]), "{costs:?}");
    assert!(
        report["plan"]["reason"]
            .as_str()
            .is_some_and(|r| !r.is_empty())
    );
    for phase in [
        "sensing",
        "localization",
        "planning",
        "control",
        "check",
        "figures",
        "total",
    ] {
        assert!(num(&report, &["timings", phase]) >= 0.0);
    }

    let figures = report["figures"].as_array().expect("figures");
    assert_eq!(figures.len(), 10, "{figures:?}");
    for f in figures {
        let path = out_dir.join(f.as_str().expect("figure path"));
        match path.extension().and_then(|e| e.to_str()) {
            Some("svg") => assert_valid_svg(&path),
            Some("png") => assert_valid_png(&path),
            other => panic!("unexpected figure type {other:?}"),
        }
    }
    // Nothing temporary is left behind.
    let leftovers: Vec<String> = std::fs::read_dir(&out_dir)
        .expect("out dir")
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

#[test]
fn noisy_scene_feedback_reaches_the_target_within_three_sigma() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = run_json(&fixture("figure6_noisy.ron"), dir.path(), &[]);
    assert_exit(&out, &[0, 3]);
    let report = json(&out);
    let std = &report["localization"]["std"];
    let sigma = num(std, &["s0"]).max(num(std, &["s0_bar"]));
    assert!(sigma > 0.0, "a noisy scene has an uncertainty");
    let error = num(&report, &["grasp", "error"]);
    assert!(
        error <= 3.0 * sigma,
        "grasp error {error} vs 1-sigma {sigma}"
    );
}

#[test]
fn stop_when_certain_senses_less_and_still_grasps() {
    let dir = tempfile::tempdir().expect("tempdir");
    let scene = fixture("figure6.ron");
    let run = |tol: &str| run_json(&scene, dir.path(), &["--stop-when-certain", tol]);
    let out = run("0.001");
    assert_exit(&out, &[0]);
    let report = json(&out);
    let stop = &report["sensing"]["stop_when_certain"];
    assert_eq!(stop["certain"], Value::Bool(true), "{stop}");
    let samples = stop["samples"].as_u64().expect("samples");
    let full = stop["full_samples"].as_u64().expect("full");
    assert!(samples < full, "{stop}");
    assert!(num(stop, &["seconds"]) < num(&report, &["sensing", "duration"]));
    assert_eq!(report["sensing"]["samples"].as_u64(), Some(samples));
    let l = num(&report, &["perimeter"]);
    assert!(num(&report, &["localization", "error"]) <= 1e-6 * l);
    assert!(num(&report, &["grasp", "error"]) <= 1e-5 * l);
    assert_eq!(report["grasp"]["holds"], Value::Bool(true));

    // A tolerance no estimate reaches: the whole duration, with a warning, and still a grasp.
    let out = run("1e-300");
    assert_exit(&out, &[0]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("not certain"), "{stderr}");
    let report = json(&out);
    let stop = &report["sensing"]["stop_when_certain"];
    assert_eq!(stop["certain"], Value::Bool(false), "{stop}");
    assert_eq!(stop["samples"], stop["full_samples"]);

    // A tolerance that is not a positive number is a usage error.
    assert_eq!(run("-1").status.code(), Some(2));
}

#[test]
fn gripper_scene_feedback_error_is_tiny() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = run_json(&fixture("gripper.ron"), dir.path(), &[]);
    assert_exit(&out, &[0]);
    let report = json(&out);
    let l = num(&report, &["perimeter"]);
    let error = num(&report, &["grasp", "error"]);
    assert!(error <= 1e-4 * l, "gripper grasp error {error} (L = {l})");
}

#[test]
fn a_failed_grasp_check_exits_3_after_writing_the_report() {
    let dir = tempfile::tempdir().expect("tempdir");
    let text = std::fs::read_to_string(fixture("figure6.ron")).expect("fixture");
    // The open-loop law ends about 1e-4 off; a normal tolerance of 1e-12 rad cannot be met.
    let text = text
        .trim_end()
        .trim_end_matches(')')
        .trim_end()
        .trim_end_matches(',')
        .to_string()
        + ",\n    grasp: (controller: OpenLoop, normal_tolerance: 1e-12),\n)\n";
    let scene = dir.path().join("strict.ron");
    std::fs::write(&scene, text).expect("write scene");
    let out_dir = dir.path().join("out");
    let out = run_scene(&scene, &out_dir, &[]);
    assert_exit(&out, &[3]);
    let report = read_report(&out_dir);
    assert_eq!(report["grasp"]["holds"], Value::Bool(false));
    assert_eq!(report["grasp"]["law"], "open-loop");
}

#[test]
fn bad_scenes_exit_1_naming_the_file() {
    let dir = tempfile::tempdir().expect("tempdir");
    let bad = dir.path().join("broken.ron");
    std::fs::write(
        &bad,
        "Scene(name: \"x\", object: Ellipse(a: 2.0, b: 1.0),\n  fingers: oops)\n",
    )
    .expect("write");
    let missing = dir.path().join("missing.ron");
    for scene in [&bad, &missing] {
        let out_dir = dir.path().join("out");
        let out = run_scene(scene, &out_dir, &[]);
        assert_eq!(out.status.code(), Some(1));
        let stderr = String::from_utf8_lossy(&out.stderr);
        let name = scene.file_name().and_then(|n| n.to_str()).expect("name");
        assert!(
            stderr.contains(name),
            "message does not name {name}: {stderr}"
        );
        assert!(!out_dir.join("report.json").exists());
    }
    // A parse error says where.
    let out = rollgrasp(&["run", bad.to_str().expect("utf-8"), "--out", "unused"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("broken.ron:2:"), "no line in: {stderr}");
}

#[test]
fn unknown_flags_are_usage_errors() {
    let out = rollgrasp(&["demo", "--out", "x", "--no-such-flag"]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn a_plain_tau_in_the_scene_is_read_and_the_text_says_it_is_in_use() {
    let text = std::fs::read_to_string(root().join("fixtures/figure6.ron")).expect("fixture");
    for written in ["tau: 4.0", "tau: Some(4.0)"] {
        let scene = text.replace(
            "    sensing:",
            &format!("    grasp: ({written}),\n    sensing:"),
        );
        let mut f = tempfile::NamedTempFile::new().expect("temp");
        f.write_all(scene.as_bytes()).expect("write");
        let dir = tempfile::tempdir().expect("tempdir");
        let out = rollgrasp(&[
            "run",
            f.path().to_str().expect("utf-8"),
            "--out",
            dir.path().to_str().expect("utf-8"),
        ]);
        assert_eq!(code(&out), 0, "{written}: {}", stderr(&out));
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            stdout.contains("tau in use: 4.000 s (the scene's grasp.tau = 4"),
            "{written}: {stdout}"
        );
        let report: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(dir.path().join("report.json")).expect("report"),
        )
        .expect("json");
        assert_eq!(report["grasp"]["tau"], 4.0);
        // The embedded scene writes the optional number plainly.
        assert!(
            report["scene_ron"]
                .as_str()
                .expect("scene")
                .contains("tau: 4.0"),
            "{report}"
        );
    }
}

#[test]
fn run_writes_the_whole_motion_to_trajectory_csv() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = run_scene(&fixture("figure6.ron"), dir.path(), &[]);
    assert_exit(&out, &[0]);
    let report: Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("report.json")).expect("report"),
    )
    .expect("JSON");
    assert_eq!(report["trajectory"], "trajectory.csv");
    let text = std::fs::read_to_string(dir.path().join("trajectory.csv")).expect("written");
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("t,phase,s,s_bar,u,u_bar,theta,theta_bar,theta_object")
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert!(rows.iter().all(|r| r.len() == 9), "a short row");
    let num = |r: &[&str], i: usize| r[i].parse::<f64>().expect("a number");
    let sensing = rows.iter().filter(|r| r[1] == "sensing").count();
    let control = rows.iter().filter(|r| r[1] == "control").count();
    assert_eq!(
        sensing,
        report["sensing"]["samples"].as_u64().expect("samples") as usize
    );
    assert!(control > 0);
    // Sensing first, then control; time never goes back.
    assert!(rows[..sensing].iter().all(|r| r[1] == "sensing"));
    assert!(rows.windows(2).all(|w| num(&w[0], 0) <= num(&w[1], 0)));
    // It starts at the scene's contacts and ends at the report's final contacts.
    let first = &rows[0];
    assert_eq!(
        (num(first, 0), num(first, 2), num(first, 3)),
        (0.0, 2.44, 6.41)
    );
    let last = rows.last().expect("rows");
    let l = report["perimeter"].as_f64().expect("L");
    for (i, key) in [(2, "s"), (3, "s_bar")] {
        let fin = report["grasp"]["final"][key].as_f64().expect("final");
        assert!((num(last, i) - fin).abs() < 1e-9 * l, "{key}: {last:?}");
        assert!((0.0..l).contains(&num(last, i)));
    }
}

#[test]
fn run_writes_the_animation_and_one_page_report() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = run_scene(&fixture("gripper.ron"), dir.path(), &[]);
    assert_exit(&out, &[0, 3]);
    let report: Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("report.json")).expect("report"),
    )
    .expect("JSON");
    assert_eq!(report["animation"], "animation.svg");
    assert_eq!(report["html"], "report.html");
    let svg = std::fs::read_to_string(dir.path().join("animation.svg")).expect("animation");
    // Three bodies, each moved by a translation and a rotation through the same frames.
    assert_eq!(svg.matches("<polygon").count(), 3);
    assert_eq!(svg.matches("<animateTransform").count(), 6);
    let frames = |attr: &str| {
        svg.split(attr)
            .nth(1)
            .and_then(|s| s.split('"').next())
            .map(|v| v.split(';').count())
            .expect("an animated attribute")
    };
    let n = frames("keyTimes=\"");
    assert!(n > 10 && n <= 401, "{n} frames");
    assert_eq!(frames("type=\"translate\" values=\""), n);
    // Nothing external: no link to another file.
    assert!(!svg.contains("href"), "self-contained");
    let html = std::fs::read_to_string(dir.path().join("report.html")).expect("page");
    assert!(html.contains(&svg), "the animation is inline");
    let figures = report["figures"].as_array().expect("figures");
    let svgs = figures
        .iter()
        .filter(|f| f.as_str().is_some_and(|f| f.ends_with(".svg")))
        .count();
    assert_eq!(
        html.matches("src=\"data:image/svg+xml;base64,").count(),
        svgs
    );
    let scene = report["scene"].as_str().expect("scene");
    assert!(
        html.contains(&format!("scene &ldquo;{scene}&rdquo;")),
        "{scene}"
    );
    for caption in [
        "Scene and sensing",
        "Estimate of the contacts",
        "Plan",
        "Grasp",
    ] {
        assert!(html.contains(&format!("<caption>{caption}")), "{caption}");
    }
}

#[test]
fn a_run_that_cannot_write_its_report_leaves_no_figure() {
    // `report.html` is a folder in the output folder: the run fails at its very last write,
    // after drawing everything, and must leave the folder as it found it.
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("out");
    std::fs::create_dir_all(out.join("report.html")).expect("the obstacle");
    let output = run_scene(&fixture("figure6.ron"), &out, &[]);
    assert_eq!(code(&output), 1, "{}", stderr(&output));
    assert!(
        stderr(&output).contains("report.html"),
        "{}",
        stderr(&output)
    );
    let mut left: Vec<String> = std::fs::read_dir(&out)
        .expect("the folder")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    left.sort();
    assert_eq!(left, ["report.html"], "files left behind");
}

/// Initial contacts given a lap or more beyond the perimeter are the same placement: the
/// report's truth is in `[0, L)`, like the estimate, and the run is the one from the wrapped
/// contacts.
#[test]
fn the_reported_truth_is_wrapped_into_one_lap() {
    let dir = tempfile::tempdir().expect("tempdir");
    let text = std::fs::read_to_string(fixture("ellipse.ron")).expect("fixture");
    let laps = text.replace("initial: (s: 1.0,", "initial: (s: 31.632398636,");
    assert_ne!(laps, text);
    let scene = dir.path().join("laps.ron");
    std::fs::write(&scene, laps).expect("scene");
    let out = dir.path().join("out");
    let o = run_scene(&scene, &out, &[]);
    assert_exit(&o, &[0, 3]);
    let report = read_report(&out);
    let l = num(&report, &["perimeter"]);
    let s0 = num(&report, &["localization", "truth", "s0"]);
    assert!((0.0..l).contains(&s0), "truth s0 = {s0}, L = {l}");
    // 31.632398636 is 1 plus three laps of the ellipse fixture's perimeter.
    assert!((s0 - 1.0).abs() < 1e-6, "truth s0 = {s0}");
}
