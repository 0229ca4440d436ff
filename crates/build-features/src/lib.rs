//! Build plumbing, no code: this crate depends on the workspace's shared dependencies with
//! every feature that `cargo test --workspace` turns on in them.
//!
//! Cargo resolves features for the packages a command builds. `cargo test --workspace` builds
//! every crate with its dev-dependencies, which turn on a few more features of low-level crates
//! (`serde_core`, `bytemuck`, `num-complex`, ...) than a build of the Python module (maturin) or
//! of `xtask` alone would; each such difference makes cargo compile the whole tree above that
//! crate again. `rollgrasp-python` and `xtask` depend on this crate, so all three builds ask for
//! the same features and share one compiled tree.
//!
//! ```
//! // Nothing to call: the crate exists for its dependency list.
//! ```
