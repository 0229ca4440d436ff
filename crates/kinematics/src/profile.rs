//! Angular-velocity profiles and their closed-form integrals.
//!
//! A `Steps` profile keeps the running sums of its durations and of its rotations beside its
//! `(duration, rate)` pairs, so that the rate, the angle and the breakpoints at any time are a
//! binary search away: evaluation is logarithmic in the number of steps, and a march over a
//! profile of many steps stays linear in their number. The sums are accumulated in the order a
//! direct scan would add them, so every value is the direct scan's, bit for bit.

use crate::error::KinematicsError;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::f64::consts::TAU;
use std::ops::Deref;

/// An angular velocity over time, in rad/s, t in seconds.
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
    Steps(Steps),
}

/// The `(duration, rate)` pairs of a [`Profile::Steps`], with the running sums that make its
/// evaluation logarithmic in their number.
///
/// Reads as the slice of its pairs; serializes, deserializes and prints as that list.
///
/// ```
/// use rollgrasp_kinematics::{Profile, Steps};
///
/// let profile = Profile::Steps(Steps::new(vec![(1.0, 2.0), (0.5, -1.0)]));
/// assert_eq!(profile.rate(1.2), -1.0);
/// assert_eq!(profile.angle(1.5), 2.0 - 0.5);
/// # let Profile::Steps(steps) = &profile else { unreachable!() };
/// assert_eq!(steps.len(), 2);
/// ```
#[derive(Clone)]
pub struct Steps {
    pairs: Vec<(f64, f64)>,
    /// `ends[i]`: when step `i` ends, the running sum of the durations up to it.
    ends: Vec<f64>,
    /// `angles[i]`: the angle turned by the end of step `i`, the running sum of
    /// `rate * duration`.
    angles: Vec<f64>,
    /// `largest[i]`: the largest `|rate|` of steps `0..=i`.
    largest: Vec<f64>,
    /// Whether `ends` never decrease and hold no NaN, as for every valid profile. Only then is
    /// a binary search the direct scan's answer; other lists (refused by
    /// [`Profile::validate`], but still evaluable) are scanned.
    sorted: bool,
}

impl Steps {
    /// The steps of `pairs`, `(duration, rate)` in order.
    pub fn new(pairs: Vec<(f64, f64)>) -> Steps {
        let n = pairs.len();
        let mut ends = Vec::with_capacity(n);
        let mut angles = Vec::with_capacity(n);
        let mut largest = Vec::with_capacity(n);
        let (mut end, mut angle, mut max): (f64, f64, f64) = (0.0, 0.0, 0.0);
        for &(duration, rate) in &pairs {
            end += duration;
            angle += rate * duration;
            max = max.max(rate.abs());
            ends.push(end);
            angles.push(angle);
            largest.push(max);
        }
        let sorted = ends.iter().all(|e| !e.is_nan()) && ends.windows(2).all(|w| w[0] <= w[1]);
        Steps {
            pairs,
            ends,
            angles,
            largest,
            sorted,
        }
    }

    /// The `(duration, rate)` pairs.
    pub fn as_slice(&self) -> &[(f64, f64)] {
        &self.pairs
    }

    /// The rate the last step holds after the end (0 without steps).
    fn last_rate(&self) -> f64 {
        self.pairs.last().map_or(0.0, |s| s.1)
    }

    /// The step in force at `t`: the first whose end lies after `t` (`len()` past the end).
    fn step_at(&self, t: f64) -> usize {
        if self.sorted {
            self.ends.partition_point(|&end| !(t < end))
        } else {
            self.ends
                .iter()
                .position(|&end| t < end)
                .unwrap_or(self.ends.len())
        }
    }

    /// When step `i` starts, and the angle turned by then.
    fn start_of(&self, i: usize) -> (f64, f64) {
        match i.checked_sub(1) {
            Some(previous) => (self.ends[previous], self.angles[previous]),
            None => (0.0, 0.0),
        }
    }

    fn rate(&self, t: f64) -> f64 {
        match self.pairs.get(self.step_at(t)) {
            Some(&(_, rate)) => rate,
            None => self.last_rate(),
        }
    }

    fn angle(&self, t: f64) -> f64 {
        let i = self.step_at(t);
        let (start, turned) = self.start_of(i);
        let rate = match self.pairs.get(i) {
            Some(&(_, rate)) => rate,
            None => self.last_rate(),
        };
        turned + rate * (t - start)
    }

    /// The breakpoints (every step's end but the last's) after 0 and strictly between `lo` and
    /// `hi`, in order.
    fn breakpoints_between(&self, lo: f64, hi: f64) -> Vec<f64> {
        let inner = &self.ends[..self.ends.len().saturating_sub(1)];
        if self.sorted {
            let first = inner.partition_point(|&end| !(end > 0.0 && end > lo));
            let last = inner.partition_point(|&end| end < hi);
            inner[first..last.max(first)].to_vec()
        } else {
            inner
                .iter()
                .copied()
                .filter(|&end| end > 0.0 && end > lo && end < hi)
                .collect()
        }
    }

    fn max_abs_rate(&self, t_end: f64) -> f64 {
        // Step i starts at ends[i - 1] (step 0 at 0); the steps that start by t_end count.
        let count = if self.sorted {
            if 0.0 <= t_end {
                1 + self.ends[..self.ends.len().saturating_sub(1)]
                    .partition_point(|&end| end <= t_end)
            } else {
                0
            }
        } else {
            return (0..self.pairs.len())
                .filter(|&i| self.start_of(i).0 <= t_end)
                .map(|i| self.pairs[i].1.abs())
                .fold(0.0, f64::max);
        };
        match count.min(self.largest.len()).checked_sub(1) {
            Some(i) => self.largest[i],
            None => 0.0,
        }
    }
}

impl From<Vec<(f64, f64)>> for Steps {
    fn from(pairs: Vec<(f64, f64)>) -> Steps {
        Steps::new(pairs)
    }
}

impl Deref for Steps {
    type Target = [(f64, f64)];

    fn deref(&self) -> &[(f64, f64)] {
        &self.pairs
    }
}

impl<'a> IntoIterator for &'a Steps {
    type Item = &'a (f64, f64);
    type IntoIter = std::slice::Iter<'a, (f64, f64)>;

    fn into_iter(self) -> Self::IntoIter {
        self.pairs.iter()
    }
}

/// Equal when the pairs are (the sums follow from them).
impl PartialEq for Steps {
    fn eq(&self, other: &Steps) -> bool {
        self.pairs == other.pairs
    }
}

/// Prints as the list of pairs, as the RON form writes it.
impl std::fmt::Debug for Steps {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        std::fmt::Debug::fmt(&self.pairs, f)
    }
}

impl Serialize for Steps {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        self.pairs.serialize(serializer)
    }
}

impl<'de> Deserialize<'de> for Steps {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Steps, D::Error> {
        Vec::<(f64, f64)>::deserialize(deserializer).map(Steps::new)
    }
}

/// The largest angular velocity (rad/s) and sine frequency (Hz) a profile may give: far
/// beyond any hand, and small enough that the motion can be followed step by step.
pub const MAX_RATE: f64 = 1e4;

/// An angular velocity within [`MAX_RATE`].
fn check_rate(field: String, w: f64) -> Result<(), KinematicsError> {
    if w.abs() > MAX_RATE {
        return Err(KinematicsError::InvalidProfile {
            field,
            value: w,
            reason: "at most 1e4 rad/s is supported",
        });
    }
    Ok(())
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
                check_rate(what.to_string(), *w)?;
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
                check_rate(format!("{what}.mean"), *mean)?;
                check_rate(format!("{what}.amplitude"), *amplitude)?;
                if frequency.abs() > MAX_RATE {
                    return Err(KinematicsError::InvalidProfile {
                        field: format!("{what}.frequency"),
                        value: *frequency,
                        reason: "at most 1e4 Hz is supported",
                    });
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
                    check_rate(format!("{what}.Steps[{i}].rate"), *w)?;
                }
            }
        }
        Ok(())
    }

    /// The rate at time `t` (for `Steps`, a binary search over the step ends).
    pub fn rate(&self, t: f64) -> f64 {
        match self {
            Profile::Constant(w) => *w,
            Profile::Sine {
                mean,
                amplitude,
                frequency,
                phase,
            } => mean + amplitude * (TAU * frequency * t + phase).sin(),
            Profile::Steps(steps) => steps.rate(t),
        }
    }

    /// The angle turned from time 0 to `t`, `integral of rate`, in closed form (for `Steps`,
    /// the running sum up to the step in force plus that step's part).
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
            Profile::Steps(steps) => steps.angle(t),
        }
    }

    /// The times in `(0, t_end)` where the rate jumps (step breakpoints), in order.
    pub fn breakpoints(&self, t_end: f64) -> Vec<f64> {
        self.breakpoints_between(f64::NEG_INFINITY, t_end)
    }

    /// The times after 0 and strictly between `lo` and `hi` where the rate jumps, in order:
    /// logarithmic in the number of steps plus the number returned.
    pub fn breakpoints_between(&self, lo: f64, hi: f64) -> Vec<f64> {
        match self {
            Profile::Steps(steps) => steps.breakpoints_between(lo, hi),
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
            Profile::Steps(steps) => steps.max_abs_rate(t_end),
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
            &Profile::Steps(Steps::new(vec![(0.5, 1.0), (1.0, -2.0), (0.25, 0.5)])),
            3.0,
        );
    }

    #[test]
    fn steps_switch_at_breakpoints_and_hold_last() {
        let p = Profile::Steps(Steps::new(vec![(1.0, 2.0), (1.0, -1.0)]));
        assert_eq!(p.rate(0.999), 2.0);
        assert_eq!(p.rate(1.0), -1.0);
        assert_eq!(p.rate(10.0), -1.0);
        assert_eq!(p.breakpoints(5.0), vec![1.0]);
        assert!((p.angle(3.0) - (2.0 - 2.0)).abs() < 1e-15);
    }

    #[test]
    fn validation_names_the_field() {
        let e = Profile::Steps(Steps::new(vec![(1.0, 2.0), (0.0, 1.0)])).validate("motion.omega");
        let msg = e.expect_err("zero duration").to_string();
        assert!(msg.contains("motion.omega.Steps[1].duration"), "{msg}");
        assert!(Profile::Steps(Steps::new(vec![])).validate("x").is_err());
        assert!(Profile::Constant(f64::NAN).validate("x").is_err());
    }

    #[test]
    fn ron_syntax_of_the_contract() {
        let p: Profile =
            ron::from_str("Sine(mean: 0.5, amplitude: 0.2, frequency: 1.0, phase: 0.0)")
                .expect("parses");
        assert!(matches!(p, Profile::Sine { .. }));
        let p: Profile = ron::from_str("Steps([(1.0, 0.5), (2.0, -0.3)])").expect("parses");
        assert_eq!(p, Profile::Steps(Steps::new(vec![(1.0, 0.5), (2.0, -0.3)])));
        // The list prints and serializes as written.
        assert_eq!(format!("{p:?}"), "Steps([(1.0, 0.5), (2.0, -0.3)])");
        assert_eq!(
            ron::to_string(&p).expect("serializes"),
            "Steps([(1.0,0.5),(2.0,-0.3)])"
        );
        let p: Profile = ron::from_str("Constant(0.7853981633974483)").expect("parses");
        assert_eq!(p, Profile::Constant(std::f64::consts::FRAC_PI_4));
    }

    /// The direct scans the running sums replace: the step list walked from its start.
    mod direct {
        pub fn rate(steps: &[(f64, f64)], t: f64) -> f64 {
            let mut start = 0.0;
            for (d, w) in steps {
                if t < start + d {
                    return *w;
                }
                start += d;
            }
            steps.last().map_or(0.0, |s| s.1)
        }

        pub fn angle(steps: &[(f64, f64)], t: f64) -> f64 {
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

        pub fn breakpoints(steps: &[(f64, f64)], t_end: f64) -> Vec<f64> {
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

        pub fn max_abs_rate(steps: &[(f64, f64)], t_end: f64) -> f64 {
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

    /// Same bits, or both NaN.
    fn same(a: f64, b: f64) -> bool {
        a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
    }

    #[test]
    fn running_sums_give_the_direct_scans_values_bit_for_bit() {
        use rollgrasp_test_support::random::{normal, rng};
        let mut draws = rng(11);
        for case in 0..400 {
            let n = 1 + (normal(&mut draws).abs() * 40.0) as usize;
            let mut pairs: Vec<(f64, f64)> = (0..n)
                .map(|_| {
                    let d = 1e-3 + 0.3 * normal(&mut draws).abs();
                    (d, normal(&mut draws))
                })
                .collect();
            // Lists validation refuses still evaluate as scanned: a negative or NaN duration
            // (ends that go back), an empty list.
            match case % 10 {
                7 => pairs[n / 2].0 = -0.7,
                8 => pairs[n - 1].0 = f64::NAN,
                9 if case % 20 == 9 => pairs.clear(),
                _ => {}
            }
            let steps = Steps::new(pairs.clone());
            let profile = Profile::Steps(steps.clone());
            let total: f64 = pairs.iter().map(|p| p.0.abs()).sum::<f64>().max(1.0);
            // Times at random, at the step ends themselves (where the next rate applies),
            // before 0, past the end, and not a number.
            let mut times: Vec<f64> = (0..60)
                .map(|_| total * (normal(&mut draws) * 0.6).abs() - 0.1)
                .collect();
            times.extend(steps.ends.iter().copied());
            times.extend([
                f64::NAN,
                f64::INFINITY,
                f64::NEG_INFINITY,
                0.0,
                -0.0,
                2.0 * total,
            ]);
            for &t in &times {
                assert!(
                    same(profile.rate(t), direct::rate(&pairs, t)),
                    "rate at {t}"
                );
                assert!(
                    same(profile.angle(t), direct::angle(&pairs, t)),
                    "angle at {t}"
                );
                assert!(
                    same(profile.max_abs_rate(t), direct::max_abs_rate(&pairs, t)),
                    "max_abs_rate at {t}"
                );
                assert_eq!(
                    profile.breakpoints(t),
                    direct::breakpoints(&pairs, t),
                    "to {t}"
                );
                for &lo in times.iter().step_by(7) {
                    let want: Vec<f64> = direct::breakpoints(&pairs, t)
                        .into_iter()
                        .filter(|&x| x > lo)
                        .collect();
                    assert_eq!(profile.breakpoints_between(lo, t), want, "({lo}, {t})");
                }
            }
        }
    }
}
