//! The online localizer: samples one at a time, a verdict after each.

use crate::arrays;
use crate::errors;
use crate::localize::{Search, hand};
use crate::shapes::Shape;
use pyo3::prelude::*;
use rollgrasp_estimation::{OnlineLocalizer, OnlineOptions};

/// What one `OnlineLocalizer.update` found.
#[pyclass(module = "rollgrasp", frozen, get_all, name = "OnlineUpdate")]
#[derive(Debug, Clone)]
pub struct Update {
    /// Samples received so far.
    samples: usize,
    /// Finger 1's contact at the first sample, or `None` before an estimate exists.
    s0: Option<f64>,
    /// Finger 2's contact at the first sample, or `None`.
    s0_bar: Option<f64>,
    /// 1-sigma of `(s0, s0_bar)`, or `None`.
    std: Option<(f64, f64)>,
    /// The cost at the estimate, or `None`.
    cost: Option<f64>,
    /// Distinct grasps that fit as well (1 = unique), or `None`.
    alternatives: Option<usize>,
    /// Whether the estimate used the finger offsets.
    fused: bool,
    /// Unique and precise to the tolerance.
    certain: bool,
    /// Whether this update ran the global search.
    global_search: bool,
}

#[pymethods]
impl Update {
    fn __repr__(&self) -> String {
        format!(
            "OnlineUpdate(samples={}, s0={:?}, s0_bar={:?}, certain={})",
            self.samples, self.s0, self.s0_bar, self.certain
        )
    }
}

/// The online localizer (see the stub).
#[pyclass(module = "rollgrasp", name = "OnlineLocalizer")]
#[derive(Debug)]
pub struct PyOnlineLocalizer {
    inner: OnlineLocalizer<'static>,
}

#[pymethods]
impl PyOnlineLocalizer {
    #[new]
    #[pyo3(signature = (object, finger, finger_bar, *, tolerance=0.01, strategy="fused",
        noise_u=None, noise_theta=None, noise_offset=None, recheck_every=None, min_samples=5))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        object: &Bound<'_, Shape>,
        finger: &Bound<'_, Shape>,
        finger_bar: &Bound<'_, Shape>,
        tolerance: f64,
        strategy: &str,
        noise_u: Option<f64>,
        noise_theta: Option<f64>,
        noise_offset: Option<f64>,
        recheck_every: Option<usize>,
        min_samples: usize,
    ) -> PyResult<Self> {
        let search = Search {
            strategy: Some(strategy),
            starts: 20,
            seed: 0,
            guess: None,
            noise_u: noise_u.unwrap_or(0.0),
            noise_theta: noise_theta.unwrap_or(0.0),
            noise_offset: noise_offset.unwrap_or(0.0),
        };
        let localize = search.options(search.strategy(&[])?.0)?;
        let mut options = OnlineOptions::default()
            .with_tolerance(tolerance)
            .with_min_samples(min_samples)
            .with_localize(localize);
        if let Some(every) = recheck_every {
            options = options.with_recheck_every(every);
        }
        let inner = OnlineLocalizer::new_owned(hand(object, finger, finger_bar), options)
            .map_err(|e| errors::localization(&e))?;
        Ok(Self { inner })
    }

    /// Adds one sample (5 or 7 numbers: `t, u, u_bar, theta, theta_bar[, offset_x,
    /// offset_y]`) and updates the answer. A refused sample is not kept.
    fn update(&mut self, py: Python<'_>, sample: &Bound<'_, PyAny>) -> PyResult<Update> {
        let sample = arrays::one_sample(sample, "sample")?;
        let inner = &mut self.inner;
        let update = py
            .detach(|| inner.push(sample))
            .map_err(|e| errors::localization(&e))?;
        let e = update.estimate;
        Ok(Update {
            samples: update.samples,
            s0: e.map(|e| e.s0),
            s0_bar: e.map(|e| e.s0_bar),
            std: e.and_then(|e| e.std),
            cost: e.map(|e| e.cost),
            alternatives: e.map(|e| e.alternatives),
            fused: e.is_some_and(|e| e.fused),
            certain: update.certain,
            global_search: update.global,
        })
    }

    /// Samples received so far, as an `(n, 5)` or `(n, 7)` array.
    #[getter]
    fn samples<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(arrays::samples_array(py, self.inner.samples())?.into_any())
    }

    /// The `k` of the object's `k`-fold rotational symmetry (1 for none).
    #[getter]
    fn symmetry(&self) -> usize {
        self.inner.symmetry()
    }
}
