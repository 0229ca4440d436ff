//! Angular-velocity profiles and their closed-form integrals.

use crate::error::KinematicsError;
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

/// An angular velocity over time, in rad/s, t in seconds (CONTRACT section 2).
///
/// RON: `Constant(0.5)`, `Sine(mean: 0.5, amplitude: 0.2, frequency: 1.0, phase: 0.0)`,
/// `Steps([(1.0, 0.5), (2.0, -0.3)])`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Profile {
    /// A constant rate.
    Constant(f64),
    /// `mean + amplitude * sin(2 pi frequency t + phase)`.
    Sine {
        /// The mean rate.
        mean: f64,
        /// The amplitude of the oscillation.
        amplitude: f64,
        /// The frequency in Hz.
        frequency: f64,
        /// The phase in radians.
        phase: f64,
    },
    /// Piecewise constant `(duration, rate)` steps; the last rate holds after the end, and at a
    /// breakpoint the new rate applies.
    Steps(Vec<(f64, f64)>),
}

impl Profile {
    /// Checks that every number is finite and every step duration positive; `what` names the
    /// profile in the message (e.g. "motion.omega").
    pub fn validate(&self, what: &str) -> Result<(), KinematicsError> {
        let bad = |field: String, value: f64| KinematicsError::InvalidProfile {
            field,
            value,
            reason: "must be finite",
        };
        match self {
            Profile::Constant(w) => {
                if !w.is_finite() {
                    return Err(bad(what.to_string(), *w));
                }
            }
            Profile::Sine {
                mean,
                amplitude,
                frequency,
                phase,
            } => {
                for (name, v) in [
                    ("mean", mean),
                    ("amplitude", amplitude),
                    ("frequency", frequency),
                    ("phase", phase),
                ] {
                    if !v.is_finite() {
                        return Err(bad(format!("{what}.{name}"), *v));
                    }
                }
            }
            Profile::Steps(steps) => {
                if steps.is_empty() {
                    return Err(KinematicsError::InvalidProfile {
                        field: what.to_string(),
                        value: 0.0,
                        reason: "Steps needs at least one (duration, rate) pair",
                    });
                }
                for (i, (d, w)) in steps.iter().enumerate() {
                    if !(d.is_finite() && *d > 0.0) {
                        return Err(KinematicsError::InvalidProfile {
                            field: format!("{what}.Steps[{i}].duration"),
                            value: *d,
                            reason: "must be finite and positive",
                        });
                    }
                    if !w.is_finite() {
                        return Err(bad(format!("{what}.Steps[{i}].rate"), *w));
                    }
                }
            }
        }
        Ok(())
    }

    /// The rate at time `t`.
    pub fn rate(&self, t: f64) -> f64 {
        match self {
            Profile::Constant(w) => *w,
            Profile::Sine {
                mean,
                amplitude,
                frequency,
                phase,
            } => mean + amplitude * (TAU * frequency * t + phase).sin(),
            Profile::Steps(steps) => {
                let mut start = 0.0;
                for (d, w) in steps {
                    if t < start + d {
                        return *w;
                    }
                    start += d;
                }
                steps.last().map_or(0.0, |s| s.1)
            }
        }
    }

    /// The angle turned from time 0 to `t`, `integral of rate`, in closed form.
    pub fn angle(&self, t: f64) -> f64 {
        match self {
            Profile::Constant(w) => w * t,
            Profile::Sine {
                mean,
                amplitude,
                frequency,
                phase,
            } => {
                let k = TAU * frequency;
                if k == 0.0 {
                    (mean + amplitude * phase.sin()) * t
                } else {
                    mean * t + amplitude / k * (phase.cos() - (k * t + phase).cos())
                }
            }
            Profile::Steps(steps) => {
                let mut start = 0.0;
                let mut acc = 0.0;
                for (d, w) in steps {
                    if t < start + d {
                        return acc + w * (t - start);
                    }
                    acc += w * d;
                    start += d;
                }
                acc + steps.last().map_or(0.0, |s| s.1) * (t - start)
            }
        }
    }

    /// The times in `(0, t_end)` where the rate jumps (step breakpoints), in order.
    pub fn breakpoints(&self, t_end: f64) -> Vec<f64> {
        match self {
            Profile::Steps(steps) => {
                let mut out = Vec::new();
                let mut start = 0.0;
                for (d, _) in steps.iter().take(steps.len().saturating_sub(1)) {
                    start += d;
                    if start > 0.0 && start < t_end {
                        out.push(start);
                    }
                }
                out
            }
            _ => Vec::new(),
        }
    }

    /// The largest absolute rate over `[0, t_end]` (an upper bound for `Sine`).
    pub fn max_abs_rate(&self, t_end: f64) -> f64 {
        match self {
            Profile::Constant(w) => w.abs(),
            Profile::Sine {
                mean, amplitude, ..
            } => mean.abs() + amplitude.abs(),
            Profile::Steps(steps) => {
                let mut start = 0.0;
                let mut m: f64 = 0.0;
                for (d, w) in steps {
                    if start <= t_end {
                        m = m.max(w.abs());
                    }
                    start += d;
                }
                m
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check_integral(p: &Profile, t_end: f64) {
        // The closed form must match a fine midpoint quadrature of the rate.
        let n = 240_000; // aligns the grid with the step breakpoints below
        let h = t_end / n as f64;
        let q: f64 = (0..n).map(|i| p.rate((i as f64 + 0.5) * h) * h).sum();
        assert!(
            (q - p.angle(t_end)).abs() < 1e-8,
            "{p:?}: {q} vs {}",
            p.angle(t_end)
        );
    }

    #[test]
    fn angles_are_integrals_of_rates() {
        check_integral(&Profile::Constant(0.7), 3.0);
        check_integral(
            &Profile::Sine {
                mean: 0.3,
                amplitude: 0.5,
                frequency: 0.7,
                phase: 0.4,
            },
            3.0,
        );
        check_integral(
            &Profile::Steps(vec![(0.5, 1.0), (1.0, -2.0), (0.25, 0.5)]),
            3.0,
        );
    }

    #[test]
    fn steps_switch_at_breakpoints_and_hold_last() {
        let p = Profile::Steps(vec![(1.0, 2.0), (1.0, -1.0)]);
        assert_eq!(p.rate(0.999), 2.0);
        assert_eq!(p.rate(1.0), -1.0);
        assert_eq!(p.rate(10.0), -1.0);
        assert_eq!(p.breakpoints(5.0), vec![1.0]);
        assert!((p.angle(3.0) - (2.0 - 2.0)).abs() < 1e-15);
    }

    #[test]
    fn validation_names_the_field() {
        let e = Profile::Steps(vec![(1.0, 2.0), (0.0, 1.0)]).validate("motion.omega");
        let msg = e.expect_err("zero duration").to_string();
        assert!(msg.contains("motion.omega.Steps[1].duration"), "{msg}");
        assert!(Profile::Steps(vec![]).validate("x").is_err());
        assert!(Profile::Constant(f64::NAN).validate("x").is_err());
    }

    #[test]
    fn ron_syntax_of_the_contract() {
        let p: Profile =
            ron::from_str("Sine(mean: 0.5, amplitude: 0.2, frequency: 1.0, phase: 0.0)")
                .expect("parses");
        assert!(matches!(p, Profile::Sine { .. }));
        let p: Profile = ron::from_str("Steps([(1.0, 0.5), (2.0, -0.3)])").expect("parses");
        assert_eq!(p, Profile::Steps(vec![(1.0, 0.5), (2.0, -0.3)]));
        let p: Profile = ron::from_str("Constant(0.7853981633974483)").expect("parses");
        assert_eq!(p, Profile::Constant(std::f64::consts::FRAC_PI_4));
    }
}
