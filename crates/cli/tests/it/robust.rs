//! The robustness suite on the built binary: generated adversarial scenes (the fixtures with a
//! number replaced by a non-finite, huge, tiny, zero or negative value, or cut short),
//! measurement files and flag values, run through `check`, `simulate`, `localize` and `run`.
//! Whatever the input, the binary ends within a time bound with a documented exit code
//! (0, 1, 2 or 3, `docs/formats.md`), never panics or aborts, leaves no file in its output
//! folder when it fails with 1, and its message is an `error:` line (after any warnings)
//! naming the file.
//!
//! Cases per property: `PROPTEST_CASES` (default 24, each case runs the binary).

use crate::common::{files_in, root};
use proptest::prelude::*;
use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::sync::mpsc;
use std::time::Duration;

/// Far above any accepted input's cost on a loaded 2-core machine; a hang is far longer.
const TIMEOUT: Duration = Duration::from_secs(120);

const SCENES: [&str; 4] = [
    "fixtures/figure6.ron",
    "fixtures/ellipse.ron",
    "fixtures/gripper.ron",
    "fixtures/sine_steps.ron",
];

const NASTY: [&str; 13] = [
    "NaN",
    "inf",
    "-inf",
    "1e308",
    "-1e308",
    "1e-308",
    "5e-324",
    "0.0",
    "-1.0",
    "1e12",
    "1e-9",
    "1e6",
    "99999999999999999999999",
];

fn cases() -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(24)
}

/// Runs the binary with `args` from the repository root, giving up after [`TIMEOUT`].
fn run(args: Vec<String>) -> Output {
    let (send, receive) = mpsc::channel();
    let shown = args.join(" ");
    std::thread::spawn(move || {
        let out = Command::new(env!("CARGO_BIN_EXE_rollgrasp"))
            .args(&args)
            .current_dir(root())
            .stdin(Stdio::null())
            .output();
        let _ = send.send(out);
    });
    receive
        .recv_timeout(TIMEOUT)
        .unwrap_or_else(|_| panic!("no answer within {TIMEOUT:?} (a hang): rollgrasp {shown}"))
        .expect("the binary starts")
}

/// The positions of the numbers in `text` (a digit run with its sign, point and exponent).
fn numbers(text: &str) -> Vec<(usize, usize)> {
    let bytes = text.as_bytes();
    let mut found = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        let starts = bytes[i].is_ascii_digit()
            && (i == 0 || !(bytes[i - 1].is_ascii_alphanumeric() || bytes[i - 1] == b'_'));
        if starts {
            let begin = if i > 0 && bytes[i - 1] == b'-' {
                i - 1
            } else {
                i
            };
            let mut end = i;
            while end < bytes.len()
                && (bytes[end].is_ascii_digit()
                    || matches!(bytes[end], b'.' | b'e' | b'E' | b'-' | b'+'))
            {
                end += 1;
            }
            found.push((begin, end));
            i = end;
        } else {
            i += 1;
        }
    }
    found
}

/// What every run must satisfy, whatever its input.
fn assert_sound(out: &Output, out_dir: &Path, what: &str) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    let code = out.status.code();
    assert!(
        matches!(code, Some(0..=3)),
        "{what}: exit {code:?} (a signal or an undocumented code); stderr: {stderr}"
    );
    assert!(!stderr.contains("panicked"), "{what}: a panic: {stderr}");
    if code == Some(1) {
        // Warnings may come first; the error is the last line.
        let last = stderr.lines().last().unwrap_or("");
        assert!(
            last.starts_with("error: "),
            "{what}: not an error line: {stderr}"
        );
        let left = files_in(out_dir);
        assert!(
            left.is_empty(),
            "{what}: failed but left {left:?}; stderr: {stderr}"
        );
    }
}

fn mutate(text: &str, pick: usize, value: &str, cut: Option<usize>) -> String {
    let spots = numbers(text);
    let mut mutated = if spots.is_empty() {
        text.to_string()
    } else {
        let (a, b) = spots[pick % spots.len()];
        format!("{}{value}{}", &text[..a], &text[b..])
    };
    if let Some(c) = cut {
        let mut at = c % (mutated.len() + 1);
        while !mutated.is_char_boundary(at) {
            at -= 1;
        }
        mutated.truncate(at);
    }
    mutated
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), rng_seed: proptest::test_runner::RngSeed::Fixed(0x5eed_0c11), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn mutated_scenes_through_every_command(
        scene in 0..SCENES.len(),
        pick in 0usize..10_000,
        value in 0..NASTY.len(),
        cut in proptest::option::weighted(0.15, 0usize..100_000),
        command in 0usize..3,
    ) {
        let text = std::fs::read_to_string(root().join(SCENES[scene])).expect("fixture");
        let mutated = mutate(&text, pick, NASTY[value], cut);
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("mutant.ron");
        std::fs::write(&path, &mutated).expect("write");
        let out_dir = dir.path().join("out");
        let p = path.display().to_string();
        let o = out_dir.display().to_string();
        let args: Vec<String> = match command {
            0 => vec!["check".into(), p.clone(), "--out".into(), o],
            1 => vec!["simulate".into(), p.clone(), "--out".into(), o],
            _ => vec!["run".into(), p.clone(), "--out".into(), o],
        };
        let what = format!("{} on {} with a number -> {} (cut {cut:?})", args[0], SCENES[scene], NASTY[value]);
        let out = run(args);
        assert_sound(&out, &out_dir, &what);
        if out.status.code() == Some(1) {
            let stderr = String::from_utf8_lossy(&out.stderr);
            prop_assert!(stderr.contains("mutant.ron"), "{what}: the message does not name the file: {stderr}");
        }
    }

    #[test]
    fn mutated_measurements_and_flags_through_localize(
        pick in 0usize..10_000,
        value in 0..NASTY.len(),
        cut in proptest::option::weighted(0.15, 0usize..100_000),
        flag in 0usize..5,
        flag_value in 0..NASTY.len(),
    ) {
        let text = std::fs::read_to_string(root().join("fixtures/figure6_noisy.measurements.ron"))
            .expect("fixture");
        let mutated = mutate(&text, pick, NASTY[value], cut);
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("mutant.measurements.ron");
        std::fs::write(&path, &mutated).expect("write");
        let out_dir = dir.path().join("out");
        let mut args: Vec<String> = vec![
            "localize".into(),
            "fixtures/figure6_noisy.ron".into(),
            path.display().to_string(),
            "--out".into(),
            out_dir.display().to_string(),
        ];
        let v = NASTY[flag_value].to_string();
        match flag {
            0 => args.extend(["--noise-u".into(), v]),
            1 => args.extend(["--noise-theta".into(), v]),
            2 => args.extend(["--strategy".into(), "multi".into(), "--starts".into(), v]),
            3 => args.extend(["--strategy".into(), "single".into(), "--guess".into(), format!("{v},1.0")]),
            _ => {}
        }
        let what = format!("{args:?} with a number -> {} (cut {cut:?})", NASTY[value]);
        let out = run(args);
        assert_sound(&out, &out_dir, &what);
    }
}

#[test]
fn the_number_finder_finds_signed_numbers_and_skips_names() {
    let text = "a1: 2.5, b: -3e-2, c: (x: 10)";
    let found: Vec<&str> = numbers(text).iter().map(|&(a, b)| &text[a..b]).collect();
    assert_eq!(found, ["2.5", "-3e-2", "10"]);
    assert_eq!(mutate("x: 1.5", 0, "NaN", None), "x: NaN");
    assert_eq!(mutate("x: 1.5", 0, "NaN", Some(3)), "x: ");
}
