//! The exact path: each step's end from equation (10) and the rotations alone.
//!
//! For a finger, `h(u) = Phi_alpha(u_ref, u) - Phi_beta(s_ref, s_ref - (u - u_ref))` must equal
//! `Delta theta_object - Delta theta`, and `h' = k_alpha + k_beta > 0` while the contact is
//! valid. Under `Prescribed` each contact is then a monotone 1-D root. Under `Gripper` the
//! object's orientation is unknown; eliminating it leaves two equations in `(u, u_bar)`,
//! equation (10) between the fingers and the axis constraint
//! `theta_object + atan2(g_y, g_x) = 0`, solved by Newton's method from the last state.

use super::evaluated::{Contact, EvaluatedState};
use super::state::State;
use super::stepper::{StepFailure, Stepper};
use crate::error::KinematicsError;
use crate::per_finger::PerFinger;
use rollgrasp_geometry::Finger;
use std::f64::consts::{PI, TAU};

/// Outcome of the monotone 1-D contact solve.
enum ContactSolve {
    /// The contact that satisfies equation (10).
    Root(Contact),
    /// The contact condition fails before the root, with this relative curvature.
    Lost { relative_curvature: f64 },
}

/// `x` wrapped into `[-pi, pi)`.
fn wrap_pi(x: f64) -> f64 {
    x - TAU * ((x + PI) / TAU).floor()
}

impl Stepper<'_> {
    /// The state at `t` under `Prescribed`: each contact's root of equation (10).
    pub(super) fn step_prescribed(
        &self,
        cur: &EvaluatedState,
        t: f64,
    ) -> Result<EvaluatedState, StepFailure> {
        let angles = self.drive.angles(t);
        let reference = &self.reference.state;
        let mut contacts = cur.contacts;
        for f in Finger::BOTH {
            // Equation (10): h(u) = (theta_object - theta_object_ref) - (theta - theta_ref).
            let turn = (angles.object - reference.theta_object)
                - (angles.finger[f] - reference.rotation(f));
            match self.solve_monotone(f, &cur.contacts[f], turn) {
                ContactSolve::Root(contact) => contacts[f] = contact,
                ContactSolve::Lost { relative_curvature } => {
                    return Err(StepFailure::Error(KinematicsError::ContactLost {
                        t,
                        finger: f,
                        relative_curvature,
                    }));
                }
            }
        }
        let state = State {
            t,
            u: contacts.first.u,
            u_bar: contacts.second.u,
            s: contacts.first.s,
            s_bar: contacts.second.s,
            theta: angles.finger.first,
            theta_bar: angles.finger.second,
            theta_object: angles.object,
        };
        Ok(EvaluatedState {
            state,
            contacts,
            gripper: None,
        })
    }

    /// Solves `h(u) = turn` for `finger` from the contact `start` by Newton's method with steps
    /// of at most the scan length, checking the contact condition at every iterate: the
    /// iterates chain from the start to the root, so the condition is checked at least every
    /// scan length along the way. A bracket is kept once the root is passed, and steps that
    /// leave it bisect instead.
    fn solve_monotone(&self, finger: Finger, start: &Contact, turn: f64) -> ContactSolve {
        let rolling = self.rolling;
        let margin = rolling.options.contact_margin;
        let scan_length = rolling.scan_length;
        let from = &self.reference.state;
        let contact_at = |u: f64| rolling.contact(finger, from, u);
        let residual = |x: &Contact| self.reference.curvature_side(finger, x) - turn;
        let r_start = residual(start);
        if r_start == 0.0 {
            return ContactSolve::Root(*start);
        }
        // `before` is the last iterate known to lie before the root (same sign as r_start,
        // valid contact); `after` the nearest one past it, once found.
        let mut before = *start;
        let mut r_before = r_start;
        let mut after: Option<Contact> = None;
        let mut x = *start;
        let mut r_x = r_start;
        let max_iter = 64 + (1e7 as usize);
        for _ in 0..max_iter {
            let k = x.relative_curvature();
            let mut u_next = x.u - r_x / k;
            let step = u_next - x.u;
            if step.abs() > scan_length {
                u_next = x.u + scan_length.copysign(step);
            }
            if let Some(a) = &after {
                let (lo, hi) = if before.u < a.u {
                    (before.u, a.u)
                } else {
                    (a.u, before.u)
                };
                if !(u_next > lo && u_next < hi) {
                    u_next = 0.5 * (before.u + a.u);
                }
            }
            let moved = (u_next - x.u).abs();
            let next = contact_at(u_next);
            let r_next = residual(&next);
            if !(next.relative_curvature() > margin) {
                if r_next.signum() == r_start.signum() && r_next != 0.0 {
                    // The condition fails before the root is reached.
                    return ContactSolve::Lost {
                        relative_curvature: next.relative_curvature(),
                    };
                }
                // Past the root: the root lies between `before` and `next`; keep the valid
                // side.
                let mut bad = next;
                let mut ok = before;
                for _ in 0..60 {
                    let m = contact_at(0.5 * (ok.u + bad.u));
                    if m.relative_curvature() > margin {
                        if residual(&m).signum() != r_start.signum() {
                            after = Some(m);
                            break;
                        }
                        ok = m;
                    } else {
                        bad = m;
                    }
                    if (bad.u - ok.u).abs() <= 4.0 * f64::EPSILON * (1.0 + ok.u.abs()) {
                        return ContactSolve::Lost {
                            relative_curvature: bad.relative_curvature(),
                        };
                    }
                }
                before = ok;
                r_before = residual(&ok);
                let Some(a) = after else {
                    return ContactSolve::Lost {
                        relative_curvature: bad.relative_curvature(),
                    };
                };
                x = if r_before.abs() < residual(&a).abs() {
                    before
                } else {
                    a
                };
                r_x = residual(&x);
                continue;
            }
            if r_next == 0.0 {
                return ContactSolve::Root(next);
            }
            if r_next.signum() == r_start.signum() {
                before = next;
                r_before = r_next;
            } else {
                after = Some(next);
            }
            x = next;
            r_x = r_next;
            let width = after.map_or(f64::INFINITY, |a| (a.u - before.u).abs());
            let tol = 2.0 * f64::EPSILON * (1.0 + u_next.abs());
            if moved <= tol || width <= tol {
                // Return the better of the two bracket ends.
                return match after {
                    Some(a) if residual(&a).abs() < r_before.abs() => ContactSolve::Root(a),
                    Some(_) => ContactSolve::Root(before),
                    None => ContactSolve::Root(x),
                };
            }
        }
        ContactSolve::Lost {
            relative_curvature: x.relative_curvature(),
        }
    }

    /// The state at `t` under `Gripper`: Newton's method on equation (10) between the fingers
    /// and the axis constraint, from the contacts the rates at `cur` predict. The Jacobian in
    /// `(u, u_bar)` is `[[-K1, K2], [K1 (1 + A), K2 B]]`, determinant `-K1 K2 (1 + A + B)`.
    pub(super) fn step_gripper(
        &self,
        cur: &EvaluatedState,
        t: f64,
    ) -> Result<EvaluatedState, StepFailure> {
        let rolling = self.rolling;
        let reference = &self.reference;
        let two_scans = 2.0 * rolling.scan_length;
        let angles = self.drive.angles(t);
        let turned = PerFinger::from_fn(|f| angles.finger[f] - reference.state.rotation(f));
        let contact_rate = self.velocities(cur).contact;
        let dt = t - cur.state.t;
        let mut u = PerFinger::from_fn(|f| cur.state.on_finger(f) + contact_rate[f] * dt);
        for f in Finger::BOTH {
            if !u[f].is_finite() || (u[f] - cur.contacts[f].u).abs() > two_scans {
                u[f] = cur.contacts[f].u + two_scans.copysign(contact_rate[f] * dt);
            }
        }
        let scale = 1.0 + cur.state.u.abs() + cur.state.u_bar.abs();
        let mut contacts = rolling.contacts(&reference.state, u);
        let mut converged = false;
        for _ in 0..40 {
            let terms = super::Rolling::gripper_terms(&contacts).ok_or(StepFailure::TooFar)?;
            let h1 = reference.curvature_side(Finger::First, &contacts.first);
            let h2 = reference.curvature_side(Finger::Second, &contacts.second);
            let theta_object = reference.state.theta_object + h1 + turned.first;
            // Equation (10) between the fingers, and the axis constraint.
            let between = h2 + turned.second - h1 - turned.first;
            let axis = wrap_pi(theta_object + terms.g.y.atan2(terms.g.x));
            let (k1, k2) = (
                contacts.first.relative_curvature(),
                contacts.second.relative_curvature(),
            );
            let (j11, j12, j21, j22) = (-k1, k2, k1 * (1.0 + terms.a), k2 * terms.b);
            let det = j11 * j22 - j12 * j21;
            if !(det.abs() > 0.0 && det.is_finite()) {
                return Err(StepFailure::Error(KinematicsError::Singular {
                    t,
                    denominator: terms.denominator(),
                }));
            }
            let newton = PerFinger {
                first: -(j22 * between - j12 * axis) / det,
                second: -(-j21 * between + j11 * axis) / det,
            };
            if !(newton.first.abs() <= two_scans && newton.second.abs() <= two_scans) {
                return Err(StepFailure::TooFar);
            }
            u = PerFinger::from_fn(|f| u[f] + newton[f]);
            contacts = rolling.contacts(&reference.state, u);
            if newton.first.abs() + newton.second.abs() <= 8.0 * f64::EPSILON * scale {
                converged = true;
                break;
            }
        }
        if !converged {
            return Err(StepFailure::TooFar);
        }
        let gripper = super::Rolling::gripper_terms(&contacts);
        let theta_object = reference.state.theta_object
            + reference.curvature_side(Finger::First, &contacts.first)
            + turned.first;
        let state = State {
            t,
            u: contacts.first.u,
            u_bar: contacts.second.u,
            s: contacts.first.s,
            s_bar: contacts.second.s,
            theta: angles.finger.first,
            theta_bar: angles.finger.second,
            theta_object,
        };
        Ok(EvaluatedState {
            state,
            contacts,
            gripper,
        })
    }
}
