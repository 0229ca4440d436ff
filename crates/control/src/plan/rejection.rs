//! Why the planner rejects a candidate grasp, as values: the check that failed and its numbers.

use super::Candidate;
use rollgrasp_geometry::Finger;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt;

/// Why a candidate grasp is rejected: the first of the planner's feasibility checks it fails
/// (see [`GraspPlanner`](crate::GraspPlanner)), with the numbers it failed on.
///
/// `Display` gives the sentence a report prints; [`kind`](Rejection::kind) and
/// [`code`](Rejection::code) tell the reasons apart without reading it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub enum Rejection {
    /// The pair's chord leaves the object (possible on a non-convex object): squeezing the two
    /// contacts together would not hold it.
    ChordLeavesObject {
        /// Where, as a fraction of the way along the chord from `s` to `s_bar`.
        fraction: f64,
        /// The signed distance of that chord point from the boundary (not negative: outside
        /// or on it; NaN if it could not be computed).
        outside: f64,
    },
    /// The contact condition `k_alpha(u) + k_beta(s) > margin` fails somewhere along a
    /// finger's path: there the contact would speed up without bound or be lost.
    ContactCondition {
        /// The finger whose path fails.
        finger: Finger,
        /// The smallest relative curvature along its path, 1/length.
        relative_curvature: f64,
        /// The margin it had to stay above, 1/length
        /// ([`PlanOptions::curvature_margin_for`](crate::PlanOptions::curvature_margin_for)).
        margin: f64,
    },
    /// A finger's boundary reaches into the object away from its contact.
    FingerPenetratesObject {
        /// The finger.
        finger: Finger,
        /// How deep, in length units (NaN if it could not be computed).
        depth: f64,
        /// Where, as a fraction of the way from the start to the targets.
        fraction: f64,
    },
    /// The two fingers come closer to each other than the allowed gap.
    FingersTooClose {
        /// Their distance, in length units (NaN if it could not be computed).
        gap: f64,
        /// The smallest allowed gap, in length units
        /// ([`PlanOptions::min_gap_for`](crate::PlanOptions::min_gap_for)).
        min_gap: f64,
        /// Where, as a fraction of the way from the start to the targets.
        fraction: f64,
    },
}

impl Rejection {
    /// Which check failed.
    pub fn kind(&self) -> RejectionKind {
        match self {
            Rejection::ChordLeavesObject { .. } => RejectionKind::ChordLeavesObject,
            Rejection::ContactCondition { .. } => RejectionKind::ContactCondition,
            Rejection::FingerPenetratesObject { .. } => RejectionKind::FingerPenetratesObject,
            Rejection::FingersTooClose { .. } => RejectionKind::FingersTooClose,
        }
    }

    /// The stable machine-readable name of the check that failed: [`RejectionKind::code`].
    pub fn code(&self) -> &'static str {
        self.kind().code()
    }
}

impl fmt::Display for Rejection {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Rejection::ChordLeavesObject { fraction, outside } => write!(
                f,
                "the chord leaves the object ({:.0} % along it, {outside:.3e} outside)",
                100.0 * fraction
            ),
            Rejection::ContactCondition {
                finger,
                relative_curvature,
                margin,
            } => write!(
                f,
                "contact condition: {finger}'s relative curvature falls to \
                 {relative_curvature:.3e} (margin {margin:.3e}) along its path"
            ),
            Rejection::FingerPenetratesObject {
                finger,
                depth,
                fraction,
            } => write!(
                f,
                "{finger} passes through the object (depth {depth:.3e}) {:.0} % of the way",
                100.0 * fraction
            ),
            Rejection::FingersTooClose {
                gap,
                min_gap,
                fraction,
            } => write!(
                f,
                "the fingers come within {gap:.3e} of each other (minimum {min_gap:.3e}) {:.0} % of \
                 the way",
                100.0 * fraction
            ),
        }
    }
}

/// The planner's feasibility checks, as a [`Rejection`] names the one that failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum RejectionKind {
    /// [`Rejection::ChordLeavesObject`].
    ChordLeavesObject,
    /// [`Rejection::ContactCondition`].
    ContactCondition,
    /// [`Rejection::FingerPenetratesObject`].
    FingerPenetratesObject,
    /// [`Rejection::FingersTooClose`].
    FingersTooClose,
}

impl RejectionKind {
    /// Every kind, in the order of their [`label`](RejectionKind::label)s.
    pub const ALL: [RejectionKind; 4] = [
        RejectionKind::ChordLeavesObject,
        RejectionKind::ContactCondition,
        RejectionKind::FingerPenetratesObject,
        RejectionKind::FingersTooClose,
    ];

    /// A stable, machine-readable name, in snake case: `chord_leaves_object`,
    /// `contact_condition`, `finger_penetrates_object` or `fingers_too_close`. A code never
    /// changes once given.
    pub fn code(self) -> &'static str {
        match self {
            RejectionKind::ChordLeavesObject => "chord_leaves_object",
            RejectionKind::ContactCondition => "contact_condition",
            RejectionKind::FingerPenetratesObject => "finger_penetrates_object",
            RejectionKind::FingersTooClose => "fingers_too_close",
        }
    }

    /// The words a summary counts it under, e.g. "contact condition fails".
    pub fn label(self) -> &'static str {
        match self {
            RejectionKind::ChordLeavesObject => "chord leaves the object",
            RejectionKind::ContactCondition => "contact condition fails",
            RejectionKind::FingerPenetratesObject => "finger passes through the object",
            RejectionKind::FingersTooClose => "fingers too close",
        }
    }
}

/// How many candidates were rejected for each reason.
///
/// `Display` lists the counts in the order of the kinds' labels, "3 contact condition fails,
/// 2 fingers too close", and nothing when none was rejected.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct RejectionCounts {
    counts: BTreeMap<RejectionKind, usize>,
}

impl RejectionCounts {
    /// The counts over `candidates` (feasible ones count for nothing).
    pub fn of(candidates: &[Candidate]) -> RejectionCounts {
        let mut counts = RejectionCounts::default();
        for rejection in candidates.iter().filter_map(|c| c.rejection.as_ref()) {
            *counts.counts.entry(rejection.kind()).or_default() += 1;
        }
        counts
    }

    /// How many were rejected as `kind`.
    pub fn get(&self, kind: RejectionKind) -> usize {
        self.counts.get(&kind).copied().unwrap_or(0)
    }

    /// How many were rejected in all.
    pub fn total(&self) -> usize {
        self.counts.values().sum()
    }

    /// True when none was rejected.
    pub fn is_empty(&self) -> bool {
        self.total() == 0
    }

    /// The kinds with at least one rejection and their counts, in the order of their labels.
    pub fn iter(&self) -> impl Iterator<Item = (RejectionKind, usize)> + '_ {
        RejectionKind::ALL
            .into_iter()
            .map(|kind| (kind, self.get(kind)))
            .filter(|&(_, n)| n > 0)
    }
}

impl fmt::Display for RejectionCounts {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, (kind, n)) in self.iter().enumerate() {
            if i > 0 {
                f.write_str(", ")?;
            }
            write!(f, "{n} {}", kind.label())?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeSet;

    fn one_of_each() -> [Rejection; 4] {
        [
            Rejection::ChordLeavesObject {
                fraction: 0.25,
                outside: 1.5e-3,
            },
            Rejection::ContactCondition {
                finger: Finger::Second,
                relative_curvature: 0.0421,
                margin: 0.1,
            },
            Rejection::FingerPenetratesObject {
                finger: Finger::First,
                depth: 2.5e-4,
                fraction: 0.5,
            },
            Rejection::FingersTooClose {
                gap: 0.01234,
                min_gap: 0.02,
                fraction: 1.0,
            },
        ]
    }

    /// The sentences are the ones reports print, word for word, and each starts the way its
    /// kind's label says.
    #[test]
    fn rejections_read_as_the_reports_print_them() {
        let texts: Vec<String> = one_of_each().iter().map(Rejection::to_string).collect();
        assert_eq!(
            texts,
            [
                "the chord leaves the object (25 % along it, 1.500e-3 outside)",
                "contact condition: finger 2's relative curvature falls to 4.210e-2 (margin \
                 1.000e-1) along its path",
                "finger 1 passes through the object (depth 2.500e-4) 50 % of the way",
                "the fingers come within 1.234e-2 of each other (minimum 2.000e-2) 100 % of the \
                 way",
            ]
        );
    }

    #[test]
    fn kinds_have_distinct_snake_case_codes_and_labels_in_order() {
        let kinds: Vec<RejectionKind> = one_of_each().iter().map(Rejection::kind).collect();
        assert_eq!(kinds, RejectionKind::ALL);
        let codes: BTreeSet<&str> = kinds.iter().map(|k| k.code()).collect();
        assert_eq!(codes.len(), kinds.len());
        for code in &codes {
            assert!(
                code.chars().all(|c| c.is_ascii_lowercase() || c == '_'),
                "{code}"
            );
        }
        for r in one_of_each() {
            assert_eq!(r.code(), r.kind().code());
        }
        // `ALL` (and so every summary) is in the labels' alphabetical order.
        let labels: Vec<&str> = RejectionKind::ALL.iter().map(|k| k.label()).collect();
        let mut sorted = labels.clone();
        sorted.sort_unstable();
        assert_eq!(labels, sorted);
    }

    #[test]
    fn counts_list_each_reason_once_in_label_order() {
        let candidate = |rejection: Option<Rejection>| Candidate {
            pair_index: 0,
            target: (0.0, 1.0),
            delta: (0.1, -0.1),
            tau: 1.0,
            min_relative_curvature: (1.0, 1.0),
            feasible: rejection.is_none(),
            rejection,
        };
        let [chord, contact, _, close] = one_of_each();
        let candidates = [
            candidate(Some(close)),
            candidate(Some(contact)),
            candidate(None),
            candidate(Some(close)),
            candidate(Some(chord)),
            candidate(Some(contact)),
            candidate(Some(contact)),
        ];
        let counts = RejectionCounts::of(&candidates);
        assert_eq!(
            counts.to_string(),
            "1 chord leaves the object, 3 contact condition fails, 2 fingers too close"
        );
        assert_eq!(counts.get(RejectionKind::ContactCondition), 3);
        assert_eq!(counts.get(RejectionKind::FingerPenetratesObject), 0);
        assert_eq!(counts.total(), 6);
        assert!(!counts.is_empty());
        let none = RejectionCounts::of(&candidates[2..3]);
        assert!(none.is_empty() && none.to_string().is_empty());
    }
}
