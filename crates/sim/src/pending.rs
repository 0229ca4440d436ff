//! Stand-in for the part of `rollgrasp-kinematics` that has not landed yet (same API).
//! Delete this module and import from `rollgrasp_kinematics` once it is there.
#![allow(missing_docs, dead_code)]

use rollgrasp_geometry::Shape;
use rollgrasp_kinematics::{KinematicsError, Motion};
use serde::{Deserialize, Serialize};

pub struct Hand {
    pub object: Shape,
    pub finger: Shape,
    pub finger_bar: Shape,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Initial {
    pub s: f64,
    pub s_bar: f64,
    pub u: f64,
    pub u_bar: f64,
    #[serde(default)]
    pub theta_object: f64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct State {
    pub t: f64,
    pub u: f64,
    pub u_bar: f64,
    pub s: f64,
    pub s_bar: f64,
    pub theta: f64,
    pub theta_bar: f64,
    pub theta_object: f64,
}

#[derive(Debug, Clone, Default)]
pub struct RollingOptions {}

pub struct Rolling {
    initial: Initial,
    motion: Motion,
}

impl Rolling {
    pub fn new(
        _hand: Hand,
        initial: Initial,
        motion: Motion,
        _options: RollingOptions,
    ) -> Result<Rolling, KinematicsError> {
        Ok(Rolling { initial, motion })
    }

    /// Placeholder physics: the contacts stand still.
    pub fn exact(&self, times: &[f64]) -> Result<Vec<State>, KinematicsError> {
        Ok(times
            .iter()
            .map(|&t| State {
                t,
                u: self.initial.u,
                u_bar: self.initial.u_bar,
                s: self.initial.s,
                s_bar: self.initial.s_bar,
                theta: self.motion.omega().angle(t),
                theta_bar: self.motion.omega_bar().angle(t),
                theta_object: self.initial.theta_object,
            })
            .collect())
    }
}
