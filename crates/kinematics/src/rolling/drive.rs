//! The drive of a march: the fingers' rotations and the object's orientation at any time, and
//! the angular velocities behind them, either from the motion's profiles (in closed form) or
//! held constant from one state (what a controller commands for one step).

use crate::motion::Motion;
use crate::per_finger::PerFinger;
use crate::profile::Profile;
use rollgrasp_geometry::Finger;
use std::f64::consts::TAU;

/// The fingers' rotations since `t = 0` and the prescribed object orientation at one time.
#[derive(Debug, Clone, Copy)]
pub(super) struct Angles {
    /// `theta`, `theta_bar`.
    pub finger: PerFinger<f64>,
    /// `theta_object` (NaN under `Gripper` from the profiles: the kinematics decide it).
    pub object: f64,
}

/// The angular velocities at one time.
#[derive(Debug, Clone, Copy)]
pub(super) struct Rates {
    /// `omega`, `omega_bar`.
    pub finger: PerFinger<f64>,
    /// `omega_object` (NaN under `Gripper` from the profiles, 0 when held: the kinematics
    /// decide it).
    pub object: f64,
}

/// The angular velocities driving a march.
#[derive(Debug, Clone, Copy)]
pub(super) enum Drive<'a> {
    /// The motion's profiles, with the object's orientation at `t = 0` for `Prescribed`.
    Profiles {
        motion: &'a Motion,
        initial_orientation: f64,
    },
    /// Rates held from time `from`, where the angles are `angles`.
    Held {
        from: f64,
        angles: Angles,
        rates: Rates,
    },
}

impl Drive<'_> {
    /// The fingers' rotations and the prescribed object orientation at `t`.
    pub fn angles(&self, t: f64) -> Angles {
        match self {
            Drive::Profiles {
                motion,
                initial_orientation,
            } => Angles {
                finger: PerFinger::from_fn(|f| motion.finger_profile(f).angle(t)),
                object: match motion.object_profile() {
                    Some(omega_object) => initial_orientation + omega_object.angle(t),
                    None => f64::NAN,
                },
            },
            Drive::Held {
                from,
                angles,
                rates,
            } => {
                let dt = t - from;
                Angles {
                    finger: PerFinger::from_fn(|f| angles.finger[f] + rates.finger[f] * dt),
                    object: angles.object + rates.object * dt,
                }
            }
        }
    }

    /// The rates at `t`, where `mid` is a time strictly inside the current segment between
    /// breakpoints: a step rate is taken there, so that an integrator stage at the segment's
    /// end does not see the next step's value.
    pub fn rates(&self, t: f64, mid: f64) -> Rates {
        let at = |p: &Profile| match p {
            Profile::Steps(_) => p.rate(mid),
            _ => p.rate(t),
        };
        match self {
            Drive::Profiles { motion, .. } => Rates {
                finger: PerFinger::from_fn(|f| at(motion.finger_profile(f))),
                object: motion.object_profile().map_or(f64::NAN, at),
            },
            Drive::Held { rates, .. } => *rates,
        }
    }

    /// Breakpoints strictly between `a` and `b`, ordered from `a` to `b`.
    pub fn breakpoints(&self, a: f64, b: f64) -> Vec<f64> {
        let Drive::Profiles { motion, .. } = self else {
            return Vec::new();
        };
        let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
        let mut between = motion.breakpoints_between(lo, hi);
        if a > b {
            between.reverse();
        }
        between
    }

    /// A bound on how fast the rates change (rad/s^2), from the sine profiles.
    pub fn rate_change_bound(&self) -> f64 {
        let Drive::Profiles { motion, .. } = self else {
            return 0.0;
        };
        let sine = |p: &Profile| match p {
            Profile::Sine {
                amplitude,
                frequency,
                ..
            } => amplitude.abs() * TAU * frequency.abs(),
            _ => 0.0,
        };
        let mut bound = sine(motion.finger_profile(Finger::First))
            + sine(motion.finger_profile(Finger::Second));
        if let Some(omega_object) = motion.object_profile() {
            bound += sine(omega_object);
        }
        bound
    }
}
