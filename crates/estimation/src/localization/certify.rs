//! The certificate of the global search: branch and bound over `[0, L)^2` with a rigorous
//! lower bound of equation (12)'s cost on every cell.
//!
//! # The bound
//!
//! Residual `i` separates, `r_i(a, b) = F_i(a) - G_i(b) - d_i` with
//! `F_i(a) = phi(a - du_i) - phi(a)`, and `F_i'(a) = k(a - du_i) - k(a)`. Over an interval
//! `A` of half-width `w / 2` and centre `c`, `|F_i(a) - F_i(c)| <= (w / 2) max_A |F_i'|`, and
//! `max_A |F_i'|` is at most the largest difference between the curvature enclosures of the
//! arcs `A - du_i` and `A` ([`Shape::curvature_enclosure`], proven by interval arithmetic, not
//! sampled). The same holds for `G_i` over `B`. So on the cell `A x B` every residual lies in
//! `r_i(c, c') +- m_i`, `m_i` the two radii plus `1e-12` for the arc-length table's error in
//! the tangent angle, and the cost is at least `sum_i max(|r_i(c, c')| - m_i, 0)^2` (the
//! quick bound). Where that cannot prune, the tight bound keeps the slopes' signs (see
//! `tight_bound`).
//!
//! # The search
//!
//! Cells start at `L / 16` a side (over `[0, L / 2)` in `s0` on an ellipse, whose half turn
//! maps the rest onto it) and are split in four until each is
//!
//! - **pruned**: its bound is above the threshold, the best cost plus the tolerance within
//!   which answers are equally good, so it holds no placement that good;
//! - **covered**: it lies within the neighbourhood of an answer already found, the box of
//!   half-widths `max(1e-6 L, 2 sqrt(tolerance (J^T J)^-1_jj))` in which the cost stays within
//!   the tolerance of the answer's to first order (the answer's own spread); or
//! - **searched**: at the finest size (at most half of `1e-6 L`) neither, so
//!   Levenberg-Marquardt runs from its centre, and what it finds joins the answers.
//!
//! The cells wait in a queue, the one of least bound first. A cell whose centre is cheaper
//! than the best answer so far is searched as soon as it is no wider than an eighth of a grid
//! cell, so that a basin the grid missed is found first and lowers the threshold for the rest.
//! Once the least bound in the queue reaches the best cost, no placement fits better than the
//! best answer: it is optimal. The search goes on until the queue is empty (complete: every
//! placement within the threshold lies in a covered or searched cell) or its budget of cells
//! and solves runs out. The result is a [`Certificate`].

use std::collections::{BinaryHeap, HashMap};
use std::rc::Rc;

use rollgrasp_geometry::{Curve, periodic_distance};

use super::finish::{SAME_MINIMUM, inverse_information, same_place};
use super::global::push_symmetric_copies;
use super::{Certificate, LocalizationError, LocalizationProblem, Localizer, Placement};
use crate::lm::Report;

/// Cells a side at the coarsest level.
const ROOT_CELLS: usize = 16;
/// The most cells bounded before the certificate is given up as incomplete.
pub(crate) const MAX_CELLS: usize = 20_000;
/// The most equation evaluations the search may spend on the intervals of its cells (each
/// interval costs one per equation), so that a problem of a million samples is not certified
/// for minutes: a second at most. Beyond it the certificate is left incomplete.
const MAX_WORK: usize = 10_000_000;
/// The most cells bounded after optimality is proven, looking for equally good answers (the
/// edge of the region within the threshold can take many: the grid has reported the equally
/// good answers it found already).
pub(crate) const MAX_EQUAL_CELLS: usize = 2_000;
/// The most local solves from searched cells.
pub(crate) const MAX_SEARCHES: usize = 48;
/// Allowance per residual for the arc-length table's error in the tangent angle (four
/// evaluations of `phi`, each within `2e-14` rad, and their rounding).
const TABLE_ALLOWANCE: f64 = 1e-12;
/// Projected Newton steps towards a quadrant's minimum in the tight bound.
const NEWTON_STEPS: usize = 6;
/// An answer's neighbourhood is at most this fraction of the perimeter a side: a wider
/// spread means a barely determined answer, whose equally good placements are searched.
const MAX_NEIGHBOURHOOD: f64 = 0.02;

/// One interval of a coordinate, `[lo, lo + width)`, with each residual's half of equation
/// (11) at the centre and its radius over the interval.
struct Side {
    /// Half the interval's width.
    half: f64,
    /// Per residual: `F_i(c)` (or `G_i(c)`), the enclosure `[slope_lo, slope_hi]` of `F_i'`
    /// over the interval, and the radius `(w / 2) max |F_i'| + allowance`.
    centre: Vec<f64>,
    slope_lo: Vec<f64>,
    slope_hi: Vec<f64>,
    radius: Vec<f64>,
}

impl Side {
    fn new(problem: &LocalizationProblem<'_>, lo: f64, width: f64, first: bool) -> Side {
        let object = problem.object();
        let (du, du_bar) = problem.rolled();
        let shifts = if first { du } else { du_bar };
        let c = lo + 0.5 * width;
        let phi_c = object.tangent_angle(c);
        let (klo, khi) = object.curvature_enclosure(lo, lo + width);
        let n = shifts.len();
        let mut side = Side {
            half: 0.5 * width,
            centre: Vec::with_capacity(n),
            slope_lo: Vec::with_capacity(n),
            slope_hi: Vec::with_capacity(n),
            radius: Vec::with_capacity(n),
        };
        for &d in shifts {
            side.centre.push(object.tangent_angle(c - d) - phi_c);
            let (slo, shi) = object.curvature_enclosure(lo - d, lo - d + width);
            let (lo_slope, hi_slope) = (slo - khi, shi - klo);
            side.slope_lo.push(lo_slope);
            side.slope_hi.push(hi_slope);
            let slope = lo_slope.abs().max(hi_slope.abs());
            side.radius.push(0.5 * width * slope + TABLE_ALLOWANCE);
        }
        side
    }
}

/// A cell: its level (side `L / (16 2^level)`) and its indices in either coordinate.
#[derive(Debug, Clone, Copy)]
struct Cell {
    level: u32,
    ia: u64,
    ib: u64,
}

/// A found answer's neighbourhood: the box of half-widths `ra`, `rb` about it.
struct Neighbourhood {
    s0: f64,
    s0_bar: f64,
    ra: f64,
    rb: f64,
}

impl Localizer {
    /// Certifies the answers `found` (sorted by cost, best first) of a global search on
    /// `problem`: branch and bound on the rigorous cell bound of the module docs, with the
    /// answers of its searched cells added to `found`. `grid_cell` is the grid's spacing.
    pub(super) fn certify(
        &mut self,
        problem: &mut LocalizationProblem<'_>,
        grid_cell: f64,
        found: &mut Vec<(Placement, Report)>,
    ) -> Result<Certificate, LocalizationError> {
        let l = problem.perimeter();
        let Some(&(best, _)) = found.iter().min_by(|a, b| a.0.cost.total_cmp(&b.0.cost)) else {
            return Ok(Certificate::empty());
        };
        let (mut tolerance, _) = self.equivalence_tolerance(problem, &best);
        let mut best_cost = best.cost;
        let mut threshold = best_cost + tolerance;
        let mut areas: Vec<Neighbourhood> = found
            .iter()
            .map(|(p, _)| neighbourhood(problem, p, tolerance))
            .collect();

        let root = l / ROOT_CELLS as f64;
        // An ellipse's half turn maps `s0 + L / 2` onto `s0` with the same residuals, and its
        // answers come with their copies: the first half of `s0` is enough.
        let shift = self.symmetry_shift(problem);
        let a_cells = match shift {
            Some(p) if (p - 0.5 * l).abs() <= 1e-12 * l => ROOT_CELLS / 2,
            _ => ROOT_CELLS,
        };
        // The finest level: cells at most half the smallest neighbourhood.
        let finest = ((2.0 * root / (SAME_MINIMUM * l)).log2().ceil() as u32).max(1);
        let eager = ((root / (grid_cell / 8.0)).log2().ceil().max(0.0)) as u32;

        let d = problem.measured().to_vec();
        // Each interval costs one evaluation per equation: the budget is of both.
        let side_budget = MAX_WORK / d.len().max(1);
        let mut sides = a_cells + ROOT_CELLS;
        if sides > side_budget {
            // Too many equations for even the coarsest cells.
            let mut certificate = Certificate::empty();
            certificate.best_cost = best_cost;
            certificate.threshold = threshold;
            return Ok(certificate);
        }
        let mut queue: BinaryHeap<Queued> = BinaryHeap::new();
        let mut cache_a: HashMap<(u32, u64), Rc<Side>> = HashMap::new();
        let mut cache_b: HashMap<(u32, u64), Rc<Side>> = HashMap::new();
        let mut stats = Stats {
            cells: 0,
            pruned_bound: f64::INFINITY,
        };
        // The root level: every cell bounded against the threshold of the answers so far.
        let root_a: Vec<Side> = (0..a_cells)
            .map(|i| Side::new(problem, i as f64 * root, root, true))
            .collect();
        let root_b: Vec<Side> = (0..ROOT_CELLS)
            .map(|i| Side::new(problem, i as f64 * root, root, false))
            .collect();
        for (ia, fa) in root_a.iter().enumerate() {
            for (ib, gb) in root_b.iter().enumerate() {
                let cell = Cell {
                    level: 0,
                    ia: ia as u64,
                    ib: ib as u64,
                };
                if let Some(q) =
                    stats.examine(cell, root, &d, fa, gb, (best_cost, threshold), &areas, l)
                {
                    queue.push(q);
                }
            }
        }
        let mut searched = 0usize;
        let mut complete = true;
        // How many cells had been bounded when optimality was proven.
        let mut optimal_at = None;
        // The least bound of the cells left when the search stops.
        let mut left = f64::INFINITY;
        // Best first: the cell of least bound, where a placement better than the best may be.
        // So once the least bound reaches the best cost, no better placement exists; what
        // follows looks for the equally good ones.
        while let Some(Queued {
            bound,
            cell,
            centre_cost,
        }) = queue.pop()
        {
            if bound > threshold {
                // Every cell left is bounded above the threshold (which fell since some were
                // queued).
                left = queue.drain().fold(bound, |m, q| m.min(q.bound));
                break;
            }
            if bound >= best_cost * (1.0 - 1e-9) && optimal_at.is_none() {
                optimal_at = Some(stats.cells);
            }
            let exhausted = stats.cells >= MAX_CELLS
                || sides + 4 > side_budget
                || searched >= MAX_SEARCHES
                || optimal_at.is_some_and(|c| stats.cells - c >= MAX_EQUAL_CELLS);
            if exhausted {
                // The cells left stay unresolved.
                complete = false;
                left = queue.drain().fold(bound, |m, q| m.min(q.bound));
                break;
            }
            let width = root / 2f64.powi(cell.level as i32);
            let (a0, b0) = (cell.ia as f64 * width, cell.ib as f64 * width);
            if covered(&areas, a0, b0, width, l) {
                continue;
            }
            let promising = centre_cost < best_cost && cell.level >= eager;
            if cell.level >= finest || promising {
                searched += 1;
                let start = (a0 + 0.5 * width, b0 + 0.5 * width);
                let solver = self.options.solver;
                let (p, r) = self.refine(solver, problem, start)?;
                if !found.iter().any(|(q, _)| same_place(&p, q, l)) {
                    // With its symmetric copies (the search covers one half of `s0` only).
                    let before = found.len();
                    found.push((p, r));
                    push_symmetric_copies(problem, shift, &p, r, found);
                    for (q, _) in &found[before..] {
                        areas.push(neighbourhood(problem, q, tolerance));
                    }
                }
                if p.cost < best_cost {
                    // The tolerance of equally good answers is the new best's; the threshold
                    // never rises above one already pruned against.
                    best_cost = p.cost;
                    tolerance = self.equivalence_tolerance(problem, &p).0;
                    threshold = threshold.min(best_cost + tolerance);
                }
                if cell.level >= finest {
                    continue;
                }
                // A promising cell is split like any other: its solve says where one minimum
                // is, not that the cell holds no other.
            }
            let level = cell.level + 1;
            let half = 0.5 * width;
            // A column's (or a row's) intervals serve every cell split in it: each is
            // computed once.
            let mut side = |first: bool, index: u64, lo: f64| {
                let cache = if first { &mut cache_a } else { &mut cache_b };
                Rc::clone(cache.entry((level, index)).or_insert_with(|| {
                    sides += 1;
                    Rc::new(Side::new(problem, lo, half, first))
                }))
            };
            let sides_a = [0, 1].map(|k| side(true, 2 * cell.ia + k, a0 + k as f64 * half));
            let sides_b = [0, 1].map(|k| side(false, 2 * cell.ib + k, b0 + k as f64 * half));
            for (da, fa) in sides_a.iter().enumerate() {
                for (db, gb) in sides_b.iter().enumerate() {
                    let child = Cell {
                        level,
                        ia: 2 * cell.ia + da as u64,
                        ib: 2 * cell.ib + db as u64,
                    };
                    if let Some(q) =
                        stats.examine(child, half, &d, fa, gb, (best_cost, threshold), &areas, l)
                    {
                        queue.push(q);
                    }
                }
            }
        }
        let lower_bound = stats.pruned_bound.min(left);
        found.sort_by(|a, b| a.0.cost.total_cmp(&b.0.cost));
        Ok(Certificate {
            best_cost,
            lower_bound,
            optimal: lower_bound >= best_cost * (1.0 - 1e-9),
            threshold,
            cells: stats.cells,
            searched,
            complete,
        })
    }
}

/// A cell waiting in the queue, least bound first: the heap is a max-heap, so the order is
/// that of the bounds reversed (`total_cmp`, so that equal bounds are equal).
struct Queued {
    bound: f64,
    cell: Cell,
    centre_cost: f64,
}

impl PartialEq for Queued {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other).is_eq()
    }
}

impl Eq for Queued {}

impl PartialOrd for Queued {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Queued {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        other.bound.total_cmp(&self.bound)
    }
}

/// What the search counts: the cells bounded and the least bound of those pruned.
struct Stats {
    cells: usize,
    pruned_bound: f64,
}

impl Stats {
    /// Bounds `cell` (side `width`, intervals `fa` and `gb`) given the best cost and the
    /// threshold `levels`: `None` when it is pruned (its bound above the threshold) or
    /// covered by an answer's neighbourhood, else the queue's entry. The tight bound is
    /// computed in full unless it is below the best cost, so that the queue's order knows
    /// which cells may still hold a better placement.
    #[allow(clippy::too_many_arguments)] // one cell's description
    fn examine(
        &mut self,
        cell: Cell,
        width: f64,
        d: &[f64],
        fa: &Side,
        gb: &Side,
        levels: (f64, f64),
        areas: &[Neighbourhood],
        l: f64,
    ) -> Option<Queued> {
        let (best_cost, threshold) = levels;
        self.cells += 1;
        let (quick, centre_cost) = cell_bound(d, fa, gb);
        if quick > threshold {
            self.pruned_bound = self.pruned_bound.min(quick);
            return None;
        }
        let (a0, b0) = (cell.ia as f64 * width, cell.ib as f64 * width);
        if covered(areas, a0, b0, width, l) {
            return None;
        }
        let bound = match tight_bound(d, fa, gb, best_cost) {
            Some(tight) if tight > threshold => {
                self.pruned_bound = self.pruned_bound.min(tight);
                return None;
            }
            Some(tight) => quick.max(tight),
            None => quick,
        };
        Some(Queued {
            bound,
            cell,
            centre_cost,
        })
    }
}

/// Whether the cell `[a0, a0 + width] x [b0, b0 + width]` lies within an answer's
/// neighbourhood.
fn covered(areas: &[Neighbourhood], a0: f64, b0: f64, width: f64, l: f64) -> bool {
    areas
        .iter()
        .any(|n| within(a0, width, n.s0, n.ra, l) && within(b0, width, n.s0_bar, n.rb, l))
}

/// The cell's quick lower bound (every residual within its radius of its centre value) and
/// the cost at its centre.
fn cell_bound(d: &[f64], fa: &Side, gb: &Side) -> (f64, f64) {
    let mut bound = 0.0;
    let mut cost = 0.0;
    for (i, &di) in d.iter().enumerate() {
        let r = fa.centre[i] - gb.centre[i] - di;
        let gap = (r.abs() - fa.radius[i] - gb.radius[i]).max(0.0);
        bound += gap * gap;
        cost += r * r;
    }
    // The sum's own rounding, relative.
    (bound * (1.0 - 1e-12), cost)
}

/// The cell's tight lower bound, for cells the quick one cannot prune: with `x = (a, b)`
/// the offset from the centre, `r_i(x)` lies in `r_i(0) + [F_i'] x_a - [G_i'] x_b` (the
/// slope enclosures) widened by the allowance, and the cost is at least the sum of squared
/// distances from 0 to these intervals. On each quadrant of the cell (the signs of `x_a`,
/// `x_b` fixed) the interval's ends are affine in `x`, so that sum is convex there, and a
/// convex function is at least its tangent plane at any point: the bound is the value at a
/// point near the quadrant's minimum (a few projected Newton steps) plus the least the
/// tangent plane drops over the quadrant. Four quadrants, the smallest bound; but as soon as
/// one quadrant shows that the bound cannot exceed `stop` (its relaxation reaches `stop`, or
/// its bound is at most `stop`), `None`: the cell cannot be pruned at `stop`. The quadrant
/// downhill from the centre goes first.
fn tight_bound(d: &[f64], fa: &Side, gb: &Side, stop: f64) -> Option<f64> {
    let (ha, hb) = (fa.half, gb.half);
    let mut best = f64::INFINITY;
    // The cost's gradient at the centre, with the slopes' midpoints.
    let (mut ga, mut gbg) = (0.0, 0.0);
    for (i, &di) in d.iter().enumerate() {
        let r = fa.centre[i] - gb.centre[i] - di;
        ga += r * (fa.slope_lo[i] + fa.slope_hi[i]);
        gbg -= r * (gb.slope_lo[i] + gb.slope_hi[i]);
    }
    let (sa0, sb0) = (
        if ga > 0.0 { -1.0 } else { 1.0 },
        if gbg > 0.0 { -1.0 } else { 1.0 },
    );
    for (sa, sb) in [(sa0, sb0), (sa0, -sb0), (-sa0, sb0), (-sa0, -sb0)] {
        // In this quadrant `x_a = sa u`, `x_b = sb v`, `u` in `[0, ha]`, `v` in `[0, hb]`;
        // `[F'] x_a` has ends `sa u [slope_lo, slope_hi]` (swapped when `sa < 0`), and
        // `-[G'] x_b` has ends `-sb v [slope_hi, slope_lo]` likewise.
        let ends = |i: usize| -> ([f64; 2], [f64; 2]) {
            let (flo, fhi) = if sa > 0.0 {
                (fa.slope_lo[i], fa.slope_hi[i])
            } else {
                (-fa.slope_hi[i], -fa.slope_lo[i])
            };
            let (glo, ghi) = if sb > 0.0 {
                (-gb.slope_hi[i], -gb.slope_lo[i])
            } else {
                (gb.slope_lo[i], gb.slope_hi[i])
            };
            // lo(u, v) = r0 - allowance + flo u + glo v; hi likewise with the upper slopes.
            ([flo, glo], [fhi, ghi])
        };
        let value_and_gradient = |u: f64, v: f64| -> (f64, [f64; 2], [[f64; 2]; 2]) {
            let mut f = 0.0;
            let mut g = [0.0; 2];
            let mut h = [[0.0; 2]; 2];
            for (i, &di) in d.iter().enumerate() {
                let r0 = fa.centre[i] - gb.centre[i] - di;
                let pad = 2.0 * TABLE_ALLOWANCE;
                let (lo_s, hi_s) = ends(i);
                let lo = r0 - pad + lo_s[0] * u + lo_s[1] * v;
                let hi = r0 + pad + hi_s[0] * u + hi_s[1] * v;
                let (e, s) = if lo > 0.0 {
                    (lo, lo_s)
                } else if hi < 0.0 {
                    (hi, hi_s)
                } else {
                    continue;
                };
                f += e * e;
                g[0] += 2.0 * e * s[0];
                g[1] += 2.0 * e * s[1];
                h[0][0] += 2.0 * s[0] * s[0];
                h[0][1] += 2.0 * s[0] * s[1];
                h[1][1] += 2.0 * s[1] * s[1];
            }
            h[1][0] = h[0][1];
            (f, g, h)
        };
        let (mut u, mut v) = (0.5 * ha, 0.5 * hb);
        for _ in 0..NEWTON_STEPS {
            let (f, g, h) = value_and_gradient(u, v);
            if f <= stop {
                // The relaxation itself is that low here: no bound above `stop` can follow.
                return None;
            }
            // A coordinate at an end of its range whose gradient points out stays there.
            let free_u = !((u <= 0.0 && g[0] > 0.0) || (u >= ha && g[0] < 0.0));
            let free_v = !((v <= 0.0 && g[1] > 0.0) || (v >= hb && g[1] < 0.0));
            let det = h[0][0] * h[1][1] - h[0][1] * h[1][0];
            let (step_u, step_v) = match (free_u, free_v) {
                (true, true) if det > 0.0 && det.is_finite() => (
                    -(h[1][1] * g[0] - h[0][1] * g[1]) / det,
                    -(h[0][0] * g[1] - h[1][0] * g[0]) / det,
                ),
                (true, false) | (true, true) if h[0][0] > 0.0 => (-g[0] / h[0][0], 0.0),
                (false, true) if h[1][1] > 0.0 => (0.0, -g[1] / h[1][1]),
                _ => break,
            };
            let (nu, nv) = ((u + step_u).clamp(0.0, ha), (v + step_v).clamp(0.0, hb));
            if nu == u && nv == v {
                break;
            }
            (u, v) = (nu, nv);
        }
        let (f, g, _) = value_and_gradient(u, v);
        // The least of `g . (y - x)` over the quadrant's box is at one of its corners.
        let drop =
            (g[0] * (0.0 - u)).min(g[0] * (ha - u)) + (g[1] * (0.0 - v)).min(g[1] * (hb - v));
        best = best.min(f + drop);
        if best <= stop {
            return None;
        }
    }
    Some(best.max(0.0) * (1.0 - 1e-12))
}

/// Whether the interval `[lo, lo + width]` lies within `radius` of `centre`, the short way
/// round a perimeter `l`.
fn within(lo: f64, width: f64, centre: f64, radius: f64, l: f64) -> bool {
    width <= 2.0 * radius
        && periodic_distance(lo, centre, l) <= radius
        && periodic_distance(lo + width, centre, l) <= radius
}

/// The neighbourhood of answer `p`: half-widths `max(1e-6 L, 2 sqrt(tol (J^T J)^-1_jj))`,
/// at most [`MAX_NEIGHBOURHOOD`] of the perimeter.
fn neighbourhood(
    problem: &LocalizationProblem<'_>,
    p: &Placement,
    tolerance: f64,
) -> Neighbourhood {
    let l = problem.perimeter();
    let floor = SAME_MINIMUM * l;
    let (ra, rb) = match inverse_information(problem.jacobian_at(p.s0, p.s0_bar).as_ref()) {
        Ok(inv) => (
            2.0 * (tolerance * inv[0][0]).max(0.0).sqrt(),
            2.0 * (tolerance * inv[1][1]).max(0.0).sqrt(),
        ),
        Err(_) => (floor, floor),
    };
    let cap = MAX_NEIGHBOURHOOD * l;
    Neighbourhood {
        s0: p.s0,
        s0_bar: p.s0_bar,
        ra: ra.clamp(floor, cap),
        rb: rb.clamp(floor, cap),
    }
}

#[cfg(test)]
mod tests {
    use rand::Rng;
    use rollgrasp_geometry::Curve;

    use super::super::bound_tests::{listed, random_minimum, reported, scene_with_samples};
    use super::super::symmetry_tests::common;
    use super::{ROOT_CELLS, Side, cell_bound, tight_bound};
    use crate::{LocalizationProblem, Localizer};

    /// On random scenes, noise-free and noisy, and random cells of every size from a
    /// sixteenth of the perimeter down to a millionth, most of them near the truth where the
    /// cost is small: neither bound is ever above the cost at any of 74 points of the cell,
    /// and the tight bound is not trivial: on most narrow cells it is at least half the least
    /// cost sampled.
    #[test]
    fn no_bound_is_above_the_cost_anywhere_in_its_cell() {
        let mut rng = common::rng(17);
        let (mut cells, mut tight_wins, mut quick_zero) = (0, 0, 0);
        for index in 0..30 {
            let (scene, clean) = common::random_scene(&mut rng, index);
            let samples = if index % 2 == 0 {
                clean
            } else {
                common::noisy(&clean, &scene, 2e-3, 2e-3, &mut rng)
            };
            let problem = LocalizationProblem::new(&scene.hand, &samples).expect("problem");
            let l = problem.perimeter();
            let d = problem.measured();
            for trial in 0..150 {
                let level = rng.random_range(0..18);
                let width = l / ROOT_CELLS as f64 / 2f64.powi(level);
                let (a0, b0) = if trial % 3 == 0 {
                    (rng.random::<f64>() * l, rng.random::<f64>() * l)
                } else {
                    let spread = width * rng.random_range(0.0..6.0);
                    (
                        scene.s0 + spread * (rng.random::<f64>() - 0.5) - 0.5 * width,
                        scene.s0_bar + spread * (rng.random::<f64>() - 0.5) - 0.5 * width,
                    )
                };
                let fa = Side::new(&problem, a0, width, true);
                let gb = Side::new(&problem, b0, width, false);
                let (quick, _) = cell_bound(d, &fa, &gb);
                let tight = tight_bound(d, &fa, &gb, f64::NEG_INFINITY).expect("a bound");
                let mut points: Vec<(f64, f64)> = (0..49)
                    .map(|k| ((k % 7) as f64 / 6.0, (k / 7) as f64 / 6.0))
                    .collect();
                points.extend((0..25).map(|_| (rng.random::<f64>(), rng.random::<f64>())));
                let least = points
                    .iter()
                    .map(|&(x, y)| problem.cost(a0 + x * width, b0 + y * width))
                    .fold(f64::INFINITY, f64::min);
                for (name, bound) in [("quick", quick), ("tight", tight)] {
                    assert!(
                        bound <= least,
                        "{}: the {name} bound {bound:e} of the cell at ({a0}, {b0}), {width:e} \
                         wide, is above the cost {least:e} inside it",
                        scene.description
                    );
                }
                cells += 1;
                // Narrow cells, where the slope enclosures are tight.
                if level >= 10 && least > 1e-12 {
                    quick_zero += 1;
                    tight_wins += usize::from(tight >= 0.5 * least);
                }
            }
        }
        assert_eq!(cells, 30 * 150);
        assert!(
            quick_zero >= 300 && tight_wins * 10 >= 8 * quick_zero,
            "the tight bound is within a factor 2 of the cost on only {tight_wins} of the \
             {quick_zero} narrow cells"
        );
    }

    /// The certificate's claims, checked from outside on random scenes, noise-free and noisy,
    /// against the minima that Levenberg-Marquardt reaches from 300 random starts: every
    /// certificate is optimal, and none of those minima is cheaper than the best by more than
    /// rounding; on the complete ones (most), each that costs at most the threshold is one of
    /// the reported answers.
    #[test]
    fn every_minimum_under_the_threshold_is_reported() {
        let mut rng = common::rng(23);
        let (mut under, mut complete) = (0, 0);
        for index in 0..24 {
            let (scene, samples) = scene_with_samples(&mut rng, index);
            let mut localizer = Localizer::new(common::global())
                .expect("options")
                .keeping_impossible();
            let found = localizer
                .localize(&scene.hand, &samples)
                .expect("localizes");
            let certificate = found.certificate.expect("the global search certifies");
            assert!(
                certificate.optimal && certificate.lower_bound >= certificate.best_cost,
                "{}: {certificate:?}",
                scene.description
            );
            complete += usize::from(certificate.complete);
            if certificate.complete {
                assert!(certificate.lower_bound > certificate.threshold);
            }
            let mut problem = LocalizationProblem::new(&scene.hand, &samples).expect("problem");
            for _ in 0..300 {
                let reached = random_minimum(&mut localizer, &mut problem, &mut rng);
                assert!(
                    reached.cost >= certificate.best_cost * (1.0 - 1e-6) - 1e-24,
                    "{}: a minimum at ({}, {}) costs {:e}, below the certified best {:e}",
                    scene.description,
                    reached.s0,
                    reached.s0_bar,
                    reached.cost,
                    certificate.best_cost
                );
                if reached.cost > certificate.threshold || !certificate.complete {
                    continue;
                }
                under += 1;
                assert!(
                    reported(&found, &reached),
                    "{}: a minimum at ({}, {}) costs {:e}, under the threshold {:e}, but the \
                     search reports only {:?}",
                    scene.description,
                    reached.s0,
                    reached.s0_bar,
                    reached.cost,
                    certificate.threshold,
                    listed(&found)
                );
            }
            assert!(found.perimeter == problem.object().perimeter());
        }
        assert!(under >= 500, "only {under} solves ended under a threshold");
        assert!(
            complete >= 18,
            "only {complete} of 24 certificates are complete"
        );
    }
}
