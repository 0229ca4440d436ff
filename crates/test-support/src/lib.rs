//! # rollgrasp-test-support: the set-up every layer's tests share
//!
//! Tests and benches of every crate build the same hands (the paper's Figure 6, an ellipse),
//! draw from the same seeded generators and compare with the same tolerances. They are written
//! once here, so that a change to the Figure 6 object or to a tolerance reaches every suite.
//! It depends on the geometry layer only, so that any crate can take it as a
//! dev-dependency; generators that need a higher layer live in that layer's own tests.
//!
//! Not published: a test helper may panic on an input the test itself got wrong.
//!
//! ## Example
//!
//! ```
//! use rollgrasp_geometry::Curve;
//! use rollgrasp_test_support::{hands, tolerance};
//!
//! let hand = hands::figure6();
//! let l = hand.object.perimeter();
//! let lap = hand.object.total_curvature(0.0, l);
//! assert!((lap - std::f64::consts::TAU).abs() < tolerance::ROUNDING);
//! ```

#![deny(missing_docs)]

pub mod hands;
pub mod random;
pub mod tolerance;
