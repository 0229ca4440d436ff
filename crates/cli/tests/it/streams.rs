//! `track`'s stream in bounded memory: an overlong line, a line that is not UTF-8 and a line
//! with a misspelt field are each skipped with a warning naming the line, and the stream goes
//! on; a result that cannot be written is an error.

use crate::common::{code, files_in, root, stderr};
use std::io::Write;
use std::process::{Command, Output, Stdio};

/// `rollgrasp track fixtures/ellipse.ron` fed `input` (raw bytes).
fn track(input: Vec<u8>) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_rollgrasp"))
        .args(["--format", "json", "track", "fixtures/ellipse.ron"])
        .current_dir(root())
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawns");
    let mut stdin = child.stdin.take().expect("stdin");
    let writer = std::thread::spawn(move || {
        // The reader may stop early; a broken pipe here is not the test's concern.
        let _ = stdin.write_all(&input);
    });
    let out = child.wait_with_output().expect("finishes");
    writer.join().expect("writer");
    out
}

const FIRST: &str = r#"{"t": 0.0, "u": 0.0, "u_bar": 0.3, "theta": 0.0, "theta_bar": 0.0}"#;
const SECOND: &str = r#"{"t": 0.125, "u": 2.4765577408968698, "u_bar": 0.2407975746407846, "theta": 0.075, "theta_bar": 0.1375}"#;

#[test]
fn an_overlong_line_is_skipped_and_the_stream_goes_on() {
    let mut input = format!("{FIRST}\n").into_bytes();
    // 8 MiB without a newline until the end: read no further than the cap into memory.
    input.extend(std::iter::repeat_n(b' ', 8 << 20));
    input.extend(format!("{FIRST}\n{SECOND}\n").bytes());
    let out = track(input);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let err = stderr(&out);
    assert!(
        err.contains(&format!(
            "stdin line 2: skipped: {} bytes; a line is at most 65536 bytes",
            (8 << 20) + FIRST.len()
        )),
        "{err}"
    );
    let lines: Vec<&str> = std::str::from_utf8(&out.stdout)
        .expect("utf8")
        .lines()
        .collect();
    assert_eq!(lines.len(), 2, "{lines:?}");
    assert!(lines[1].contains("\"samples\":2"), "{}", lines[1]);
}

#[test]
fn a_line_that_is_not_utf8_is_skipped_like_any_bad_line() {
    let mut input = format!("{FIRST}\n").into_bytes();
    input.extend(b"{\"t\": 0.1, \"u\": \xff\xfe}\n");
    input.extend(format!("{SECOND}\n").bytes());
    let out = track(input);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    assert!(
        stderr(&out).contains("warning: stdin line 2: skipped: not valid UTF-8"),
        "{}",
        stderr(&out)
    );
    assert_eq!(
        std::str::from_utf8(&out.stdout)
            .expect("utf8")
            .lines()
            .count(),
        2
    );
}

#[test]
fn a_misspelt_field_is_reported_not_dropped() {
    let misspelt = SECOND.replace(
        "\"theta_bar\": 0.1375",
        "\"theta_bar\": 0.1375, \"ofset\": [1.0, 2.0]",
    );
    let out = track(format!("{FIRST}\n{misspelt}\n").into_bytes());
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    assert!(
        stderr(&out).contains("stdin line 2: skipped: unknown field `ofset`"),
        "{}",
        stderr(&out)
    );
    assert_eq!(
        std::str::from_utf8(&out.stdout)
            .expect("utf8")
            .lines()
            .count(),
        1
    );
}

#[test]
fn a_result_that_cannot_be_written_is_an_error() {
    for args in [
        vec!["antipodal", "fixtures/ellipse.ron"],
        vec!["--format", "json", "antipodal", "fixtures/ellipse.ron"],
    ] {
        let full = std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .expect("/dev/full");
        let out = Command::new(env!("CARGO_BIN_EXE_rollgrasp"))
            .args(&args)
            .current_dir(root())
            .stdout(full)
            .output()
            .expect("runs");
        assert_eq!(code(&out), 1, "{args:?}: {}", stderr(&out));
        assert!(
            stderr(&out).starts_with("error: writing to stdout"),
            "{}",
            stderr(&out)
        );
    }
}

#[test]
fn a_closed_stdout_is_an_error_and_dev_null_is_not() {
    let bin = env!("CARGO_BIN_EXE_rollgrasp");
    let shell = |redirect: &str| {
        Command::new("sh")
            .arg("-c")
            .arg(format!("\"$0\" antipodal fixtures/ellipse.ron {redirect}"))
            .arg(bin)
            .current_dir(root())
            .output()
            .expect("sh runs")
    };
    let closed = shell(">&-");
    assert_eq!(code(&closed), 1, "{}", stderr(&closed));
    assert!(
        stderr(&closed).contains("standard output is closed"),
        "{}",
        stderr(&closed)
    );
    let discarded = shell("> /dev/null");
    assert_eq!(code(&discarded), 0, "{}", stderr(&discarded));
}

#[test]
fn an_interrupted_study_leaves_no_temporary_file_and_exits_130() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("s");
    let child = Command::new(env!("CARGO_BIN_EXE_rollgrasp"))
        .args(["study", "--trials", "1000000", "--threads", "1", "--out"])
        .arg(&out)
        .current_dir(root())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("spawns");
    // Wait until the rows file is being written (its temporary file exists).
    let started = std::time::Instant::now();
    let temporary = || {
        std::fs::read_dir(&out)
            .map(|d| {
                d.filter_map(Result::ok)
                    .any(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
            })
            .unwrap_or(false)
    };
    while !temporary() {
        assert!(
            started.elapsed() < std::time::Duration::from_secs(60),
            "no rows file"
        );
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("kill runs");
    assert!(status.success());
    let out_status = child.wait_with_output().expect("waits");
    assert_eq!(out_status.status.code(), Some(130), "{out_status:?}");
    assert!(String::from_utf8_lossy(&out_status.stderr).contains("interrupted"));
    // The folder it created goes too when nothing else was written into it.
    let left = files_in(&out);
    assert!(
        left.iter().all(|n| !n.ends_with(".tmp")),
        "temporary files left: {left:?}"
    );
    assert!(
        !left.is_empty() || !out.exists(),
        "an empty output folder was left"
    );
}

/// An absurd first line (an offset of 1e300, a rotation of 1e300) is refused on its own, so
/// the good lines after it still give estimates instead of each failing on the first one.
#[test]
fn an_absurd_first_line_does_not_spoil_the_lines_after_it() {
    let good = std::fs::read_to_string(
        root().join("crates/cli/tests/bad_inputs/huge_offset_stream.jsonl"),
    )
    .expect("stream");
    let out = track(good.into_bytes());
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    assert!(
        stderr(&out).contains("stdin line 1: skipped: sample 0: offset.x = 1.000e300"),
        "{}",
        stderr(&out)
    );
    let answered = std::str::from_utf8(&out.stdout)
        .expect("utf8")
        .lines()
        .filter(|l| l.contains("\"s0\":") && !l.contains("\"s0\":null"))
        .count();
    assert!(
        answered >= 10,
        "only {answered} estimates: {}",
        stderr(&out)
    );
    let rotation = SECOND.replace("\"theta\": 0.075", "\"theta\": 1e300");
    let mut lines = vec![FIRST.to_string(), rotation];
    lines.extend(good_lines().into_iter().skip(1));
    let out = track(lines.join("\n").into_bytes());
    assert!(
        stderr(&out).contains("stdin line 2: skipped: sample 1: theta = 1.000e300 is beyond"),
        "{}",
        stderr(&out)
    );
}

/// The ellipse fixture's exact stream, one JSON line per sample (offsets left out).
fn good_lines() -> Vec<String> {
    let text = std::fs::read_to_string(
        root().join("crates/cli/tests/bad_inputs/huge_offset_stream.jsonl"),
    )
    .expect("stream");
    text.lines()
        .skip(1)
        .map(|l| match l.find(", \"offset\"") {
            Some(i) => format!("{}}}", &l[..i]),
            None => l.to_string(),
        })
        .collect()
}
