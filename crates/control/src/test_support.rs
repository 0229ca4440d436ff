//! The hands this crate's unit tests, integration tests and benches roll on, written once.
//!
//! The unit tests include it as `crate::test_support` (under `cfg(test)`); `tests/` and
//! `benches/` include the same file with `#[path = "../src/test_support.rs"] mod test_support;`,
//! since they cannot see a `cfg(test)` module of the library. It names every crate, this one
//! included, by its public path (`lib.rs` makes `rollgrasp_control` name the crate itself in
//! its unit tests), so it compiles the same way in all three places.

// Each includer uses only part of it.
#![allow(dead_code)]

use rollgrasp_control::ContactEstimate;
use rollgrasp_geometry::Hand;
use rollgrasp_geometry::{FIGURE6_POINTS, Shape, ShapeSpec};

/// Contacts on the [`figure6`] hand away from every antipodal pair, so that a plan from them
/// has somewhere to roll: the start of the laws' tests and of the benches.
pub const FIGURE6_CONTACTS: ContactEstimate = ContactEstimate {
    u: 1.9,
    u_bar: 0.7,
    s: 3.1,
    s_bar: 8.0,
};

/// Builds a shape the test knows to be valid; a failure is a bug in the test.
pub fn shape(spec: ShapeSpec) -> Shape {
    spec.build().unwrap_or_else(|e| panic!("{e}"))
}

/// Two disk fingers of radius 0.4 (the paper's Figure 6 fingers) on `object`.
pub fn disk_hand(object: Shape) -> Hand {
    let d = shape(ShapeSpec::Disk { radius: 0.4 });
    Hand {
        object,
        finger: d.clone(),
        finger_bar: d,
    }
}

/// The paper's Figure 6 hand: the concave spline object and two disks of radius 0.4.
pub fn figure6() -> Hand {
    disk_hand(shape(ShapeSpec::ClosedSpline {
        points: FIGURE6_POINTS.to_vec(),
    }))
}
