//! `localize`: where the fingers touched the object at the first sample, and the result class.

use crate::arrays;
use crate::errors;
use crate::shapes::Shape;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rollgrasp_estimation::{
    FusedOptions, GridOptions, Localization as Found, LocalizeOptions, Localizer,
    MultiStartOptions, NoiseModel, Sample, SingleStartOptions, Strategy,
};
use rollgrasp_geometry::Hand;
use std::time::Instant;

/// The strategy names, as the command line's `--strategy` spells them.
pub const STRATEGIES: [&str; 4] = ["single", "multi", "global", "fused"];

/// The search settings of `localize` (the command line's flags of the same names).
#[derive(Debug, Clone, Copy)]
pub struct Search<'a> {
    /// `single`, `multi`, `global`, `fused`, or `None` for the command line's default.
    pub strategy: Option<&'a str>,
    /// `multi`: random starts.
    pub starts: usize,
    /// `single` / `multi`: seed of the random starts.
    pub seed: u64,
    /// `single`: the initial guess.
    pub guess: Option<(f64, f64)>,
    /// 1-sigma of the tactile readings; 0 estimates it from the residuals.
    pub noise_u: f64,
    /// 1-sigma of the finger rotations; 0 estimates it from the residuals.
    pub noise_theta: f64,
    /// `fused`: 1-sigma of each offset coordinate; 0 estimates it from the residuals.
    pub noise_offset: f64,
}

impl Search<'_> {
    /// The strategy and its name: `None` chooses as the command line does (`fused` when every
    /// sample has an offset, else `global`).
    pub fn strategy(&self, samples: &[Sample]) -> PyResult<(Strategy, &'static str)> {
        let strategy = match self.strategy {
            None => Strategy::for_samples(samples),
            Some("single") => Strategy::SingleStart(SingleStartOptions::new(self.guess, self.seed)),
            Some("multi") => Strategy::MultiStart(MultiStartOptions::new(self.starts, self.seed)),
            Some("global") => Strategy::Global(GridOptions::default()),
            Some("fused") => Strategy::Fused(FusedOptions::default()),
            Some(other) => {
                return Err(errors::input(format!(
                    "strategy must be one of {}, got {other:?}",
                    STRATEGIES.join(", ")
                )));
            }
        };
        Ok((strategy, strategy_name(&strategy)))
    }

    /// The localization options with `strategy`.
    pub fn options(&self, mut strategy: Strategy) -> PyResult<LocalizeOptions> {
        for (name, value) in [
            ("noise_u", self.noise_u),
            ("noise_theta", self.noise_theta),
            ("noise_offset", self.noise_offset),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(errors::input(format!(
                    "{name} must be a finite number >= 0 (0: estimate it from the residuals), \
                     got {value}"
                )));
            }
        }
        if let Strategy::Fused(fused) = &mut strategy {
            fused.offset_noise = self.noise_offset;
        }
        Ok(LocalizeOptions::new(strategy)
            .with_noise(NoiseModel::new(self.noise_u, self.noise_theta)))
    }
}

/// The strategy's name as `--strategy` spells it.
pub fn strategy_name(strategy: &Strategy) -> &'static str {
    match strategy {
        Strategy::SingleStart(_) => "single",
        Strategy::MultiStart(_) => "multi",
        Strategy::Fused(_) => "fused",
        _ => "global",
    }
}

/// The hand of three shapes.
pub fn hand(
    object: &Bound<'_, Shape>,
    finger: &Bound<'_, Shape>,
    finger_bar: &Bound<'_, Shape>,
) -> Hand {
    Hand {
        object: object.get().inner.clone(),
        finger: finger.get().inner.clone(),
        finger_bar: finger_bar.get().inner.clone(),
    }
}

/// The result of `localize`: the estimate, every local minimum found, the 1-sigma and the
/// warnings.
#[pyclass(module = "rollgrasp", frozen, name = "Localization")]
#[derive(Debug, Clone)]
pub struct PyLocalization {
    found: Found,
    strategy: &'static str,
}

impl PyLocalization {
    /// The result class of `found`, searched with `strategy`.
    pub fn new(found: Found, strategy: &'static str) -> Self {
        Self { found, strategy }
    }
}

#[pymethods]
impl PyLocalization {
    /// Finger 1's contact on the object at the first sample, in `[0, L)`.
    #[getter]
    fn s0(&self) -> f64 {
        self.found.s0
    }
    /// Finger 2's contact on the object at the first sample, in `[0, L)`.
    #[getter]
    fn s0_bar(&self) -> f64 {
        self.found.s0_bar
    }
    /// The cost `sum r_i^2` (equation 12; the fused cost with `fused`) at the estimate.
    #[getter]
    fn cost(&self) -> f64 {
        self.found.cost
    }
    /// The object's perimeter `L`.
    #[getter]
    fn perimeter(&self) -> f64 {
        self.found.perimeter
    }
    /// 1-sigma of `(s0, s0_bar)`, or `None` when the problem is singular at the answer.
    #[getter]
    fn std(&self) -> Option<(f64, f64)> {
        self.found.std
    }
    /// The 2 x 2 covariance of `(s0, s0_bar)` behind `std`, or `None`.
    #[getter]
    fn covariance(&self) -> Option<[[f64; 2]; 2]> {
        self.found.covariance
    }
    /// Every distinct local minimum found, best first, as `(s0, s0_bar, cost)`.
    #[getter]
    fn solutions(&self) -> Vec<(f64, f64, f64)> {
        self.found
            .solutions
            .iter()
            .map(|p| (p.s0, p.s0_bar, p.cost))
            .collect()
    }
    /// How many of `solutions` (the first ones) fit the data as well as the best.
    #[getter]
    fn equivalent(&self) -> usize {
        self.found.equivalent
    }
    /// The answers as good as the best (the first `equivalent` solutions).
    #[getter]
    fn equivalents(&self) -> Vec<(f64, f64, f64)> {
        self.found
            .equivalents()
            .iter()
            .map(|p| (p.s0, p.s0_bar, p.cost))
            .collect()
    }
    /// The warnings, as the command line prints them.
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.found
            .warnings
            .iter()
            .map(ToString::to_string)
            .collect()
    }
    /// The strategy that ran: `single`, `multi`, `global` or `fused`.
    #[getter]
    fn strategy(&self) -> &'static str {
        self.strategy
    }
    /// The global search's grid side, when a grid ran (`global`, `fused`), else `None`.
    #[getter]
    fn grid_size(&self) -> Option<usize> {
        self.found.grid_size
    }
    /// Whether the answer is certified: the global search's branch and bound proved that no
    /// placement fits better (`global` with an optimal certificate); `False` for `fused` (a
    /// grid, no proof) and for the random starts of `single` and `multi`.
    #[getter]
    fn certified(&self) -> bool {
        self.found.certificate.is_some_and(|c| c.optimal)
    }
    /// What the global search's branch and bound proved, as a dict (`best_cost`, `cells`,
    /// `complete`, `lower_bound`, `optimal`, `searched`, `threshold`, the keys of the JSON
    /// documents),
    /// or `None` for the other strategies.
    #[getter]
    fn certificate<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(c) = self.found.certificate else {
            return Ok(None);
        };
        let d = PyDict::new(py);
        d.set_item("best_cost", c.best_cost)?;
        d.set_item("cells", c.cells)?;
        d.set_item("complete", c.complete)?;
        d.set_item(
            "lower_bound",
            c.lower_bound.is_finite().then_some(c.lower_bound),
        )?;
        d.set_item("optimal", c.optimal)?;
        d.set_item("searched", c.searched)?;
        d.set_item("threshold", c.threshold)?;
        Ok(Some(d))
    }
    /// The residual variance used: the noise model's, or `cost / (n - 2)`.
    #[getter]
    fn residual_variance(&self) -> f64 {
        self.found.residual_variance
    }

    fn __repr__(&self) -> String {
        format!(
            "Localization(s0={:?}, s0_bar={:?}, cost={:e}, strategy={:?}, solutions={}, equivalent={})",
            self.found.s0,
            self.found.s0_bar,
            self.found.cost,
            self.strategy,
            self.found.solutions.len(),
            self.found.equivalent
        )
    }
}

/// Localizes the fingers (see the stub for the parameters).
#[pyfunction]
#[pyo3(signature = (object, finger, finger_bar, samples, *, strategy=None, noise_u=None,
    noise_theta=None, noise_offset=None, starts=20, seed=0, guess=None))]
#[allow(clippy::too_many_arguments)]
pub fn localize(
    py: Python<'_>,
    object: &Bound<'_, Shape>,
    finger: &Bound<'_, Shape>,
    finger_bar: &Bound<'_, Shape>,
    samples: &Bound<'_, PyAny>,
    strategy: Option<&str>,
    noise_u: Option<f64>,
    noise_theta: Option<f64>,
    noise_offset: Option<f64>,
    starts: usize,
    seed: u64,
    guess: Option<(f64, f64)>,
) -> PyResult<PyLocalization> {
    let samples = arrays::samples(samples, "samples")?;
    let search = Search {
        strategy,
        starts,
        seed,
        guess,
        noise_u: noise_u.unwrap_or(0.0),
        noise_theta: noise_theta.unwrap_or(0.0),
        noise_offset: noise_offset.unwrap_or(0.0),
    };
    let (strategy, name) = search.strategy(&samples)?;
    let options = search.options(strategy)?;
    let hand = hand(object, finger, finger_bar);
    let found = py
        .detach(|| Localizer::new(options).and_then(|mut l| l.localize(&hand, &samples)))
        .map_err(|e| errors::localization(&e))?;
    Ok(PyLocalization::new(found, name))
}

/// The time of the same call as `localize(..., strategy=strategy)` made from Rust, for the
/// overhead benchmark: the mean seconds of `repeats` calls, with the inputs converted once
/// beforehand.
#[pyfunction]
#[pyo3(name = "_rust_localize_seconds", signature = (object, finger, finger_bar, samples, repeats, *, strategy=None))]
pub fn rust_localize_seconds(
    py: Python<'_>,
    object: &Bound<'_, Shape>,
    finger: &Bound<'_, Shape>,
    finger_bar: &Bound<'_, Shape>,
    samples: &Bound<'_, PyAny>,
    repeats: usize,
    strategy: Option<&str>,
) -> PyResult<f64> {
    let samples = arrays::samples(samples, "samples")?;
    let search = Search {
        strategy,
        starts: 20,
        seed: 0,
        guess: None,
        noise_u: 0.0,
        noise_theta: 0.0,
        noise_offset: 0.0,
    };
    let (strategy, _) = search.strategy(&samples)?;
    let options = search.options(strategy)?;
    let hand = hand(object, finger, finger_bar);
    let repeats = repeats.max(1);
    py.detach(|| {
        let start = Instant::now();
        for _ in 0..repeats {
            let found = Localizer::new(options).and_then(|mut l| l.localize(&hand, &samples))?;
            std::hint::black_box(found);
        }
        Ok(start.elapsed().as_secs_f64() / repeats as f64)
    })
    .map_err(|e| errors::localization(&e))
}
