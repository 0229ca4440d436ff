//! Every figure drawn from synthetic data: both files appear, are well formed, and nothing
//! temporary is left behind; bad data is refused before anything is written.

use super::*;
use std::f64::consts::{PI, TAU};
use std::path::Path;

fn circle(c: P2, r: f64, n: usize) -> Vec<P2> {
    (0..n)
        .map(|k| {
            let a = TAU * k as f64 / n as f64;
            [c[0] + r * a.cos(), c[1] + r * a.sin()]
        })
        .collect()
}

fn ellipse(a: f64, b: f64, rot: f64, n: usize) -> Vec<P2> {
    (0..n)
        .map(|k| {
            let t = TAU * k as f64 / n as f64;
            let (x, y) = (a * t.cos(), b * t.sin());
            [x * rot.cos() - y * rot.sin(), x * rot.sin() + y * rot.cos()]
        })
        .collect()
}

/// An ellipse (semi-axes 2 and 1, turned by `rot`) held by two unit disks at the ends of its
/// minor axis.
fn config(rot: f64, finger_turn: [f64; 2]) -> Configuration {
    let object = ellipse(2.0, 1.0, rot, 200);
    let n = [-rot.sin(), rot.cos()];
    let contacts = [[n[0], n[1]], [-n[0], -n[1]]];
    let centres = [[2.0 * n[0], 2.0 * n[1]], [-2.0 * n[0], -2.0 * n[1]]];
    let fingers = [circle(centres[0], 1.0, 100), circle(centres[1], 1.0, 100)];
    let mark = |i: usize| {
        let c: P2 = centres[i];
        Some([
            c,
            [c[0] + finger_turn[i].cos(), c[1] + finger_turn[i].sin()],
        ])
    };
    Configuration {
        object,
        object_mark: Some([[0.0, 0.0], [2.0 * rot.cos(), 2.0 * rot.sin()]]),
        fingers,
        finger_marks: [mark(0), mark(1)],
        contacts,
    }
}

fn panel(title: &str, rot: f64) -> ScenePanel {
    ScenePanel {
        title: title.to_string(),
        subtitle: format!("object turned {rot:.2} rad"),
        config: config(rot, [rot, 2.0 * rot]),
        reference: None,
        reference_label: String::new(),
        traces: [ellipse(2.0, 1.0, rot, 9), vec![]],
        cones: None,
        ticks: vec![],
    }
}

fn assert_written(w: &Written, dir: &Path) {
    let svg = std::fs::read_to_string(&w.svg).expect("svg readable");
    assert!(svg.trim_start().starts_with("<svg") || svg.trim_start().starts_with("<?xml"));
    assert!(svg.trim_end().ends_with("</svg>"), "svg is not closed");
    let png = std::fs::read(&w.png).expect("png readable");
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    assert_eq!(&png[12..16], b"IHDR");
    let leftovers: Vec<_> = std::fs::read_dir(dir)
        .expect("dir")
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
}

/// Where the figures go: `ROLLGRASP_FIGURE_DIR` (to look at them) or a temporary directory.
fn out_dir() -> (Option<tempfile::TempDir>, std::path::PathBuf) {
    match std::env::var_os("ROLLGRASP_FIGURE_DIR") {
        Some(d) => {
            let p = std::path::PathBuf::from(d);
            std::fs::create_dir_all(&p).expect("create figure dir");
            (None, p)
        }
        None => {
            let t = tempfile::tempdir().expect("tempdir");
            let p = t.path().to_path_buf();
            (Some(t), p)
        }
    }
}

#[test]
fn scene_figures_are_written() {
    let (_keep, dir) = out_dir();
    let mut d = panel("(d) the estimate over the truth (dashed)", 0.5);
    d.reference = Some(config(0.45, [0.4, 0.9]));
    let fig = Figure6 {
        title: "Localization, after the paper's Figure 6".to_string(),
        panels: [
            panel("(a) initial configuration", 0.0),
            panel("(b) after sensing", 0.5),
            panel("(c) one random initial guess", 1.2),
            d,
        ],
        caption: vec![
            "F1 turns at pi/4 rad/s, F2 at 3pi/2 rad/s, the object at -0.4 rad/s.".to_string(),
        ],
    };
    let w = fig.write(&dir, "figure6").expect("figure 6");
    assert_written(&w, &dir);

    let mut g = panel("at the grasp", PI / 3.0);
    g.traces = [vec![], vec![]];
    let [a, b] = g.config.contacts;
    let axis = [b[0] - a[0], b[1] - a[1]];
    let len = (axis[0] * axis[0] + axis[1] * axis[1]).sqrt();
    let n = [axis[0] / len, axis[1] / len];
    g.cones = Some([
        Cone {
            apex: a,
            axis: n,
            half_angle: 0.5f64.atan(),
            contains_chord: true,
        },
        Cone {
            apex: b,
            axis: [-n[0], -n[1]],
            half_angle: 0.5f64.atan(),
            contains_chord: false,
        },
    ]);
    g.reference = Some(config(PI / 3.0 + 0.05, [0.0, 0.0]));
    let grasp = GraspPicture {
        title: "The grasp".to_string(),
        panel: g,
        caption: vec![
            "normals opposite within 0.01 rad; chord inside both cones (mu = 0.5)".to_string(),
        ],
    };
    assert_written(&grasp.write(&dir, "grasp").expect("grasp"), &dir);
}

#[test]
fn plots_are_written() {
    let (_keep, dir) = out_dir();
    let l = 9.6884;
    let sense: Vec<P2> = (0..=30)
        .map(|k| k as f64 * 0.1)
        .map(|t| [t, 2.44 - 1.3 * t])
        .collect();
    let control: Vec<P2> = (0..=40)
        .map(|k| 3.0 + k as f64 * 0.05)
        .map(|t| [t, -1.46 + 0.9 * (t - 3.0)])
        .collect();
    let est: Vec<P2> = control.iter().map(|p| [p[0], p[1] + 0.02]).collect();
    let finger = |name: &str, target: f64| FingerHistory {
        title: format!("finger {name}"),
        y_label: "arc length along the object (unwrapped)".to_string(),
        series: vec![
            Series {
                label: "true contact".to_string(),
                points: sense.iter().chain(&control).copied().collect(),
                dashed: false,
            },
            Series {
                label: "controller's estimate".to_string(),
                points: est.clone(),
                dashed: true,
            },
        ],
        target: Some((format!("target {target:.3}"), target)),
    };
    let hist = ContactHistory {
        title: "Contact positions over time".to_string(),
        perimeter: l,
        fingers: [finger("F1: s", 0.34), finger("F2: s_bar", 0.34)],
        phases: vec![
            Phase {
                name: "sensing".to_string(),
                start: 0.0,
                end: 3.0,
            },
            Phase {
                name: "controlled rolling".to_string(),
                start: 3.0,
                end: 5.0,
            },
        ],
        caption: vec!["the feedback law reaches both targets at t = 5 s".to_string()],
    };
    assert_written(&hist.write(&dir, "contacts").expect("history"), &dir);

    let n = 90;
    let cost: Vec<f64> = (0..n * n)
        .map(|k| {
            let (i, j) = ((k % n) as f64 + 0.5, (k / n) as f64 + 0.5);
            let (x, y) = (i * l / n as f64, j * l / n as f64);
            let d = (TAU * (x - 2.44) / l).sin().powi(2) + (TAU * (y - 6.41) / l).sin().powi(2);
            d * d
        })
        .collect();
    let map = CostMap {
        title: "Localization cost".to_string(),
        perimeter: l,
        n,
        cost,
        minima: vec![[2.44, 6.41], [2.44 + l / 2.0, 6.41 - l / 2.0]],
        truth: vec![[2.44, 6.41]],
        estimate: [2.44, 6.41],
        caption: vec!["4 minima".to_string()],
    };
    assert_written(&map.write(&dir, "cost").expect("cost"), &dir);

    let t: Vec<f64> = (1..=18).map(|k| k as f64 / 6.0).collect();
    let measured: Vec<f64> = t.iter().map(|t| (2.0 * t).sin()).collect();
    let residual: Vec<f64> = t.iter().map(|t| 1e-13 * (7.0 * t).cos()).collect();
    let predicted: Vec<f64> = measured.iter().zip(&residual).map(|(m, r)| m + r).collect();
    let sigma: Vec<f64> = t.iter().map(|t| 2e-13 * (1.0 + 0.1 * t)).collect();
    let res = ResidualPlot {
        title: "Residuals".to_string(),
        t,
        measured,
        predicted,
        residual,
        sigma,
        caption: vec![],
    };
    assert_written(&res.write(&dir, "residuals").expect("residuals"), &dir);
    let svg = std::fs::read_to_string(dir.join("residuals.svg")).expect("svg");
    assert!(
        svg.contains("1-sigma of each residual"),
        "the band has its legend"
    );
    let short = ResidualPlot {
        sigma: vec![1.0],
        ..res
    };
    assert!(
        short.write(&dir, "short").is_err(),
        "a band per sample or none"
    );
}

#[test]
fn bad_data_is_refused_before_writing() {
    let dir = tempfile::tempdir().expect("tempdir");
    let map = CostMap {
        perimeter: 1.0,
        n: 3,
        cost: vec![1.0; 8],
        ..Default::default()
    };
    let err = map.write(dir.path(), "cost").expect_err("wrong grid size");
    assert!(matches!(err, FigureError::Data { .. }), "{err}");
    assert!(err.to_string().contains("expected n^2 = 9"), "{err}");
    let mut p = panel("(a)", 0.0);
    p.config.contacts[1][0] = f64::NAN;
    let fig = GraspPicture {
        panel: p,
        ..Default::default()
    };
    let err = fig.write(dir.path(), "grasp").expect_err("NaN contact");
    assert!(err.to_string().contains("not finite"), "{err}");
    assert_eq!(
        std::fs::read_dir(dir.path()).expect("dir").count(),
        0,
        "nothing may be written"
    );
    // A directory that does not exist: an I/O error naming the file.
    let res = ResidualPlot {
        t: vec![0.0],
        residual: vec![0.0],
        ..Default::default()
    };
    let missing = dir.path().join("no/such/dir");
    let err = res
        .write(&missing, "residuals")
        .expect_err("missing directory");
    assert!(err.to_string().contains("residuals.svg"), "{err}");
}
