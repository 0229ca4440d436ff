//! Scene files: the documented example, strict parsing with positions, and the checks of the
//! build that name the field.

use crate::{GOOD, build, replace};
use rollgrasp_sim::{Scene, SimError};

const DOCUMENTED_EXAMPLE: &str = r#"Scene(
    name: "figure6",
    object: ClosedSpline(points: [(2.01, 0.0), (1.642, 0.948), (0.713, 1.234)]),
    fingers: (Disk(radius: 0.4), Disk(radius: 0.4)),
    initial: (s: 2.44, s_bar: 6.41, u: 0.0, u_bar: 0.0, theta_object: 0.0),
    motion: Prescribed(
        omega: Constant(0.7853981633974483),
        omega_bar: Constant(4.71238898038469),
        omega_object: Constant(-0.4),
    ),
    sensing: (duration: 3.0, interval: 0.16666666666666666, noise: (u: 0.0, theta: 0.0), seed: 1),
)
"#;

/// The (line, column) of a parse error, checking that the message names the file and starts
/// with `file:line:column:`.
fn parse_error(text: &str) -> (usize, usize, String) {
    match Scene::parse(text, "scenes/s.ron") {
        Err(e @ SimError::Parse { line, column, .. }) => {
            let msg = e.to_string();
            assert!(
                msg.starts_with(&format!("scenes/s.ron:{line}:{column}: ")),
                "{msg}"
            );
            (line, column, msg)
        }
        other => panic!("expected a parse error, got {other:?}"),
    }
}

/// The one-based (line, column) of the first occurrence of `needle` in `text`.
fn position_of(text: &str, needle: &str) -> (usize, usize) {
    let at = text.find(needle).expect("needle present");
    let before = &text[..at];
    let line = before.matches('\n').count() + 1;
    let column = at - before.rfind('\n').map_or(0, |i| i + 1) + 1;
    (line, column)
}

#[test]
fn the_documented_example_parses_with_its_values() {
    let scene = build(DOCUMENTED_EXAMPLE, "example")
        .expect("valid")
        .scene()
        .clone();
    assert_eq!(scene.name, "figure6");
    assert_eq!(scene.initial.s_bar, 6.41);
    assert_eq!(scene.sensing.interval, 1.0 / 6.0);
    assert_eq!(scene.sensing.seed, 1);
    assert_eq!(scene.sensing.sample_times().len(), 19);
    // The outer name is optional when reading.
    let bare = DOCUMENTED_EXAMPLE.trim_start_matches("Scene");
    assert_eq!(Scene::parse(bare, "bare").expect("bare"), scene);
}

#[test]
fn theta_object_defaults_to_zero() {
    let scene = build(GOOD, "good").expect("valid").scene().clone();
    assert_eq!(scene.initial.theta_object, 0.0);
    assert_eq!(scene.initial.u_bar, 0.2);
}

#[test]
fn writing_and_reading_back_gives_the_same_scene() {
    for text in [DOCUMENTED_EXAMPLE, GOOD] {
        let scene = build(text, "s").expect("valid").scene().clone();
        let written = scene.to_ron_string().expect("formats");
        assert!(written.starts_with("Scene(\n    name: "), "{written}");
        assert_eq!(build(&written, "again").expect("reads").scene(), &scene);
    }
    // The documented layout is what we write, line for line.
    let scene = Scene::parse(DOCUMENTED_EXAMPLE, "s").expect("valid");
    let written = scene.to_ron_string().expect("formats");
    for line in [
        "    initial: (s: 2.44, s_bar: 6.41, u: 0.0, u_bar: 0.0, theta_object: 0.0),",
        "    fingers: (Disk(radius: 0.4), Disk(radius: 0.4)),",
    ] {
        assert!(
            written.lines().any(|l| l == line),
            "{line} not in\n{written}"
        );
    }
}

#[test]
fn an_unknown_field_is_an_error_at_its_position() {
    let text = replace(GOOD, "seed: 7", "seed: 7, sed: 1");
    let (line, column, msg) = parse_error(&text);
    let (want_line, want_col) = position_of(&text, "sed: 1");
    assert_eq!(line, want_line, "{msg}");
    // ron points at or just after the field name.
    assert!((want_col..=want_col + 4).contains(&column), "{msg}");
    assert!(msg.contains("`sed`"), "{msg}");
}

#[test]
fn a_misspelt_top_level_field_is_an_error() {
    let text = replace(GOOD, "    sensing:", "    sensors:");
    let (line, _, msg) = parse_error(&text);
    assert_eq!(line, position_of(&text, "sensors").0, "{msg}");
    assert!(msg.contains("sensors"), "{msg}");
}

#[test]
fn a_missing_field_is_an_error_naming_it() {
    let text = replace(GOOD, "u: 0.1, ", "");
    let (line, _, msg) = parse_error(&text);
    assert_eq!(line, position_of(&text, "initial").0, "{msg}");
    assert!(msg.contains("`u`"), "{msg}");
    let text = replace(GOOD, ", seed: 7", "");
    let (_, _, msg) = parse_error(&text);
    assert!(msg.contains("`seed`"), "{msg}");
}

#[test]
fn a_wrong_type_is_an_error_at_its_position() {
    let text = replace(GOOD, "seed: 7", "seed: \"seven\"");
    let (line, column, msg) = parse_error(&text);
    let (want_line, want_col) = position_of(&text, "\"seven\"");
    assert_eq!(line, want_line, "{msg}");
    assert!(column >= want_col - 1 && column <= want_col + 8, "{msg}");
    let text = replace(GOOD, "radius: 0.4", "radius: (0.4)");
    let (line, _, msg) = parse_error(&text);
    assert_eq!(line, position_of(&text, "radius").0, "{msg}");
}

#[test]
fn malformed_and_truncated_text_are_errors_with_positions() {
    let text = replace(GOOD, "b: 1.2),", "b: 1.2)");
    let (line, _, msg) = parse_error(&text);
    assert_eq!(line, position_of(&text, "fingers").0, "{msg}");

    let cut = &GOOD[..GOOD.find("motion").expect("motion")];
    let (line, _, msg) = parse_error(cut);
    // At the end of the text, or at the last thing it read.
    let last_line = cut.trim_end().lines().count();
    assert!(line >= last_line, "{msg}");
    assert!(msg.contains("end"), "{msg}");

    let (_, _, msg) = parse_error("");
    assert!(!msg.is_empty());
    let (_, _, msg) = parse_error(&replace(GOOD, "Scene(", "Scena("));
    assert!(msg.contains("Scena"), "{msg}");
    let (_, _, msg) = parse_error(&replace(GOOD, "Gripper(", "Grip("));
    assert!(msg.contains("Grip"), "{msg}");
}

fn semantic_error(text: &str) -> String {
    Scene::parse(text, "scenes/s.ron").expect("parses");
    let e = build(text, "scenes/s.ron").expect_err("invalid");
    assert!(
        !matches!(e, SimError::Parse { .. }),
        "a semantic error, not a parse error: {e}"
    );
    let msg = e.to_string();
    assert!(msg.starts_with("scenes/s.ron: "), "{msg}");
    msg
}

#[test]
fn semantic_errors_name_the_field() {
    let cases = [
        (
            "Ellipse(a: 2.0, b: 1.2)",
            "Ellipse(a: 2.0, b: -1.2)",
            "object",
        ),
        ("Disk(radius: 0.4)", "Disk(radius: 0.0)", "fingers.0"),
        (
            "Ellipse(a: 0.5, b: 0.3)",
            "ClosedSpline(points: [(0.0, 0.0), (1.0, 0.0)])",
            "fingers.1",
        ),
        ("duration: 2.0", "duration: 0.0", "sensing.duration"),
        ("duration: 2.0", "duration: inf", "sensing.duration"),
        ("interval: 0.25", "interval: -0.25", "sensing.interval"),
        ("interval: 0.25", "interval: NaN", "sensing.interval"),
        ("interval: 0.25", "interval: 1.5", "sensing"),
        ("u: 0.001", "u: -0.001", "sensing.noise.u"),
        ("theta: 0.002", "theta: inf", "sensing.noise.theta"),
        ("s: 1.0", "s: NaN", "initial.s"),
        (
            "u_bar: 0.2",
            "u_bar: 0.2, theta_object: -inf",
            "initial.theta_object",
        ),
        (
            "Steps([(1.0, 0.5), (2.0, -0.3)])",
            "Steps([(1.0, 0.5), (0.0, -0.3)])",
            "motion.omega_bar.Steps[1].duration",
        ),
        (
            "Steps([(1.0, 0.5), (2.0, -0.3)])",
            "Steps([])",
            "motion.omega_bar",
        ),
        ("mean: 0.5", "mean: NaN", "motion.omega.mean"),
    ];
    for (from, to, field) in cases {
        let msg = semantic_error(&replace(GOOD, from, to));
        assert!(msg.contains(field), "{to}: {msg}");
    }
}

#[test]
fn the_number_of_intervals_rounds_half_away_from_zero() {
    // 1.25 / 0.5 = 2.5 rounds to 3 intervals (4 samples); 0.75 / 0.5 = 1.5 rounds to 2.
    let scene = |duration: &str| {
        let text = replace(GOOD, "duration: 2.0", &format!("duration: {duration}"));
        let text = replace(&text, "interval: 0.25", "interval: 0.5");
        build(&text, "s")
    };
    let built = scene("1.25").expect("valid");
    assert_eq!(built.sample_times(), [0.0, 0.5, 1.0, 1.5]);
    assert_eq!(built.scene().sensing.sample_times(), built.sample_times());
    assert_eq!(scene("0.75").expect("valid").sample_times().len(), 3);
    let msg = scene("0.7").expect_err("one interval").to_string();
    assert!(
        msg.contains("sensing") && msg.contains("at least 2"),
        "{msg}"
    );
}

#[test]
fn load_names_a_missing_file() {
    let e = Scene::load("no/such/scene.ron").expect_err("missing");
    assert!(matches!(e, SimError::Read { .. }));
    assert!(e.to_string().contains("no/such/scene.ron"), "{e}");
}

/// `build_with_shapes` takes a shape built from the scene's own description and builds any
/// other: a shape of another description never replaces the scene's.
#[test]
fn build_with_shapes_uses_only_the_scenes_own_shapes() {
    use rollgrasp_geometry::{Curve, ShapeSpec};
    let scene = Scene::figure6();
    let plain = scene.clone().build("figure6").expect("figure 6 builds");
    let object = scene.object.build().expect("its object builds");
    let wrong_finger = ShapeSpec::Disk { radius: 0.9 }.build().expect("a disk");
    let reused = scene
        .clone()
        .build_with_shapes("figure6", [Some(object), Some(wrong_finger), None])
        .expect("figure 6 builds");
    assert_eq!(reused.hand().object, plain.hand().object);
    assert_eq!(reused.hand().finger, plain.hand().finger);
    assert_eq!(reused.hand().finger_bar, plain.hand().finger_bar);
    assert!((reused.hand().finger.perimeter() - plain.hand().finger.perimeter()).abs() < 1e-15);
    assert_eq!(reused.perimeter(), plain.perimeter());
    // The checks still run: a scene refused by `build` is refused with shapes given.
    let mut bad = scene.clone();
    bad.sensing.interval = -1.0;
    let shapes = [scene.object.build().ok(), None, None];
    let err = bad
        .build_with_shapes("bad", shapes)
        .expect_err("a negative interval is refused");
    assert!(err.to_string().contains("sensing.interval"), "{err}");
}
