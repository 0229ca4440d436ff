//! The feature sets that make one crate's build reuse the workspace's compiled dependencies.
//!
//! Cargo compiles a dependency once per feature set. `cargo test --workspace` turns on more
//! features of low-level crates than a build of `rollgrasp-python` (maturin) or `xtask` alone,
//! because dev-dependencies take part; without `rollgrasp-build-features`, which asks for those
//! features, CI would compile the tree above each such crate two or three times.
//! [`missing_features`] says which features a single-crate build lacks, so that a new
//! dependency cannot silently bring the extra builds back.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// Package (`name vX.Y.Z`) to its enabled features, as `cargo tree` prints them.
pub type FeatureSets = BTreeMap<String, BTreeSet<String>>;

/// The features cargo enables in each package for `cargo tree <selection>`, host and target
/// packages together.
///
/// # Errors
/// When cargo cannot run or fails: its message.
pub fn feature_sets(root: &Path, selection: &[&str]) -> Result<FeatureSets, String> {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let output = std::process::Command::new(cargo)
        .current_dir(root)
        .arg("tree")
        .args(selection)
        .args(["--prefix", "none", "--format", "{p}|{f}"])
        .output()
        .map_err(|e| format!("cannot run cargo: {e}"))?;
    if !output.status.success() {
        return Err(String::from_utf8_lossy(&output.stderr).trim().to_string());
    }
    let mut sets = FeatureSets::new();
    for line in String::from_utf8_lossy(&output.stdout).lines() {
        let line = line.trim_end_matches(" (*)");
        let Some((package, features)) = line.split_once('|') else {
            continue;
        };
        // A workspace package prints its path after the version; the name and version are
        // what identify it.
        let package: String = package.split(' ').take(2).collect::<Vec<_>>().join(" ");
        let features = features
            .split(',')
            .filter(|f| !f.is_empty())
            .map(String::from);
        sets.entry(package).or_default().extend(features);
    }
    Ok(sets)
}

/// The packages that `crate_name` built alone would compile with other features than
/// `cargo test --workspace` does, each with the workspace's features that it lacks.
///
/// # Errors
/// As [`feature_sets`].
pub fn missing_features(root: &Path, crate_name: &str) -> Result<FeatureSets, String> {
    let workspace = feature_sets(root, &["--workspace", "--edges", "normal,build,dev"])?;
    let alone = feature_sets(root, &["--package", crate_name, "--edges", "normal,build"])?;
    let mut missing = FeatureSets::new();
    for (package, features) in &alone {
        let wanted = workspace.get(package).cloned().unwrap_or_default();
        let lacking: BTreeSet<String> = wanted.difference(features).cloned().collect();
        if !lacking.is_empty() {
            missing.insert(package.clone(), lacking);
        }
    }
    Ok(missing)
}
