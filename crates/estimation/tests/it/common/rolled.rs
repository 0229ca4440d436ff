//! Exact data from the kinematics layer: a hand rolled under constant angular velocities,
//! sampled as a tactile sensor would (readings wrapped, rotations counted from the first
//! sample), with the finger offsets that the hand's joints would measure. The crate's unit
//! tests include this file too (with `#[path]`), so that both kinds of test run on one scene.
#![allow(dead_code)]

use rollgrasp_estimation::Sample;
use rollgrasp_geometry::{Curve, Hand, ShapeSpec, wrap};
use rollgrasp_kinematics::{Initial, Motion, Profile, Rolling, RollingOptions};
use rollgrasp_test_support::hands::{self, shape};

/// A rolled scene: the hand, its samples (without offsets), the offsets apart, and the true
/// contacts at the first sample.
pub struct Rolled {
    pub hand: Hand,
    /// The samples without their offsets.
    pub samples: Vec<Sample>,
    /// The measured offset of every sample.
    pub offsets: Vec<(f64, f64)>,
    pub truth: (f64, f64),
}

impl Rolled {
    /// The samples with their offsets, as a measurements file with offsets gives them.
    pub fn with_offsets(&self) -> Vec<Sample> {
        self.samples
            .iter()
            .zip(&self.offsets)
            .map(|(s, &o)| Sample {
                offset: Some(o),
                ..*s
            })
            .collect()
    }
}

/// The ellipse fixture's object (semi-axes 2 and 1.2) with a disk finger and an elliptic one:
/// exact samples every 1/8 s for 2 s (16 equations), with exact offsets. Equation (12) alone
/// has four equally good answers.
pub fn ellipse() -> Rolled {
    let hand = Hand {
        finger_bar: shape(ShapeSpec::Ellipse { a: 0.5, b: 0.35 }),
        ..hands::ellipse()
    };
    let initial = Initial {
        s: 1.0,
        s_bar: 6.0,
        u: 0.0,
        u_bar: 0.3,
        theta_object: 0.3,
    };
    let motion = Motion::Prescribed {
        omega: Profile::Constant(0.6),
        omega_bar: Profile::Constant(1.1),
        omega_object: Profile::Constant(-0.3),
    };
    let rolling = Rolling::new(hand.clone(), initial, motion, RollingOptions::default())
        .expect("valid scene");
    let times: Vec<f64> = (0..=16).map(|k| k as f64 * 0.125).collect();
    let states = rolling.exact(&times).expect("rolls");
    let (l1, l2) = (hand.finger.perimeter(), hand.finger_bar.perimeter());
    let samples = states
        .iter()
        .map(|s| Sample {
            t: s.t,
            u: wrap(s.u, l1),
            u_bar: wrap(s.u_bar, l2),
            theta: s.theta - states[0].theta,
            theta_bar: s.theta_bar - states[0].theta_bar,
            offset: None,
        })
        .collect();
    let offsets = states
        .iter()
        .map(|s| {
            let o = rolling.offset(s);
            (o.x, o.y)
        })
        .collect();
    Rolled {
        hand,
        samples,
        offsets,
        truth: (initial.s, initial.s_bar),
    }
}
