//! How far a localization is from the truth, up to the object's rotational symmetry.

use crate::scene::Experiment;
use rollgrasp_control::GraspPlan;
use rollgrasp_estimation::Localization;
use rollgrasp_geometry::{periodic_distance, wrap};

// The procedure scores against the same symmetry order the online localizer uses to tell
// its equally good answers apart, so it is that one, not a copy.
pub use rollgrasp_estimation::symmetry_order;

/// A localization compared with the truth.
#[derive(Debug, Clone, PartialEq)]
pub struct Score {
    /// The distance from the estimate to the nearest of the truth's equally good answers (the
    /// larger of the two fingers', the short way round).
    pub error: f64,
    /// The object's rotational symmetry order `k` (1 when it has none).
    pub symmetry: usize,
    /// The truth's equally good answers `(s0, s0_bar)`, in `[0, L)` (the truth first).
    pub truth_equivalents: Vec<(f64, f64)>,
    /// The symmetry shift `(i L/k, j L/k)` from the truth to the image the estimate is
    /// nearest to (`(0, 0)` for an object without symmetry).
    pub symmetry_shift: (f64, f64),
}

impl Score {
    /// The grasp targets for the true contacts, in `[0, L)`: the plan's targets (in the
    /// estimate's frame) moved back by the symmetry shift.
    pub fn grasp_target(&self, plan: &GraspPlan, l: f64) -> (f64, f64) {
        (
            wrap(plan.target.0 - self.symmetry_shift.0, l),
            wrap(plan.target.1 - self.symmetry_shift.1, l),
        )
    }
}

/// Scores `localization` against the experiment's true contacts at `t = 0`, with the
/// symmetry order found from the object itself.
pub fn score(experiment: &Experiment, localization: &Localization) -> Score {
    let l = experiment.perimeter();
    let initial = experiment.initial();
    let symmetry = symmetry_order(&experiment.hand().object);
    let truth_equivalents = equivalents(initial.s, initial.s_bar, symmetry, l);
    let estimate = (localization.s0, localization.s0_bar);
    let (nearest, error) = truth_equivalents
        .iter()
        .enumerate()
        .map(|(i, t)| (i, pair_distance(estimate, *t, l)))
        .fold(
            (0, f64::INFINITY),
            |best, x| if x.1 < best.1 { x } else { best },
        );
    // The symmetry that maps the truth to the image the estimate found: the hand's targets
    // are in the estimate's frame, so the truth's contacts go to the targets moved back by it.
    let step = l / symmetry as f64;
    let symmetry_shift = (
        (nearest / symmetry) as f64 * step,
        (nearest % symmetry) as f64 * step,
    );
    Score {
        error,
        symmetry,
        truth_equivalents,
        symmetry_shift,
    }
}

/// The truth's images under a `k`-fold symmetry, each coordinate independently, in `[0, L)`;
/// the truth itself first.
pub fn equivalents(s0: f64, s0_bar: f64, k: usize, l: f64) -> Vec<(f64, f64)> {
    let k = k.max(1);
    let step = l / k as f64;
    let mut v = Vec::with_capacity(k * k);
    for i in 0..k {
        for j in 0..k {
            v.push((
                wrap(s0 + i as f64 * step, l),
                wrap(s0_bar + j as f64 * step, l),
            ));
        }
    }
    v
}

/// The larger of the two coordinates' distances, the short way round.
pub fn pair_distance(a: (f64, f64), b: (f64, f64), l: f64) -> f64 {
    periodic_distance(a.0, b.0, l).max(periodic_distance(a.1, b.1, l))
}
