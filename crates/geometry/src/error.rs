//! The error type of the geometry layer.

use thiserror::Error;

/// A number as messages print it: plainly (`0.4`, `-2`, `NaN`, `inf`) in the range people
/// write by hand, `1e-4 <= |x| < 1e6` or zero, and otherwise in short scientific notation
/// (`1.000e-300`), never as a 300-digit decimal. A precision (`{:.4}`) applies to the plain
/// form.
///
/// ```
/// use rollgrasp_geometry::Short;
/// assert_eq!(Short(-0.4).to_string(), "-0.4");
/// assert_eq!(Short(1e-300).to_string(), "1.000e-300");
/// assert_eq!(Short(2.5e8).to_string(), "2.500e8");
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Short(pub f64);

impl std::fmt::Display for Short {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let x = self.0;
        let magnitude = x.abs();
        if !x.is_finite() || x == 0.0 || (1e-4..1e6).contains(&magnitude) {
            match f.precision() {
                Some(digits) => write!(f, "{x:.digits$}"),
                None => write!(f, "{x}"),
            }
        } else {
            write!(f, "{x:.3e}")
        }
    }
}

/// Everything that can go wrong when a curve is built or queried.
///
/// Each variant names the value or point at fault so that a scene author can find it, and has a
/// stable machine-readable [`code`](GeometryError::code).
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum GeometryError {
    /// A size (radius, semi-axis, tolerance) is zero, negative or not finite.
    #[error("{what} must be a finite positive number, got {}", Short(*.value))]
    NonPositive {
        /// Which size, e.g. "Disk radius".
        what: &'static str,
        /// The offending value.
        value: f64,
    },
    /// A spline control point has a coordinate that is NaN or infinite.
    #[error("ClosedSpline point {index} is not finite: ({}, {})", Short(*.x), Short(*.y))]
    NonFinitePoint {
        /// Zero-based index of the point in the list.
        index: usize,
        /// Its x coordinate.
        x: f64,
        /// Its y coordinate.
        y: f64,
    },
    /// Fewer than three distinct spline points.
    #[error("ClosedSpline needs at least 3 points, got {count}")]
    TooFewPoints {
        /// Number of points after dropping a repeated closing point.
        count: usize,
    },
    /// More spline points than [`ClosedSpline::MAX_POINTS`](crate::ClosedSpline::MAX_POINTS):
    /// the self-intersection check grows with the square of the count.
    #[error("ClosedSpline has {count} points; at most {max} are supported")]
    TooManyPoints {
        /// Number of points given.
        count: usize,
        /// The largest number accepted.
        max: usize,
    },
    /// Two consecutive spline points coincide, which makes the curve stop or loop.
    #[error("ClosedSpline points {first} and {second} coincide at ({}, {})", Short(*.x), Short(*.y))]
    DuplicatePoint {
        /// Index of the first of the two points.
        first: usize,
        /// Index of the second (wraps to 0 after the last).
        second: usize,
        /// x coordinate of the repeated point.
        x: f64,
        /// y coordinate of the repeated point.
        y: f64,
    },
    /// The points run clockwise; every curve runs counter-clockwise (its inward normal is the
    /// tangent turned left, its curvature positive where it is convex).
    #[error(
        "ClosedSpline points are listed clockwise (signed area {:.4}); list them counter-clockwise", Short(*.area)
    )]
    Clockwise {
        /// Signed area enclosed by the curve (negative for clockwise).
        area: f64,
    },
    /// The curve's velocity (nearly) vanishes: a cusp or a stop.
    #[error(
        "ClosedSpline's outline nearly stops and turns back between points {from} and {to} (a cusp); move those points so the outline passes through them smoothly, without doubling back"
    )]
    NotRegular {
        /// Spline parameter where the speed is smallest.
        t: f64,
        /// Index of the point that starts the piece.
        from: usize,
        /// Index of the point that ends the piece.
        to: usize,
        /// The speed |c'(t)| found there.
        speed: f64,
    },
    /// The outline bends so sharply for its size between two points that its length cannot be
    /// measured to the table's accuracy there.
    #[error(
        "ClosedSpline's outline bends too sharply for its size between points {from} and {to} to be measured along its length; move those points so the outline turns there more gently (a point almost on the line through its neighbours, or points crowded together, make such a bend)"
    )]
    SharpBend {
        /// Index of the point that starts the piece.
        from: usize,
        /// Index of the point that ends the piece.
        to: usize,
    },
    /// All the points lie on one line: the outline encloses no area.
    #[error(
        "ClosedSpline's {count} points lie on one line (or nearly), so the outline through them encloses no area; an object's outline must go around it"
    )]
    Collinear {
        /// Number of points.
        count: usize,
    },
    /// The curve crosses itself.
    #[error(
        "ClosedSpline intersects itself: the piece between points {piece_a} and {next_a} crosses the piece between points {piece_b} and {next_b} near ({:.4}, {:.4})", Short(*.x), Short(*.y)
    )]
    SelfIntersecting {
        /// First crossing piece (start point index).
        piece_a: usize,
        /// Its end point index.
        next_a: usize,
        /// Second crossing piece (start point index).
        piece_b: usize,
        /// Its end point index.
        next_b: usize,
        /// Approximate x of the crossing.
        x: f64,
        /// Approximate y of the crossing.
        y: f64,
    },
    /// The arc-length table could not reach its accuracy (pathological curve).
    #[error(
        "the curve bends too sharply for its size near parameter t = {t:.4} to be measured along its length to {tolerance:.3e}; smooth it there (a ClosedSpline: move its points apart)"
    )]
    ArcLength {
        /// The target accuracy.
        tolerance: f64,
        /// Where it failed.
        t: f64,
    },
    /// A disk has a continuum of antipodal pairs, so no finite list exists.
    #[error(
        "a disk has a continuum of antipodal pairs (every diameter): there is no finite list to report"
    )]
    ContinuumOfAntipodalPairs,
    /// A polygon tolerance so fine that the polygon would need too many vertices, or that could
    /// not be made fine enough to separate two close parts of the curve.
    #[error(
        "the shapes' sizes are too far apart to check for collisions: outlining the object to {} takes about {} vertices (at most about 1e6); make the finger and the object closer in size or the object's curvature less extreme", Short(*.tolerance), Short(*.vertices)
    )]
    ToleranceTooSmall {
        /// The requested tolerance.
        tolerance: f64,
        /// The number of vertices it would need (or had when it gave up).
        vertices: f64,
    },
    /// A size or a proportion outside the range the arc-length table and the polygons are
    /// accurate in: an axis, a radius or a spline's extent beyond `1e-100 ..= 1e100`, or an
    /// ellipse more elongated than 1000 to 1.
    #[error("{what} is {}; {allowed}", Short(*.value))]
    OutOfRange {
        /// Which size or proportion, e.g. "Ellipse semi-axis a" or "Ellipse axis ratio".
        what: &'static str,
        /// Its value.
        value: f64,
        /// The supported range, in words.
        allowed: &'static str,
    },
    /// A query received a non-finite argument.
    #[error("{what} must be finite, got {value}")]
    NonFinite {
        /// Which argument.
        what: &'static str,
        /// The value.
        value: f64,
    },
}

impl GeometryError {
    /// A stable, machine-readable name of the variant, in snake case, for tables and JSON:
    ///
    /// | variant | code |
    /// |---|---|
    /// | `NonPositive` | `non_positive` |
    /// | `NonFinitePoint` | `non_finite_point` |
    /// | `TooFewPoints` | `too_few_points` |
    /// | `TooManyPoints` | `too_many_points` |
    /// | `DuplicatePoint` | `duplicate_point` |
    /// | `Clockwise` | `clockwise` |
    /// | `NotRegular` | `not_regular` |
    /// | `Collinear` | `collinear` |
    /// | `SharpBend` | `sharp_bend` |
    /// | `SelfIntersecting` | `self_intersecting` |
    /// | `ArcLength` | `arc_length` |
    /// | `ContinuumOfAntipodalPairs` | `continuum_of_antipodal_pairs` |
    /// | `ToleranceTooSmall` | `tolerance_too_small` |
    /// | `NonFinite` | `non_finite` |
    /// | `OutOfRange` | `out_of_range` |
    ///
    /// A code never changes once given; a new variant gets a new code.
    pub fn code(&self) -> &'static str {
        match self {
            GeometryError::NonPositive { .. } => "non_positive",
            GeometryError::NonFinitePoint { .. } => "non_finite_point",
            GeometryError::TooFewPoints { .. } => "too_few_points",
            GeometryError::TooManyPoints { .. } => "too_many_points",
            GeometryError::DuplicatePoint { .. } => "duplicate_point",
            GeometryError::Clockwise { .. } => "clockwise",
            GeometryError::NotRegular { .. } => "not_regular",
            GeometryError::Collinear { .. } => "collinear",
            GeometryError::SharpBend { .. } => "sharp_bend",
            GeometryError::SelfIntersecting { .. } => "self_intersecting",
            GeometryError::ArcLength { .. } => "arc_length",
            GeometryError::ContinuumOfAntipodalPairs => "continuum_of_antipodal_pairs",
            GeometryError::ToleranceTooSmall { .. } => "tolerance_too_small",
            GeometryError::NonFinite { .. } => "non_finite",
            GeometryError::OutOfRange { .. } => "out_of_range",
        }
    }
}

/// Rejects a positive size outside `1e-100 ..= 1e100`: squares and curvatures of such sizes
/// stay far from overflow and underflow, and the tables' tolerances (relative to the size)
/// stay representable.
pub(crate) fn check_size(what: &'static str, value: f64) -> Result<(), GeometryError> {
    if (1e-100..=1e100).contains(&value) {
        Ok(())
    } else {
        Err(GeometryError::OutOfRange {
            what,
            value,
            allowed: "sizes from 1e-100 to 1e100 are supported",
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeSet;

    /// One value of every variant; the match makes a new variant a compile error here, so it
    /// cannot be added without a code and a place in the distinctness test.
    fn one_of_each() -> Vec<GeometryError> {
        let all = vec![
            GeometryError::NonPositive {
                what: "Disk radius",
                value: 0.0,
            },
            GeometryError::NonFinitePoint {
                index: 0,
                x: f64::NAN,
                y: 0.0,
            },
            GeometryError::TooFewPoints { count: 2 },
            GeometryError::TooManyPoints {
                count: 10_001,
                max: 10_000,
            },
            GeometryError::DuplicatePoint {
                first: 1,
                second: 2,
                x: 0.0,
                y: 0.0,
            },
            GeometryError::Clockwise { area: -1.0 },
            GeometryError::NotRegular {
                t: 0.5,
                from: 0,
                to: 1,
                speed: 0.0,
            },
            GeometryError::Collinear { count: 3 },
            GeometryError::SharpBend { from: 1, to: 2 },
            GeometryError::SelfIntersecting {
                piece_a: 0,
                next_a: 1,
                piece_b: 2,
                next_b: 3,
                x: 0.0,
                y: 0.0,
            },
            GeometryError::ArcLength {
                tolerance: 1e-13,
                t: 0.0,
            },
            GeometryError::ContinuumOfAntipodalPairs,
            GeometryError::ToleranceTooSmall {
                tolerance: 1e-300,
                vertices: 1e150,
            },
            GeometryError::NonFinite {
                what: "position",
                value: f64::NAN,
            },
            GeometryError::OutOfRange {
                what: "Ellipse axis ratio",
                value: 1e12,
                allowed: "at most 1000 is supported",
            },
        ];
        for e in &all {
            match e {
                GeometryError::NonPositive { .. }
                | GeometryError::NonFinitePoint { .. }
                | GeometryError::TooFewPoints { .. }
                | GeometryError::TooManyPoints { .. }
                | GeometryError::DuplicatePoint { .. }
                | GeometryError::Clockwise { .. }
                | GeometryError::NotRegular { .. }
                | GeometryError::Collinear { .. }
                | GeometryError::SharpBend { .. }
                | GeometryError::SelfIntersecting { .. }
                | GeometryError::ArcLength { .. }
                | GeometryError::ContinuumOfAntipodalPairs
                | GeometryError::ToleranceTooSmall { .. }
                | GeometryError::NonFinite { .. }
                | GeometryError::OutOfRange { .. } => {}
            }
        }
        all
    }

    #[test]
    fn every_variant_has_its_own_snake_case_code() {
        let all = one_of_each();
        let codes: BTreeSet<&str> = all.iter().map(GeometryError::code).collect();
        assert_eq!(codes.len(), all.len(), "{codes:?}");
        for code in codes {
            assert!(
                !code.is_empty()
                    && code.chars().all(|c| c.is_ascii_lowercase() || c == '_')
                    && !code.starts_with('_')
                    && !code.ends_with('_'),
                "{code}"
            );
        }
        assert_eq!(
            GeometryError::TooFewPoints { count: 2 }.code(),
            "too_few_points"
        );
    }
}
