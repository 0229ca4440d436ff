//! # rollgrasp-kinematics: two fingers rolling on a planar object
//!
//! (Work in progress: profiles and motion models are here; contact kinematics, exact
//! configurations and the ODE path follow.)

#![deny(missing_docs)]

mod error;
mod motion;
mod profile;

pub use error::{Finger, KinematicsError};
pub use motion::Motion;
pub use profile::Profile;
