//! # rollgrasp: find and grasp a planar curved object by rolling two fingers on it
//!
//! This crate is the facade of the rollgrasp layers: nothing but re-exports, so that one
//! dependency gives the whole library and nothing of the command line (which is the
//! `rollgrasp-cli` crate). Each layer is re-exported under a short name:
//!
//! * [`geometry`]: closed planar curves in arc length (disks, ellipses, closed splines),
//!   curvature, tangent angle, total curvature, shape queries, antipodal pairs.
//! * [`kinematics`]: two fingers rolling on the object (the paper's equations 4 to 10), exact
//!   configurations and the integrated path, with contact and collision checks.
//! * [`estimation`]: Levenberg-Marquardt and finger localization from tactile data
//!   (equations 11 and 12).
//! * [`control`]: planning and rolling to an antipodal grasp.
//! * [`sim`]: scene files, simulated sensors, measurement and truth files, the whole procedure.
//! * `study` (with the `study` feature): the Monte Carlo study over random scenes.
//!
//! The layers depend on each other in that order only (geometry knows nothing of motion,
//! kinematics nothing of files), and none of them, nor this crate, pulls in the command line's
//! dependencies: `cargo xtask layers` checks both in CI. A project that needs only some layers
//! depends on those crates directly (`rollgrasp-geometry`, `rollgrasp-estimation`, ...).
//!
//! ## Example
//!
//! ```
//! use rollgrasp::geometry::{Curve, ShapeSpec};
//!
//! let disk = ShapeSpec::Disk { radius: 0.4 }.build()?;
//! assert!((disk.perimeter() - 0.8 * std::f64::consts::PI).abs() < 1e-12);
//! # Ok::<(), rollgrasp::geometry::GeometryError>(())
//! ```

#![deny(missing_docs)]

pub use rollgrasp_control as control;
pub use rollgrasp_estimation as estimation;
pub use rollgrasp_geometry as geometry;
pub use rollgrasp_kinematics as kinematics;
pub use rollgrasp_sim as sim;
#[cfg(feature = "study")]
pub use rollgrasp_study as study;

/// The README's examples, compiled and run as doctests of this crate so that the front page
/// cannot drift from the library.
#[doc = include_str!("../../../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;
