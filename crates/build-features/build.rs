//! Present so that the `[build-dependencies]` of this crate take part in the build.
fn main() {}
