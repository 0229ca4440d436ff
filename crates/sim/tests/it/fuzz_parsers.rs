//! Fuzzing the scene and data-file parsers: arbitrary text, and mutations of the checked-in
//! fixtures (byte flips, truncations, a number replaced by NaN, an infinity, a huge, tiny,
//! zero or negative value). Whatever the input, parsing, building and, for the few mutants
//! that stay valid and small, the simulation itself must return (`Ok` or a `SimError` whose
//! message names the origin), never panic, and finish within a time bound.
//!
//! The number of cases per property comes from `PROPTEST_CASES` (default 64 here, so that CI
//! stays fast); run e.g. `PROPTEST_CASES=20000 cargo test -p rollgrasp-sim --test it
//! --release fuzz_parsers` for a longer session.

use crate::build;
use proptest::prelude::*;
use rollgrasp_sim::{Measurements, Scene, Truth, simulate};
use std::sync::mpsc;
use std::time::Duration;

/// Generous on a loaded 2-core machine; a hang is orders of magnitude longer.
const TIMEOUT: Duration = Duration::from_secs(60);

/// Mutants that still build are simulated only when they are this small, to keep the
/// session's time bounded (the sample count's own cap is checked by the build).
const MAX_SIMULATED_SAMPLES: usize = 200;

const SCENES: [&str; 4] = [
    include_str!("../../../../fixtures/figure6.ron"),
    include_str!("../../../../fixtures/ellipse.ron"),
    include_str!("../../../../fixtures/gripper.ron"),
    include_str!("../../../../fixtures/sine_steps.ron"),
];

const MEASUREMENTS: [&str; 2] = [
    include_str!("../../../../fixtures/figure6_noisy.measurements.ron"),
    include_str!("../../../../fixtures/ellipse.measurements.ron"),
];

const TRUTH: &str = include_str!("../../../../fixtures/ellipse.truth.ron");

/// Values that break naive code: non-finite, huge, tiny, zero, negative, and an integer too
/// long for any integer type.
const NASTY: [&str; 14] = [
    "NaN",
    "inf",
    "-inf",
    "1e308",
    "-1e308",
    "1e400",
    "1e-308",
    "5e-324",
    "0.0",
    "-0.0",
    "-1.0",
    "1e12",
    "1e-9",
    "99999999999999999999999",
];

fn cases() -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(64)
}

/// Runs `f` on its own thread: `Err` if it panics or does not finish within [`TIMEOUT`].
fn bounded<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> Result<T, String> {
    let (send, receive) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = send.send(f());
    });
    match receive.recv_timeout(TIMEOUT) {
        Ok(value) => Ok(value),
        Err(mpsc::RecvTimeoutError::Timeout) => Err(format!("no answer within {TIMEOUT:?}")),
        Err(mpsc::RecvTimeoutError::Disconnected) => Err("panicked".to_string()),
    }
}

/// Byte ranges of the numbers in `text` (an optional sign, digits, a point, an exponent).
fn numbers(text: &str) -> Vec<(usize, usize)> {
    let bytes = text.as_bytes();
    let mut found = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        let starts = bytes[i].is_ascii_digit()
            || (bytes[i] == b'-' && bytes.get(i + 1).is_some_and(u8::is_ascii_digit));
        // A digit inside a name (`Steps`, `u_bar`... hold none, but be safe) is not a number.
        let after_name = i > 0 && (bytes[i - 1].is_ascii_alphabetic() || bytes[i - 1] == b'_');
        if starts && !after_name {
            let start = i;
            i += 1;
            while i < bytes.len()
                && (bytes[i].is_ascii_digit()
                    || matches!(bytes[i], b'.' | b'e' | b'E')
                    || (matches!(bytes[i], b'-' | b'+') && matches!(bytes[i - 1], b'e' | b'E')))
            {
                i += 1;
            }
            found.push((start, i));
        } else {
            i += 1;
        }
    }
    found
}

/// One way of damaging a valid file.
#[derive(Debug, Clone)]
enum Mutation {
    /// Replace the byte at (position mod length) by this one.
    Flip(usize, u8),
    /// Keep only the first (position mod length) bytes.
    Truncate(usize),
    /// Replace the (index mod count)-th number by `NASTY[which]`.
    Number(usize, usize),
    /// Replace the (index mod count)-th number by this value.
    Value(usize, f64),
    /// Delete the bytes of (position mod length) .. + len.
    Delete(usize, usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(p, b)| Mutation::Flip(p, b)),
        any::<usize>().prop_map(Mutation::Truncate),
        (any::<usize>(), 0..NASTY.len()).prop_map(|(i, w)| Mutation::Number(i, w)),
        (any::<usize>(), any::<f64>()).prop_map(|(i, v)| Mutation::Value(i, v)),
        (any::<usize>(), 1usize..40).prop_map(|(p, n)| Mutation::Delete(p, n)),
    ]
}

fn mutate(text: &str, mutations: &[Mutation]) -> String {
    let mut bytes = text.as_bytes().to_vec();
    for m in mutations {
        if bytes.is_empty() {
            break;
        }
        let len = bytes.len();
        match *m {
            Mutation::Flip(p, b) => bytes[p % len] = b,
            Mutation::Truncate(p) => bytes.truncate(p % len),
            Mutation::Delete(p, n) => {
                let start = p % len;
                bytes.drain(start..(start + n).min(len));
            }
            Mutation::Number(i, _) | Mutation::Value(i, _) => {
                let current = String::from_utf8_lossy(&bytes).into_owned();
                let spans = numbers(&current);
                if spans.is_empty() {
                    continue;
                }
                let (a, b) = spans[i % spans.len()];
                let replacement = match *m {
                    Mutation::Number(_, w) => NASTY[w].to_string(),
                    Mutation::Value(_, v) => format!("{v:?}"),
                    _ => unreachable!(),
                };
                let mut next = current.into_bytes();
                next.splice(a..b, replacement.into_bytes());
                bytes = next;
            }
        }
    }
    String::from_utf8_lossy(&bytes).into_owned()
}

/// Parses, builds and (when small) simulates a scene text; an error must name its origin.
fn exercise_scene(text: String) -> Result<(), String> {
    let outcome = bounded(move || -> Result<(), String> {
        let origin = "fuzz.ron";
        let check = |e: rollgrasp_sim::SimError| {
            let message = e.to_string();
            if message.contains(origin) {
                Ok(())
            } else {
                Err(format!("error does not name its origin: {message}"))
            }
        };
        let scene = match Scene::parse(&text, origin) {
            Ok(scene) => scene,
            Err(e) => return check(e),
        };
        let experiment = match scene.build(origin) {
            Ok(experiment) => experiment,
            Err(e) => return check(e),
        };
        if experiment.sample_times().len() <= MAX_SIMULATED_SAMPLES {
            // A motion that cannot be carried out is an error like any other here.
            let _ = simulate(&experiment);
        }
        Ok(())
    });
    outcome.and_then(|r| r)
}

fn exercise_data(text: String) -> Result<(), String> {
    bounded(move || {
        let _ = Measurements::from_ron_str(&text, "m.ron");
        let _ = Truth::from_ron_str(&text, "t.ron");
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), rng_seed: proptest::test_runner::RngSeed::Fixed(0x5eed_0517), ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_text_never_panics_or_hangs(text in any::<String>()) {
        prop_assert_eq!(exercise_scene(text.clone()), Ok(()));
        prop_assert_eq!(exercise_data(text), Ok(()));
    }

    /// Text from RON's own alphabet reaches deeper into the parser than arbitrary Unicode.
    #[test]
    fn ron_like_text_never_panics_or_hangs(
        text in "(Scene|Measurements|Disk|Ellipse|ClosedSpline|Steps|Constant|Some|NaN|inf|[(),:\\[\\]0-9.e\\- ]|[a-z_]{1,8}){0,60}",
    ) {
        prop_assert_eq!(exercise_scene(text.clone()), Ok(()));
        prop_assert_eq!(exercise_data(text), Ok(()));
    }

    #[test]
    fn mutated_scenes_are_parsed_or_rejected_cleanly(
        which in 0..SCENES.len(),
        mutations in prop::collection::vec(mutation(), 1..4),
    ) {
        let text = mutate(SCENES[which], &mutations);
        prop_assert_eq!(exercise_scene(text), Ok(()));
    }

    #[test]
    fn mutated_data_files_are_parsed_or_rejected_cleanly(
        which in 0..MEASUREMENTS.len() + 1,
        mutations in prop::collection::vec(mutation(), 1..4),
    ) {
        let original = MEASUREMENTS.get(which).copied().unwrap_or(TRUTH);
        let text = mutate(original, &mutations);
        prop_assert_eq!(exercise_data(text), Ok(()));
    }
}

#[test]
fn the_mutator_finds_every_number_of_a_line() {
    let spans = numbers("(t: 0.125, u: -2.5e-3, u_bar: 7, x1: 3)");
    let found: Vec<_> = spans
        .iter()
        .map(|&(a, b)| &"(t: 0.125, u: -2.5e-3, u_bar: 7, x1: 3)"[a..b])
        .collect();
    assert_eq!(found, ["0.125", "-2.5e-3", "7", "3"]);
    let mutated = mutate("(a: 1.0, b: 2.0)", &[Mutation::Number(1, 0)]);
    assert_eq!(mutated, "(a: 1.0, b: NaN)");
}

#[test]
fn every_fixture_is_valid_before_mutation() {
    for text in SCENES {
        assert!(build(text, "fixture").is_ok());
    }
    for text in MEASUREMENTS {
        assert!(Measurements::from_ron_str(text, "fixture").is_ok());
    }
    assert!(Truth::from_ron_str(TRUTH, "fixture").is_ok());
}

#[test]
fn a_huge_sample_count_is_rejected_before_anything_is_allocated() {
    // duration / interval = 1e21 samples: the build must refuse it, not try.
    let text = SCENES[1].replace(
        "duration: 2.0, interval: 0.125",
        "duration: 1e12, interval: 1e-9",
    );
    assert_ne!(
        text, SCENES[1],
        "the fixture changed; update the replacement"
    );
    let e = build(&text, "huge.ron").expect_err("1e21 samples");
    assert!(e.to_string().contains("sensing"), "{e}");
    let scene = Scene::parse(&text, "huge.ron").expect("parses");
    // Unchecked, the sample times are empty rather than 1e21 long; and the only way to
    // simulate a scene, building it, refuses it.
    assert!(scene.sensing.sample_times().is_empty());
    assert!(scene.build("huge.ron").is_err());
}

#[test]
fn the_sample_cap_is_a_million_intervals() {
    // Just above the cap is refused by the build; at the cap the times are listed lazily
    // only by `sample_times`, which the refusal keeps from running.
    let over = SCENES[1].replace(
        "duration: 2.0, interval: 0.125",
        "duration: 1000.001, interval: 0.001",
    );
    let e = build(&over, "over.ron").expect_err("1,000,001 intervals");
    assert!(e.to_string().contains("at most 1e6"), "{e}");
    let at = SCENES[1].replace(
        "duration: 2.0, interval: 0.125",
        "duration: 1000.0, interval: 0.001",
    );
    assert!(build(&at, "at.ron").is_ok());
}

#[test]
fn a_huge_spline_is_refused_before_it_is_built() {
    // Checking a spline is quadratic in its points: a million would take hours, so the
    // count alone must refuse it, at once (the points are not even a valid curve).
    let points = vec!["(0,0)"; 1_000_000].join(",");
    let text = SCENES[1].replace(
        "Ellipse(a: 2.0, b: 1.2)",
        &format!("ClosedSpline(points: [{points}])"),
    );
    let outcome = bounded(move || build(&text, "huge_spline.ron").map(drop));
    let e = outcome
        .expect("returns in time")
        .expect_err("a million points");
    assert!(e.to_string().contains("at most 10000"), "{e}");
}
