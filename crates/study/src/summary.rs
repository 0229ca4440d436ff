//! The tables' numbers, accumulated row by row in memory that does not grow with the number
//! of trials.

use crate::histogram::LogHistogram;
use crate::rows::{Record, Row};
use crate::trial::AMBIGUOUS;
use std::collections::BTreeMap;

/// One strategy on one kind of data (exact or noisy).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LocalizationGroup {
    /// Localizations attempted.
    pub trials: u64,
    /// Localizations that succeeded.
    pub successes: u64,
    /// Localizations that returned an error (counted as failures).
    pub errors: u64,
    /// Failures whose reported equally good answers include the truth: the data could not
    /// tell them apart, and the estimator said so.
    pub ambiguous: u64,
    /// Error as a fraction of the perimeter (localizations that ran).
    pub error: LogHistogram,
    /// Time per localization, microseconds.
    pub time_us: LogHistogram,
}

/// One strategy at one noise level, against the Cramer-Rao bound.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CrbGroup {
    /// Localizations attempted.
    pub trials: u64,
    /// Successful localizations with a reported covariance (the ones compared).
    pub compared: u64,
    /// Sum over compared of `(e0^2 + e1^2) / 2`.
    pub sum_sq: f64,
    /// Sum over compared of `(var0 + var1) / 2`.
    pub sum_var: f64,
    /// Sum over compared of `(e0^2 / var0 + e1^2 / var1) / 2`.
    pub sum_normalized: f64,
}

impl CrbGroup {
    /// Root mean square error of the compared localizations, arc length.
    pub fn rmse(&self) -> f64 {
        (self.sum_sq / self.compared as f64).sqrt()
    }
    /// Root mean of the reported variances (the bound), arc length.
    pub fn bound(&self) -> f64 {
        (self.sum_var / self.compared as f64).sqrt()
    }
    /// Root mean square of the errors in units of their own reported sigma (1 for an
    /// efficient estimator whose covariance is right).
    pub fn normalized(&self) -> f64 {
        (self.sum_normalized / self.compared as f64).sqrt()
    }
}

/// One control law at one noise level.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct GraspGroup {
    /// Procedures attempted.
    pub trials: u64,
    /// Procedures that completed (a grasp error exists).
    pub completed: u64,
    /// Completed with a grasp that holds.
    pub holds: u64,
    /// Grasp error as a fraction of the perimeter.
    pub error: LogHistogram,
    /// Failures by reason.
    pub failures: BTreeMap<String, u64>,
}

/// The tables of a study, accumulated row by row in memory independent of the number of
/// trials.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Summary {
    /// Trials seen.
    pub trials: u64,
    /// Trials per object kind: (seen, accepted).
    pub objects: BTreeMap<&'static str, (u64, u64)>,
    /// Rejected scenes by reason.
    pub rejected: BTreeMap<String, u64>,
    /// Localization by (strategy, exact or noisy); strategies in the order first seen.
    pub localization: Vec<((String, bool), LocalizationGroup)>,
    /// Noisy localization against the bound, by (strategy, noise level).
    pub crb: Vec<((String, f64), CrbGroup)>,
    /// Grasp by (law, noise level).
    pub grasp: Vec<((String, f64), GraspGroup)>,
}

fn entry<'a, K: PartialEq + Clone, V: Default>(v: &'a mut Vec<(K, V)>, key: &K) -> &'a mut V {
    let i = match v.iter().position(|(k, _)| k == key) {
        Some(i) => i,
        None => {
            v.push((key.clone(), V::default()));
            v.len() - 1
        }
    };
    &mut v[i].1
}

impl Summary {
    /// Adds one row.
    pub fn add(&mut self, row: &Row) {
        match row.record {
            Record::Scene => {
                self.trials += 1;
                let o = self.objects.entry(row.object.as_str()).or_insert((0, 0));
                o.0 += 1;
                if row.ok {
                    o.1 += 1;
                } else {
                    *self.rejected.entry(row.detail.clone()).or_insert(0) += 1;
                }
            }
            Record::Localization => {
                let noisy = row.noise > 0.0;
                let g = entry(&mut self.localization, &(row.label.clone(), noisy));
                g.trials += 1;
                g.successes += u64::from(row.ok);
                g.ambiguous += u64::from(row.detail == AMBIGUOUS);
                if row.error.is_nan() {
                    g.errors += 1;
                } else {
                    g.error.add(row.error / row.perimeter);
                }
                g.time_us.add(row.time_us);
                if noisy {
                    let c = entry(&mut self.crb, &(row.label.clone(), row.noise));
                    c.trials += 1;
                    if row.ok && row.var0 > 0.0 && row.var1 > 0.0 {
                        c.compared += 1;
                        c.sum_sq += 0.5 * (row.e0 * row.e0 + row.e1 * row.e1);
                        c.sum_var += 0.5 * (row.var0 + row.var1);
                        c.sum_normalized +=
                            0.5 * (row.e0 * row.e0 / row.var0 + row.e1 * row.e1 / row.var1);
                    }
                }
            }
            Record::Grasp => {
                let g = entry(&mut self.grasp, &(row.label.clone(), row.noise));
                g.trials += 1;
                if row.error.is_nan() {
                    *g.failures.entry(row.detail.clone()).or_insert(0) += 1;
                } else {
                    g.completed += 1;
                    g.holds += u64::from(row.ok);
                    g.error.add(row.error / row.perimeter);
                }
            }
        }
    }

    /// Accepted trials.
    pub fn accepted(&self) -> u64 {
        self.objects.values().map(|o| o.1).sum()
    }
}
