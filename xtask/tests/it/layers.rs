//! The workspace's dependencies match the layer diagram of `docs/architecture.md`
//! (`cargo xtask layers`).

#[test]
fn the_dependencies_match_the_documented_layers() {
    let root = xtask::workspace_root();
    let summary = xtask::layers::check(&root).unwrap_or_else(|e| panic!("{e}"));
    let count = |name: &str| {
        summary
            .crates
            .iter()
            .find(|(_, c, _)| c == name)
            .map(|(_, _, n)| *n)
            .unwrap_or_else(|| panic!("{name} is not in the summary"))
    };
    // The downstream example pulls in its two layers and what they pull in, no more.
    let example = count(xtask::layers::DOWNSTREAM_EXAMPLE);
    let geometry = count("rollgrasp-geometry");
    let estimation = count("rollgrasp-estimation");
    assert!(
        estimation > geometry && example == estimation + 1,
        "{summary}"
    );
}
