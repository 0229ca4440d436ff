//! # rollgrasp-example-downstream: localization from two layers
//!
//! What a robotics project that has its own hand and its own simulator needs from rollgrasp:
//! the shapes ([`rollgrasp_geometry`]) and the localizer ([`rollgrasp_estimation`]), and no
//! kinematics, simulator, command line or plotting. `cargo xtask layers` keeps it that way: it
//! fails if this crate's normal dependencies grow beyond those two layers.
//!
//! The program makes the tactile samples of the paper's Figure 6 itself, then asks the
//! localizer where the fingers started:
//!
//! * two disk fingers of radius 0.4 on the Figure 6 spline
//!   ([`FIGURE6_POINTS`](rollgrasp_geometry::FIGURE6_POINTS)), the contacts at `t_0` at
//!   `s0 = 2.44`, `s0_bar = 6.41`, both readings `u0 = 0`;
//! * constant rates: the fingers turn at `pi/4` and `3 pi/2` rad/s, the object at `-0.4` rad/s;
//! * a sample every 1/6 s for 3 s.
//!
//! Rolling without slipping moves a contact as far along the object as along the finger
//! (`s = s0 - u`), so equation (10) of the paper leaves one unknown per finger and sample:
//! `h(u) = Phi_alpha(0, u) - Phi_beta(s0, s0 - u) = (omega_object - omega) t`, where `Phi` is the
//! total curvature ([`Curve::total_curvature`]). `h` increases with `u` (its slope is the sum
//! of the two curvatures at the contact), so [`reading_at`] brackets the root and polishes it
//! by Newton's method, bisecting whenever a step would leave the bracket. The sensor reports
//! the reading wrapped to the finger's perimeter and the finger's rotation since `t_0`, which
//! is all a [`Sample`] holds.
//!
//! ```text
//! cargo run -p rollgrasp-example-downstream
//! ```

use rollgrasp_estimation::{
    GridOptions, Localization, LocalizeOptions, Localizer, Sample, Strategy,
};
use rollgrasp_geometry::{Curve, FIGURE6_POINTS, Hand, Shape, ShapeSpec, periodic_distance, wrap};
use std::f64::consts::PI;
use std::process::ExitCode;

/// Finger 1's contact on the object at `t_0`.
const S0: f64 = 2.44;
/// Finger 2's contact on the object at `t_0`.
const S0_BAR: f64 = 6.41;
/// Finger 1's rate, rad/s.
const OMEGA: f64 = PI / 4.0;
/// Finger 2's rate, rad/s.
const OMEGA_BAR: f64 = 1.5 * PI;
/// The object's rate, rad/s.
const OMEGA_OBJECT: f64 = -0.4;
/// Time between samples, seconds.
const INTERVAL: f64 = 1.0 / 6.0;
/// Samples in 3 s, both ends included.
const SAMPLES: usize = 19;

fn figure6_hand() -> Result<Hand, rollgrasp_geometry::GeometryError> {
    let disk = ShapeSpec::Disk { radius: 0.4 }.build()?;
    Ok(Hand {
        object: ShapeSpec::ClosedSpline {
            points: FIGURE6_POINTS.to_vec(),
        }
        .build()?,
        finger: disk.clone(),
        finger_bar: disk,
    })
}

/// Why a reading could not be computed.
#[derive(Debug, PartialEq)]
enum RollError {
    /// `h` did not reach the target within the bracket search: the contact would have to
    /// roll further than any finger of this example can.
    NoBracket { target: f64 },
    /// `h` stopped increasing: the contact is lost (the curvatures sum to zero or less).
    NotMonotone { u: f64 },
}

impl std::fmt::Display for RollError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RollError::NoBracket { target } => {
                write!(
                    f,
                    "equation (10) has no root for h(u) = {target} within reach"
                )
            }
            RollError::NotMonotone { u } => {
                write!(f, "the contact is lost near u = {u} (h stops increasing)")
            }
        }
    }
}

/// The unwrapped reading `u` (with `u0 = 0`) of a finger whose contact on `object` started at
/// `s0`, when the object has turned `target` radians more than the finger: the root of
/// `h(u) = Phi_finger(0, u) - Phi_object(s0, s0 - u) = target`.
fn reading_at(object: &Shape, finger: &Shape, s0: f64, target: f64) -> Result<f64, RollError> {
    let h = |u: f64| finger.total_curvature(0.0, u) - object.total_curvature(s0, s0 - u) - target;
    let slope = |u: f64| finger.curvature(u) + object.curvature(s0 - u);
    // h(0) = -target; walk out in doubling steps until the sign changes.
    let (mut lo, mut hi) = (0.0, 0.0);
    let direction = target.signum();
    let mut reach = 0.25;
    let mut bracketed = target == 0.0;
    for _ in 0..40 {
        if bracketed {
            break;
        }
        let u = direction * reach;
        if h(u) * direction >= 0.0 {
            (lo, hi) = if direction > 0.0 { (lo, u) } else { (u, hi) };
            bracketed = true;
        } else if direction > 0.0 {
            lo = u;
        } else {
            hi = u;
        }
        reach *= 2.0;
    }
    if !bracketed {
        return Err(RollError::NoBracket { target });
    }
    if target == 0.0 {
        return Ok(0.0);
    }
    // Newton from the bracket's middle, bisecting when a step leaves the bracket; h(lo) < 0
    // < h(hi) throughout. 200 halvings are more than the 64 bits of an f64 can tell apart.
    let mut u = 0.5 * (lo + hi);
    for _ in 0..200 {
        let value = h(u);
        if value == 0.0 {
            return Ok(u);
        }
        if value < 0.0 {
            lo = u;
        } else {
            hi = u;
        }
        let k = slope(u);
        if k <= 0.0 {
            return Err(RollError::NotMonotone { u });
        }
        let newton = u - value / k;
        let next = if newton > lo && newton < hi {
            newton
        } else {
            0.5 * (lo + hi)
        };
        if next == u || hi - lo <= f64::EPSILON * u.abs().max(1.0) {
            return Ok(next);
        }
        u = next;
    }
    Ok(u)
}

/// The samples a hand's sensors record in the Figure 6 motion: at each time, both readings
/// wrapped to the finger's perimeter and both rotations since `t_0`; no finger offsets.
fn figure6_samples(hand: &Hand) -> Result<Vec<Sample>, RollError> {
    (0..SAMPLES)
        .map(|k| {
            let t = k as f64 * INTERVAL;
            let u = reading_at(&hand.object, &hand.finger, S0, (OMEGA_OBJECT - OMEGA) * t)?;
            let u_bar = reading_at(
                &hand.object,
                &hand.finger_bar,
                S0_BAR,
                (OMEGA_OBJECT - OMEGA_BAR) * t,
            )?;
            Ok(Sample {
                t,
                u: wrap(u, hand.finger.perimeter()),
                u_bar: wrap(u_bar, hand.finger_bar.perimeter()),
                theta: OMEGA * t,
                theta_bar: OMEGA_BAR * t,
                offset: None,
            })
        })
        .collect()
}

/// The one call into the estimation layer: the global search on equation (12), which cannot
/// miss the answer's basin.
fn localize(
    hand: &Hand,
    samples: &[Sample],
) -> Result<Localization, rollgrasp_estimation::LocalizationError> {
    let options = LocalizeOptions::new(Strategy::Global(GridOptions::default()));
    Localizer::new(options)?.localize(hand, samples)
}

/// The estimate's distance from the truth: the larger of the two contacts', the short way
/// round the object.
fn error(found: &Localization) -> f64 {
    let l = found.perimeter;
    periodic_distance(found.s0, S0, l).max(periodic_distance(found.s0_bar, S0_BAR, l))
}

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let hand = figure6_hand()?;
    let samples = figure6_samples(&hand).map_err(|e| e.to_string())?;
    let found = localize(&hand, &samples)?;
    println!(
        "{} samples: s0 = {:.9}, s0_bar = {:.9} (truth {S0}, {S0_BAR}; error {:.1e}, {} equally good answer(s))",
        samples.len(),
        found.s0,
        found.s0_bar,
        error(&found),
        found.equivalent
    );
    Ok(())
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_figure6_fingers_are_found_within_1e_8_of_the_truth() {
        let hand = figure6_hand().expect("the Figure 6 hand");
        let samples = figure6_samples(&hand).expect("equation (10) solves");
        assert_eq!(samples.len(), 19);
        assert_eq!(samples[18].t, 3.0);
        let found = localize(&hand, &samples).expect("localizes");
        assert!(error(&found) < 1e-8, "{found:?}");
        assert_eq!(found.equivalent, 1, "Figure 6's object has no symmetry");
    }

    #[test]
    fn each_reading_satisfies_equation_10_and_rolls_without_slipping() {
        let hand = figure6_hand().expect("the Figure 6 hand");
        for k in 1..SAMPLES {
            let t = k as f64 * INTERVAL;
            for (s0, omega) in [(S0, OMEGA), (S0_BAR, OMEGA_BAR)] {
                let target = (OMEGA_OBJECT - omega) * t;
                let u = reading_at(&hand.object, &hand.finger, s0, target).expect("root");
                // The object turns slower than the fingers, so the contacts roll backwards
                // along the fingers.
                assert!(u < 0.0, "t = {t}: u = {u}");
                let h =
                    hand.finger.total_curvature(0.0, u) - hand.object.total_curvature(s0, s0 - u);
                assert!(
                    (h - target).abs() < 1e-12,
                    "t = {t}: h = {h}, want {target}"
                );
            }
        }
        assert_eq!(reading_at(&hand.object, &hand.finger, S0, 0.0), Ok(0.0));
    }

    #[test]
    fn a_target_beyond_reach_is_an_error_not_a_loop() {
        let hand = figure6_hand().expect("the Figure 6 hand");
        // 40 doublings reach 1.4e11 of arc length; h grows by about 2.5 per unit, so a target
        // of 1e30 radians is out of reach.
        assert_eq!(
            reading_at(&hand.object, &hand.finger, S0, 1e30),
            Err(RollError::NoBracket { target: 1e30 })
        );
    }
}
