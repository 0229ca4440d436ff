//! # xtask: project automation for rollgrasp
//!
//! Run through the cargo alias `cargo xtask <task>` (see `.cargo/config.toml`):
//!
//! * `cargo xtask fixtures` regenerates `fixtures/`: the scene files defined in
//!   [`fixtures::definitions`], and beside each `<name>.ron` its simulated
//!   `<name>.measurements.ron` and `<name>.truth.ron`. `cargo xtask fixtures --check`
//!   regenerates in memory and fails, naming the first stale, missing or unexpected file.
//! * `cargo xtask layers` checks that the crates depend on each other as the layer diagram of
//!   `docs/architecture.md` says, and that no library crate pulls in the command line's
//!   dependencies ([`layers`]); it prints how many crates each workspace crate pulls in.
//! * `cargo xtask proptest [--cases N]` runs the property suite of equation (10), the `eq10`
//!   module of the kinematics crate's integration tests
//!   (`cargo test --workspace --test it -- eq10::`, on the optimized dev profile and the
//!   workspace's features, so it reuses the test build),
//!   with `PROPTEST_CASES=N`.
//!
//! Tests of this crate run the fixture and layer checks, so `cargo test --workspace` catches a
//! forgotten regeneration or a dependency that breaks the layers. The library part exists so
//! that those tests can call the checks directly.
//!
//! ```no_run
//! let root = xtask::workspace_root();
//! xtask::fixtures::check(&root)?;
//! xtask::layers::check(&root)?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![deny(missing_docs)]

pub mod build_features;
pub mod fixtures;
pub mod layers;

use std::path::PathBuf;

/// The workspace's root directory (the parent of `xtask/`).
pub fn workspace_root() -> PathBuf {
    let manifest = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    manifest.parent().map(PathBuf::from).unwrap_or(manifest)
}
