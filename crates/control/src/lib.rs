//! # rollgrasp-control: from a localized hand to an antipodal grasp
//!
//! placeholder doc
#![deny(missing_docs)]

mod check;
mod contact;
mod error;
mod fallback;
mod law;
mod plan;
mod rate;

pub use check::{GraspCheck, GraspCheckOptions, check_grasp};
pub use contact::{ContactEstimate, ContactTracker, HandGeometry};
pub use error::ControlError;
pub use law::{
    Command, ControlKind, ControlLaw, ControlOptions, ControlStart, Feedback, Observation,
    OpenLoop, control_law,
};
pub use plan::{Candidate, GraspPlan, GraspPlanner, PairTarget, PlanOptions, plan_grasp};
pub use rate::{ObjectMotion, ObjectRateEstimator, gripper_coefficients, object_orientation};
