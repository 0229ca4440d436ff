//! The hands the suites roll on and localize on.

use rollgrasp_geometry::{FIGURE6_POINTS, Hand, Shape, ShapeSpec};

/// The paper's Figure 6 contacts at `t = 0` on the object (`s_0`, `s0_bar`): the fixture's.
pub const FIGURE6_START: (f64, f64) = (2.44, 6.41);

/// Builds a shape the test knows to be valid; a failure is a bug in the test.
pub fn shape(spec: ShapeSpec) -> Shape {
    spec.build()
        .unwrap_or_else(|e| panic!("a test shape is invalid: {e}"))
}

/// A disk of `radius`.
pub fn disk(radius: f64) -> Shape {
    shape(ShapeSpec::Disk { radius })
}

/// Two disk fingers of radius 0.4 (the paper's Figure 6 fingers) on `object`.
pub fn disk_hand(object: Shape) -> Hand {
    Hand {
        object,
        finger: disk(0.4),
        finger_bar: disk(0.4),
    }
}

/// The paper's Figure 6 object: the concave 12-point closed spline.
pub fn figure6_object() -> Shape {
    shape(ShapeSpec::ClosedSpline {
        points: FIGURE6_POINTS.to_vec(),
    })
}

/// The paper's Figure 6 hand: the concave spline object and two disks of radius 0.4.
pub fn figure6() -> Hand {
    disk_hand(figure6_object())
}

/// Disks of radius 0.4 on the ellipse with semi-axes 2 and 1.2 (the `ellipse` fixture's hand).
pub fn ellipse() -> Hand {
    disk_hand(shape(ShapeSpec::Ellipse { a: 2.0, b: 1.2 }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rollgrasp_geometry::Curve;

    #[test]
    fn the_hands_are_the_papers() {
        let hand = figure6();
        assert!(matches!(hand.object, Shape::ClosedSpline(_)));
        assert!((hand.finger.perimeter() - 0.8 * std::f64::consts::PI).abs() < 1e-14);
        let hand = ellipse();
        assert!((hand.object.curvature(0.0) - 2.0 / (1.2 * 1.2)).abs() < 1e-12);
    }
}
