//! The checks xtask runs, as tests, so that `cargo test --workspace` runs them too: the
//! fixtures are fresh and obey the paper's equations, and the crates keep their layers.

mod build_features;
mod fixtures_fresh;
mod fixtures_physics;
mod layers;
