//! The single-crate builds of CI (maturin's build of the Python module, `cargo xtask`) ask for
//! the features `cargo test --workspace` enables, so they reuse its compiled dependencies.

use xtask::build_features::{feature_sets, missing_features};

#[test]
fn python_and_xtask_builds_ask_for_the_workspace_features() {
    let root = xtask::workspace_root();
    for crate_name in ["rollgrasp-python", "xtask"] {
        let missing = missing_features(&root, crate_name).expect("cargo tree runs");
        assert!(
            missing.is_empty(),
            "a build of {crate_name} alone lacks these features of `cargo test --workspace` \
             (add them to crates/build-features/Cargo.toml): {missing:?}"
        );
    }
}

#[test]
fn a_single_crate_without_the_feature_list_does_lack_features() {
    // The comparison can fail: the kinematics crate alone does not depend on the feature list,
    // and its build enables fewer features of serde_core (no `alloc`) than the workspace's.
    let root = xtask::workspace_root();
    let missing = missing_features(&root, "rollgrasp-kinematics").expect("cargo tree runs");
    let serde_core = missing
        .iter()
        .find(|(package, _)| package.starts_with("serde_core "))
        .map(|(_, lacking)| lacking.clone())
        .unwrap_or_default();
    assert!(serde_core.contains("alloc"), "{missing:?}");
    let workspace = feature_sets(&root, &["--workspace"]).expect("cargo tree runs");
    assert!(
        workspace
            .keys()
            .any(|p| p.starts_with("rollgrasp-kinematics "))
    );
}
