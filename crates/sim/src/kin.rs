//! The kinematics types the simulation builds on, in one place.

pub use rollgrasp_kinematics::{Hand, Initial, Rolling, RollingOptions, State};
