//! Online localization: samples arrive one at a time while the fingers roll, and after each
//! the localizer says where the fingers started and whether it is already sure (issue 6).
//!
//! # What "certain" means
//!
//! After an update the answer is *certain to `tolerance`* when
//!
//! * **it is unique**: the global search ([`Strategy::Global`], or the fused search when every
//!   sample so far has an offset) finds no other placement that fits the data as well within
//!   the noise, counting the images of the answer under the object's own rotational symmetry
//!   (both contacts moved by the same `j L / k`, which is the same physical grasp) as one;
//! * **it is precise**: both 1-sigma standard deviations are below `tolerance`;
//! * at least [`OnlineOptions::min_samples`] samples have arrived.
//!
//! # Cost per update
//!
//! Each update rebuilds the least-squares problem from the samples so far (linear in their
//! number) and runs Levenberg-Marquardt from the previous answer (the *warm start*), which
//! converges in a few iterations since one sample moves the minimum little. The global search,
//! which certifies uniqueness, runs only when it can change the verdict: on every update until
//! the answer is unique, once more when the uncertainty first drops below the tolerance (so
//! that "certain" always rests on a search over the data that include the last sample), every
//! [`OnlineOptions::recheck_every`] updates afterwards, and whenever the warm-started cost
//! jumps (the data left the basin). Each [`Update`] reports whether it searched globally and
//! how long it took.
//!
//! ```
//! use rollgrasp_estimation::{OnlineLocalizer, OnlineOptions, Sample};
//! use rollgrasp_geometry::{Curve, ShapeSpec};
//!
//! let object = ShapeSpec::Ellipse { a: 2.0, b: 1.0 }.build()?;
//! let finger = ShapeSpec::Disk { radius: 0.5 }.build()?;
//! let (s0, s0_bar) = (1.0, 4.0);
//! let mut online = OnlineLocalizer::new(&object, &finger, &finger, OnlineOptions::default())?;
//! for k in 0..12 {
//!     // Data that fit s0 = 1, s0_bar = 4 exactly (see the `localization` example).
//!     let (u, u_bar) = (0.15 * k as f64, 0.1 * k as f64);
//!     let object_turn = finger.total_curvature(0.0, u_bar)
//!         - object.total_curvature(s0_bar, s0_bar - u_bar);
//!     let theta = object_turn - finger.total_curvature(0.0, u) + object.total_curvature(s0, s0 - u);
//!     let update = online.push(Sample { t: k as f64, u, u_bar, theta, theta_bar: 0.0, offset: None })?;
//!     assert_eq!(update.samples, k + 1);
//!     assert_eq!(update.estimate.is_some(), k >= 2);
//!     // Without offsets an ellipse keeps four indistinguishable answers, only two of which
//!     // are the same grasp: never certain.
//!     assert!(!update.certain);
//! }
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::time::{Duration, Instant};

use rollgrasp_geometry::{Curve, Shape, periodic_distance};

use crate::localization::{
    Localization, LocalizationError, LocalizeOptions, Localizer, Sample, Strategy,
};

/// Default [`OnlineOptions::recheck_every`].
pub const DEFAULT_RECHECK_EVERY: usize = 10;
/// Default [`OnlineOptions::min_samples`].
pub const DEFAULT_MIN_SAMPLES: usize = 5;
/// A warm-started cost per equation this many times the previous one (plus the noise level)
/// means the data may have left the basin: search globally again.
const COST_JUMP: f64 = 4.0;

/// Settings of the [`OnlineLocalizer`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OnlineOptions {
    /// The 1-sigma uncertainty, in arc length, below which both contacts count as known.
    pub tolerance: f64,
    /// After certification, the global search is repeated every this many updates (at least 1).
    pub recheck_every: usize,
    /// No verdict "certain" before this many samples (at least 3).
    pub min_samples: usize,
    /// Use the offsets (fused localization) when every sample so far has one.
    pub use_offsets: bool,
    /// The localization settings (noise model, offset noise, grid, solver).
    pub localize: LocalizeOptions,
}

impl Default for OnlineOptions {
    fn default() -> Self {
        Self {
            tolerance: 0.01,
            recheck_every: DEFAULT_RECHECK_EVERY,
            min_samples: DEFAULT_MIN_SAMPLES,
            use_offsets: true,
            localize: LocalizeOptions::default(),
        }
    }
}

/// The current answer after an update.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// First-finger contact at the first sample, in `[0, L)`.
    pub s0: f64,
    /// Second-finger contact at the first sample, in `[0, L)`.
    pub s0_bar: f64,
    /// 1-sigma standard deviations of `s0` and `s0_bar`; `None` when not determined.
    pub std: Option<(f64, f64)>,
    /// The cost at the answer (fused cost when [`fused`](Self::fused)).
    pub cost: f64,
    /// The object's perimeter.
    pub perimeter: f64,
    /// Distinct grasps that fit as well as this one, by the last global search (1 = unique).
    pub alternatives: usize,
    /// Whether the offsets were used.
    pub fused: bool,
}

/// What one [`OnlineLocalizer::push`] found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Update {
    /// Samples received so far.
    pub samples: usize,
    /// The answer; `None` before three samples or while neither finger has rolled.
    pub estimate: Option<Estimate>,
    /// Unique and precise to the tolerance (see the [module documentation](self)).
    pub certain: bool,
    /// Whether this update ran the global search.
    pub global: bool,
    /// Wall time of the update.
    pub elapsed: Duration,
}

/// The online localizer: feed it samples with [`push`](Self::push).
#[derive(Debug)]
pub struct OnlineLocalizer<'a> {
    object: &'a Shape,
    finger: &'a Shape,
    finger_bar: &'a Shape,
    options: OnlineOptions,
    localizer: Localizer,
    samples: Vec<Sample>,
    symmetry: usize,
    last: Option<Estimate>,
    /// The last global search found a unique answer.
    unique: bool,
    /// A global search ran since the uncertainty fell below the tolerance.
    certified: bool,
    since_global: usize,
}

impl<'a> OnlineLocalizer<'a> {
    /// A localizer for these shapes.
    ///
    /// # Errors
    /// [`LocalizationError::ConstantCurvature`] for a disk-like object;
    /// [`LocalizationError::InvalidOption`] for a non-positive tolerance, `recheck_every == 0`,
    /// `min_samples < 3`, or invalid localization options.
    pub fn new(
        object: &'a Shape,
        finger: &'a Shape,
        finger_bar: &'a Shape,
        options: OnlineOptions,
    ) -> Result<Self, LocalizationError> {
        if object.is_constant_curvature() {
            return Err(LocalizationError::ConstantCurvature {
                curvature: object.curvature_range().1,
            });
        }
        if !(options.tolerance.is_finite() && options.tolerance > 0.0) {
            return Err(LocalizationError::InvalidOption {
                option: "tolerance",
                value: options.tolerance,
                reason: "must be finite and positive",
            });
        }
        if options.recheck_every == 0 {
            return Err(LocalizationError::InvalidOption {
                option: "recheck_every",
                value: 0.0,
                reason: "must be at least 1",
            });
        }
        if options.min_samples < 3 {
            return Err(LocalizationError::InvalidOption {
                option: "min_samples",
                value: options.min_samples as f64,
                reason: "must be at least 3",
            });
        }
        Ok(Self {
            object,
            finger,
            finger_bar,
            localizer: Localizer::new(options.localize)?,
            options,
            samples: Vec::new(),
            symmetry: symmetry_order(object),
            last: None,
            unique: false,
            certified: false,
            since_global: 0,
        })
    }

    /// The samples received so far.
    #[must_use]
    pub fn samples(&self) -> &[Sample] {
        &self.samples
    }

    /// The last answer, if any.
    #[must_use]
    pub fn estimate(&self) -> Option<Estimate> {
        self.last
    }

    /// The `k` of the object's `k`-fold rotational symmetry (1 for none).
    #[must_use]
    pub fn symmetry(&self) -> usize {
        self.symmetry
    }

    /// Adds one sample (with its measured [`offset`](Sample::offset), if the hand reports
    /// one) and updates the answer. The offsets are used once every sample so far has one
    /// (and [`OnlineOptions::use_offsets`]).
    ///
    /// # Errors
    /// [`LocalizationError::NonFinite`] or [`LocalizationError::TimeNotIncreasing`] for a bad
    /// sample, which is then *not* kept (the stream can go on); solver failures.
    pub fn push(&mut self, sample: Sample) -> Result<Update, LocalizationError> {
        let start = Instant::now();
        let index = self.samples.len();
        check_sample(index, &sample, self.samples.last())?;
        self.samples.push(sample);
        let mut global = false;
        let estimate = if self.samples.len() < 3 {
            None
        } else {
            match self.update(&mut global) {
                Ok(e) => Some(e),
                // Before the fingers roll the data say nothing yet; wait for more.
                Err(LocalizationError::NoRolling) => None,
                Err(e) => {
                    self.samples.pop();
                    return Err(e);
                }
            }
        };
        self.last = estimate.or(self.last);
        let precise = estimate
            .and_then(|e| e.std)
            .is_some_and(|(a, b)| a.max(b) < self.options.tolerance);
        let certain = estimate.is_some()
            && self.unique
            && self.certified
            && precise
            && self.samples.len() >= self.options.min_samples;
        Ok(Update {
            samples: self.samples.len(),
            estimate,
            certain,
            global,
            elapsed: start.elapsed(),
        })
    }

    /// The offsets are used now.
    fn fused_now(&self) -> bool {
        self.options.use_offsets && Strategy::for_samples(&self.samples) == Strategy::Fused
    }

    fn run(&mut self, warm: Option<(f64, f64)>) -> Result<(Localization, bool), LocalizationError> {
        if self.fused_now() {
            let found = match warm {
                Some(guess) => self.localizer.localize_fused_near(
                    self.object,
                    self.finger,
                    self.finger_bar,
                    &self.samples,
                    guess,
                )?,
                None => self.localizer.localize(
                    self.object,
                    self.finger,
                    self.finger_bar,
                    &self.samples,
                    &Strategy::Fused,
                )?,
            };
            return Ok((found, true));
        }
        let strategy = match warm {
            Some(guess) => Strategy::SingleStart {
                guess: Some(guess),
                seed: 0,
            },
            None => Strategy::Global,
        };
        let found = self.localizer.localize(
            self.object,
            self.finger,
            self.finger_bar,
            &self.samples,
            &strategy,
        )?;
        Ok((found, false))
    }

    fn update(&mut self, global: &mut bool) -> Result<Estimate, LocalizationError> {
        let fused_now = self.fused_now();
        let previous = self.last.filter(|e| e.fused == fused_now);
        let n_eq = (self.samples.len() - 1) as f64;
        let mut found = None;
        if let Some(prev) = previous {
            let (warm, fused) = self.run(Some((prev.s0, prev.s0_bar)))?;
            let per_eq = warm.cost / n_eq;
            let prev_per_eq = prev.cost / (n_eq - 1.0).max(1.0);
            // The noise level enters the jump test only when it is known: without a noise model
            // the residual variance is estimated from this very cost, which would hide any jump.
            let noise_level = if self.options.localize.noise.is_zero() {
                0.0
            } else {
                warm.residual_variance
            };
            let jumped = per_eq > COST_JUMP * (prev_per_eq + noise_level) + 1e-14;
            let precise = warm
                .std
                .is_some_and(|(a, b)| a.max(b) < self.options.tolerance);
            self.since_global += 1;
            let need_global = !self.unique
                || jumped
                || (precise && !self.certified)
                || self.since_global >= self.options.recheck_every;
            if !precise {
                self.certified = false;
            }
            if !need_global {
                found = Some((warm, fused, prev.alternatives));
            }
        }
        let (found, fused, alternatives) = match found {
            Some(f) => f,
            None => {
                *global = true;
                self.since_global = 0;
                let (g, fused) = self.run(None)?;
                let alternatives = self.distinct_grasps(&g);
                self.unique = alternatives == 1;
                let precise = g
                    .std
                    .is_some_and(|(a, b)| a.max(b) < self.options.tolerance);
                self.certified = precise;
                (g, fused, alternatives)
            }
        };
        Ok(Estimate {
            s0: found.s0,
            s0_bar: found.s0_bar,
            std: found.std,
            cost: found.cost,
            perimeter: found.perimeter,
            alternatives,
            fused,
        })
    }

    /// The equally good answers of a global search, counting images under the object's
    /// symmetry (both contacts moved by the same `j L / k`) once.
    fn distinct_grasps(&self, found: &Localization) -> usize {
        let l = found.perimeter;
        let k = self.symmetry.max(1);
        let step = l / k as f64;
        let eq = found.equivalents();
        let tol = 1e-6 * l;
        let mut classes: Vec<(f64, f64)> = Vec::new();
        for p in eq {
            let same = classes.iter().any(|&(a, b)| {
                (0..k).any(|j| {
                    let shift = j as f64 * step;
                    periodic_distance(p.s0, a + shift, l) <= tol.max(3.0 * std_of(found).0)
                        && periodic_distance(p.s0_bar, b + shift, l)
                            <= tol.max(3.0 * std_of(found).1)
                })
            });
            if !same {
                classes.push((p.s0, p.s0_bar));
            }
        }
        classes.len().max(1)
    }
}

fn std_of(found: &Localization) -> (f64, f64) {
    found.std.unwrap_or((0.0, 0.0))
}

fn check_sample(
    index: usize,
    s: &Sample,
    previous: Option<&Sample>,
) -> Result<(), LocalizationError> {
    let mut fields = vec![
        ("t", s.t),
        ("u", s.u),
        ("u_bar", s.u_bar),
        ("theta", s.theta),
        ("theta_bar", s.theta_bar),
    ];
    if let Some((x, y)) = s.offset {
        fields.push(("offset.x", x));
        fields.push(("offset.y", y));
    }
    for (field, value) in fields {
        if !value.is_finite() {
            return Err(LocalizationError::NonFinite {
                index,
                field,
                value,
            });
        }
    }
    if let Some(p) = previous {
        // Both times are finite (checked above).
        if s.t <= p.t {
            return Err(LocalizationError::TimeNotIncreasing {
                index,
                previous: p.t,
                time: s.t,
            });
        }
    }
    Ok(())
}

/// The largest `k <= 12` with `k_beta(s + L/k) = k_beta(s)` at 256 points (to `1e-7` of the
/// largest curvature); 1 when there is none.
#[must_use]
pub fn symmetry_order(object: &Shape) -> usize {
    let l = object.perimeter();
    let (lo, hi) = object.curvature_range();
    let tol = 1e-7 * lo.abs().max(hi.abs()) + 1e-12;
    let n = 256;
    let ks: Vec<f64> = (0..n)
        .map(|i| object.curvature(l * i as f64 / n as f64))
        .collect();
    (2..=12)
        .rev()
        .find(|&k| {
            (0..n).all(|i| {
                let s = l * i as f64 / n as f64;
                (object.curvature(s + l / k as f64) - ks[i]).abs() <= tol
            })
        })
        .unwrap_or(1)
}
