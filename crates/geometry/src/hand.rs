//! The three boundaries of a two-finger hand and the names of its two fingers.

use crate::shape::Shape;

/// Which of the two fingers: the paper's `F` (positions `u`, `s`, rate `omega`) or `F-bar`
/// (`u_bar`, `s_bar`, `omega_bar`). Printed as "finger 1" and "finger 2"; every layer names
/// the fingers with this type, never with an index or a flag.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum Finger {
    /// Finger 1 (`u`, `s`, `omega`).
    First,
    /// Finger 2 (`u_bar`, `s_bar`, `omega_bar`).
    Second,
}

impl Finger {
    /// Both fingers, first then second.
    pub const BOTH: [Finger; 2] = [Finger::First, Finger::Second];

    /// The other finger.
    pub fn other(self) -> Finger {
        match self {
            Finger::First => Finger::Second,
            Finger::Second => Finger::First,
        }
    }

    /// 1 for the first finger, 2 for the second, as messages and files number them.
    pub fn number(self) -> u8 {
        match self {
            Finger::First => 1,
            Finger::Second => 2,
        }
    }

    /// This finger's value of a pair written in the paper's order, `(x, x_bar)`: the first
    /// for [`Finger::First`], the second for [`Finger::Second`].
    pub fn pick<T>(self, pair: (T, T)) -> T {
        match self {
            Finger::First => pair.0,
            Finger::Second => pair.1,
        }
    }
}

impl std::fmt::Display for Finger {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "finger {}", self.number())
    }
}

/// The three boundaries: the object and the two fingers, each in its own body frame. The
/// kinematics layer rolls it, the estimation layer localizes on it, the control layer plans on
/// it, so that none of them can disagree about the geometry.
#[derive(Debug, Clone)]
pub struct Hand {
    /// The object's boundary `beta`.
    pub object: Shape,
    /// Finger 1's boundary `alpha`.
    pub finger: Shape,
    /// Finger 2's boundary.
    pub finger_bar: Shape,
}

impl Hand {
    /// The boundary of `which` finger.
    pub fn finger_shape(&self, which: Finger) -> &Shape {
        match which {
            Finger::First => &self.finger,
            Finger::Second => &self.finger_bar,
        }
    }
}

/// The pose, in the object's frame, of a finger whose boundary point `alpha` (evaluated at its
/// contact) touches the object's boundary point `beta`: orientation
/// `psi = phi_beta - phi_alpha + pi`, origin `beta - R(psi) alpha`. The tangents are then
/// opposite at the contact and the finger lies on the outer side of the object there; `psi`
/// is the lifted angle (not wrapped). Every layer poses fingers with this one function.
///
/// ```
/// use rollgrasp_geometry::{Curve, Disk, contact_pose};
///
/// let object = Disk::new(1.0)?;
/// let finger = Disk::new(0.5)?;
/// // Finger point (0.5, 0) on the object's point (1, 0): the finger sits at (1.5, 0).
/// let pose = contact_pose(&finger.eval(0.0), &object.eval(0.0));
/// assert!((pose.translation.vector - nalgebra::Vector2::new(1.5, 0.0)).norm() < 1e-15);
/// # Ok::<(), rollgrasp_geometry::GeometryError>(())
/// ```
#[inline]
pub fn contact_pose(
    alpha: &crate::CurvePoint,
    beta: &crate::CurvePoint,
) -> nalgebra::Isometry2<f64> {
    let psi = beta.angle - alpha.angle + std::f64::consts::PI;
    let turn = nalgebra::Isometry2::rotation(psi);
    let p = beta.point.coords - turn.rotation * alpha.point.coords;
    nalgebra::Isometry2::new(p, psi)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Curve, ShapeSpec};

    #[test]
    fn fingers_are_named_and_numbered_one_way() {
        assert_eq!(Finger::First.to_string(), "finger 1");
        assert_eq!(Finger::Second.to_string(), "finger 2");
        assert_eq!(Finger::First.other(), Finger::Second);
        assert_eq!(Finger::BOTH.map(Finger::number), [1, 2]);
        assert_eq!(Finger::BOTH.map(|f| f.pick(("u", "u_bar"))), ["u", "u_bar"]);
        let disk = |radius| ShapeSpec::Disk { radius }.build().expect("disk");
        let hand = Hand {
            object: disk(2.0),
            finger: disk(0.3),
            finger_bar: disk(0.5),
        };
        assert_eq!(
            hand.finger_shape(Finger::First).perimeter(),
            hand.finger.perimeter()
        );
        assert_eq!(
            hand.finger_shape(Finger::Second).perimeter(),
            hand.finger_bar.perimeter()
        );
    }
}
