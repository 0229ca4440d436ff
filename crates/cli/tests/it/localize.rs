//! `rollgrasp localize`, `antipodal` and `track`: the built binary on the fixtures, checked
//! against the truth files, the JSON documents, messages and exit codes.

use crate::common::{code, json, rollgrasp, rollgrasp_with_stdin, root, stderr};
use rollgrasp_sim::Truth;
use serde_json::Value;
use std::io::Write;
use std::process::Output;

fn localize_json(name: &str, extra: &[&str]) -> Value {
    let scene = format!("fixtures/{name}.ron");
    let data = format!("fixtures/{name}.measurements.ron");
    let mut args = vec![
        "--format",
        "json",
        "localize",
        scene.as_str(),
        data.as_str(),
    ];
    args.extend_from_slice(extra);
    json(&rollgrasp(&args))
}

/// The truth's contacts at `t_0` and the perimeter.
fn truth(name: &str) -> ((f64, f64), f64) {
    let t = Truth::load(root().join(format!("fixtures/{name}.truth.ron"))).expect("truth");
    ((t.samples[0].s, t.samples[0].s_bar), t.perimeter)
}

fn dist(a: f64, b: f64, l: f64) -> f64 {
    let d = (a - b).rem_euclid(l);
    d.min(l - d)
}

fn pair(v: &Value) -> (f64, f64) {
    (
        v["s0"].as_f64().expect("s0"),
        v["s0_bar"].as_f64().expect("s0_bar"),
    )
}

/// The documented shape: keys, positions in [0, L), solutions sorted by cost, first = best.
fn check_document(v: &Value) -> f64 {
    let l = v["perimeter"].as_f64().expect("perimeter");
    assert!(v["cost"].as_f64().expect("cost") >= 0.0);
    let sols = v["solutions"].as_array().expect("solutions");
    assert!(!sols.is_empty());
    assert_eq!(pair(&sols[0]), pair(v));
    assert_eq!(sols[0]["cost"], v["cost"]);
    let mut last = f64::NEG_INFINITY;
    for s in sols {
        let (a, b) = pair(s);
        assert!((0.0..l).contains(&a) && (0.0..l).contains(&b), "{s}");
        let c = s["cost"].as_f64().expect("cost");
        assert!(c >= last, "not sorted: {v}");
        last = c;
    }
    l
}

#[test]
fn localize_finds_the_truth_on_the_fixtures() {
    for name in ["figure6", "gripper", "sine_steps"] {
        let v = localize_json(name, &[]);
        let l = check_document(&v);
        let ((s, sb), tl) = truth(name);
        assert!((l - tl).abs() < 1e-12 * tl, "{name}: perimeter");
        let (a, b) = pair(&v);
        assert!(
            dist(a, s, l) < 1e-9 * l && dist(b, sb, l) < 1e-9 * l,
            "{name}: {v}"
        );
        assert_eq!(v["equivalent"], 1, "{name}");
        // The paper's setting: the samples carry no finger offsets, so the default is the
        // global search on equation (12), and the document says so.
        assert_eq!(v["strategy"]["name"], "global", "{name}");
        assert_eq!(
            v["strategy"]["data"], "equation (12): readings and rotations",
            "{name}"
        );
        assert_eq!(v["noise"]["source"], "scene", "{name}");
    }
    // A hand that measures the offsets: fused is the default.
    let v = localize_json("figure6_fused", &[]);
    assert_eq!(v["strategy"]["name"], "fused", "{v}");
    assert_eq!(v["strategy"]["data"], "equation (12) + finger offsets");
    assert_eq!(v["noise"]["offset"], 0.002);
}

#[test]
fn the_ellipse_gives_its_two_possible_answers_and_discards_the_impossible_two() {
    // Equation (12) alone fits four placements equally well: each finger's contact is ambiguous
    // by L/2 on its own. In two of them both fingers sit on the same side, through each other:
    // those are discarded, and the warnings say so. The two left are the ellipse's symmetry.
    let v = localize_json("ellipse", &["--strategy", "global"]);
    let l = check_document(&v);
    let ((s, sb), _) = truth("ellipse");
    assert_eq!(v["equivalent"], 2, "{v}");
    let sols = v["solutions"].as_array().expect("solutions");
    let among_first_two = |image: (f64, f64)| {
        sols[..2].iter().any(|p| {
            let (a, b) = pair(p);
            dist(a, image.0, l) < 1e-9 * l && dist(b, image.1, l) < 1e-9 * l
        })
    };
    for (i, j) in [(0.0, 0.0), (0.5, 0.5)] {
        assert!(
            among_first_two((s + i * l, sb + j * l)),
            "({i}, {j}) L: {v}"
        );
    }
    for (i, j) in [(0.5, 0.0), (0.0, 0.5)] {
        assert!(
            !among_first_two((s + i * l, sb + j * l)),
            "({i}, {j}) L: {v}"
        );
    }
    let warnings = v["warnings"].to_string();
    assert!(
        warnings.contains("2 more answer(s) fit the data as well but are physically impossible"),
        "{warnings}"
    );
    // The third answer, if any, fits clearly worse.
    if let Some(third) = sols.get(2) {
        assert!(third["cost"].as_f64().expect("cost") > 1e6 * sols[1]["cost"].as_f64().expect("c"));
    }
}

#[test]
fn every_strategy_can_be_chosen() {
    let ((s, sb), l) = truth("figure6");
    for extra in [
        &["--strategy", "global"][..],
        &["--strategy", "multi", "--starts", "40", "--seed", "3"],
        &["--strategy", "single", "--guess", "2.5,6.3"],
    ] {
        let v = localize_json("figure6", extra);
        check_document(&v);
        let (a, b) = pair(&v);
        assert!(
            dist(a, s, l) < 1e-9 * l && dist(b, sb, l) < 1e-9 * l,
            "{extra:?}: {v}"
        );
    }
    let v = localize_json("figure6", &["--strategy", "single", "--guess", "2.5,6.3"]);
    assert_eq!(v["solutions"].as_array().expect("solutions").len(), 1);
    // Fused needs an offset in every sample: without one in sample 3, it names it.
    let mut m =
        rollgrasp_sim::Measurements::load(root().join("fixtures/figure6_fused.measurements.ron"))
            .expect("measurements");
    m.samples[3].offset = None;
    let mut f = tempfile::NamedTempFile::new().expect("temp");
    f.write_all(m.to_ron_string().expect("ron").as_bytes())
        .expect("write");
    let path = f.path().to_str().expect("utf-8");
    let out = rollgrasp(&[
        "localize",
        "fixtures/figure6_fused.ron",
        path,
        "--strategy",
        "fused",
    ]);
    assert_eq!(code(&out), 1);
    assert!(stderr(&out).contains("sample 3"), "{}", stderr(&out));
    // Without the flag, a file with a sample lacking its offset falls back to equation (12).
    let v = json(&rollgrasp(&[
        "--format",
        "json",
        "localize",
        "fixtures/figure6_fused.ron",
        path,
    ]));
    assert_eq!(v["strategy"]["name"], "global");
}

#[test]
fn text_output_is_the_default() {
    let out = rollgrasp(&[
        "localize",
        "fixtures/figure6.ron",
        "fixtures/figure6.measurements.ron",
    ]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("s0 = 2.44"), "{text}");
    assert!(serde_json::from_str::<Value>(&text).is_err());
}

#[test]
fn only_the_shapes_of_the_scene_are_used() {
    // Fingers on the same spot, an empty Steps profile and a zero sampling interval: all
    // invalid for a simulation, irrelevant for localization (the noise, the noise model of
    // the localization, is valid).
    let text = std::fs::read_to_string(root().join("fixtures/figure6.ron")).expect("fixture");
    let motion_start = text.find("motion:").expect("motion");
    let sensing_start = text.find("sensing:").expect("sensing");
    let weird = format!(
        "{}motion: Prescribed(omega: Steps([]), omega_bar: Constant(1.0), omega_object: Constant(0.0)),\n    sensing: (duration: -1.0, interval: 0.0, noise: (u: 0.0, theta: 0.0), seed: 1),\n)\n",
        &text[..motion_start],
    );
    assert!(sensing_start > motion_start);
    let weird = weird.replace("s: 2.44, s_bar: 6.41", "s: 2.44, s_bar: 2.44");
    let mut f = tempfile::NamedTempFile::new().expect("temp");
    f.write_all(weird.as_bytes()).expect("write");
    let path = f.path().to_str().expect("utf-8");
    let out = rollgrasp(&[
        "--format",
        "json",
        "localize",
        path,
        "fixtures/figure6.measurements.ron",
    ]);
    let v = json(&out);
    let ((s, sb), l) = truth("figure6");
    let (a, b) = pair(&v);
    assert!(dist(a, s, l) < 1e-9 * l && dist(b, sb, l) < 1e-9 * l, "{v}");
    // The same scene cannot be simulated.
    let tmp = tempfile::tempdir().expect("dir");
    let out = rollgrasp(&[
        "simulate",
        path,
        "--out",
        tmp.path().to_str().expect("utf-8"),
    ]);
    assert_eq!(code(&out), 1);
}

#[test]
fn a_disk_cannot_be_localized_nor_give_antipodal_pairs() {
    let text = std::fs::read_to_string(root().join("fixtures/figure6.ron")).expect("fixture");
    let start = text.find("object:").expect("object");
    let end = start + text[start..].find("\n").expect("line end");
    let disk = format!(
        "{}object: Disk(radius: 1.5),{}",
        &text[..start],
        &text[end..]
    );
    let mut f = tempfile::NamedTempFile::new().expect("temp");
    f.write_all(disk.as_bytes()).expect("write");
    let path = f.path().to_str().expect("utf-8");
    let out = rollgrasp(&["localize", path, "fixtures/figure6.measurements.ron"]);
    assert_eq!(code(&out), 1);
    assert!(
        stderr(&out).contains("cannot be localized"),
        "{}",
        stderr(&out)
    );
    assert!(out.stdout.is_empty());
    let out = rollgrasp(&["antipodal", path]);
    assert_eq!(code(&out), 1);
    assert!(stderr(&out).contains("disk"), "{}", stderr(&out));
}

#[test]
fn input_errors_exit_1_and_say_where() {
    let out = rollgrasp(&["localize", "fixtures/figure6.ron", "no/such/file.ron"]);
    assert_eq!(code(&out), 1);
    assert!(
        stderr(&out).contains("no/such/file.ron"),
        "{}",
        stderr(&out)
    );
    let out = rollgrasp(&[
        "localize",
        "no/such/scene.ron",
        "fixtures/figure6.measurements.ron",
    ]);
    assert_eq!(code(&out), 1);
    assert!(
        stderr(&out).contains("no/such/scene.ron"),
        "{}",
        stderr(&out)
    );

    let mut bad = tempfile::NamedTempFile::new().expect("temp");
    bad.write_all(b"Measurements(\n    samples: [\n        (t: 0.0, u: 0.0, u_bar: 0.0, theta: 0.0 theta_bar: 0.0),\n    ],\n)\n")
        .expect("write");
    let path = bad.path().to_str().expect("utf-8");
    let out = rollgrasp(&["localize", "fixtures/figure6.ron", path]);
    assert_eq!(code(&out), 1);
    let msg = stderr(&out);
    assert!(msg.contains(&format!("{path}:3:")), "{msg}");

    // Too few samples is bad input too.
    let mut short = tempfile::NamedTempFile::new().expect("temp");
    short.write_all(b"Measurements(samples: [(t: 0.0, u: 0.0, u_bar: 0.0, theta: 0.0, theta_bar: 0.0), (t: 1.0, u: 0.1, u_bar: 0.1, theta: 0.1, theta_bar: 0.1)])\n")
        .expect("write");
    let out = rollgrasp(&[
        "localize",
        "fixtures/figure6.ron",
        short.path().to_str().expect("utf-8"),
    ]);
    assert_eq!(code(&out), 1);
    assert!(
        stderr(&out).contains("at least 3 samples"),
        "{}",
        stderr(&out)
    );
}

#[test]
fn bad_usage_exits_2() {
    for args in [
        &["localize", "fixtures/figure6.ron"][..],
        &[
            "localize",
            "fixtures/figure6.ron",
            "fixtures/figure6.measurements.ron",
            "--strategy",
            "best",
        ],
        &[
            "localize",
            "fixtures/figure6.ron",
            "fixtures/figure6.measurements.ron",
            "--bogus",
        ],
        &["antipodal"],
        &["track"],
    ] {
        let out = rollgrasp(args);
        assert_eq!(code(&out), 2, "{args:?}: {}", stderr(&out));
    }
}

#[test]
fn antipodal_lists_each_pair_once() {
    let v = json(&rollgrasp(&[
        "--format",
        "json",
        "antipodal",
        "fixtures/figure6.ron",
    ]));
    let ((_, _), l) = truth("figure6");
    let pairs = v["pairs"].as_array().expect("pairs");
    assert!(!pairs.is_empty());
    for (i, p) in pairs.iter().enumerate() {
        let (s, sb, w) = (
            p["s"].as_f64().expect("s"),
            p["s_bar"].as_f64().expect("s_bar"),
            p["width"].as_f64().expect("width"),
        );
        assert!(0.0 <= s && s < sb && sb < l, "{p}");
        assert!(w > 0.0);
        for q in &pairs[i + 1..] {
            let same = dist(s, q["s"].as_f64().expect("s"), l) < 1e-9
                && dist(sb, q["s_bar"].as_f64().expect("s_bar"), l) < 1e-9;
            assert!(!same, "{p} twice");
        }
    }
    // An ellipse has exactly its two axes.
    let v = json(&rollgrasp(&[
        "--format",
        "json",
        "antipodal",
        "fixtures/ellipse.ron",
    ]));
    let pairs = v["pairs"].as_array().expect("pairs");
    assert_eq!(pairs.len(), 2, "{v}");
    let mut widths: Vec<f64> = pairs
        .iter()
        .map(|p| p["width"].as_f64().expect("w"))
        .collect();
    widths.sort_by(f64::total_cmp);
    assert!(
        (widths[0] - 2.4).abs() < 1e-9 && (widths[1] - 4.0).abs() < 1e-9,
        "{widths:?}"
    );
}

/// `rollgrasp track SCENE EXTRA...` with `input` on stdin.
fn track(scene: &str, input: &str, extra: &[&str]) -> Output {
    let mut args = vec!["track", scene];
    args.extend_from_slice(extra);
    rollgrasp_with_stdin(&args, input)
}

/// A measurements fixture's samples as JSON lines.
fn json_lines(name: &str) -> Vec<String> {
    let m =
        rollgrasp_sim::Measurements::load(root().join(format!("fixtures/{name}.measurements.ron")))
            .expect("fixture");
    m.samples
        .iter()
        .map(|s| {
            serde_json::json!({"t": s.t, "u": s.u, "u_bar": s.u_bar, "theta": s.theta, "theta_bar": s.theta_bar})
                .to_string()
        })
        .collect()
}

#[test]
fn track_follows_a_sample_stream_and_skips_bad_lines() {
    let lines = json_lines("figure6");
    let mut input = String::new();
    for (i, l) in lines.iter().enumerate() {
        input += l;
        input += "\n";
        if i == 4 {
            input += "{\"t\": 9.0, \"u\": oops}\n";
        }
    }
    let out = track(
        "fixtures/figure6.ron",
        &input,
        &["--tol", "0.001", "--format", "json"],
    );
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    assert!(stderr(&out).contains("stdin line 6"), "{}", stderr(&out));
    let outputs: Vec<Value> = String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).expect("one JSON object per line"))
        .collect();
    assert_eq!(outputs.len(), lines.len());
    let ((s, sb), l) = truth("figure6");
    for (k, v) in outputs.iter().enumerate() {
        assert_eq!(v["samples"], k + 1);
        if k < 2 {
            assert!(
                v["s0"].is_null() && v["s0_bar"].is_null() && v["std"].is_null(),
                "{v}"
            );
            assert_eq!(v["certain"], false);
        } else {
            let (a, b) = pair(v);
            assert!((0.0..l).contains(&a) && (0.0..l).contains(&b));
            if v["certain"] == true {
                assert!(
                    dist(a, s, l) < 1e-6 * l && dist(b, sb, l) < 1e-6 * l,
                    "{k}: {v}"
                );
            }
        }
    }
    let last = outputs.last().expect("outputs");
    assert_eq!(last["certain"], true, "exact data of the whole run: {last}");
    let first_certain = outputs
        .iter()
        .position(|v| v["certain"] == true)
        .expect("certain");
    assert!(first_certain >= 4, "certain before min_samples");
}

#[test]
fn track_on_an_ellipse_is_certain_only_of_the_truth_up_to_its_symmetry() {
    let input: String = json_lines("ellipse")
        .iter()
        .map(|l| format!("{l}\n"))
        .collect();
    let out = track("fixtures/ellipse.ron", &input, &["--format", "json"]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let ((s, sb), l) = truth("ellipse");
    let mut certain = 0;
    for line in String::from_utf8_lossy(&out.stdout).lines() {
        let v: Value = serde_json::from_str(line).expect("json");
        if v["certain"] == true {
            certain += 1;
            let (a, b) = pair(&v);
            let near =
                |k: f64| dist(a, s + k * l, l) < 1e-6 * l && dist(b, sb + k * l, l) < 1e-6 * l;
            assert!(near(0.0) || near(0.5), "certain of a wrong answer: {v}");
        }
    }
    assert!(certain > 0, "never certain on exact data");
}

#[test]
fn offsets_make_fused_the_default_and_leave_only_true_symmetries() {
    // The whole sensing phase with exact offsets (a tolerance no estimate reaches), on a hand
    // that measures them.
    let mut scene = rollgrasp_sim::Scene::load(root().join("fixtures/ellipse.ron")).expect("scene");
    scene.sensing.noise = scene.sensing.noise.clone().with_offsets(0.0);
    let experiment = scene.build("ellipse with offsets").expect("builds");
    let options = rollgrasp_sim::StopOptions {
        tolerance: 1e-300,
        offsets: true,
        ..rollgrasp_sim::StopOptions::default()
    };
    let run = rollgrasp_sim::sense_until_certain(&experiment, &options).expect("runs");
    assert!(!run.certain);
    assert!(run.measurements.samples.iter().all(|s| s.offset.is_some()));
    let mut f = tempfile::NamedTempFile::new().expect("temp");
    f.write_all(run.measurements.to_ron_string().expect("ron").as_bytes())
        .expect("write");
    let path = f.path().to_str().expect("utf-8");
    let v = json(&rollgrasp(&[
        "--format",
        "json",
        "localize",
        "fixtures/ellipse.ron",
        path,
    ]));
    let l = check_document(&v);
    assert_eq!(v["strategy"]["name"], "fused");
    assert_eq!(v["equivalent"], 2, "{v}");
    let ((s, sb), _) = truth("ellipse");
    for image in [(s, sb), (s + 0.5 * l, sb + 0.5 * l)] {
        let found = v["solutions"].as_array().expect("solutions")[..2]
            .iter()
            .any(|p| {
                let (a, b) = pair(p);
                dist(a, image.0, l) < 1e-9 * l && dist(b, image.1, l) < 1e-9 * l
            });
        assert!(found, "{image:?} not in {v}");
    }
    // The plain search on the same file fits four, of which two are impossible.
    let v = json(&rollgrasp(&[
        "--format",
        "json",
        "localize",
        "fixtures/ellipse.ron",
        path,
        "--strategy",
        "global",
    ]));
    assert_eq!(v["equivalent"], 2, "{v}");
    assert!(
        v["warnings"].to_string().contains("physically impossible"),
        "{v}"
    );
    // And the stream with offsets becomes certain.
    let input: String = run
        .measurements
        .samples
        .iter()
        .map(|m| {
            let (x, y) = m.offset.expect("offset");
            let line = serde_json::json!({"t": m.t, "u": m.u, "u_bar": m.u_bar,
                "theta": m.theta, "theta_bar": m.theta_bar, "offset": [x, y]});
            format!("{line}\n")
        })
        .collect();
    let out = track(
        "fixtures/ellipse.ron",
        &input,
        &["--tol", "0.001", "--format", "json"],
    );
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    let last: Value = serde_json::from_str(text.lines().last().expect("lines")).expect("json");
    assert_eq!(last["certain"], true, "{last}");
    assert_eq!(last["fused"], true);
}

#[test]
fn a_csv_or_json_lines_log_localizes_as_the_measurements_file_does() {
    let m =
        rollgrasp_sim::Measurements::load(root().join("fixtures/figure6_fused.measurements.ron"))
            .expect("measurements");
    let dir = tempfile::tempdir().expect("tempdir");
    let mut csv = String::from("t,u,u_bar,theta,theta_bar,offset_x,offset_y,temperature\n");
    let mut jsonl = String::new();
    for s in &m.samples {
        let (x, y) = s.offset.expect("offsets");
        csv += &format!(
            "{:?},{:?},{:?},{:?},{:?},{:?},{:?},21.5\n",
            s.t, s.u, s.u_bar, s.theta, s.theta_bar, x, y
        );
        jsonl += &format!(
            "{}\n",
            serde_json::json!({"t": s.t, "u": s.u, "u_bar": s.u_bar, "theta": s.theta,
                "theta_bar": s.theta_bar, "offset": [x, y]})
        );
    }
    let csv_path = dir.path().join("log.csv");
    let jsonl_path = dir.path().join("log.jsonl");
    let txt_path = dir.path().join("log.txt");
    std::fs::write(&csv_path, &csv).expect("write");
    std::fs::write(&jsonl_path, &jsonl).expect("write");
    std::fs::write(&txt_path, &csv).expect("write");
    let reference = localize_json("figure6_fused", &[]);
    for (path, extra) in [
        (&csv_path, &[][..]),
        (&jsonl_path, &[][..]),
        (&txt_path, &["--input-format", "csv"][..]),
    ] {
        let mut args = vec![
            "--format",
            "json",
            "localize",
            "fixtures/figure6_fused.ron",
            path.to_str().expect("utf-8"),
        ];
        args.extend_from_slice(extra);
        let out = rollgrasp(&args);
        assert_eq!(code(&out), 0, "{}", stderr(&out));
        let v = json(&out);
        for key in ["s0", "s0_bar", "cost"] {
            assert_eq!(v[key], reference[key], "{}: {key}", path.display());
        }
        assert_eq!(v["strategy"]["name"], "fused");
        // The extra column is named once, on stderr.
        let said = stderr(&out).matches("temperature").count();
        assert_eq!(said, usize::from(path != &jsonl_path), "{}", stderr(&out));
    }
    // Without a known extension or the flag it is read as RON: exit 1, with a hint.
    let out = rollgrasp(&[
        "localize",
        "fixtures/figure6.ron",
        txt_path.to_str().expect("utf-8"),
    ]);
    assert_eq!(code(&out), 1);
    assert!(stderr(&out).contains("--input-format"), "{}", stderr(&out));
    // A bad number names the line and the column.
    std::fs::write(&csv_path, csv.replacen("21.5\n0.16", "21.5\n0.1x6", 1)).expect("write");
    let out = rollgrasp(&[
        "localize",
        "fixtures/figure6.ron",
        csv_path.to_str().expect("utf-8"),
    ]);
    assert_eq!(code(&out), 1);
    assert!(
        stderr(&out).contains("log.csv:3:1: `t` is not a number"),
        "{}",
        stderr(&out)
    );
}

/// `localize --out DIR` on a RON measurements file and on the same readings as a CSV log:
/// `DIR/localize.json` is the document stdout carries, and the three figures are there.
#[test]
fn localize_out_writes_the_document_and_the_figures_for_ron_and_csv() {
    let m =
        rollgrasp_sim::Measurements::load(root().join("fixtures/figure6_noisy.measurements.ron"))
            .expect("measurements");
    let dir = tempfile::tempdir().expect("tempdir");
    let mut csv = String::from("t,u,u_bar,theta,theta_bar\n");
    for s in &m.samples {
        csv += &format!(
            "{:?},{:?},{:?},{:?},{:?}\n",
            s.t, s.u, s.u_bar, s.theta, s.theta_bar
        );
    }
    let csv_path = dir.path().join("log.csv");
    std::fs::write(&csv_path, &csv).expect("write");
    let mut estimates = Vec::new();
    for (name, data) in [
        (
            "ron",
            root().join("fixtures/figure6_noisy.measurements.ron"),
        ),
        ("csv", csv_path.clone()),
    ] {
        let out_dir = dir.path().join(name);
        let out = rollgrasp(&[
            "--format",
            "json",
            "localize",
            "fixtures/figure6_noisy.ron",
            data.to_str().expect("utf-8"),
            "--out",
            out_dir.to_str().expect("utf-8"),
        ]);
        assert_eq!(code(&out), 0, "{name}: {}", stderr(&out));
        let printed = String::from_utf8_lossy(&out.stdout).into_owned();
        let written =
            std::fs::read_to_string(out_dir.join("localize.json")).expect("localize.json");
        assert_eq!(written, printed, "{name}: the file is the printed document");
        let mut names: Vec<String> = std::fs::read_dir(&out_dir)
            .expect("out dir")
            .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        assert_eq!(
            names,
            [
                "cost.png",
                "cost.svg",
                "estimate.png",
                "estimate.svg",
                "localize.json",
                "residuals.png",
                "residuals.svg"
            ],
            "{name}"
        );
        let residuals = std::fs::read_to_string(out_dir.join("residuals.svg")).expect("svg");
        assert!(
            residuals.contains("1-sigma of each residual"),
            "{name}: the band"
        );
        let cost = std::fs::read_to_string(out_dir.join("cost.svg")).expect("svg");
        assert!(cost.contains("no truth is known"), "{name}: no truth drawn");
        let estimate = std::fs::read_to_string(out_dir.join("estimate.svg")).expect("svg");
        assert!(
            estimate.contains("sensed contacts"),
            "{name}: the contact paths"
        );
        let v: Value = serde_json::from_str(&written).expect("JSON");
        estimates.push(pair(&v));
    }
    assert_eq!(
        estimates[0], estimates[1],
        "RON and CSV give the same estimate"
    );
}
