//! The integration tests of rollgrasp-sim, one binary: scene files, the sensors' files and
//! their fuzzing, sensing until certain, the whole procedure and its stages, error codes, and
//! the order of the crate's modules.

mod bounds;
mod errors;
mod fuzz_parsers;
mod layers;
mod online_exact;
mod procedure;
mod scale;
mod scene;

use rollgrasp_sim::{Experiment, Scene, SimError};
use std::path::PathBuf;

/// A valid scene to break one value at a time (an ellipse, so every shape builds).
pub const GOOD: &str = r#"Scene(
    name: "ellipse",
    object: Ellipse(a: 2.0, b: 1.2),
    fingers: (Disk(radius: 0.4), Ellipse(a: 0.5, b: 0.3)),
    initial: (s: 1.0, s_bar: 5.5, u: 0.1, u_bar: 0.2),
    motion: Gripper(omega: Sine(mean: 0.5, amplitude: 0.2, frequency: 1.0, phase: 0.0), omega_bar: Steps([(1.0, 0.5), (2.0, -0.3)])),
    sensing: (duration: 2.0, interval: 0.25, noise: (u: 0.001, theta: 0.002), seed: 7),
)
"#;

/// `text` with the first `from` replaced by `to`; `from` must be there.
pub fn replace(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "test bug: {from:?} not in the scene");
    text.replacen(from, to, 1)
}

/// Parses and builds a scene text, both naming `origin`.
pub fn build(text: &str, origin: &str) -> Result<Experiment, SimError> {
    Scene::parse(text, origin)?.build(origin)
}

/// A checked-in fixture scene, built.
pub fn fixture(name: &str) -> Experiment {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures")
        .join(name);
    Experiment::load(&path).unwrap_or_else(|e| panic!("{e}"))
}
