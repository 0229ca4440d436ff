//! `rollgrasp study`: a tiny study from the built binary writes its rows, tables and figures;
//! two shards merged give the same rows and tables as one unsharded run; bad usage is refused.

use crate::common::rollgrasp;
use std::path::Path;
use std::process::Output;

fn ok(out: &Output) {
    assert_eq!(
        out.status.code(),
        Some(0),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The rows without the timing column (the only one that differs between two runs).
fn untimed_rows(dir: &Path) -> Vec<String> {
    read(&dir.join("rows.csv"))
        .lines()
        .map(|l| {
            let mut f: Vec<&str> = l.split(',').collect();
            assert_eq!(f.len(), 14, "{l}");
            f[12] = "";
            f.join(",")
        })
        .collect()
}

/// The tables that depend only on the trials' results.
const RESULT_TABLES: [&str; 5] = [
    "scenes.csv",
    "rejected.csv",
    "localization.csv",
    "crb.csv",
    "grasp.csv",
];

#[test]
fn a_tiny_study_writes_rows_tables_and_figures() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("s");
    let o = rollgrasp(&[
        "--format",
        "json",
        "study",
        "--trials",
        "12",
        "--seed",
        "5",
        "--grasp-trials",
        "2",
        "--threads",
        "2",
        "--out",
        out.to_str().expect("utf-8 path"),
    ]);
    ok(&o);
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON on stdout");
    crate::json_documents::assert_documented_form(&String::from_utf8_lossy(&o.stdout));
    assert_eq!(json["trials"], 12);
    let accepted = json["accepted"].as_u64().expect("accepted");
    assert!(accepted > 0, "{json}");
    assert!(json["trials_per_minute"].as_f64().expect("rate") > 0.0);
    // Every file it wrote is listed, and each exists.
    let files: Vec<&str> = json["files"]
        .as_array()
        .expect("files")
        .iter()
        .map(|f| f.as_str().expect("path"))
        .collect();
    for name in ["rows.csv", "study.ron", "study.md"] {
        assert!(
            files.iter().any(|f| f.ends_with(name)),
            "{name} not in {files:?}"
        );
    }
    assert!(files.iter().all(|f| Path::new(f).is_file()), "{files:?}");
    // Its results: each strategy on exact and noisy data, the rates consistent with counts.
    let results = json["localization"].as_array().expect("results");
    assert_eq!(results.len(), 8, "{json}");
    for r in results {
        let (n, k) = (
            r["trials"].as_u64().expect("trials"),
            r["successes"].as_u64().expect("successes"),
        );
        assert_eq!(n, accepted, "{r}");
        assert!((r["success_rate"].as_f64().expect("rate") - k as f64 / n as f64).abs() < 1e-12);
        assert!(r["data"] == "exact" || r["data"] == "noisy", "{r}");
    }

    // One scene row per trial, every trial present, in order.
    let rows = read(&out.join("rows.csv"));
    let scene_trials: Vec<u64> = rows
        .lines()
        .skip(1)
        .filter(|l| l.split(',').nth(1) == Some("scene"))
        .map(|l| {
            l.split(',')
                .next()
                .and_then(|t| t.parse().ok())
                .expect("trial")
        })
        .collect();
    assert_eq!(scene_trials, (0..12).collect::<Vec<_>>());

    let md = read(&out.join("study.md"));
    for heading in [
        "### Localization",
        "Cramer-Rao",
        "### Grasp error per control law",
    ] {
        assert!(md.contains(heading), "{heading} missing from\n{md}");
    }
    for strategy in ["single", "multi", "global", "fused"] {
        assert!(
            md.contains(&format!("| {strategy} | exact |")),
            "{strategy}\n{md}"
        );
    }
    for law in ["feedback", "open-loop"] {
        assert!(md.contains(&format!("| {law} |")), "{law}\n{md}");
    }
    // One table per file: one header, then rows of as many cells; numbers at full precision.
    for table in RESULT_TABLES.iter().chain(&["timing.csv"]) {
        let t = read(&out.join(table));
        let mut lines = t.lines();
        let columns = lines.next().expect("a header").split(',').count();
        assert!(
            *table == "rejected.csv" || t.lines().count() >= 2,
            "{table} has no rows:\n{t}"
        );
        for line in lines {
            assert_eq!(line.split(',').count(), columns, "{table}: {line}");
        }
    }
    let localization = read(&out.join("localization.csv"));
    for line in localization.lines().skip(1) {
        let cells: Vec<&str> = line.split(',').collect();
        let (n, k): (f64, f64) = (
            cells[2].parse().expect("trials"),
            cells[3].parse().expect("successes"),
        );
        let rate: f64 = cells[4].parse().expect("success_rate");
        assert_eq!(rate, k / n, "the rate is written in full: {line}");
    }
    for fig in [
        "study_success",
        "study_errors_exact",
        "study_errors_noisy",
        "study_crb",
        "study_grasp",
    ] {
        let png = std::fs::read(out.join(format!("{fig}.png"))).expect("png written");
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{fig}.png is not a PNG");
        assert!(read(&out.join(format!("{fig}.svg"))).contains("<svg"));
    }
    // No temporary file left behind.
    for e in std::fs::read_dir(&out).expect("list") {
        let name = e.expect("entry").file_name().to_string_lossy().into_owned();
        assert!(!name.starts_with('.'), "left behind: {name}");
    }
}

#[test]
fn two_shards_merged_equal_one_unsharded_run() {
    let dir = tempfile::tempdir().expect("tempdir");
    let p = |name: &str| dir.path().join(name).to_str().expect("utf-8").to_string();
    let common = [
        "--trials",
        "10",
        "--seed",
        "9",
        "--grasp-trials",
        "3",
        "--no-fused",
    ];
    let run = |extra: &[&str], out: &str| {
        let mut args = vec!["study"];
        args.extend_from_slice(&common);
        args.extend_from_slice(extra);
        args.extend_from_slice(&["--out", out]);
        ok(&rollgrasp(&args));
    };
    run(&[], &p("whole"));
    run(&["--shard", "1/2", "--threads", "1"], &p("b"));
    run(&["--shard", "0/2"], &p("a"));
    // Shards in any order on the command line.
    let o = rollgrasp(&[
        "--format",
        "json",
        "study",
        "merge",
        "--out",
        &p("merged"),
        &p("b"),
        &p("a"),
    ]);
    ok(&o);
    let printed = String::from_utf8_lossy(&o.stdout);
    crate::json_documents::assert_documented_form(&printed);
    let json: serde_json::Value = serde_json::from_str(&printed).expect("JSON on stdout");
    assert_eq!(
        (json["shards"].as_u64(), json["trials"].as_u64()),
        (Some(2), Some(10))
    );

    let (whole, merged) = (dir.path().join("whole"), dir.path().join("merged"));
    assert_eq!(untimed_rows(&whole), untimed_rows(&merged));
    for table in RESULT_TABLES {
        assert_eq!(
            read(&whole.join(table)),
            read(&merged.join(table)),
            "{table} differs"
        );
    }
    // A shard holds only its own trials.
    let shard_a = untimed_rows(&dir.path().join("a"));
    assert!(shard_a.iter().skip(1).all(|l| {
        l.split(',')
            .next()
            .and_then(|t| t.parse::<u64>().ok())
            .expect("trial")
            % 2
            == 0
    }));

    // A missing shard, or one given twice, is refused with a message.
    let o = rollgrasp(&["study", "merge", "--out", &p("m2"), &p("a")]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("missing"),
        "{o:?}"
    );
    let o = rollgrasp(&["study", "merge", "--out", &p("m3"), &p("a"), &p("a")]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("twice"),
        "{o:?}"
    );
}

#[test]
fn bad_shard_and_threads_are_refused_with_a_message() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("x");
    let out = out.to_str().expect("utf-8");
    for (args, needle) in [
        (vec!["--shard", "2/2"], "below N"),
        (vec!["--shard", "one/2"], "whole number"),
        (vec!["--shard", "0/0"], "at least 1"),
        (vec!["--threads", "0"], "--threads"),
    ] {
        let mut a = vec!["study", "--trials", "2", "--out", out];
        a.extend_from_slice(&args);
        let o = rollgrasp(&a);
        assert_eq!(o.status.code(), Some(1), "{args:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(needle), "{args:?}: {err}");
    }
    let o = rollgrasp(&["study", "--trials", "many"]);
    assert_eq!(o.status.code(), Some(2), "bad usage");
}
