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

/// Bad usage, exit 2, with a message naming what is allowed.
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
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(needle), "{args:?}: {err}");
    }
    let o = rollgrasp(&["study", "--trials", "many"]);
    assert_eq!(o.status.code(), Some(2), "bad usage");
}

/// The lines of `stderr` that report progress.
fn progress_lines(stderr: &[u8]) -> Vec<String> {
    String::from_utf8_lossy(stderr)
        .lines()
        .filter(|l| l.starts_with("study: "))
        .map(str::to_string)
        .collect()
}

/// The `e0` column of the noisy `global` rows of a rows file.
fn noisy_global_errors(dir: &Path) -> Vec<String> {
    read(&dir.join("rows.csv"))
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(str::to_string).collect::<Vec<_>>())
        .filter(|f| f[1] == "localization" && f[5] == "global" && f[4] != "0e0")
        .map(|f| f[8].clone())
        .collect()
}

#[test]
fn a_study_of_one_scene_writes_the_tables_of_that_scene() {
    let dir = tempfile::tempdir().expect("tempdir");
    let p = |name: &str| dir.path().join(name).to_str().expect("utf-8").to_string();
    let run = |seed: &str, out: &str| {
        let o = rollgrasp(&[
            "--format",
            "json",
            "study",
            "--scene",
            "fixtures/figure6_noisy.ron",
            "--trials",
            "8",
            "--grasp-trials",
            "1",
            "--seed",
            seed,
            "--out",
            out,
        ]);
        ok(&o);
        o
    };
    let o = run("3", &p("a"));
    let printed = String::from_utf8_lossy(&o.stdout);
    crate::json_documents::assert_documented_form(&printed);
    let json: serde_json::Value = serde_json::from_str(&printed).expect("JSON");
    assert_eq!(json["scene"], "figure6_noisy", "{json}");
    assert_eq!(json["noise"], "scene", "the fixture's own noise model");
    assert_eq!(
        (json["trials"].as_u64(), json["grasp_trials"].as_u64()),
        (Some(8), Some(1))
    );
    let results = json["localization"].as_array().expect("results");
    // The fixture measures no offsets: single, multi and global on exact and noisy data.
    assert_eq!(results.len(), 6, "{json}");
    assert!(results.iter().all(|r| r["strategy"] != "fused"));
    let global_exact = results
        .iter()
        .find(|r| r["strategy"] == "global" && r["data"] == "exact")
        .expect("global on exact data");
    assert_eq!(
        global_exact["success_rate"].as_f64(),
        Some(1.0),
        "{global_exact}"
    );
    assert_eq!(global_exact["trials"].as_u64(), Some(8));
    // One object kind in the tables.
    let a = dir.path().join("a");
    assert_eq!(
        read(&a.join("scenes.csv")),
        "object,trials,accepted,rejected\nscene,8,8,0\n"
    );
    assert!(read(&a.join("study.md")).contains("the scene's own model"));
    for table in RESULT_TABLES {
        assert!(a.join(table).is_file(), "{table}");
    }
    assert!(a.join("study_success.png").is_file());
    // Each trial its own noise; another study seed, other noise.
    let first = noisy_global_errors(&a);
    assert_eq!(first.len(), 8);
    assert!(first.windows(2).all(|w| w[0] != w[1]), "{first:?}");
    run("4", &p("b"));
    let second = noisy_global_errors(&dir.path().join("b"));
    assert_eq!(second.len(), 8);
    assert!(
        first.iter().zip(&second).all(|(x, y)| x != y),
        "{first:?} {second:?}"
    );
    // The manifest names the scene.
    assert!(read(&a.join("study.ron")).contains("figure6_noisy"));
}

#[test]
fn shards_of_different_scenes_are_not_merged() {
    let dir = tempfile::tempdir().expect("tempdir");
    let p = |name: &str| dir.path().join(name).to_str().expect("utf-8").to_string();
    for (scene, shard, out) in [
        ("fixtures/figure6_noisy.ron", "0/2", "a"),
        ("fixtures/figure6_fused.ron", "1/2", "b"),
    ] {
        ok(&rollgrasp(&[
            "study",
            "--scene",
            scene,
            "--trials",
            "4",
            "--grasp-trials",
            "0",
            "--shard",
            shard,
            "--out",
            &p(out),
        ]));
    }
    let o = rollgrasp(&["study", "merge", "--out", &p("m"), &p("a"), &p("b")]);
    assert_eq!(o.status.code(), Some(1), "{o:?}");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("different study")
            && err.contains("figure6_fused")
            && err.contains("figure6_noisy"),
        "{err}"
    );
    assert!(!dir.path().join("m").join("rows.csv").exists());
}

#[test]
fn a_scene_the_simulator_refuses_is_one_error_before_any_trial() {
    let dir = tempfile::tempdir().expect("tempdir");
    let scene = dir.path().join("bad.ron");
    let text = read(&crate::common::fixture("figure6_noisy.ron")).replace(
        "fingers: (Disk(radius: 0.4),",
        "fingers: (Disk(radius: -0.4),",
    );
    std::fs::write(&scene, text).expect("write");
    let out = dir.path().join("out");
    let o = rollgrasp(&[
        "study",
        "--scene",
        scene.to_str().expect("utf-8"),
        "--trials",
        "10000",
        "--out",
        out.to_str().expect("utf-8"),
    ]);
    assert_eq!(o.status.code(), Some(1), "{o:?}");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("bad.ron") && err.contains("fingers.0"),
        "{err}"
    );
    assert!(!out.exists(), "nothing written");
    // A missing scene file is named too.
    let o = rollgrasp(&[
        "study",
        "--scene",
        "fixtures/none.ron",
        "--out",
        out.to_str().expect("utf-8"),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("fixtures/none.ron"),
        "{o:?}"
    );
}

#[test]
fn a_log_gets_a_progress_line_every_tenth_of_the_trials() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("s");
    // stderr is a pipe here, as in a batch job's log.
    let o = rollgrasp(&[
        "study",
        "--trials",
        "40",
        "--grasp-trials",
        "1",
        "--no-fused",
        "--out",
        out.to_str().expect("utf-8"),
    ]);
    ok(&o);
    let lines = progress_lines(&o.stderr);
    assert!(
        (10..=12).contains(&lines.len()),
        "one line per tenth (and one per 30 s): {lines:?}"
    );
    assert!(
        !String::from_utf8_lossy(&o.stderr).contains('\r'),
        "no bar in a log"
    );
    let mut last_done = 0;
    for line in &lines {
        // `study: 4/40 trials (10 %), 1.234 trials/s, about 12 s left`
        let done: u64 = line["study: ".len()..]
            .split('/')
            .next()
            .and_then(|d| d.parse().ok())
            .unwrap_or_else(|| panic!("{line}"));
        assert!(done >= last_done && done <= 40, "{line}");
        last_done = done;
        assert!(
            line.contains("/40 trials (") && line.contains("trials/s"),
            "{line}"
        );
        assert!(line.contains(" left"), "{line}");
    }
    assert!(
        lines
            .last()
            .is_some_and(|l| l.starts_with("study: 40/40 trials (100 %)")),
        "{lines:?}"
    );
    // The final output says how many trials were grasp trials.
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("1 grasp trials"),
        "{o:?}"
    );
}

#[test]
fn four_shards_run_in_parallel_merge_into_a_single_runs_tables() {
    let dir = tempfile::tempdir().expect("tempdir");
    let p = |name: &str| dir.path().join(name).to_str().expect("utf-8").to_string();
    let common = [
        "--trials",
        "13",
        "--seed",
        "21",
        "--grasp-trials",
        "2",
        "--threads",
        "1",
    ];
    let command = |extra: &[&str], out: &str| {
        let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_rollgrasp"));
        c.arg("study")
            .args(common)
            .args(extra)
            .args(["--out", out])
            .current_dir(crate::common::root())
            .stdin(std::process::Stdio::null())
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped());
        c
    };
    // Four processes at once, as a job array or GNU parallel runs them.
    let children: Vec<_> = (0..4)
        .map(|i| {
            command(&["--shard", &format!("{i}/4")], &p(&format!("shard{i}")))
                .spawn()
                .expect("spawns")
        })
        .collect();
    for child in children {
        ok(&child.wait_with_output().expect("waits"));
    }
    ok(&command(&[], &p("whole")).output().expect("runs"));
    let mut merge = vec!["study", "merge", "--out"];
    let merged = p("merged");
    merge.push(&merged);
    let shards: Vec<String> = (0..4).map(|i| p(&format!("shard{i}"))).collect();
    merge.extend(shards.iter().map(String::as_str));
    ok(&rollgrasp(&merge));

    let (whole, merged) = (dir.path().join("whole"), dir.path().join("merged"));
    assert_eq!(untimed_rows(&whole), untimed_rows(&merged));
    // Every file but the timings is the same, byte for byte.
    let mut names: Vec<String> = std::fs::read_dir(&whole)
        .expect("list")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    let mut merged_names: Vec<String> = std::fs::read_dir(&merged)
        .expect("list")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    merged_names.sort();
    assert_eq!(names, merged_names);
    for name in &names {
        // Timings, and the tables and figures that hold them (study.md's timing table).
        if matches!(name.as_str(), "rows.csv" | "timing.csv" | "study.md") {
            continue;
        }
        assert!(
            std::fs::read(whole.join(name)).expect("read")
                == std::fs::read(merged.join(name)).expect("read"),
            "{name} differs"
        );
    }
    // study.md differs only in its timing table.
    let untimed_md = |d: &Path| -> String {
        let md = read(&d.join("study.md"));
        let start = md.find("### Time per localization").expect("timing table");
        let end = md[start + 1..]
            .find("\n### ")
            .map_or(md.len(), |e| start + 1 + e);
        format!("{}{}", &md[..start], &md[end..])
    };
    assert_eq!(untimed_md(&whole), untimed_md(&merged));
}

#[test]
fn merge_checks_manifests_rows_and_its_output_folder_and_reruns_leave_no_stale_figure() {
    let dir = tempfile::tempdir().expect("tempdir");
    let p = |name: &str| dir.path().join(name).to_str().expect("utf-8").to_string();
    let study = |extra: &[&str], out: &str| {
        let mut args = vec!["study", "--trials", "6", "--seed", "4", "--no-fused"];
        args.extend_from_slice(extra);
        args.extend_from_slice(&["--out", out]);
        ok(&rollgrasp(&args));
    };
    study(&["--grasp-trials", "2", "--shard", "0/2"], &p("a"));
    study(&["--grasp-trials", "2", "--shard", "1/2"], &p("b"));
    let merge = |out: &str, shards: &[&str]| {
        let mut args = vec!["study", "merge", "--out", out];
        args.extend_from_slice(shards);
        rollgrasp(&args)
    };
    let fails_with = |o: &Output, text: &str| {
        assert_eq!(o.status.code(), Some(1), "{o:?}");
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(stderr.contains(text), "expected `{text}` in: {stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
    };
    // Into one of its own inputs: refused, and the input is untouched.
    let before = read(&dir.path().join("a/rows.csv"));
    fails_with(
        &merge(&p("a"), &[&p("a"), &p("b")]),
        "is one of the shard folders",
    );
    assert_eq!(read(&dir.path().join("a/rows.csv")), before);
    // A manifest whose shard index is not below its count.
    let manifest = dir.path().join("b/study.ron");
    let good = read(&manifest);
    std::fs::write(&manifest, good.replace("index: 1", "index: 7")).expect("write");
    fails_with(
        &merge(&p("m1"), &[&p("a"), &p("b")]),
        "index must be below count",
    );
    std::fs::write(&manifest, &good).expect("restore");
    // Rows of shard 0 in shard 1's folder.
    std::fs::copy(dir.path().join("a/rows.csv"), dir.path().join("b/rows.csv")).expect("copy");
    fails_with(
        &merge(&p("m2"), &[&p("a"), &p("b")]),
        "does not belong to shard 1/2",
    );
    assert!(
        !dir.path().join("m2/rows.csv").exists(),
        "no merged rows left"
    );
    // A re-run without grasp trials into a folder that had them removes the grasp figure.
    study(&["--grasp-trials", "2"], &p("w"));
    assert!(dir.path().join("w/study_grasp.png").is_file());
    study(&["--grasp-trials", "0"], &p("w"));
    assert!(
        !dir.path().join("w/study_grasp.png").exists(),
        "a stale figure stayed"
    );
    assert!(
        !dir.path().join("w/study_grasp.svg").exists(),
        "a stale figure stayed"
    );
}
