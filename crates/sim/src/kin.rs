//! The kinematics types the simulation builds on, in one place.

pub use crate::pending::{Hand, Initial, Rolling, RollingOptions, State};
