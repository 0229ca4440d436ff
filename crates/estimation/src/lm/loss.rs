//! Robust loss functions `rho(s)` of the squared residual `s = r^2`.

use super::LmError;

/// How each squared residual `s = r_i^2` enters the cost `C(x) = sum_i rho(r_i^2)`.
///
/// Every loss satisfies `rho(s) ~ s` for small `s`, so with small residuals all losses give the
/// same cost as [`Loss::Squared`], which is the plain `sum r_i^2` of the cost convention (no
/// factor one half). The robust losses grow more slowly for large residuals, which limits the
/// pull of outliers.
///
/// The solver handles a robust loss by iteratively reweighted least squares: at each iterate,
/// row `i` of the Jacobian and residual `i` are scaled by `sqrt(rho'(s_i))`. This is the Triggs
/// correction of Ceres for losses with `rho'' <= 0`, which both robust losses here are; the full
/// correction would add a term in `rho''` that can make the Gauss-Newton matrix indefinite, and
/// Ceres drops it in that case too.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Loss {
    /// `rho(s) = s`: ordinary least squares.
    #[default]
    Squared,
    /// Huber: `rho(s) = s` for `|r| <= delta`, `2 delta |r| - delta^2` beyond (linear growth).
    Huber {
        /// Residual magnitude where the loss turns from quadratic to linear (positive).
        delta: f64,
    },
    /// Cauchy (Lorentzian): `rho(s) = scale^2 ln(1 + s / scale^2)` (logarithmic growth).
    Cauchy {
        /// Residual magnitude where the loss starts to flatten (positive).
        scale: f64,
    },
}

impl Loss {
    /// `rho(r^2)`, the contribution of one residual `r` to the cost.
    #[must_use]
    pub fn cost(&self, r: f64) -> f64 {
        let s = r * r;
        match *self {
            Loss::Squared => s,
            Loss::Huber { delta } => {
                let a = r.abs();
                if a <= delta {
                    s
                } else {
                    2.0 * delta * a - delta * delta
                }
            }
            Loss::Cauchy { scale } => {
                let c2 = scale * scale;
                c2 * (s / c2).ln_1p()
            }
        }
    }

    /// `rho'(r^2)`, the IRLS weight of residual `r` (1 for small residuals, less for large).
    #[must_use]
    pub fn weight(&self, r: f64) -> f64 {
        match *self {
            Loss::Squared => 1.0,
            Loss::Huber { delta } => {
                let a = r.abs();
                if a <= delta { 1.0 } else { delta / a }
            }
            Loss::Cauchy { scale } => 1.0 / (1.0 + (r / scale) * (r / scale)),
        }
    }

    pub(crate) fn validate(&self) -> Result<(), LmError> {
        let (setting, value) = match *self {
            Loss::Squared => return Ok(()),
            Loss::Huber { delta } => ("Huber delta", delta),
            Loss::Cauchy { scale } => ("Cauchy scale", scale),
        };
        if value.is_finite() && value > 0.0 {
            Ok(())
        } else {
            Err(LmError::InvalidConfig {
                setting,
                value,
                reason: "must be positive and finite",
            })
        }
    }
}
