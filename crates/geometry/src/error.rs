//! The error type of the geometry layer.

use thiserror::Error;

/// Everything that can go wrong when a curve is built or queried.
///
/// Each variant names the value or point at fault so that a scene author can find it, and has a
/// stable machine-readable [`code`](GeometryError::code).
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum GeometryError {
    /// A size (radius, semi-axis, tolerance) is zero, negative or not finite.
    #[error("{what} must be a finite positive number, got {value}")]
    NonPositive {
        /// Which size, e.g. "Disk radius".
        what: &'static str,
        /// The offending value.
        value: f64,
    },
    /// A spline control point has a coordinate that is NaN or infinite.
    #[error("ClosedSpline point {index} is not finite: ({x}, {y})")]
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
    #[error("ClosedSpline points {first} and {second} coincide at ({x}, {y})")]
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
        "ClosedSpline points are listed clockwise (signed area {area}); list them counter-clockwise"
    )]
    Clockwise {
        /// Signed area enclosed by the curve (negative for clockwise).
        area: f64,
    },
    /// The curve's velocity (nearly) vanishes: a cusp or a stop.
    #[error(
        "ClosedSpline is not regular near parameter t = {t:.4} (between points {from} and {to}): speed {speed:.3e}"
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
    /// The curve crosses itself.
    #[error(
        "ClosedSpline intersects itself: the piece between points {piece_a} and {next_a} crosses the piece between points {piece_b} and {next_b} near ({x:.4}, {y:.4})"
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
    #[error("arc-length reparameterization did not reach {tolerance:e} near parameter t = {t}")]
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
        "polygon tolerance {tolerance:e} is unusable for this curve (about {vertices:.0} vertices)"
    )]
    ToleranceTooSmall {
        /// The requested tolerance.
        tolerance: f64,
        /// The number of vertices it would need (or had when it gave up).
        vertices: f64,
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
    /// | `SelfIntersecting` | `self_intersecting` |
    /// | `ArcLength` | `arc_length` |
    /// | `ContinuumOfAntipodalPairs` | `continuum_of_antipodal_pairs` |
    /// | `ToleranceTooSmall` | `tolerance_too_small` |
    /// | `NonFinite` | `non_finite` |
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
            GeometryError::SelfIntersecting { .. } => "self_intersecting",
            GeometryError::ArcLength { .. } => "arc_length",
            GeometryError::ContinuumOfAntipodalPairs => "continuum_of_antipodal_pairs",
            GeometryError::ToleranceTooSmall { .. } => "tolerance_too_small",
            GeometryError::NonFinite { .. } => "non_finite",
        }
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
                | GeometryError::SelfIntersecting { .. }
                | GeometryError::ArcLength { .. }
                | GeometryError::ContinuumOfAntipodalPairs
                | GeometryError::ToleranceTooSmall { .. }
                | GeometryError::NonFinite { .. } => {}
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
