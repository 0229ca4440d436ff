//! # xtask: project automation for rollgrasp
//!
//! Run through the cargo alias `cargo xtask <task>` (see `.cargo/config.toml`):
//!
//! * `cargo xtask fixtures` regenerates `fixtures/`: the scene files defined in
//!   [`fixtures::definitions`], and beside each `<name>.ron` its simulated
//!   `<name>.measurements.ron` and `<name>.truth.ron`. `cargo xtask fixtures --check`
//!   regenerates in memory and fails, naming the first stale, missing or unexpected file.
//!   A test of this crate runs the check, so `cargo test --workspace` catches a forgotten
//!   regeneration.
//! * `cargo xtask proptest [--cases N]` runs the property suite of equation (10), the `eq10`
//!   module of the kinematics crate's integration tests
//!   (`cargo test -p rollgrasp-kinematics --test it -- eq10::`, on the optimized dev profile),
//!   with `PROPTEST_CASES=N`.
//!
//! The library part exists so that tests can call the fixture check directly.
//!
//! ```no_run
//! let root = xtask::workspace_root();
//! xtask::fixtures::check(&root)?;
//! # Ok::<(), xtask::fixtures::FixtureError>(())
//! ```

#![deny(missing_docs)]

pub mod fixtures;

use std::path::PathBuf;

/// The workspace's root directory (the parent of `xtask/`).
pub fn workspace_root() -> PathBuf {
    let manifest = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    manifest.parent().map(PathBuf::from).unwrap_or(manifest)
}
