//! Whether two contacts hold the object: the grasp check after the rolling.

use crate::error::{ControlError, finite, positive};
use rollgrasp_geometry::{Curve, Shape};
use serde::{Deserialize, Serialize};

/// Tolerances of the grasp check (optional scene fields, with these defaults).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GraspCheckOptions {
    /// Coulomb friction coefficient at the contacts (default 0.5): the friction cone's
    /// half-angle is `atan(mu)`.
    pub mu: f64,
    /// Largest angle, radians, by which the two inward normals may miss being exactly
    /// opposite (default 5 degrees).
    pub normal_tolerance: f64,
}

impl Default for GraspCheckOptions {
    fn default() -> GraspCheckOptions {
        GraspCheckOptions {
            mu: 0.5,
            normal_tolerance: 5f64.to_radians(),
        }
    }
}

/// The outcome of [`check_grasp`], with every number it was decided on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GraspCheck {
    /// True when the normals are opposite within the tolerance and the chord lies inside both
    /// friction cones.
    pub holds: bool,
    /// The angle between the inward normal at `s` and the reversed inward normal at `s_bar`,
    /// radians (0 for an exactly antipodal pair).
    pub normal_angle_error: f64,
    /// The tolerance it was compared with, radians.
    pub normal_tolerance: f64,
    /// The angle between the chord and the inward normal at each contact, radians (the chord
    /// taken from that contact towards the other).
    pub cone_angles: (f64, f64),
    /// The friction cone's half-angle `atan(mu)`, radians.
    pub friction_limit: f64,
    /// The friction coefficient.
    pub mu: f64,
    /// The distance between the two contact points.
    pub width: f64,
    /// In words: what holds or what fails.
    pub reason: String,
}

/// Checks a two-finger grasp at object positions `s` and `s_bar`.
///
/// Two point contacts with friction hold a planar object (force closure) when the segment
/// joining them lies inside both friction cones; the normal test adds the paper's antipodal
/// condition that the two normals be (nearly) opposite. Squeezing acts along the chord, so the
/// chord must point into the object at both ends, which is what the cone angles measure.
///
/// Errors: non-finite positions, a non-positive `mu` or tolerance.
pub fn check_grasp(
    object: &Shape,
    s: f64,
    s_bar: f64,
    options: &GraspCheckOptions,
) -> Result<GraspCheck, ControlError> {
    finite("grasp position s", s, 0.0)?;
    finite("grasp position s_bar", s_bar, 0.0)?;
    positive("grasp.mu", options.mu)?;
    positive("grasp.normal_tolerance", options.normal_tolerance)?;
    let p = object.eval(s);
    let q = object.eval(s_bar);
    let (n1, n2) = (p.normal(), q.normal());
    let chord = q.point - p.point;
    let width = chord.norm();
    let angle = |a: nalgebra::Vector2<f64>, b: nalgebra::Vector2<f64>| {
        rollgrasp_geometry::cross(a, b).atan2(a.dot(&b)).abs()
    };
    let normal_angle_error = angle(n1, -n2);
    let friction_limit = options.mu.atan();
    let cone_angles = if width > 0.0 {
        (angle(n1, chord), angle(n2, -chord))
    } else {
        // Coincident contacts cannot squeeze anything.
        (std::f64::consts::PI, std::f64::consts::PI)
    };
    let normals_ok = normal_angle_error <= options.normal_tolerance;
    let cones_ok = cone_angles.0 <= friction_limit && cone_angles.1 <= friction_limit;
    let holds = normals_ok && cones_ok;
    let deg = |x: f64| x.to_degrees();
    let reason = format!(
        "normals {} opposite within {:.2} deg ({:.3} deg off); chord {} both friction cones \
         of half-angle {:.2} deg (mu = {}): {:.3} and {:.3} deg from the normals",
        if normals_ok { "are" } else { "are NOT" },
        deg(options.normal_tolerance),
        deg(normal_angle_error),
        if cones_ok { "inside" } else { "NOT inside" },
        deg(friction_limit),
        options.mu,
        deg(cone_angles.0),
        deg(cone_angles.1),
    );
    Ok(GraspCheck {
        holds,
        normal_angle_error,
        normal_tolerance: options.normal_tolerance,
        cone_angles,
        friction_limit,
        mu: options.mu,
        width,
        reason,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rollgrasp_geometry::ShapeSpec;

    fn ellipse() -> Shape {
        ShapeSpec::Ellipse { a: 2.0, b: 1.0 }
            .build()
            .unwrap_or_else(|e| panic!("{e}"))
    }

    #[test]
    fn ellipse_axes_hold_and_a_skewed_pair_does_not() {
        let e = ellipse();
        let l = e.perimeter();
        let opts = GraspCheckOptions::default();
        for (s, sb) in [(0.0, 0.5 * l), (0.25 * l, 0.75 * l)] {
            let g = check_grasp(&e, s, sb, &opts).unwrap_or_else(|e| panic!("{e}"));
            assert!(g.holds, "{}", g.reason);
            assert!(
                g.normal_angle_error < 1e-9 && g.cone_angles.0 < 1e-9 && g.cone_angles.1 < 1e-9
            );
        }
        // Moving one end along the boundary tilts the chord out of the cone gradually.
        let g = check_grasp(&e, 0.0, 0.5 * l + 0.3, &opts).unwrap_or_else(|e| panic!("{e}"));
        assert!(g.normal_angle_error > 0.0 && g.cone_angles.1 > 0.0);
        let far = check_grasp(&e, 0.0, 0.5 * l + 1.2, &opts).unwrap_or_else(|e| panic!("{e}"));
        assert!(!far.holds, "{}", far.reason);
        // Two neighbouring points: the chord is tangent-like, far outside both cones.
        let near = check_grasp(&e, 1.0, 1.1, &opts).unwrap_or_else(|e| panic!("{e}"));
        assert!(!near.holds && near.cone_angles.0 > 1.0);
    }

    #[test]
    fn friction_decides_a_pair_whose_normals_pass() {
        let e = ellipse();
        let l = e.perimeter();
        let loose = GraspCheckOptions {
            mu: 0.5,
            normal_tolerance: 1.0,
        };
        let g = check_grasp(&e, 0.0, 0.5 * l + 0.2, &loose).unwrap_or_else(|e| panic!("{e}"));
        let frictionless = GraspCheckOptions {
            mu: 1e-6,
            ..loose.clone()
        };
        let h =
            check_grasp(&e, 0.0, 0.5 * l + 0.2, &frictionless).unwrap_or_else(|e| panic!("{e}"));
        assert!(g.cone_angles.1 < g.friction_limit, "{}", g.reason);
        assert!(!h.holds);
        assert!(check_grasp(&e, f64::NAN, 0.0, &loose).is_err());
        assert!(check_grasp(&e, 0.0, 1.0, &GraspCheckOptions { mu: -1.0, ..loose }).is_err());
    }
}
