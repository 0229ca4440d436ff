//! # rollgrasp-geometry: closed planar curves in arc length
//!
//! The bottom layer of rollgrasp. Everything above it (rolling kinematics, localization,
//! control, simulation) talks about boundaries through the [`Curve`] trait: a closed, simple,
//! regular, C2 curve, oriented counter-clockwise, addressed by **arc-length position** `s`
//! (periodic with the perimeter `L`). It gives the point, the unit tangent `T`, the inward normal
//! `N = rot90(T)`, the signed curvature (positive where convex), the *unwrapped* tangent angle
//! `phi(s)` with `phi(s + L) = phi(s) + 2 pi`, and the total curvature
//! `Phi(a, b) = phi(b) - phi(a)` for any reals `a`, `b` (the paper's section 3.1).
//!
//! The shapes are [`Disk`] (closed form), [`Ellipse`] and [`ClosedSpline`] (arc-length tables,
//! see below). [`ShapeSpec`] is their serde form, as scene files write them in RON
//! (`Disk(radius: 0.4)`), and [`Shape`] the validated runtime enum. [`Hand`] holds the three
//! boundaries of a two-finger hand and [`Finger`] names its fingers. Errors are
//! [`GeometryError`]s, each with a stable [`code`](GeometryError::code).
//!
//! ## Arc length
//!
//! Ellipses and splines have no closed-form arc length. Each builds, once, a table of pieces
//! (module `arclen`): on each piece the speed is a 32-term Chebyshev series integrated exactly,
//! the inverse map `t(s)` and the tangent angle `phi(s)` are 16-term series. A piece is accepted
//! only when the round trip `|S(t(s)) - s|` is below `1e-13 L` at its test points, the speed
//! series matches the true speed and the angle series the exact angle (to 2e-14 rad);
//! otherwise it is halved. A query is a bucket lookup and two short polynomial evaluations, no
//! integration and no `atan2`; the pieces are pinned to join exactly, so one lap of `phi` is
//! `2 pi` up to one rounding.
//!
//! ## Shape queries
//!
//! [`ShapeQuery`] wraps a shape for parry2d: [`polygonize`] inscribes a polygon whose edges stay
//! within a given tolerance of the curve (sagitta `k h^2 / 8`, edges split until measured and
//! estimated deviations are within it), kept as a parry `Polyline` (BVH) and, for convex
//! curves, a `ConvexPolygon`. Point queries ([`ShapeQuery::signed_distance`],
//! [`ShapeQuery::closest_position`]) project onto the polygon and then take Newton steps on the
//! exact curve, so they are the exact curve's answer. Distances, intersection tests and
//! [`ShapeQuery::penetration`] between posed shapes start from parry and refine on the exact
//! curves the same way.
//!
//! ## Antipodal pairs
//!
//! [`antipodal_pairs`] finds every pair whose inward normals are opposite and lie along the
//! chord (paper section 4, footnote 2). The curve is cut at its inflection points into pieces
//! on which the tangent angle is monotone; for each pair of pieces and each lap count, the
//! *parallel-tangent partners* `phi(s_bar) = phi(s) + pi (mod 2 pi)` form one branch, along
//! which the chord condition `T(s) . (p(s_bar) - p(s)) = 0` is sampled wherever either point
//! crosses a grid node (spacing set so the tangent turns at most 0.05 rad per cell), and each
//! sign change is polished by Newton's method on both conditions. Non-convex curves lose no
//! pair this way (a pair can only be missed where two pairs are about to merge);
//! its documentation gives the details. A disk's continuum of pairs is an error.
//!
//! ## Design
//!
//! Geometry knows nothing about time, motion, solvers or files beyond the shape description.
//! Vectors are nalgebra 0.34 (the version parry2d-f64 0.25 is built on).
//!
//! ## Example
//!
//! ```
//! use rollgrasp_geometry::{Curve, ShapeSpec};
//!
//! let ellipse = ShapeSpec::Ellipse { a: 2.0, b: 1.0 }.build()?;
//! let l = ellipse.perimeter();
//! // One lap of the tangent is a full turn, whatever the shape.
//! assert!((ellipse.total_curvature(0.3, 0.3 + l) - std::f64::consts::TAU).abs() < 1e-12);
//! // At the end of the major axis the curvature is a / b^2.
//! assert!((ellipse.curvature(0.0) - 2.0).abs() < 1e-12);
//! # Ok::<(), rollgrasp_geometry::GeometryError>(())
//! ```

#![deny(missing_docs)]

mod antipodal;
mod arclen;
mod bounds;
mod cheb;
mod curve;
mod disk;
mod ellipse;
mod error;
mod hand;
mod query;
mod shape;
mod spline;

pub use antipodal::{AntipodalPair, antipodal_pairs};
pub use curve::{Curve, CurvePoint, cross, periodic_distance, rot90, shortest_step, wrap};
pub use disk::Disk;
pub use ellipse::Ellipse;
pub use error::{GeometryError, Short};
pub use hand::{Finger, Hand, contact_pose};
pub use query::{Polygon, ShapeQuery, polygonize};
pub use shape::{Shape, ShapeSpec};
pub use spline::ClosedSpline;

/// The 12-point spline of the paper's Figure 6 object, as the fixtures use it.
pub const FIGURE6_POINTS: [(f64, f64); 12] = [
    (2.01, 0.0),
    (1.642, 0.948),
    (0.713, 1.234),
    (0.0, 1.095),
    (-0.622, 1.078),
    (-1.372, 0.792),
    (-1.65, 0.0),
    (-1.242, -0.717),
    (-0.623, -1.078),
    (0.0, -1.245),
    (0.713, -1.234),
    (1.512, -0.873),
];
