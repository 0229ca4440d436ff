//! The checks along a motion: the contact condition, the gripper's singularity, each finger
//! against the object away from its contact, and finger against finger. A state is checked in
//! full; an accepted step has the contact condition scanned along it and the collision checks
//! whose budget ran low made again; a failure is narrowed down by bisection in time to its
//! first instant.

use super::Rolling;
use super::evaluated::EvaluatedState;
use super::stepper::{Budget, Path, StepFailure, Stepper, Travel};
use crate::error::KinematicsError;
use crate::per_finger::PerFinger;
use rollgrasp_geometry::Finger;

/// Clearances measured at one state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Clearances {
    /// Each finger's clearance from the object away from its contact.
    pub object: PerFinger<f64>,
    /// The gap between the fingers.
    pub gap: f64,
}

impl Rolling {
    /// The contact condition `k_alpha + k_beta > contact_margin` for `finger` at time `t`.
    #[inline]
    pub(super) fn check_contact(
        &self,
        finger: Finger,
        t: f64,
        relative_curvature: f64,
    ) -> Result<(), KinematicsError> {
        if !(relative_curvature > self.options.contact_margin) {
            return Err(KinematicsError::ContactLost {
                t,
                finger,
                relative_curvature,
            });
        }
        Ok(())
    }

    /// Full checks of one state: contact condition, singularity, collisions.
    pub(super) fn check_state(&self, at: &EvaluatedState) -> Result<Clearances, KinematicsError> {
        let t = at.state.t;
        for f in Finger::BOTH {
            self.check_contact(f, t, at.contacts[f].relative_curvature())?;
        }
        if self.is_gripper() {
            self.check_singular(at, None)?;
        }
        let first = self.check_object(at, Finger::First)?;
        let second = self.check_object(at, Finger::Second)?;
        let gap = self.check_gap(at)?;
        Ok(Clearances {
            object: PerFinger { first, second },
            gap,
        })
    }

    /// The gripper's `|1 + A + B|` is above the tolerance and (given the value `before` at the
    /// start of a step) has not changed sign on the way.
    pub(super) fn check_singular(
        &self,
        at: &EvaluatedState,
        before: Option<f64>,
    ) -> Result<(), KinematicsError> {
        let t = at.state.t;
        let d = at.denominator().unwrap_or(f64::NAN);
        let flipped = before.is_some_and(|b| b.signum() != d.signum());
        if !(d.abs() > self.options.singular_tolerance) || flipped {
            return Err(KinematicsError::Singular { t, denominator: d });
        }
        Ok(())
    }

    /// `finger`'s clearance from the object away from its contact, an error past the
    /// penetration tolerance.
    fn check_object(&self, at: &EvaluatedState, finger: Finger) -> Result<f64, KinematicsError> {
        let contact = &at.contacts[finger];
        let clearance = self.collider.object_clearance(
            finger,
            &contact.finger_pose(),
            &contact.on_object,
            contact.s,
            contact.u,
        );
        if clearance < -self.penetration_tolerance {
            return Err(KinematicsError::FingerObjectCollision {
                t: at.state.t,
                finger,
                depth: -clearance,
            });
        }
        Ok(clearance)
    }

    /// The gap between the fingers, an error at or below the smallest gap allowed.
    fn check_gap(&self, at: &EvaluatedState) -> Result<f64, KinematicsError> {
        let gap = self.collider.finger_gap(
            &at.contacts.first.finger_pose(),
            &at.contacts.second.finger_pose(),
        );
        if !(gap > self.options.min_finger_gap) {
            return Err(KinematicsError::FingerFingerCollision { t: at.state.t, gap });
        }
        Ok(gap)
    }

    /// The contact condition at points spaced at most the scan length between two states
    /// (reported at the later one's time).
    pub(super) fn scan_contacts(
        &self,
        cur: &EvaluatedState,
        next: &EvaluatedState,
    ) -> Result<(), KinematicsError> {
        let t = next.state.t;
        for f in Finger::BOTH {
            self.check_contact(f, t, next.contacts[f].relative_curvature())?;
            let (a, b) = (cur.contacts[f].u, next.contacts[f].u);
            let n = ((b - a).abs() / self.scan_length).ceil() as usize;
            for j in 1..n {
                let u = a + (b - a) * j as f64 / n as f64;
                let k = self.contact(f, &cur.state, u).relative_curvature();
                self.check_contact(f, t, k)?;
            }
        }
        Ok(())
    }
}

impl Stepper<'_> {
    /// Whether the contact condition along a step is already checked by its solve: the exact
    /// `Prescribed` solve checks it at every iterate.
    fn scanned_by_solve(&self) -> bool {
        matches!(self.path, Path::Exact) && !self.rolling.is_gripper()
    }

    /// Checks of one accepted step: the contact condition along the way, the singularity, and
    /// the collision checks whose budget ran low (which renew it).
    pub(super) fn check_step(
        &self,
        cur: &EvaluatedState,
        next: &EvaluatedState,
        budget: &mut Budget,
        travel: Travel,
    ) -> Result<(), KinematicsError> {
        let rolling = self.rolling;
        if !self.scanned_by_solve() {
            rolling.scan_contacts(cur, next)?;
        }
        if rolling.is_gripper() {
            rolling.check_singular(next, cur.denominator())?;
        }
        for f in Finger::BOTH {
            budget.object[f].used += travel.object[f];
        }
        budget.gap.used += travel.gap;
        for f in Finger::BOTH {
            let allowance = &mut budget.object[f];
            if allowance.allowed - allowance.used <= 0.25 * allowance.allowed {
                let clearance = rolling.check_object(next, f)?;
                allowance.allowed = rolling.object_allowance(clearance);
                allowance.used = 0.0;
            }
        }
        let allowance = &mut budget.gap;
        if allowance.allowed - allowance.used <= 0.25 * allowance.allowed {
            let gap = rolling.check_gap(next)?;
            allowance.allowed = rolling.gap_allowance(gap);
            allowance.used = 0.0;
        }
        Ok(())
    }

    /// Narrows a failure found on the step from `cur` to `t_fail` down to its first time, by
    /// bisection on "the step to `t` passes every check"; returns the error seen nearest to the
    /// boundary.
    pub(super) fn refine(
        &self,
        cur: &EvaluatedState,
        t_fail: f64,
        mut err: KinematicsError,
    ) -> KinematicsError {
        let rolling = self.rolling;
        let (mut good, mut bad) = (cur.state.t, t_fail);
        for _ in 0..64 {
            if (bad - good).abs() <= 1e-13 * (1.0 + bad.abs()) {
                break;
            }
            let t_mid = 0.5 * (good + bad);
            let result = match self.propagate(cur, t_mid) {
                Ok(next) => {
                    let scan = if self.scanned_by_solve() {
                        Ok(())
                    } else {
                        rolling.scan_contacts(cur, &next)
                    };
                    scan.and_then(|_| {
                        if rolling.is_gripper() {
                            rolling.check_singular(&next, cur.denominator())?;
                        }
                        rolling.check_state(&next).map(|_| ())
                    })
                }
                Err(StepFailure::Error(e)) => Err(e),
                Err(StepFailure::TooFar) => Err(KinematicsError::NoConvergence {
                    what: "contact continuation",
                    t: t_mid,
                }),
            };
            match result {
                Ok(()) => good = t_mid,
                Err(e) => {
                    bad = t_mid;
                    err = e;
                }
            }
        }
        err
    }
}
