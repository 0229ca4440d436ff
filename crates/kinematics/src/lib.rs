//! # rollgrasp-kinematics: two fingers rolling on a planar object
//!
//! (docs follow)

#![deny(missing_docs)]

mod collide;
mod contact;
mod error;
mod motion;
mod profile;
mod rolling;

pub use contact::{
    GripperTerms, SINGULAR_TOLERANCE, contact_rates, finger_pose_in_object, gripper_omega_object,
    gripper_terms, relative_curvature,
};
pub use error::{Finger, KinematicsError};
pub use motion::Motion;
pub use profile::Profile;
pub use rolling::{Hand, Initial, Poses, Rolling, RollingOptions, State};
