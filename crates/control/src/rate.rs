//! The object's angular velocity `omega_object`, as the hand can know it: from the fingers'
//! own data, or from the gripper model ([`ObjectRateEstimator`]).

use crate::contact::{ContactEstimate, finger_pose, relative_orientation};
use crate::error::{ControlError, finite};
use rollgrasp_geometry::Curve;
use rollgrasp_geometry::Hand;
use rollgrasp_kinematics::Motion;
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// Which motion model decides the object's rate, and so how the hand estimates it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ObjectMotion {
    /// The object turns on its own (or is turned): estimate its rate from the fingers' data.
    Prescribed,
    /// A parallel gripper: the rate follows from the kinematics at the estimated contacts.
    Gripper,
}

impl From<&Motion> for ObjectMotion {
    fn from(m: &Motion) -> ObjectMotion {
        match m {
            Motion::Prescribed { .. } => ObjectMotion::Prescribed,
            Motion::Gripper { .. } => ObjectMotion::Gripper,
        }
    }
}

/// The object's orientation in the world, up to a constant, from the fingers' rotations and
/// the estimated contacts: the mean over both fingers of `theta - psi(u, s)`.
pub fn object_orientation(
    hand: &Hand,
    contacts: &ContactEstimate,
    theta: f64,
    theta_bar: f64,
) -> f64 {
    let psi = relative_orientation(&hand.object, &hand.finger, contacts.u, contacts.s);
    let psi_bar = relative_orientation(
        &hand.object,
        &hand.finger_bar,
        contacts.u_bar,
        contacts.s_bar,
    );
    0.5 * ((theta - psi) + (theta_bar - psi_bar))
}

/// The gripper model's coefficients `(A, B)` at the given contacts (see
/// [`ObjectRateEstimator`]).
pub fn gripper_coefficients(hand: &Hand, contacts: &ContactEstimate) -> (f64, f64) {
    let p1 = finger_pose(&hand.object, &hand.finger, contacts.u, contacts.s);
    let p2 = finger_pose(
        &hand.object,
        &hand.finger_bar,
        contacts.u_bar,
        contacts.s_bar,
    );
    let o1 = p1.translation.vector;
    let o2 = p2.translation.vector;
    let c1 = hand.object.point(contacts.s).coords;
    let c2 = hand.object.point(contacts.s_bar).coords;
    let g = o2 - o1;
    let g2 = g.norm_squared();
    (g.dot(&(o1 - c1)) / g2, g.dot(&(c2 - o2)) / g2)
}

/// Estimates `omega_object`, for either motion model.
///
/// # Prescribed motion: from the fingers' own data
///
/// The paper (section 4) notes that once the contacts are known, the object's orientation
/// follows from a finger's: the finger's world orientation is `theta_object + psi(u, s)` with
/// `psi = phi_beta(s) - phi_alpha(u) + pi` (the finger's pose at a contact, as the kinematics
/// layer computes it). The hand knows how far each finger has turned (`theta`, cumulative) and
/// its contacts (`u` from the tactile sensor, `s = s0 - (u - u0)` from the localization), so
///
/// `theta_object = theta - psi(u, s) + const`, and likewise from finger 2.
///
/// The unknown constant (each finger's world orientation at the sensing start) vanishes when
/// the orientation is differenced over time, so [`object_orientation`] averages the two
/// fingers' estimates and the estimator fits a straight line, by least squares, to
/// the estimates of the last `window` seconds: its slope is `omega_object`. Differencing
/// `theta - psi` over one step is exactly equation (10) rearranged, so a constant rate is
/// recovered to rounding whatever the window; the window only trades noise (tactile noise
/// `sigma_u` makes each orientation wrong by about `K sigma_u`) against lag (half the window
/// for a changing rate).
///
/// # Gripper motion: from the model
///
/// Under `Gripper` the object's rate is not an independent input: it is whatever keeps finger 2
/// on the gripper's axis, `omega_object = (A omega + B omega_bar) / (1 + A + B)` (the
/// kinematics layer's gripper model: finger 1's origin fixed, finger 2's sliding along the axis
/// `g` between the two origins), with `A = g.(p1 - c1) / |g|^2`, `B = g.(c2 - p2) / |g|^2` from
/// the finger origins `p` and contact points `c` in the object frame at the estimated contacts
/// ([`gripper_coefficients`]). A controller that
/// wants the relative rates `w = omega - omega_object`, `w_bar = omega_bar - omega_object`
/// (the rates that move the contacts) has to command `omega = omega_object + w`; substituting
/// into the model gives the fixed point `omega_object = A w + B w_bar`, with no division, which
/// is what [`estimate`](Self::estimate) returns. (`1 + A + B = 0`, the model's
/// singularity, is where a chosen `omega` cannot be realized; the fixed point stays finite there
/// and the simulator reports the singularity.)
///
/// Feed it every observation with [`observe`](Self::observe) (under `Gripper` that is a
/// no-op), including, if available, the sensing phase's last samples (with times before the
/// control start, e.g. negative), then ask [`estimate`](Self::estimate).
#[derive(Debug, Clone)]
pub struct ObjectRateEstimator {
    model: ObjectMotion,
    window: f64,
    prior: Option<f64>,
    history: VecDeque<(f64, f64)>,
}

impl ObjectRateEstimator {
    /// A new estimator for `model`, fitting over the last `window` seconds (> 0).
    ///
    /// `prior` is the rate to use under `Prescribed` until the observations span half a window
    /// (for example the rate over the sensing phase); `None` uses the plain difference of the
    /// first two observations instead (and 0 before there are two).
    pub fn new(
        model: ObjectMotion,
        window: f64,
        prior: Option<f64>,
    ) -> Result<ObjectRateEstimator, ControlError> {
        crate::error::positive("control.rate_window", window)?;
        if let Some(p) = prior {
            finite("prior object rate", p, 0.0)?;
        }
        Ok(ObjectRateEstimator {
            model,
            window,
            prior,
            history: VecDeque::new(),
        })
    }

    /// The motion model.
    pub fn model(&self) -> ObjectMotion {
        self.model
    }

    /// Records the orientation estimate at time `t` (strictly after the previous one).
    pub fn observe(
        &mut self,
        hand: &Hand,
        t: f64,
        contacts: &ContactEstimate,
        theta: f64,
        theta_bar: f64,
    ) -> Result<(), ControlError> {
        if self.model == ObjectMotion::Gripper {
            return Ok(());
        }
        finite("observation time", t, t)?;
        finite("theta", theta, t)?;
        finite("theta_bar", theta_bar, t)?;
        contacts.validate(t)?;
        if let Some(&(previous, _)) = self.history.back()
            && t <= previous
        {
            return Err(ControlError::TimeNotIncreasing { previous, t });
        }
        self.history
            .push_back((t, object_orientation(hand, contacts, theta, theta_bar)));
        // Keep one sample older than the window so that a full window is always spanned.
        while self.history.len() > 2 && t - self.history[1].0 >= self.window {
            self.history.pop_front();
        }
        Ok(())
    }

    /// The rate from the recorded orientations (Prescribed), ignoring the model.
    pub fn measured_rate(&self) -> f64 {
        let n = self.history.len();
        if n < 2 {
            return self.prior.unwrap_or(0.0);
        }
        let span = self.history[n - 1].0 - self.history[0].0;
        if let (true, Some(p)) = (span < 0.5 * self.window, self.prior) {
            return p;
        }
        // Least-squares slope, centred to keep the sums well conditioned.
        let nf = n as f64;
        let (mt, my) = self
            .history
            .iter()
            .fold((0.0, 0.0), |(a, b), &(t, y)| (a + t / nf, b + y / nf));
        let (mut stt, mut sty) = (0.0, 0.0);
        for &(t, y) in &self.history {
            stt += (t - mt) * (t - mt);
            sty += (t - mt) * (y - my);
        }
        sty / stt
    }

    /// The estimated `omega_object` for the coming step.
    ///
    /// `relative = (w, w_bar)` are the relative rates `omega - omega_object` the caller means
    /// to command; the `Gripper` model needs them (its object rate is `A w + B w_bar` at
    /// `contacts`), the `Prescribed` estimate ignores them and `contacts`.
    pub fn estimate(&self, hand: &Hand, contacts: &ContactEstimate, relative: (f64, f64)) -> f64 {
        match self.model {
            ObjectMotion::Prescribed => self.measured_rate(),
            ObjectMotion::Gripper => {
                let (a, b) = gripper_coefficients(hand, contacts);
                a * relative.0 + b * relative.1
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::relative_curvature;
    use rollgrasp_test_support::hands::{FIGURE6_START, figure6};

    /// Rolls both contacts exactly (constant relative rates on disk fingers: the contact speed
    /// follows from `K ds = w dt`) and checks that the estimator recovers the object's rate.
    #[test]
    fn prescribed_rate_is_recovered_from_rotations_and_contacts() {
        let hand = figure6();
        let omega_object = -0.4;
        let mut estimator = ObjectRateEstimator::new(ObjectMotion::Prescribed, 0.1, None)
            .unwrap_or_else(|e| panic!("{e}"));
        let (mut c, mut theta, mut theta_bar) = (
            ContactEstimate {
                u: 0.3,
                u_bar: 1.0,
                s: 2.0,
                s_bar: 6.0,
            },
            0.7,
            -0.2,
        );
        let dt = 0.005;
        for k in 0..60 {
            estimator
                .observe(&hand, k as f64 * dt, &c, theta, theta_bar)
                .unwrap_or_else(|e| panic!("{e}"));
            // Contact displacements of this step; the rotations then follow from equation (10):
            // dtheta = domega_object + Phi_beta(s, s+d) + Phi_alpha(u-d, u).
            let (d, d_bar) = (0.004 * (1.0 + (k as f64 * 0.1).sin()), -0.006);
            let object = &hand.object;
            theta += omega_object * dt
                + object.total_curvature(c.s, c.s + d)
                + hand.finger.total_curvature(c.u - d, c.u);
            theta_bar += omega_object * dt
                + object.total_curvature(c.s_bar, c.s_bar + d_bar)
                + hand.finger_bar.total_curvature(c.u_bar - d_bar, c.u_bar);
            c.s += d;
            c.u -= d;
            c.s_bar += d_bar;
            c.u_bar -= d_bar;
            assert!(relative_curvature(object, &hand.finger, c.u, c.s) > 0.0);
        }
        let rate = estimator.estimate(&hand, &c, (0.0, 0.0));
        assert!((rate - omega_object).abs() < 1e-9, "estimated {rate}");
    }

    #[test]
    fn prior_is_used_until_half_a_window_is_spanned() {
        let hand = figure6();
        let mut estimator = ObjectRateEstimator::new(ObjectMotion::Prescribed, 1.0, Some(0.25))
            .unwrap_or_else(|e| panic!("{e}"));
        let c = ContactEstimate {
            u: 0.0,
            u_bar: 0.0,
            s: 1.0,
            s_bar: 5.0,
        };
        estimator
            .observe(&hand, 0.0, &c, 0.0, 0.0)
            .unwrap_or_else(|e| panic!("{e}"));
        estimator
            .observe(&hand, 0.1, &c, 0.1, 0.1)
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(estimator.measured_rate(), 0.25);
        estimator
            .observe(&hand, 0.6, &c, 0.6, 0.6)
            .unwrap_or_else(|e| panic!("{e}"));
        assert!((estimator.measured_rate() - 1.0).abs() < 1e-12);
        assert!(matches!(
            estimator.observe(&hand, 0.6, &c, 0.6, 0.6),
            Err(ControlError::TimeNotIncreasing { .. })
        ));
    }

    /// The model's coefficients against the definition: the object must turn so that the
    /// direction from finger 1's origin to finger 2's stays fixed in the world.
    #[test]
    fn gripper_rate_keeps_the_finger_axis_fixed() {
        let hand = figure6();
        let (s, s_bar) = FIGURE6_START;
        let c = ContactEstimate {
            u: 0.2,
            u_bar: -0.4,
            s,
            s_bar,
        };
        let (w, w_bar) = (0.8, -1.3);
        let estimator = ObjectRateEstimator::new(ObjectMotion::Gripper, 0.1, None)
            .unwrap_or_else(|e| panic!("{e}"));
        let omega_object = estimator.estimate(&hand, &c, (w, w_bar));
        let object = &hand.object;
        let k = relative_curvature(object, &hand.finger, c.u, c.s);
        let k_bar = relative_curvature(object, &hand.finger_bar, c.u_bar, c.s_bar);
        let axis_angle = |c: &ContactEstimate| {
            let origin = finger_pose(object, &hand.finger, c.u, c.s)
                .translation
                .vector;
            let origin_bar = finger_pose(object, &hand.finger_bar, c.u_bar, c.s_bar)
                .translation
                .vector;
            let g = origin_bar - origin;
            g.y.atan2(g.x)
        };
        // World angle of g = theta_object + angle in the object frame: its rate must vanish.
        let h = 1e-6;
        let step = |c: &ContactEstimate, sign: f64| {
            let (d, d_bar) = (sign * h * w / k, sign * h * w_bar / k_bar);
            ContactEstimate {
                u: c.u - d,
                s: c.s + d,
                u_bar: c.u_bar - d_bar,
                s_bar: c.s_bar + d_bar,
            }
        };
        let axis_rate = (axis_angle(&step(&c, 1.0)) - axis_angle(&step(&c, -1.0))) / (2.0 * h);
        assert!(
            (omega_object + axis_rate).abs() < 1e-6,
            "omega_object {omega_object}, axis turns at {axis_rate}"
        );
        // And the model's closed form, `(A omega + B omega_bar) / (1 + A + B)`, agrees at the
        // fixed point.
        let (a, b) = gripper_coefficients(&hand, &c);
        let (omega, omega_bar) = (omega_object + w, omega_object + w_bar);
        assert!(((a * omega + b * omega_bar) / (1.0 + a + b) - omega_object).abs() < 1e-12);
    }
}
