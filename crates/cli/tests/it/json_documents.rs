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
    let scene = fixture("figure6_noisy.ron");
    let scene = scene.to_str().expect("utf-8 path");
    let data = fixture("figure6_noisy.measurements.ron");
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
        assert_eq!(json(&out)["strategy"], strategy);
    }
    assert_documented_form(&stdout(&rollgrasp(&[
        "--format",
        "json",
        "antipodal",
        scene,
    ])));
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
    assert_eq!(report["localization"]["strategy"], "Fused");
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
        "multi-start",
        "--starts",
        "4",
    ]);
    assert_exit(&out, &[0, 3]);
    let report: Value = serde_json::from_slice(&out.stdout).expect("JSON");
    // The scene's sensing seed seeds the starts.
    assert_eq!(
        report["localization"]["strategy"],
        "MultiStart { starts: 4, seed: 1 }"
    );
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
    let out = rollgrasp_with_stdin(&["track", scene.to_str().expect("utf-8 path")], &input);
    let text = stdout(&out);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), m.samples.len());
    for line in lines {
        let value: Value = serde_json::from_str(line).expect("one JSON document per line");
        let canonical = serde_json::to_string(&value).expect("serializes");
        assert_eq!(numbers_masked(line), numbers_masked(&canonical), "{line}");
    }
}
