//! The fused search ([`Strategy::Fused`](crate::Strategy::Fused)): candidates from equation
//! (12)'s grid, pruned by its band, refined on the fused residuals; and the fused finish. The
//! argument is at [`FusedOptions`](crate::FusedOptions).

use faer::Mat;
use rollgrasp_geometry::periodic_distance;

use super::FusedProblem;
use crate::lm::{LeastSquaresProblem, LevenbergMarquardt, Report};
use crate::localization::finish::{
    COST_FLOOR_PER_EQUATION, INDISTINGUISHABLE_VARIANCES, best_of, distinct_solutions,
    equally_good, inverse_information, scaled, solution_warnings, standard_deviations,
};
use crate::localization::grid::{curvature_spread, grid_side};
use crate::localization::{
    GridOptions, Localization, LocalizationError, LocalizationWarning, Localizer, Placement,
};

impl Localizer {
    /// [`Strategy::Fused`](crate::Strategy::Fused): the pruned global search described at
    /// [`FusedOptions`](crate::FusedOptions), on the grid of `options`.
    pub(crate) fn fused_global(
        &mut self,
        problem: &mut FusedProblem<'_>,
        options: &GridOptions,
    ) -> Result<Localization, LocalizationError> {
        let l = problem.base.perimeter();
        let spread = curvature_spread(problem.object);
        let m = options
            .size
            .unwrap_or_else(|| grid_side(l, spread, options.resolution));
        let h = l / m as f64;
        let mut grid = std::mem::take(&mut self.fused_grid);
        let band = grid.build(problem, m);
        if problem.weight_at.is_none() {
            // The weight from the noise model at the best node of equation (12); the grid's
            // offset tables do not depend on it.
            let (j, lc) = grid.best_c12_node();
            problem.reweight(j as f64 * h, lc as f64 * h);
        }
        let w2 = problem.weight * problem.weight;
        let mut warnings = Vec::new();
        let mut found: Vec<(Placement, Report)> = Vec::new();

        // Equation (12)'s candidates: its grid minima within its own band, the lowest fused
        // cost first; the cheapest `refine` of them give the first upper bound.
        let minima12 = grid.c12_minima(band);
        let lowest12 = minima12.first().map_or(0.0, |c| c.2.max(0.0));
        let mut candidates: Vec<(usize, usize, f64)> = minima12
            .iter()
            .take_while(|c| c.2.max(0.0).sqrt() <= lowest12.sqrt() + band)
            .map(|&(j, lc, c12)| (j, lc, c12 + w2 * grid.offset_cost(j, lc)))
            .collect();
        candidates.sort_by(|a, b| a.2.total_cmp(&b.2));
        let screening = self.options.screening;
        let mut best = f64::INFINITY;
        for &(j, lc, _) in candidates.iter().take(options.refine.max(1)) {
            let start = (j as f64 * h, lc as f64 * h);
            if near_found(&found, start, h, l) {
                continue;
            }
            let (p, r) = self.refine_fused(screening, problem, start)?;
            best = best.min(p.cost);
            found.push((p, r));
        }

        // Everything as good as `best` has C_12 <= best: only nodes within equation (12)'s
        // band of that can be next to it, and of those only the ones whose cell's lower
        // bound of the fused cost is at most `best`.
        let threshold = {
            let t = best.max(0.0).sqrt() + band;
            t * t
        };
        let minima = grid.fused_minima(threshold, best, w2);
        for &(j, lc, _, lower) in &minima {
            if lower > best {
                continue;
            }
            let start = (j as f64 * h, lc as f64 * h);
            if near_found(&found, start, h, l) {
                continue;
            }
            if found.len() >= options.max_refine {
                warnings.push(LocalizationWarning::RefinementLimit {
                    limit: options.max_refine,
                });
                break;
            }
            let (p, r) = self.refine_fused(screening, problem, start)?;
            best = best.min(p.cost);
            found.push((p, r));
        }
        self.fused_grid = grid;
        self.polish_fused(problem, &mut found)?;
        Ok(self.finish_fused(problem, found, warnings, Some(m)))
    }

    /// Levenberg-Marquardt on the fused residuals from `start`.
    pub(crate) fn refine_fused(
        &mut self,
        solver: LevenbergMarquardt,
        problem: &mut FusedProblem<'_>,
        start: (f64, f64),
    ) -> Result<(Placement, Report), LocalizationError> {
        let l = problem.base.perimeter();
        self.refine_periodic(solver, problem, l, start)
    }

    /// The screened candidates that may be as good as the best, refined again with the
    /// full-precision solver and put in their place (a screened duplicate of an answer already
    /// polished is dropped), by the same code as equation (12)'s search.
    fn polish_fused(
        &mut self,
        problem: &mut FusedProblem<'_>,
        found: &mut Vec<(Placement, Report)>,
    ) -> Result<(), LocalizationError> {
        let l = problem.base.perimeter();
        let tolerance = |_: &Self, problem: &FusedProblem<'_>, best: &Placement| {
            equivalence(problem, best.cost).0
        };
        // Duplicates only at the same place: the fused search refines each symmetric copy.
        self.polish_periodic(problem, l, l, tolerance, found)
    }

    /// The finish of [`finish`](Localizer::finish) for the fused problem: its own weighting
    /// of "equally good" and its sandwich covariance.
    pub(crate) fn finish_fused(
        &mut self,
        problem: &mut FusedProblem<'_>,
        mut found: Vec<(Placement, Report)>,
        mut warnings: Vec<LocalizationWarning>,
        grid_size: Option<usize>,
    ) -> Localization {
        let l = problem.base.perimeter();
        let (solutions, best_report) = distinct_solutions(&mut found, l);
        let best = best_of(&solutions);
        let (tolerance, variance) = equivalence(problem, best.cost);
        let equivalent = equally_good(&solutions, tolerance);
        solution_warnings(
            equivalent,
            problem.base.object(),
            best_report.as_ref(),
            &mut warnings,
        );
        let covariance = uncertainty(problem, &best, variance, &mut warnings);
        let std = standard_deviations(covariance, l, &mut warnings);
        Localization {
            s0: best.s0,
            s0_bar: best.s0_bar,
            cost: best.cost,
            perimeter: l,
            solutions,
            equivalent,
            std,
            covariance,
            residual_variance: variance,
            warnings,
            grid_size,
            reports: std::mem::take(&mut self.log),
            certificate: None,
        }
    }
}

/// A start right next to a refined answer lies in its basin.
fn near_found(found: &[(Placement, Report)], start: (f64, f64), h: f64, l: f64) -> bool {
    found.iter().any(|(p, _)| {
        periodic_distance(p.s0, start.0, l) < 1.5 * h
            && periodic_distance(p.s0_bar, start.1, l) < 1.5 * h
    })
}

/// The cost margin of "equally good" and the residual variance behind it.
fn equivalence(problem: &FusedProblem<'_>, best_cost: f64) -> (f64, f64) {
    let n = problem.num_residuals();
    let variance = if problem.variance > 0.0 {
        problem.variance
    } else if n > 2 {
        best_cost / (n - 2) as f64
    } else {
        0.0
    };
    (
        n as f64 * COST_FLOOR_PER_EQUATION + INDISTINGUISHABLE_VARIANCES * variance,
        variance,
    )
}

/// First-order covariance: the sandwich `A^-1 (sum_m sigma_m^2 J^T g_m g_m^T J) A^-1`,
/// `A = J^T J`, `g_m` the change of the residuals per unit of measurement `m`, with a noise
/// model; else `sigma^2 A^-1` with `sigma^2` estimated from the residuals. `A^-1` comes from
/// the SVD of `J` ([`inverse_information`]).
fn uncertainty(
    problem: &mut FusedProblem<'_>,
    best: &Placement,
    variance: f64,
    warnings: &mut Vec<LocalizationWarning>,
) -> Option<[[f64; 2]; 2]> {
    if !best.s0.is_finite() {
        return None;
    }
    let x = [best.s0, best.s0_bar];
    let mut j = Mat::<f64>::zeros(problem.num_residuals(), 2);
    problem.jacobian(&x, j.as_mut());
    let inv = match inverse_information(j.as_ref()) {
        Ok(inv) => inv,
        Err(warning) => {
            warnings.push(warning);
            return None;
        }
    };
    if problem.variance == 0.0 {
        return Some(scaled(inv, variance));
    }
    let mid = problem.sandwich_middle(x);
    let mut out = [[0.0; 2]; 2];
    for a in 0..2 {
        for b in 0..2 {
            let mut acc = 0.0;
            for c in 0..2 {
                for d in 0..2 {
                    acc += inv[a][c] * mid[c][d] * inv[d][b];
                }
            }
            out[a][b] = acc;
        }
    }
    Some(out)
}
