//! Percentiles in bounded memory: a histogram in logarithmic bins.

use std::collections::BTreeMap;

/// A histogram of positive values in logarithmic bins of 0.5 % relative width, with the exact
/// count, minimum and maximum: percentiles to 0.5 % in memory that does not grow with the
/// number of values (at most a few thousand bins are ever occupied between `1e-18` and `1e6`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LogHistogram {
    bins: BTreeMap<i32, u64>,
    /// Values at or below [`LogHistogram::FLOOR`] (zero included).
    low: u64,
    count: u64,
    min: f64,
    max: f64,
}

impl LogHistogram {
    /// Values at or below this share one bin (reported as the exact minimum).
    pub const FLOOR: f64 = 1e-18;
    const RATIO: f64 = 1.005;

    /// Adds a value; NaN is ignored (the caller counts failures separately), negative values
    /// count as zero.
    pub fn add(&mut self, v: f64) {
        if v.is_nan() {
            return;
        }
        let v = v.max(0.0);
        if self.count == 0 {
            self.min = v;
            self.max = v;
        } else {
            self.min = self.min.min(v);
            self.max = self.max.max(v);
        }
        self.count += 1;
        if v <= Self::FLOOR {
            self.low += 1;
        } else {
            let b = ((v / Self::FLOOR).ln() / Self::RATIO.ln()).floor();
            // Finite values stay far inside i32 (ln(1e308 / 1e-18) / ln(1.005) < 1.6e5).
            let b = if b.is_finite() { b as i32 } else { i32::MAX };
            *self.bins.entry(b).or_insert(0) += 1;
        }
    }

    /// Adds every value of `other` (exactly: the bins are the same).
    pub fn merge(&mut self, other: &LogHistogram) {
        if other.count == 0 {
            return;
        }
        if self.count == 0 {
            self.min = other.min;
            self.max = other.max;
        } else {
            self.min = self.min.min(other.min);
            self.max = self.max.max(other.max);
        }
        self.count += other.count;
        self.low += other.low;
        for (&b, &c) in &other.bins {
            *self.bins.entry(b).or_insert(0) += c;
        }
    }

    /// Number of values added.
    pub fn count(&self) -> u64 {
        self.count
    }

    /// The largest value (NaN when empty).
    pub fn max(&self) -> f64 {
        if self.count == 0 { f64::NAN } else { self.max }
    }

    /// The `q`-quantile by the nearest-rank rule (the smallest value with at least `q n`
    /// values at or below it), to the bin's 0.5 %; NaN when empty.
    pub fn quantile(&self, q: f64) -> f64 {
        if self.count == 0 {
            return f64::NAN;
        }
        let rank = ((q.clamp(0.0, 1.0) * self.count as f64).ceil() as u64).max(1);
        if rank >= self.count {
            return self.max;
        }
        let mut seen = self.low;
        if seen >= rank {
            return self.min;
        }
        for (&b, &c) in &self.bins {
            seen += c;
            if seen >= rank {
                // The bin's geometric middle, inside the exact range of the data.
                let mid = Self::FLOOR * Self::RATIO.powf(f64::from(b) + 0.5);
                return mid.clamp(self.min, self.max);
            }
        }
        self.max
    }

    /// Fraction of values at or below `v` (bin resolution), for cumulative plots.
    pub fn fraction_below(&self, v: f64) -> f64 {
        if self.count == 0 {
            return f64::NAN;
        }
        let mut seen = self.low;
        if v > Self::FLOOR {
            let top = ((v / Self::FLOOR).ln() / Self::RATIO.ln()).floor();
            for (&b, &c) in &self.bins {
                if f64::from(b) > top {
                    break;
                }
                seen += c;
            }
        }
        seen as f64 / self.count as f64
    }
}
