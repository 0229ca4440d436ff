//! Every JSON document the tool prints or writes is in the form `docs/formats.md` gives: one
//! pretty-printed document (two-space indentation, keys in alphabetical order at every level)
//! ending in a newline, or for `track` one compact document per line; and `report.json` holds
//! the same document `run --format json` prints.

use crate::common::{assert_exit, code, fixture, json, rollgrasp, rollgrasp_with_stdin, stderr};
use serde_json::Value;

/// `text` is one JSON document in the documented form: what serde_json writes for it with its
/// keys sorted (serde_json's maps are sorted), pretty-printed, with a final newline. Numbers
/// are compared as tokens only: serde_json's parser may round the last digit of a float, so
/// writing a parsed number again need not give its text back.
pub fn assert_documented_form(text: &str) {
    let value: Value = serde_json::from_str(text).expect("one JSON document");
    let mut canonical = serde_json::to_string_pretty(&value).expect("serializes");
    canonical.push('\n');
    assert_eq!(
        numbers_masked(text),
        numbers_masked(&canonical),
        "not in the documented form: {text}"
    );
}

/// `json` with every number outside a string replaced by `#`.
fn numbers_masked(json: &str) -> String {
    let mut out = String::with_capacity(json.len());
    let (mut in_string, mut escaped, mut in_number) = (false, false, false);
    for c in json.chars() {
        if in_string {
            out.push(c);
            match (escaped, c) {
                (true, _) => escaped = false,
                (false, '\\') => escaped = true,
                (false, '"') => in_string = false,
                _ => {}
            }
        } else if c.is_ascii_digit() || matches!(c, '-' | '+' | '.' | 'e' | 'E') && in_number {
            if !in_number {
                out.push('#');
            }
            in_number = true;
        } else if c == '-' {
            out.push('#');
            in_number = true;
        } else {
            in_number = false;
            in_string = c == '"';
            out.push(c);
        }
    }
    out
}

#[test]
fn numbers_are_masked_outside_strings_only() {
    assert_eq!(
        numbers_masked(r#"{"a1": -1.5e-7, "b": [2, 3.0], "c": "x\"9"}"#),
        r#"{"a1": #, "b": [#, #], "c": "x\"9"}"#
    );
}

fn stdout(out: &std::process::Output) -> String {
    assert_eq!(code(out), 0, "{}", stderr(out));
    String::from_utf8(out.stdout.clone()).expect("UTF-8")
}

#[test]
fn localize_antipodal_and_simulate_print_documents_in_the_documented_form() {
    let scene = fixture("figure6_fused.ron");
    let scene = scene.to_str().expect("utf-8 path");
    let data = fixture("figure6_fused.measurements.ron");
    let data = data.to_str().expect("utf-8 path");
    for strategy in ["single", "multi", "global", "fused"] {
        let out = rollgrasp(&[
            "--format",
            "json",
            "localize",
            scene,
            data,
            "--strategy",
            strategy,
        ]);
        let text = stdout(&out);
        assert_documented_form(&text);
        let v = json(&out);
        assert_eq!(v["strategy"]["name"], strategy);
        assert_eq!(v["schema"], rollgrasp_cli::json::SCHEMA);
        assert_eq!(v["tool_version"], env!("CARGO_PKG_VERSION"));
        assert!(v["timing_us"].as_f64().is_some_and(|t| t > 0.0), "{v}");
        // The 1-sigma has one shape everywhere: `{"s0", "s0_bar"}`.
        assert!(
            v["std"]["s0"].is_number() && v["std"]["s0_bar"].is_number(),
            "{v}"
        );
    }
    assert_documented_form(&stdout(&rollgrasp(&[
        "--format",
        "json",
        "antipodal",
        scene,
    ])));
    let check = stdout(&rollgrasp(&["--format", "json", "check", scene]));
    assert_documented_form(&check);
    let v: Value = serde_json::from_str(&check).expect("JSON");
    assert_eq!(v["schema"], rollgrasp_cli::json::SCHEMA);
    let dir = tempfile::tempdir().expect("tempdir");
    let out = rollgrasp(&[
        "--format",
        "json",
        "simulate",
        scene,
        "--out",
        dir.path().to_str().expect("utf-8 path"),
    ]);
    assert_documented_form(&stdout(&out));
}

#[test]
fn the_report_is_in_the_documented_form_with_every_optional_part_present() {
    let dir = tempfile::tempdir().expect("tempdir");
    let scene = fixture("figure6.ron");
    let out = rollgrasp(&[
        "--format",
        "json",
        "run",
        scene.to_str().expect("utf-8 path"),
        "--out",
        dir.path().to_str().expect("utf-8 path"),
        "--compare-control",
        "--stop-when-certain",
        "0.01",
    ]);
    assert_exit(&out, &[0]);
    let printed = String::from_utf8(out.stdout.clone()).expect("UTF-8");
    assert_documented_form(&printed);
    let written = std::fs::read_to_string(dir.path().join("report.json")).expect("report.json");
    assert_eq!(printed, written, "stdout and report.json differ");
    let report: Value = serde_json::from_str(&written).expect("JSON");
    // The optional parts this run asked for are objects, not null.
    let comparison = report["control_comparison"]
        .as_object()
        .expect("both laws compared");
    assert_eq!(
        comparison.keys().collect::<Vec<_>>(),
        ["feedback", "open-loop"]
    );
    assert!(
        report["sensing"]["stop_when_certain"].is_object(),
        "{report}"
    );
    // The paper's setting: no offsets, the global search on equation (12).
    assert_eq!(report["localization"]["strategy"]["name"], "global");
    assert_eq!(
        report["localization"]["strategy"]["data"],
        "equation (12): readings and rotations"
    );
    assert_eq!(report["localization"]["noise"]["source"], "scene");
    assert_eq!(report["schema"], rollgrasp_cli::json::SCHEMA);
    assert_eq!(report["tool_version"], env!("CARGO_PKG_VERSION"));
    // The report holds the scene that ran: it reads back as the fixture's scene.
    let ran = rollgrasp_sim::Scene::parse(
        report["scene_ron"].as_str().expect("the scene as RON"),
        "report.json",
    )
    .expect("parses");
    assert_eq!(ran, rollgrasp_sim::Scene::load(&scene).expect("fixture"));
    assert!(
        report["localization"]["solver"]["reports"][0]["termination"].is_string(),
        "{report}"
    );
}

#[test]
fn a_strategy_with_parameters_is_named_with_them_in_the_report() {
    let dir = tempfile::tempdir().expect("tempdir");
    let scene = fixture("figure6.ron");
    let out = rollgrasp(&[
        "--format",
        "json",
        "run",
        scene.to_str().expect("utf-8 path"),
        "--out",
        dir.path().to_str().expect("utf-8 path"),
        "--strategy",
        "multi",
        "--starts",
        "4",
    ]);
    assert_exit(&out, &[0, 3]);
    let report: Value = serde_json::from_slice(&out.stdout).expect("JSON");
    // The scene's sensing seed seeds the starts: a name plus parameters, never a Debug string.
    assert_eq!(
        report["localization"]["strategy"],
        serde_json::json!({"data": "equation (12): readings and rotations", "name": "multi", "seed": 1, "starts": 4})
    );
    // `--seed` wins over the scene's.
    let out = rollgrasp(&[
        "--format",
        "json",
        "run",
        scene.to_str().expect("utf-8 path"),
        "--out",
        dir.path().to_str().expect("utf-8 path"),
        "--strategy",
        "multi",
        "--starts",
        "4",
        "--seed",
        "5",
    ]);
    assert_exit(&out, &[0, 3]);
    let report: Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(report["localization"]["strategy"]["seed"], 5);
}

#[test]
fn track_prints_one_compact_document_per_line_with_sorted_keys() {
    let m = rollgrasp_sim::Measurements::load(fixture("figure6.measurements.ron")).expect("data");
    let input: String = m
        .samples
        .iter()
        .map(|s| {
            format!(
                "{{\"t\": {}, \"u\": {}, \"u_bar\": {}, \"theta\": {}, \"theta_bar\": {}}}\n",
                s.t, s.u, s.u_bar, s.theta, s.theta_bar
            )
        })
        .collect();
    let scene = fixture("figure6.ron");
    let out = rollgrasp_with_stdin(
        &[
            "--format",
            "json",
            "track",
            scene.to_str().expect("utf-8 path"),
        ],
        &input,
    );
    let text = stdout(&out);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), m.samples.len());
    for line in lines {
        let value: Value = serde_json::from_str(line).expect("one JSON document per line");
        assert_eq!(value["schema"], rollgrasp_cli::json::SCHEMA);
        let canonical = serde_json::to_string(&value).expect("serializes");
        assert_eq!(numbers_masked(line), numbers_masked(&canonical), "{line}");
    }
}

#[test]
fn track_prints_text_lines_in_text_mode() {
    let m = rollgrasp_sim::Measurements::load(fixture("figure6.measurements.ron")).expect("data");
    let input: String = m
        .samples
        .iter()
        .map(|s| {
            format!(
                "{{\"t\": {}, \"u\": {}, \"u_bar\": {}, \"theta\": {}, \"theta_bar\": {}}}\n",
                s.t, s.u, s.u_bar, s.theta, s.theta_bar
            )
        })
        .collect();
    let scene = fixture("figure6.ron");
    let out = rollgrasp_with_stdin(&["track", scene.to_str().expect("utf-8 path")], &input);
    let text = stdout(&out);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), m.samples.len());
    assert!(lines[0].contains("no estimate yet"), "{}", lines[0]);
    let last = lines.last().expect("lines");
    assert!(
        last.contains("s0 = 2.44") && last.contains(", certain"),
        "{last}"
    );
    for line in lines {
        assert!(
            serde_json::from_str::<Value>(line).is_err(),
            "JSON in text mode: {line}"
        );
    }
}

#[test]
fn a_guess_without_the_single_strategy_is_a_usage_error() {
    let scene = fixture("figure6.ron");
    let scene = scene.to_str().expect("utf-8 path");
    let data = fixture("figure6.measurements.ron");
    let dir = tempfile::tempdir().expect("tempdir");
    for args in [
        vec![
            "localize",
            scene,
            data.to_str().expect("utf-8"),
            "--guess",
            "1,2",
        ],
        vec![
            "localize",
            scene,
            data.to_str().expect("utf-8"),
            "--strategy",
            "multi",
            "--guess",
            "1,2",
        ],
        vec![
            "run",
            scene,
            "--out",
            dir.path().to_str().expect("utf-8"),
            "--guess",
            "1,2",
        ],
    ] {
        let out = rollgrasp(&args);
        assert_eq!(code(&out), 2, "{args:?}: {}", stderr(&out));
        assert!(stderr(&out).contains("--guess"), "{}", stderr(&out));
    }
}

#[test]
fn wrapped_and_unwrapped_positions_have_their_own_names() {
    for name in ["figure6.ron", "sine_steps.ron", "gripper.ron"] {
        let dir = tempfile::tempdir().expect("tempdir");
        let scene = fixture(name);
        let out = rollgrasp(&[
            "--format",
            "json",
            "run",
            scene.to_str().expect("utf-8 path"),
            "--out",
            dir.path().to_str().expect("utf-8 path"),
        ]);
        assert_exit(&out, &[0]);
        let report = json(&out);
        let l = report["perimeter"].as_f64().expect("L");
        let plan = &report["plan"];
        let num = |v: &Value| v.as_f64().expect("number");
        for key in ["s", "s_bar"] {
            // The pair's ends are named in the fingers' assignment, as the targets are.
            assert!(
                (num(&plan["pair"][key]) - num(&plan["target"][key])).abs() < 1e-9 * l,
                "{name}: {plan}"
            );
            // `start` is wrapped into [0, L); `start_unwrapped` is the same modulo L.
            let start = num(&plan["start"][key]);
            assert!((0.0..l).contains(&start), "{name}: {plan}");
            let unwrapped = num(&plan["start_unwrapped"][key]);
            assert!(
                (unwrapped - start - l * ((unwrapped - start) / l).round()).abs() < 1e-9 * l,
                "{name}: {plan}"
            );
        }
    }
}
