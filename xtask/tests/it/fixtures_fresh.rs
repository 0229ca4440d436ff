//! The checked-in fixtures are what `cargo xtask fixtures` generates today.

#[test]
fn fixtures_are_up_to_date() {
    let root = xtask::workspace_root();
    match xtask::fixtures::check(&root) {
        Ok(n) => assert!(n >= 15, "only {n} fixture files"),
        Err(e) => panic!("{e}"),
    }
}
