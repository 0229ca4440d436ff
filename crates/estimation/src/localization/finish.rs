//! The finish of every strategy: the distinct minima, the answers that fit equally well, the
//! generalized least-squares estimate when the noise is known, the covariance, and the
//! warnings. The fused search has its own weighting and covariance but shares the rest.

use faer::MatRef;
use rollgrasp_geometry::{Curve, periodic_distance, wrap};

use super::noise::{Generalized, NoiseStructure, inverse_2x2};
use super::{
    Localization, LocalizationError, LocalizationProblem, LocalizationWarning, Localizer, Placement,
};
use crate::lm::{LmError, Report, covariance};

/// Two placements closer than this fraction of the perimeter (in both coordinates, the short
/// way round) are the same minimum found twice.
pub(super) const SAME_MINIMUM: f64 = 1e-6;
/// The same for a screened candidate (looser tolerances) against a polished answer.
pub(super) const SCREENED_SAME: f64 = 1e-3;
/// Per-equation cost below which two answers count as equally good even without noise: the
/// residuals are then at the level of the arc-length tables' rounding.
pub(crate) const COST_FLOOR_PER_EQUATION: f64 = 1e-16;
/// Answers whose cost exceeds the best by less than this many residual variances cannot be told
/// apart by the data (a likelihood-ratio test with one degree of freedom at about 95 %).
pub(crate) const INDISTINGUISHABLE_VARIANCES: f64 = 4.0;
/// Below this relative curvature spread the object is nearly a disk.
const NEARLY_CONSTANT: f64 = 0.05;
/// A finger whose object contact saw less than this fraction of the object's curvature spread
/// barely informs its own position.
const LITTLE_VARIATION: f64 = 0.05;
/// A 1-sigma uncertainty above this fraction of the perimeter means the answer is barely
/// determined.
const LARGE_UNCERTAINTY: f64 = 0.02;
/// Smallest over largest eigenvalue of `J^T J` below which the problem is unobservable.
const ILL_CONDITIONED: f64 = 1e-12;

impl Localizer {
    /// Sorting, deduplication, uncertainty and warnings, common to the strategies on equation
    /// (12).
    pub(super) fn finish(
        &mut self,
        problem: &mut LocalizationProblem<'_>,
        mut found: Vec<(Placement, Report)>,
        mut warnings: Vec<LocalizationWarning>,
        grid_size: Option<usize>,
    ) -> Result<Localization, LocalizationError> {
        let l = problem.perimeter();
        let (mut solutions, best_report) = distinct_solutions(&mut found, l);
        let mut best = best_of(&solutions);

        let (tolerance, residual_variance) = self.equivalence_tolerance(problem, &best);
        let equivalent = equally_good(&solutions, tolerance);
        if !self.options.noise.is_zero() {
            // With a known noise model, the equally good answers move to the generalized
            // least-squares estimate, which discounts the error that the shared readings u_0,
            // u_bar_0 put into every equation.
            for k in 0..equivalent.min(solutions.len()) {
                if let Some(p) = self.generalized(problem, &solutions[k])? {
                    solutions[k] = p;
                }
            }
            solutions.sort_by(|a, b| a.cost.total_cmp(&b.cost));
            best = best_of(&solutions);
        }
        solution_warnings(
            equivalent,
            problem.object(),
            best_report.as_ref(),
            &mut warnings,
        );

        let covariance = self.uncertainty(problem, &best, residual_variance, &mut warnings);
        let std = standard_deviations(covariance, l, &mut warnings);
        observability_warnings(problem, &best, &mut warnings);

        Ok(Localization {
            s0: best.s0,
            s0_bar: best.s0_bar,
            cost: best.cost,
            perimeter: l,
            solutions,
            equivalent,
            std,
            covariance,
            residual_variance,
            warnings,
            grid_size,
            reports: std::mem::take(&mut self.log),
            certificate: None,
        })
    }

    /// The generalized least-squares estimate from `p`: residuals weighted by their noise
    /// covariance at `p` ([`Generalized`]). `None` when that covariance is singular.
    fn generalized(
        &mut self,
        problem: &mut LocalizationProblem<'_>,
        p: &Placement,
    ) -> Result<Option<Placement>, LocalizationError> {
        let Some(structure) = NoiseStructure::new(problem, p.s0, p.s0_bar, &self.options.noise)
        else {
            return Ok(None);
        };
        let l = problem.perimeter();
        let start = [wrap(p.s0, l) + l, wrap(p.s0_bar, l) + l];
        // Newton's steps on the two placements (the shared readings' terms eliminated in
        // closed form); the general solver on all four unknowns where they fail.
        if let Some((x, report)) =
            crate::online::generalized_minimum(problem, start, &self.options.noise)
            && report.termination.is_converged()
        {
            self.log.push(report);
            let (s0, s0_bar) = (wrap(x[0], l), wrap(x[1], l));
            return Ok(Some(Placement {
                s0,
                s0_bar,
                cost: problem.cost(s0, s0_bar),
            }));
        }
        let mut x = [start[0], start[1], 0.0, 0.0];
        let mut generalized = Generalized::new(problem, structure);
        let report =
            self.options
                .solver
                .minimize_in_place(&mut generalized, &mut x, &mut self.ws)?;
        self.log.push(report);
        let (s0, s0_bar) = (wrap(x[0], l), wrap(x[1], l));
        Ok(Some(Placement {
            s0,
            s0_bar,
            cost: problem.cost(s0, s0_bar),
        }))
    }

    /// First-order covariance of the estimate. With a noise model it is `(J^T S^-1 J)^-1`,
    /// `S` the residual covariance of [`LocalizationProblem::residual_covariance`] (the
    /// residuals share `u_0`, so `S` is not diagonal): the covariance of the generalized
    /// least-squares estimate and the Cramer-Rao bound, from the factored `S`
    /// ([`NoiseStructure::information`]). Without, `sigma^2 (J^T J)^-1` with `sigma^2`
    /// estimated from the residuals.
    fn uncertainty(
        &self,
        problem: &LocalizationProblem<'_>,
        best: &Placement,
        residual_variance: f64,
        warnings: &mut Vec<LocalizationWarning>,
    ) -> Option<[[f64; 2]; 2]> {
        if !best.s0.is_finite() {
            return None;
        }
        let noise = &self.options.noise;
        if noise.is_zero() {
            let j = problem.jacobian_at(best.s0, best.s0_bar);
            return match inverse_information(j.as_ref()) {
                Ok(inv) => Some(scaled(inv, residual_variance)),
                Err(warning) => {
                    warnings.push(warning);
                    None
                }
            };
        }
        let information = NoiseStructure::new(problem, best.s0, best.s0_bar, noise)
            .and_then(|s| s.information(&problem.jacobian_rows(best.s0, best.s0_bar)));
        let Some(information) = information else {
            warnings.push(LocalizationWarning::IllConditioned { ratio: 0.0 });
            return None;
        };
        match invert_information(information) {
            Ok(inv) => Some(inv),
            Err(warning) => {
                warnings.push(warning);
                None
            }
        }
    }

    /// The cost margin within which answers count as equally good, and the residual variance
    /// behind it: from the noise model, or from the best cost when the model is zero.
    pub(super) fn equivalence_tolerance(
        &self,
        problem: &LocalizationProblem<'_>,
        best: &Placement,
    ) -> (f64, f64) {
        let n = problem.num_equations();
        let noise = &self.options.noise;
        let residual_variance = if noise.is_zero() {
            if n > 2 {
                best.cost / (n - 2) as f64
            } else {
                0.0
            }
        } else {
            problem.mean_residual_variance(best.s0, best.s0_bar, noise)
        };
        let tolerance =
            n as f64 * COST_FLOOR_PER_EQUATION + INDISTINGUISHABLE_VARIANCES * residual_variance;
        (tolerance, residual_variance)
    }
}

/// `(J^T J)^-1` for an `m x 2` Jacobian `j`, by the solver's SVD route ([`covariance`]: the
/// thin SVD of `J`, never `J^T J` formed and inverted), or the warning that `J^T J` is
/// (nearly) singular: its smallest over largest eigenvalue at most [`ILL_CONDITIONED`]. Every
/// covariance of the localization comes from here.
pub(super) fn inverse_information(
    j: MatRef<'_, f64>,
) -> Result<[[f64; 2]; 2], LocalizationWarning> {
    let ill = |ratio| LocalizationWarning::IllConditioned { ratio };
    let c = match covariance(j, 1.0) {
        Ok(c) => c,
        // The solver's ratio is of singular values, whose squares are the eigenvalues.
        Err(LmError::RankDeficient { ratio, .. }) => return Err(ill(ratio * ratio)),
        Err(_) => return Err(ill(f64::NAN)),
    };
    let inv = [[c[(0, 0)], c[(0, 1)]], [c[(1, 0)], c[(1, 1)]]];
    // The eigenvalues of (J^T J)^-1 are those of J^T J inverted: the same ratio.
    let ratio = eigenvalue_ratio(inv);
    if ratio.partial_cmp(&ILL_CONDITIONED) != Some(std::cmp::Ordering::Greater) {
        return Err(ill(ratio));
    }
    Ok(inv)
}

/// The smallest over the largest eigenvalue of a symmetric `2 x 2` matrix (0 when the largest
/// is not positive).
fn eigenvalue_ratio(m: [[f64; 2]; 2]) -> f64 {
    let (p, q, r) = (m[0][0], m[0][1], m[1][1]);
    let mean = 0.5 * (p + r);
    let root = (0.25 * (p - r) * (p - r) + q * q).sqrt();
    let (lmax, lmin) = (mean + root, mean - root);
    if lmax > 0.0 { lmin / lmax } else { 0.0 }
}

/// The inverse of a `2 x 2` information matrix, or the warning that it is (nearly) singular:
/// its smallest over largest eigenvalue at most [`ILL_CONDITIONED`].
pub(crate) fn invert_information(
    information: [[f64; 2]; 2],
) -> Result<[[f64; 2]; 2], LocalizationWarning> {
    let ratio = eigenvalue_ratio(information);
    if ratio.partial_cmp(&ILL_CONDITIONED) != Some(std::cmp::Ordering::Greater) {
        return Err(LocalizationWarning::IllConditioned { ratio });
    }
    inverse_2x2(information).ok_or(LocalizationWarning::IllConditioned { ratio })
}

/// `m` times `scale`, entry by entry.
pub(super) fn scaled(m: [[f64; 2]; 2], scale: f64) -> [[f64; 2]; 2] {
    m.map(|row| row.map(|v| v * scale))
}

/// Sorts `found` by cost and keeps one placement per distinct minimum (mod `l`), cheapest
/// first, with the report of the run that found the best; shared by every strategy.
pub(super) fn distinct_solutions(
    found: &mut [(Placement, Report)],
    l: f64,
) -> (Vec<Placement>, Option<Report>) {
    found.sort_by(|a, b| a.0.cost.total_cmp(&b.0.cost));
    let mut solutions: Vec<Placement> = Vec::with_capacity(found.len());
    let mut best_report = None;
    for (p, r) in found.iter() {
        if !solutions.iter().any(|q| same_place(p, q, l)) {
            if solutions.is_empty() {
                best_report = Some(*r);
            }
            solutions.push(*p);
        }
    }
    (solutions, best_report)
}

/// The cheapest of `solutions`. They are never empty (every strategy refines at least once:
/// the grid has at least its global minimum, and the band admits it), but a NaN placement
/// rather than a panic keeps that an invariant of the strategies, not of this function.
pub(super) fn best_of(solutions: &[Placement]) -> Placement {
    solutions.first().copied().unwrap_or(Placement {
        s0: f64::NAN,
        s0_bar: f64::NAN,
        cost: f64::NAN,
    })
}

/// How many of `solutions` (sorted, cheapest first) fit within `tolerance` of the best; at
/// least 1, so that the best always counts.
pub(super) fn equally_good(solutions: &[Placement], tolerance: f64) -> usize {
    let best = solutions.first().map_or(f64::NAN, |p| p.cost);
    solutions
        .iter()
        .take_while(|p| p.cost <= best + tolerance)
        .count()
        .max(1)
}

/// The warnings about the answer itself: several equally good ones, or a best one whose
/// solver run did not converge.
pub(super) fn solution_warnings(
    equivalent: usize,
    object: &rollgrasp_geometry::Shape,
    best_report: Option<&Report>,
    warnings: &mut Vec<LocalizationWarning>,
) {
    if equivalent > 1 {
        warnings.push(LocalizationWarning::Indistinguishable {
            count: equivalent,
            symmetry: crate::online::symmetry_order(object),
        });
    }
    if let Some(r) = best_report
        && !r.termination.is_converged()
    {
        warnings.push(LocalizationWarning::NotConverged {
            reason: r.termination.to_string(),
        });
    }
}

/// The 1-sigma uncertainties from a covariance, with a warning when either exceeds
/// [`LARGE_UNCERTAINTY`] of the perimeter `l`.
pub(super) fn standard_deviations(
    covariance: Option<[[f64; 2]; 2]>,
    l: f64,
    warnings: &mut Vec<LocalizationWarning>,
) -> Option<(f64, f64)> {
    let std = covariance.map(|c| (c[0][0].sqrt(), c[1][1].sqrt()));
    if let Some((a, b)) = std
        && a.max(b) > LARGE_UNCERTAINTY * l
    {
        warnings.push(LocalizationWarning::LargeUncertainty {
            std: a.max(b),
            perimeter: l,
        });
    }
    std
}

/// Two placements are the same minimum found twice (mod `l`).
pub(super) fn same_place(p: &Placement, q: &Placement, l: f64) -> bool {
    periodic_distance(p.s0, q.s0, l) <= SAME_MINIMUM * l
        && periodic_distance(p.s0_bar, q.s0_bar, l) <= SAME_MINIMUM * l
}

/// The warnings about what the data can say at all: an object that is nearly a disk, or a
/// finger whose contact saw too little of the object's curvature.
fn observability_warnings(
    problem: &LocalizationProblem<'_>,
    best: &Placement,
    warnings: &mut Vec<LocalizationWarning>,
) {
    let object = problem.object();
    let (lo, hi) = object.curvature_range();
    let spread = hi - lo;
    let scale = lo.abs().max(hi.abs());
    if scale > 0.0 && spread < NEARLY_CONSTANT * scale {
        warnings.push(LocalizationWarning::NearlyConstantCurvature {
            relative_spread: spread / scale,
        });
        // Every finger then sees little variation; one warning says it.
        return;
    }
    if !best.s0.is_finite() {
        return;
    }
    let (du, du_bar) = problem.rolled();
    for (finger, s0, rolled) in [(1, best.s0, du), (2, best.s0_bar, du_bar)] {
        let (mut dmin, mut dmax) = (0.0f64, 0.0f64);
        let k0 = object.curvature(s0);
        let (mut kmin, mut kmax) = (k0, k0);
        for &d in rolled {
            dmin = dmin.min(d);
            dmax = dmax.max(d);
            let k = object.curvature(s0 - d);
            kmin = kmin.min(k);
            kmax = kmax.max(k);
        }
        let relative_variation = (kmax - kmin) / spread;
        if relative_variation < LITTLE_VARIATION {
            warnings.push(LocalizationWarning::LittleRolling {
                finger,
                swept: dmax - dmin,
                relative_variation,
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rollgrasp_geometry::ShapeSpec;

    fn warning_for(object: &rollgrasp_geometry::Shape) -> String {
        let mut warnings = Vec::new();
        solution_warnings(2, object, None, &mut warnings);
        assert_eq!(warnings.len(), 1);
        warnings[0].to_string()
    }

    #[test]
    fn symmetry_is_named_only_when_the_object_has_one() {
        let ellipse = ShapeSpec::Ellipse { a: 2.0, b: 1.2 }
            .build()
            .expect("ellipse");
        let text = warning_for(&ellipse);
        assert!(text.contains("2-fold rotational symmetry"), "{text}");
        // A pear: no rotational symmetry, so two equally good answers are two placements.
        let points = (0..12)
            .map(|i| {
                let a = std::f64::consts::TAU * i as f64 / 12.0;
                let r = 1.0 + 0.3 * a.cos() + 0.1 * (2.0 * a).sin();
                (r * a.cos(), r * a.sin())
            })
            .collect();
        let pear = ShapeSpec::ClosedSpline { points }.build().expect("pear");
        let text = warning_for(&pear);
        assert!(text.contains("has no symmetry"), "{text}");
        assert!(!text.contains("rotational symmetry"), "{text}");
    }
}
