//! The global search of equation (12) ([`Strategy::Global`](super::Strategy::Global)): the
//! grid's minima refined in order of cost while they may hold an answer as good as the best,
//! the symmetric copies of every answer, the branch and bound that certifies them (`certify`),
//! or without it the fine window around the best answers. Why no basin can hide is documented
//! at [`GridOptions`].

use rollgrasp_geometry::{Curve, periodic_distance, wrap};

use super::finish::{SAME_MINIMUM, same_place};
use super::grid::{GridSearch, curvature_spread, grid_search, grid_side};
use super::{
    GridOptions, Localization, LocalizationError, LocalizationProblem, LocalizationWarning,
    Localizer, Placement,
};
use crate::lm::Report;

/// The fine window of [`Localizer::narrow_basins`]: spacing `h / NARROW_SUBDIVISION`, half-width
/// `NARROW_HALF_WIDTH` grid cells (the study's narrow basins lay 0.3 to 2.5 cells from their
/// neighbour).
const NARROW_SUBDIVISION: usize = 8;
const NARROW_HALF_WIDTH: usize = 3;

impl Localizer {
    /// [`Strategy::Global`](super::Strategy::Global) on `problem` with the grid settings
    /// `grid`.
    pub(super) fn global(
        &mut self,
        problem: &mut LocalizationProblem<'_>,
        grid: &GridOptions,
    ) -> Result<Localization, LocalizationError> {
        let mut found = Vec::new();
        let mut warnings = Vec::new();
        let m = self.grid_candidates(problem, grid, &mut found, &mut warnings)?;
        // One polish per symmetric family: its copies have the same residuals, so they are
        // shifted from the polished answer rather than polished again.
        let shift = self.symmetry_shift(problem);
        self.polish(problem, shift, &mut found)?;
        for k in 0..found.len() {
            let (p, r) = found[k];
            push_symmetric_copies(problem, shift, &p, r, &mut found);
        }
        // The branch and bound finds a narrow basin beside an answer by itself; without it
        // the fine window around the best answers stands in.
        if !grid.certify {
            self.narrow_basins(problem, m, &mut found)?;
        }
        let certificate = if grid.certify {
            let certificate = self.certify(problem, problem.perimeter() / m as f64, &mut found)?;
            // Every minimum not found lies in a pruned or unresolved cell.
            self.unrefined_bound = self.unrefined_bound.max(certificate.lower_bound);
            if !certificate.complete {
                warnings.push(LocalizationWarning::CertificateIncomplete {
                    cells: certificate.cells,
                    searched: certificate.searched,
                    optimal: certificate.optimal,
                });
            }
            Some(certificate)
        } else {
            None
        };
        let mut localization = self.finish(problem, found, warnings, Some(m))?;
        localization.certificate = certificate;
        Ok(localization)
    }

    /// The grid stage and the screened refinements of its minima; returns the grid side.
    fn grid_candidates(
        &mut self,
        problem: &mut LocalizationProblem<'_>,
        options: &GridOptions,
        found: &mut Vec<(Placement, Report)>,
        warnings: &mut Vec<LocalizationWarning>,
    ) -> Result<usize, LocalizationError> {
        let l = problem.perimeter();
        let spread = curvature_spread(problem.object());
        let m = options
            .size
            .unwrap_or_else(|| grid_side(l, spread, options.resolution));
        let h = l / m as f64;
        // On an object with a rotational symmetry every answer has copies, shifted by the
        // symmetry in either coordinate, with the same residuals: one of each is refined and
        // the others are its shifts. The grid has the symmetry too only when the shift is a
        // whole number of cells; otherwise the node next to a copy is off by a fraction of a
        // cell, maybe in another thin valley, and every grid minimum is refined.
        let period = match self.symmetry_shift(problem) {
            Some(p) if m.is_multiple_of(((l / p).round() as usize).max(1)) => p,
            _ => l,
        };
        let GridSearch {
            minima,
            band,
            threshold,
        } = grid_search(problem, m, Some(options.refine), &mut self.grid);
        // A basin whose grid minimum costs `c` holds no placement cheaper than
        // `(sqrt(c) - band)^2`: the bound of those left unrefined, the ones the grid did not
        // list first.
        let floor = |c: f64| (c.max(0.0).sqrt() - band).max(0.0).powi(2);
        self.unrefined_bound = if threshold.is_finite() {
            floor(threshold)
        } else {
            f64::INFINITY
        };
        let mut best = f64::INFINITY;
        let mut refined = Vec::new();
        for (rank, gm) in minima.iter().enumerate() {
            let in_band = gm.cost.sqrt() <= best.sqrt() + band;
            if rank >= options.refine && !in_band {
                // Sorted by grid cost: no later minimum is in the band either.
                self.unrefined_bound = self.unrefined_bound.min(floor(gm.cost));
                break;
            }
            if found.len() >= options.max_refine {
                self.unrefined_bound = self.unrefined_bound.min(floor(gm.cost));
                if in_band {
                    warnings.push(LocalizationWarning::RefinementLimit {
                        limit: options.max_refine,
                    });
                }
                break;
            }
            // A grid minimum right next to a refined answer lies in its basin.
            let near = found.iter().any(|(p, _)| {
                periodic_distance(p.s0, gm.s0, l) < 1.5 * h
                    && periodic_distance(p.s0_bar, gm.s0_bar, l) < 1.5 * h
            });
            // On a symmetric object, one next to a shifted copy of a refined grid minimum is
            // that minimum's copy (the same node shifted, `P` being a whole number of cells),
            // whose refinement is the refined answer's copy.
            let copy = period < l
                && refined.iter().any(|&(a, b): &(f64, f64)| {
                    let da = periodic_distance(a, gm.s0, period);
                    let db = periodic_distance(b, gm.s0_bar, period);
                    da < 1.5 * h
                        && db < 1.5 * h
                        && (periodic_distance(a, gm.s0, l) > da
                            || periodic_distance(b, gm.s0_bar, l) > db)
                });
            if near || copy {
                continue;
            }
            let screening = self.options.screening;
            let (p, r) = self.refine(screening, problem, (gm.s0, gm.s0_bar))?;
            best = best.min(p.cost);
            found.push((p, r));
            refined.push((gm.s0, gm.s0_bar));
        }
        Ok(m)
    }

    /// The shift of the rotational symmetry that the global search searches up to: the
    /// object's ([`Shape::symmetry_shift`](rollgrasp_geometry::Shape::symmetry_shift)), unless
    /// the localizer is blind to it.
    pub(super) fn symmetry_shift(&self, problem: &LocalizationProblem<'_>) -> Option<f64> {
        if self.symmetry {
            problem.object().symmetry_shift()
        } else {
            None
        }
    }

    /// Searches a fine window around each answer that may be as good as the best, and refines
    /// from every fine local minimum there. A basin narrower than a grid cell can sit next to
    /// another minimum (along the valley of a weakly determined direction, when a finger
    /// rolled little): the grid then descends, and the refinement slides, into the neighbour,
    /// and the finer basin is only seen at a finer spacing.
    fn narrow_basins(
        &mut self,
        problem: &mut LocalizationProblem<'_>,
        m: usize,
        found: &mut Vec<(Placement, Report)>,
    ) -> Result<(), LocalizationError> {
        let Some(&(best, _)) = found.first() else {
            return Ok(());
        };
        let l = problem.perimeter();
        let h = l / m as f64;
        let (tolerance, _) = self.equivalence_tolerance(problem, &best);
        let limit = 2.0 * best.cost + 4.0 * tolerance;
        let centers: Vec<Placement> = found
            .iter()
            .map(|(p, _)| *p)
            .filter(|p| p.cost <= limit)
            .collect();
        let step = h / NARROW_SUBDIVISION as f64;
        // The window around a symmetric copy of a centre is the same landscape, shifted: one
        // window per orbit, and the copies of what it finds.
        let shift = self.symmetry_shift(problem);
        let period = shift.unwrap_or(l);
        let mut searched: Vec<Placement> = Vec::new();
        let mut added = false;
        for c in centers {
            if searched.iter().any(|q| {
                periodic_distance(q.s0, c.s0, period) <= SAME_MINIMUM * l
                    && periodic_distance(q.s0_bar, c.s0_bar, period) <= SAME_MINIMUM * l
            }) {
                continue;
            }
            searched.push(c);
            let starts = window_minima(problem, &c, step, NARROW_HALF_WIDTH * NARROW_SUBDIVISION);
            for start in starts {
                let known = found.iter().any(|(q, _)| {
                    periodic_distance(q.s0, start.0, l) < 1.5 * step
                        && periodic_distance(q.s0_bar, start.1, l) < 1.5 * step
                });
                if known {
                    continue;
                }
                let solver = self.options.solver;
                let (p, r) = self.refine(solver, problem, start)?;
                // An answer better than any found at its place (a new place, or a closer
                // approach to a known one) brings its copies, so that they are as good.
                let best_here = found
                    .iter()
                    .filter(|(q, _)| same_place(&p, q, l))
                    .all(|(q, _)| p.cost < q.cost);
                found.push((p, r));
                if best_here {
                    push_symmetric_copies(problem, shift, &p, r, found);
                }
                added = true;
            }
        }
        if added {
            found.sort_by(|a, b| a.0.cost.total_cmp(&b.0.cost));
        }
        Ok(())
    }
}

/// With the shift `P` of a rotational symmetry of the object ([`Shape::symmetry_shift`]), the
/// other placements with the residuals of `p`: `p` shifted by `P` in either coordinate or
/// both (equation (11) only sees differences of tangent angle along each finger's contact,
/// which the symmetry keeps), each with its cost evaluated there and the report of the run
/// that found `p`. Nothing without a shift.
///
/// [`Shape::symmetry_shift`]: rollgrasp_geometry::Shape::symmetry_shift
pub(super) fn push_symmetric_copies(
    problem: &LocalizationProblem<'_>,
    shift: Option<f64>,
    p: &Placement,
    report: Report,
    found: &mut Vec<(Placement, Report)>,
) {
    let Some(shift) = shift else {
        return;
    };
    let l = problem.perimeter();
    let copies = (l / shift).round() as usize;
    for i in 0..copies {
        for j in 0..copies {
            if i == 0 && j == 0 {
                continue;
            }
            let s0 = wrap(p.s0 + i as f64 * shift, l);
            let s0_bar = wrap(p.s0_bar + j as f64 * shift, l);
            let cost = problem.cost(s0, s0_bar);
            found.push((Placement { s0, s0_bar, cost }, report));
        }
    }
}

/// The interior local minima of the exact cost on the `(2 k + 1)^2` window of spacing `step`
/// centred on `c`, except the node at the centre (the basin of `c` itself). The cost
/// separates (`r_i = F_i(a) - G_i(b)`), so the window needs `2 (2 k + 1) (n + 1)` curve
/// evaluations, not `(2 k + 1)^2 (2 n + 2)`.
fn window_minima(
    problem: &LocalizationProblem<'_>,
    c: &Placement,
    step: f64,
    k: usize,
) -> Vec<(f64, f64)> {
    let object = problem.object();
    let (du, du_bar) = problem.rolled();
    let d = problem.measured();
    let n = d.len();
    let p = 2 * k + 1;
    let offset = |j: usize| (j as f64 - k as f64) * step;
    let mut f = vec![0.0; p * n];
    let mut g = vec![0.0; p * n];
    for j in 0..p {
        let a = c.s0 + offset(j);
        let b = c.s0_bar + offset(j);
        let (ta, tb) = (object.tangent_angle(a), object.tangent_angle(b));
        for i in 0..n {
            f[j * n + i] = object.tangent_angle(a - du[i]) - ta - d[i];
            g[j * n + i] = object.tangent_angle(b - du_bar[i]) - tb;
        }
    }
    let mut cost = vec![0.0; p * p];
    for ja in 0..p {
        let fa = &f[ja * n..][..n];
        for jb in 0..p {
            let gb = &g[jb * n..][..n];
            cost[ja * p + jb] = fa.iter().zip(gb).map(|(x, y)| (x - y) * (x - y)).sum();
        }
    }
    let mut out = Vec::new();
    for ja in 1..p - 1 {
        for jb in 1..p - 1 {
            if ja.abs_diff(k) <= 1 && jb.abs_diff(k) <= 1 {
                continue;
            }
            let v = cost[ja * p + jb];
            let lowest = (0..3).all(|x| {
                (0..3).all(|y| (x, y) == (1, 1) || v < cost[(ja + x - 1) * p + (jb + y - 1)])
            });
            if lowest {
                out.push((c.s0 + offset(ja), c.s0_bar + offset(jb)));
            }
        }
    }
    out
}
