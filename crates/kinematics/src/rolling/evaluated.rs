//! A state with what it takes to step from it: each finger's contact evaluated on both curves,
//! the gripper model's terms, and the reference state that equation (10) is measured from.

use super::Rolling;
use super::state::State;
use crate::contact::{GripperTerms, gripper_terms_from, pose_from_points};
use crate::per_finger::PerFinger;
use nalgebra::{Isometry2, Point2};
use rollgrasp_geometry::{Curve, CurvePoint, Finger};

/// One finger's contact, evaluated: its positions and the boundary points there.
#[derive(Debug, Clone, Copy)]
pub(super) struct Contact {
    /// The position on the finger.
    pub u: f64,
    /// The position on the object.
    pub s: f64,
    /// The finger's boundary point `alpha(u)`.
    pub on_finger: CurvePoint,
    /// The object's boundary point `beta(s)`.
    pub on_object: CurvePoint,
}

impl Contact {
    /// `k_alpha(u) + k_beta(s)`: the contact exists while it is positive.
    #[inline]
    pub fn relative_curvature(&self) -> f64 {
        self.on_finger.curvature + self.on_object.curvature
    }

    /// The finger's pose in the object frame.
    #[inline]
    pub fn finger_pose(&self) -> Isometry2<f64> {
        pose_from_points(&self.on_finger, &self.on_object)
    }
}

/// The state a march measures its angles and positions from, with its tangent angles.
#[derive(Debug, Clone, Copy)]
pub(super) struct Reference {
    pub state: State,
    /// Each finger's tangent angle `phi_alpha` at its contact.
    pub finger_tangent: PerFinger<f64>,
    /// The object's tangent angle `phi_beta` at each finger's contact.
    pub object_tangent: PerFinger<f64>,
}

impl Reference {
    /// Equation (10)'s curvature side for `finger`'s `contact`,
    /// `Phi_alpha(u_ref, u) - Phi_beta(s_ref, s)`: the difference of the tangents' turns.
    #[inline]
    pub fn curvature_side(&self, finger: Finger, contact: &Contact) -> f64 {
        (contact.on_finger.angle - self.finger_tangent[finger])
            - (contact.on_object.angle - self.object_tangent[finger])
    }
}

/// A march's cursor: a state and what it took to evaluate it.
#[derive(Debug, Clone, Copy)]
pub(super) struct EvaluatedState {
    pub state: State,
    pub contacts: PerFinger<Contact>,
    /// The gripper model's terms (`None` under `Prescribed`, or where the fingers' origins
    /// coincide).
    pub gripper: Option<GripperTerms>,
}

impl EvaluatedState {
    /// The gripper's `1 + A + B` here, if there are terms.
    #[inline]
    pub fn denominator(&self) -> Option<f64> {
        self.gripper.map(|g| g.denominator())
    }
}

impl Rolling {
    /// The reference for equation (10) at `state`.
    pub(super) fn reference(&self, state: &State) -> Reference {
        Reference {
            state: *state,
            finger_tangent: PerFinger::from_fn(|f| {
                self.hand.finger_shape(f).tangent_angle(state.on_finger(f))
            }),
            object_tangent: PerFinger::from_fn(|f| {
                self.hand.object.tangent_angle(state.on_object(f))
            }),
        }
    }

    /// `finger`'s contact at position `u` on the finger, rolled there from `from`.
    #[inline]
    pub(super) fn contact(&self, finger: Finger, from: &State, u: f64) -> Contact {
        let s = from.rolled_on_object(finger, u);
        Contact {
            u,
            s,
            on_finger: self.hand.finger_shape(finger).eval(u),
            on_object: self.hand.object.eval(s),
        }
    }

    /// Both contacts at positions `u` on the fingers, rolled there from `from`.
    #[inline]
    pub(super) fn contacts(&self, from: &State, u: PerFinger<f64>) -> PerFinger<Contact> {
        PerFinger::from_fn(|f| self.contact(f, from, u[f]))
    }

    /// The gripper model's terms of two contacts.
    pub(super) fn gripper_terms(contacts: &PerFinger<Contact>) -> Option<GripperTerms> {
        let first = contacts.first.finger_pose();
        let second = contacts.second.finger_pose();
        gripper_terms_from(
            Point2::from(first.translation.vector),
            contacts.first.on_object.point,
            Point2::from(second.translation.vector),
            contacts.second.on_object.point,
        )
    }

    /// `state` evaluated, its contacts rolled from `reference`'s state.
    pub(super) fn evaluate(&self, reference: &Reference, state: State) -> EvaluatedState {
        let contacts = self.contacts(&reference.state, PerFinger::from_fn(|f| state.on_finger(f)));
        let gripper = if self.is_gripper() {
            Self::gripper_terms(&contacts)
        } else {
            None
        };
        EvaluatedState {
            state,
            contacts,
            gripper,
        }
    }

    /// `finger`'s pose in the object frame at `state`.
    pub(super) fn finger_in_object(&self, finger: Finger, state: &State) -> Isometry2<f64> {
        pose_from_points(
            &self.hand.finger_shape(finger).eval(state.on_finger(finger)),
            &self.hand.object.eval(state.on_object(finger)),
        )
    }
}
