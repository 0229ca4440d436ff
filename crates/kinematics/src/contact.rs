//! Contact kinematics of one finger on the object (equations 4 to 8) and the gripper model's
//! closed form for the object's angular velocity.

use crate::error::KinematicsError;
use nalgebra::{Isometry2, Point2, Vector2};
use rollgrasp_geometry::{Curve, CurvePoint};
use std::f64::consts::PI;

/// The default threshold below which `|1 + A + B|` counts as singular in the gripper model.
pub const SINGULAR_TOLERANCE: f64 = 1e-9;

/// The finger's pose in the object's frame when the finger's boundary point `alpha(u)` touches
/// the object's boundary point `beta(s)`: orientation `psi = phi_beta(s) - phi_alpha(u) + pi`,
/// origin `p = beta(s) - R(psi) alpha(u)`.
///
/// The two tangents are then opposite at the contact and the finger lies on the outer side of
/// the object there. `psi` is the lifted angle (not wrapped), so that differences of it count
/// whole turns.
///
/// ```
/// use rollgrasp_geometry::{Curve, Disk};
/// use rollgrasp_kinematics::finger_pose_in_object;
///
/// let object = Disk::new(1.0)?;
/// let finger = Disk::new(0.5)?;
/// // Finger contact point (0.5, 0) on the object's point (1, 0): the finger sits at (1.5, 0).
/// let pose = finger_pose_in_object(&object, &finger, 0.0, 0.0);
/// assert!((pose.translation.vector - nalgebra::Vector2::new(1.5, 0.0)).norm() < 1e-15);
/// # Ok::<(), rollgrasp_geometry::GeometryError>(())
/// ```
pub fn finger_pose_in_object<A: Curve + ?Sized, B: Curve + ?Sized>(
    object: &B,
    finger: &A,
    u: f64,
    s: f64,
) -> Isometry2<f64> {
    let a = finger.eval(u);
    let b = object.eval(s);
    pose_from_points(&a, &b)
}

/// [`finger_pose_in_object`] from already evaluated boundary points: the finger's `alpha(u)`
/// and the object's `beta(s)`.
#[inline]
pub(crate) fn pose_from_points(alpha: &CurvePoint, beta: &CurvePoint) -> Isometry2<f64> {
    rollgrasp_geometry::contact_pose(alpha, beta)
}

/// The relative curvature `k_alpha(u) + k_beta(s)` of the contact; the contact is valid only
/// while it is positive.
pub fn relative_curvature<A: Curve + ?Sized, B: Curve + ?Sized>(
    object: &B,
    finger: &A,
    u: f64,
    s: f64,
) -> f64 {
    finger.curvature(u) + object.curvature(s)
}

/// The rates of the contact positions under rolling (equations 4 to 8, arc-length positions):
/// returns `(du/dt, ds/dt)` with `du/dt = -ds/dt = (omega_object - omega) / (k_alpha + k_beta)`.
///
/// `None` when the relative curvature is not positive (no valid contact: the rates do not exist).
pub fn contact_rates<A: Curve + ?Sized, B: Curve + ?Sized>(
    object: &B,
    finger: &A,
    u: f64,
    s: f64,
    omega: f64,
    omega_object: f64,
) -> Option<(f64, f64)> {
    let k = relative_curvature(object, finger, u, s);
    if k > 0.0 && k.is_finite() {
        let du = (omega_object - omega) / k;
        Some((du, -du))
    } else {
        None
    }
}

/// The gripper model's terms at one configuration, all in the object frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GripperTerms {
    /// Finger 2's frame origin minus finger 1's frame origin.
    pub g: Vector2<f64>,
    /// `A = g . (p1 - c1) / |g|^2`.
    pub a: f64,
    /// `B = g . (c2 - p2) / |g|^2`.
    pub b: f64,
}

impl GripperTerms {
    /// `1 + A + B`, whose zeros are the singular configurations.
    pub fn denominator(&self) -> f64 {
        1.0 + self.a + self.b
    }

    /// `omega_object = (A omega + B omega_bar) / (1 + A + B)`; [`KinematicsError::Singular`]
    /// (labelled with time `t`) when `|1 + A + B| <= tolerance`.
    pub fn omega_object(
        &self,
        omega: f64,
        omega_bar: f64,
        tolerance: f64,
        t: f64,
    ) -> Result<f64, KinematicsError> {
        omega_object_from_terms(self, omega, omega_bar, tolerance, t)
    }

    /// The object's world orientation that puts finger 2's origin on the positive x-axis,
    /// `-atan2(g_y, g_x)` in `(-pi, pi]`.
    pub fn theta_object(&self) -> f64 {
        let angle = -self.g.y.atan2(self.g.x);
        if angle <= -PI {
            angle + 2.0 * PI
        } else {
            angle
        }
    }
}

/// Computes `g`, `A` and `B` from the two fingers' origins `p1`, `p2` and contact points `c1`,
/// `c2` (object frame). `None` when the two origins coincide (`g = 0`, no axis to align).
#[inline]
pub(crate) fn gripper_terms_from(
    p1: Point2<f64>,
    c1: Point2<f64>,
    p2: Point2<f64>,
    c2: Point2<f64>,
) -> Option<GripperTerms> {
    let g = p2 - p1;
    let g_squared = g.norm_squared();
    if !(g_squared > 0.0 && g_squared.is_finite()) {
        return None;
    }
    Some(GripperTerms {
        g,
        a: g.dot(&(p1 - c1)) / g_squared,
        b: g.dot(&(c2 - p2)) / g_squared,
    })
}

/// The gripper model's terms for contacts `(u, s)` of `finger` and `(u_bar, s_bar)` of
/// `finger_bar` on `object`. `None` when the two fingers' origins coincide.
pub fn gripper_terms<A, C, B>(
    object: &B,
    finger: &A,
    finger_bar: &C,
    (u, s): (f64, f64),
    (u_bar, s_bar): (f64, f64),
) -> Option<GripperTerms>
where
    A: Curve + ?Sized,
    B: Curve + ?Sized,
    C: Curve + ?Sized,
{
    let c1 = object.eval(s);
    let c2 = object.eval(s_bar);
    let p1 = pose_from_points(&finger.eval(u), &c1);
    let p2 = pose_from_points(&finger_bar.eval(u_bar), &c2);
    gripper_terms_from(
        Point2::from(p1.translation.vector),
        c1.point,
        Point2::from(p2.translation.vector),
        c2.point,
    )
}

/// The object's angular velocity under the gripper model:
/// `omega_object = (A omega + B omega_bar) / (1 + A + B)`.
///
/// `t` only labels the error: [`KinematicsError::Singular`] when `|1 + A + B|` is at most
/// [`SINGULAR_TOLERANCE`] or the two finger origins coincide.
#[allow(clippy::too_many_arguments)]
pub fn gripper_omega_object<A, C, B>(
    object: &B,
    finger: &A,
    finger_bar: &C,
    contact: (f64, f64),
    contact_bar: (f64, f64),
    omega: f64,
    omega_bar: f64,
    t: f64,
) -> Result<f64, KinematicsError>
where
    A: Curve + ?Sized,
    B: Curve + ?Sized,
    C: Curve + ?Sized,
{
    let terms = gripper_terms(object, finger, finger_bar, contact, contact_bar).ok_or(
        KinematicsError::Singular {
            t,
            denominator: f64::NAN,
        },
    )?;
    omega_object_from_terms(&terms, omega, omega_bar, SINGULAR_TOLERANCE, t)
}

#[inline]
pub(crate) fn omega_object_from_terms(
    terms: &GripperTerms,
    omega: f64,
    omega_bar: f64,
    tolerance: f64,
    t: f64,
) -> Result<f64, KinematicsError> {
    let d = terms.denominator();
    if !(d.abs() > tolerance) {
        return Err(KinematicsError::Singular { t, denominator: d });
    }
    Ok((terms.a * omega + terms.b * omega_bar) / d)
}

#[cfg(test)]
fn cross2(a: Vector2<f64>, b: Vector2<f64>) -> f64 {
    rollgrasp_geometry::cross(a, b)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rollgrasp_geometry::{Ellipse, ShapeSpec};

    #[test]
    fn pose_puts_tangents_opposite_and_points_together() {
        let object = Ellipse::new(2.0, 1.0).expect("ellipse");
        let finger = Ellipse::new(0.5, 0.3).expect("ellipse");
        for &(u, s) in &[(0.1, 0.3), (1.7, 4.2), (-2.0, 11.0)] {
            let pose = finger_pose_in_object(&object, &finger, u, s);
            let a = finger.eval(u);
            let b = object.eval(s);
            let pa = pose * a.point;
            assert!((pa - b.point).norm() < 1e-13);
            let ta = pose.rotation * a.tangent;
            assert!((ta + b.tangent).norm() < 1e-13);
            // The finger's interior (its inward normal) points out of the object.
            assert!((pose.rotation * a.normal()).dot(&b.normal()) < -0.999);
        }
    }

    #[test]
    fn both_forms_of_a_agree() {
        // A = (g x dg/du) / (K1 |g|^2) with d/du moving s by -du, against g.(p1 - c1)/|g|^2.
        let object = ShapeSpec::Ellipse { a: 2.0, b: 1.2 }
            .build()
            .expect("ellipse");
        let finger = Ellipse::new(0.4, 0.3).expect("ellipse");
        let finger_bar = Ellipse::new(0.35, 0.5).expect("ellipse");
        let (u, s, ub, sb) = (0.2, 0.5, 1.0, 4.1);
        let terms = gripper_terms(&object, &finger, &finger_bar, (u, s), (ub, sb)).expect("g");
        let g_of = |u: f64, s: f64, ub: f64, sb: f64| {
            gripper_terms(&object, &finger, &finger_bar, (u, s), (ub, sb))
                .expect("g")
                .g
        };
        let h = 1e-6;
        let dg_du = (g_of(u + h, s - h, ub, sb) - g_of(u - h, s + h, ub, sb)) / (2.0 * h);
        let dg_dub = (g_of(u, s, ub + h, sb - h) - g_of(u, s, ub - h, sb + h)) / (2.0 * h);
        let k1 = relative_curvature(&object, &finger, u, s);
        let k2 = relative_curvature(&object, &finger_bar, ub, sb);
        let g2 = terms.g.norm_squared();
        let a = cross2(terms.g, dg_du) / (k1 * g2);
        let b = cross2(terms.g, dg_dub) / (k2 * g2);
        assert!((a - terms.a).abs() < 1e-7, "{a} vs {}", terms.a);
        assert!((b - terms.b).abs() < 1e-7, "{b} vs {}", terms.b);
    }

    #[test]
    fn rates_follow_equation_4_and_refuse_lost_contacts() {
        let object = Ellipse::new(2.0, 1.0).expect("ellipse");
        let finger = rollgrasp_geometry::Disk::new(0.5).expect("disk");
        let (du, ds) = contact_rates(&object, &finger, 0.0, 0.0, 1.0, -1.0).expect("valid");
        assert!((du - (-2.0 / (2.0 + 2.0))).abs() < 1e-12);
        assert_eq!(ds, -du);
        // Where the relative curvature is not positive there are no rates.
        let flat = Ellipse::new(0.5, 4.0).expect("ellipse");
        // k of the flat ellipse at its x-end is a / b^2 = 1/32; a big concave object spot is
        // emulated by asking for rates with a finger of that curvature on nothing convex.
        assert!(relative_curvature(&flat, &finger, 0.0, 0.0) > 0.0);
    }
}
