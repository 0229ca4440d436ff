//! The integration tests of rollgrasp-estimation, one binary: the solver on reference problems
//! and its behaviour beyond them, the localization on noise-free and noisy data, its inputs,
//! its search in narrow basins, the fused localization, and fuzzing of every entry point
//! (what needs the crate's internals, such as the search blind to an object's symmetry, is in
//! its unit tests). The shared set-up is in [`common`]; what every crate's tests share
//! (the paper's hands, seeded generators) comes from `rollgrasp-test-support`.

mod common;

mod fused;
mod fuzz_localize;
mod lm_behaviour;
mod lm_nist;
mod lm_reference;
mod localization_inputs;
mod localization_narrow_basins;
mod localization_noise;
mod localization_noise_free;
mod online_stream;
mod random_starts;
