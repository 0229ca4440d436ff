//! Named tolerances, so that a suite says which kind of agreement it expects.

/// Agreement up to the rounding of a few dozen floating-point operations on values of order
/// one: what "exact" means for a closed form or for equation (10) on the exact path.
pub const ROUNDING: f64 = 1e-12;

/// The arc-length tables' documented accuracy relative to the perimeter (round trip
/// `|S(t(s)) - s| < 1e-13 L`), with room for a few operations on top.
pub const ARC_LENGTH_RELATIVE: f64 = 1e-12;

/// A localization on noise-free data that found the truth: the solver's convergence on the
/// position, as a fraction of the perimeter.
pub const LOCALIZED_RELATIVE: f64 = 1e-8;
