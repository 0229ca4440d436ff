//! `rollgrasp simulate`: the built binary on the fixtures, its outputs, messages and exit codes.

use crate::common::{code, rollgrasp, root, stderr};
use std::path::Path;

/// The file's text after its leading `//` comment lines (the fixtures' preamble).
fn without_preamble(path: &Path) -> String {
    let text = std::fs::read_to_string(path).expect("fixture");
    text.lines()
        .skip_while(|l| l.starts_with("//"))
        .map(|l| format!("{l}\n"))
        .collect()
}

/// The names in `dir`, sorted (hidden temporary files included).
fn listing(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .expect("list")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// All numbers of a RON text, in order, and the text with every number replaced by `#`.
fn numbers_and_shape(text: &str) -> (Vec<f64>, String) {
    let mut numbers = Vec::new();
    let mut shape = String::new();
    for token in text.split_inclusive([' ', ',', '(', ')', '[', ']', '\n']) {
        let end = token.trim_end_matches([' ', ',', '(', ')', '[', ']', '\n']);
        match end.parse::<f64>() {
            Ok(x) if !end.is_empty() => {
                numbers.push(x);
                shape.push('#');
                shape.push_str(&token[end.len()..]);
            }
            _ => shape.push_str(token),
        }
    }
    (numbers, shape)
}

#[test]
fn simulate_writes_the_fixtures_data() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let out_dir = tmp.path().join("new").join("out");
    let out_arg = out_dir.to_str().expect("utf-8 path");
    let out = rollgrasp(&["simulate", "fixtures/figure6.ron", "--out", out_arg]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    assert_eq!(listing(&out_dir), ["measurements.ron", "truth.ron"]);
    for (written, fixture) in [
        ("measurements.ron", "figure6.measurements.ron"),
        ("truth.ron", "figure6.truth.ron"),
    ] {
        let got = std::fs::read_to_string(out_dir.join(written)).expect("written");
        let want = without_preamble(&root().join("fixtures").join(fixture));
        // Same layout; the same numbers up to the last bits, which may depend on the build's
        // optimization level (the fixtures come from `cargo xtask`, this binary from the test
        // profile; see `xtask::fixtures::ROUNDING`).
        let (got_numbers, got_shape) = numbers_and_shape(&got);
        let (want_numbers, want_shape) = numbers_and_shape(&want);
        assert_eq!(got_shape, want_shape, "{written}");
        assert_eq!(got_numbers.len(), want_numbers.len());
        assert!(
            got_numbers.len() > 90,
            "{written}: {} numbers",
            got_numbers.len()
        );
        for (a, b) in got_numbers.iter().zip(&want_numbers) {
            assert!(
                (a - b).abs() <= 1e-12 * a.abs().max(1.0),
                "{written}: {a} vs {b}"
            );
        }
    }
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("19 samples"), "{stdout}");

    // One build gives the same bytes every time (noise included).
    for scene in ["fixtures/figure6.ron", "fixtures/figure6_noisy.ron"] {
        let runs: Vec<Vec<u8>> = ["a", "b"]
            .iter()
            .map(|sub| {
                let dir = tmp.path().join(sub);
                let out = rollgrasp(&["simulate", scene, "--out", dir.to_str().expect("utf-8")]);
                assert_eq!(code(&out), 0, "{}", stderr(&out));
                let mut bytes = std::fs::read(dir.join("measurements.ron")).expect("m");
                bytes.extend(std::fs::read(dir.join("truth.ron")).expect("t"));
                bytes
            })
            .collect();
        assert_eq!(runs[0], runs[1], "{scene}");
    }
}

#[test]
fn json_format_prints_one_document_and_nothing_else() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let out_arg = tmp.path().to_str().expect("utf-8 path");
    let out = rollgrasp(&[
        "--format",
        "json",
        "simulate",
        "fixtures/ellipse.ron",
        "--out",
        out_arg,
    ]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("stdout is JSON");
    assert_eq!(json["samples"], 17);
    assert_eq!(json["scene"], "ellipse");
    assert!(json["warnings"].as_array().expect("warnings").is_empty());
    // The global flag also works after the subcommand.
    let out = rollgrasp(&[
        "simulate",
        "fixtures/ellipse.ron",
        "--out",
        out_arg,
        "--format",
        "json",
    ]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    serde_json::from_slice::<serde_json::Value>(&out.stdout).expect("stdout is JSON");
}

#[test]
fn bad_input_exits_1_naming_the_file_and_position() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let out_dir = tmp.path().join("out");
    let out_arg = out_dir.to_str().expect("utf-8 path");

    let out = rollgrasp(&["simulate", "fixtures/no-such-scene.ron", "--out", out_arg]);
    assert_eq!(code(&out), 1);
    assert!(
        stderr(&out).contains("fixtures/no-such-scene.ron"),
        "{}",
        stderr(&out)
    );

    let scene = tmp.path().join("typo.ron");
    let text = std::fs::read_to_string(root().join("fixtures/figure6.ron")).expect("fixture");
    std::fs::write(&scene, text.replace("seed: 1", "seeed: 1")).expect("write");
    let scene_arg = scene.to_str().expect("utf-8 path");
    let out = rollgrasp(&["simulate", scene_arg, "--out", out_arg]);
    assert_eq!(code(&out), 1);
    let message = stderr(&out);
    let line = text
        .lines()
        .position(|l| l.contains("seed: 1"))
        .expect("line")
        + 1;
    assert!(
        message.contains(&format!("{scene_arg}:{line}:")),
        "{message}"
    );
    assert!(message.contains("seeed"), "{message}");

    std::fs::write(
        &scene,
        text.replace("interval: 0.16666666666666666", "interval: -1.0"),
    )
    .expect("write");
    let out = rollgrasp(&["simulate", scene_arg, "--out", out_arg]);
    assert_eq!(code(&out), 1);
    assert!(
        stderr(&out).contains("sensing.interval"),
        "{}",
        stderr(&out)
    );
    assert!(!out_dir.exists(), "nothing is created for a bad scene");
}

#[test]
fn a_failing_motion_exits_1_naming_time_and_finger_and_writes_nothing() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let out_dir = tmp.path().join("out");
    std::fs::create_dir(&out_dir).expect("mkdir");
    // An earlier run's file must survive a failing one untouched.
    std::fs::write(out_dir.join("truth.ron"), "old").expect("seed");
    let scene = tmp.path().join("big.ron");
    let text = std::fs::read_to_string(root().join("fixtures/figure6.ron")).expect("fixture");
    // Fingers too flat for the object's concave parts: the contact breaks or they collide.
    let text = text.replace(
        "fingers: (Disk(radius: 0.4), Disk(radius: 0.4))",
        "fingers: (Disk(radius: 1.5), Disk(radius: 1.5))",
    );
    std::fs::write(&scene, text).expect("write");
    let out = rollgrasp(&[
        "simulate",
        scene.to_str().expect("utf-8"),
        "--out",
        out_dir.to_str().expect("utf-8"),
    ]);
    assert_eq!(code(&out), 1);
    let message = stderr(&out);
    assert!(message.contains("big.ron"), "{message}");
    assert!(message.contains("t = "), "{message}");
    assert!(message.contains("finger"), "{message}");
    assert_eq!(listing(&out_dir), ["truth.ron"]);
    assert_eq!(
        std::fs::read_to_string(out_dir.join("truth.ron")).expect("old"),
        "old"
    );
}

#[test]
fn an_unwritable_output_exits_1_naming_it() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let file = tmp.path().join("plain-file");
    std::fs::write(&file, "").expect("write");
    let out_dir = file.join("out");
    let out = rollgrasp(&[
        "simulate",
        "fixtures/figure6.ron",
        "--out",
        out_dir.to_str().expect("utf-8"),
    ]);
    assert_eq!(code(&out), 1);
    assert!(stderr(&out).contains("plain-file"), "{}", stderr(&out));
    assert_eq!(listing(tmp.path()), ["plain-file"]);
}

#[test]
fn bad_usage_exits_2() {
    for args in [
        &[][..],
        &["frobnicate"][..],
        &["simulate"][..],
        &["simulate", "fixtures/figure6.ron"][..],
        &["simulate", "fixtures/figure6.ron", "--out", "x", "--bogus"][..],
        &[
            "--format",
            "xml",
            "simulate",
            "fixtures/figure6.ron",
            "--out",
            "x",
        ][..],
    ] {
        let out = rollgrasp(args);
        assert_eq!(code(&out), 2, "{args:?}: {}", stderr(&out));
        assert!(!stderr(&out).is_empty(), "{args:?}");
    }
    assert!(!root().join("x").exists());
    let out = rollgrasp(&["--help"]);
    assert_eq!(code(&out), 0);
    assert!(String::from_utf8_lossy(&out.stdout).contains("simulate"));
}

#[test]
fn readings_too_far_apart_warn_on_stderr_and_still_succeed() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let scene = tmp.path().join("sparse.ron");
    let text = std::fs::read_to_string(root().join("fixtures/figure6.ron")).expect("fixture");
    // One sample a second: finger 2's reading moves by about 1.6 per sample, more than half
    // its perimeter (0.4 pi = 1.26).
    std::fs::write(
        &scene,
        text.replace("interval: 0.16666666666666666", "interval: 1.0"),
    )
    .expect("write");
    let out_dir = tmp.path().join("out");
    let out = rollgrasp(&[
        "--format",
        "json",
        "simulate",
        scene.to_str().expect("utf-8"),
        "--out",
        out_dir.to_str().expect("utf-8"),
    ]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let message = stderr(&out);
    assert!(
        message.contains("warning:") && message.contains("finger 2"),
        "{message}"
    );
    assert!(!message.contains("finger 1"), "{message}");
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("stdout is JSON");
    assert!(!json["warnings"].as_array().expect("warnings").is_empty());
    assert_eq!(listing(&out_dir), ["measurements.ron", "truth.ron"]);
}
