//! The error type of the geometry layer.

use thiserror::Error;

/// Everything that can go wrong when a curve is built or queried.
///
/// Each variant names the value or point at fault so that a scene author can find it.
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
    /// The points run clockwise; the contract requires counter-clockwise order.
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
