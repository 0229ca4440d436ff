//! # rollgrasp-python: the Python module `rollgrasp`
//!
//! The top layer beside the command line: Python bindings (pyo3, the stable ABI from Python
//! 3.9, built with maturin: `pip install ./crates/python`) of the geometry, estimation and
//! simulation layers, with numpy arrays in and out. It computes nothing itself: every number
//! comes from a library call, and every error is the library's, raised as a subclass of
//! `rollgrasp.RollgraspError` with the library's message and `code`.
//!
//! * `arrays`: every array argument checked (shape, dtype float64, finite values) with a
//!   message that names it; the samples arrays `(n, 5)` / `(n, 7)`.
//! * `shapes`: `Disk`, `Ellipse`, `ClosedSpline` (subclasses of `Shape`), their queries over
//!   arrays of arc-length positions and their antipodal pairs.
//! * `localize`: `localize` and its result class `Localization`.
//! * `online`: `OnlineLocalizer`.
//! * `scene`: `Scene`, scene and measurements files, `simulate`, `run` (the report as a dict
//!   with the keys of the command line's `report.json`).
//! * `errors`: the exception classes.
//!
//! Long calls (localization, simulation, the procedure, antipodal pairs) release the GIL.
//! The module is tested from Python (`crates/python/tests`, pytest); its Rust library has no
//! tests of its own because a Rust test binary would have to link libpython.
//!
//! ## Example
//!
//! ```python
//! import numpy as np, rollgrasp
//! scene = rollgrasp.load_scene("fixtures/figure6.ron")
//! samples = rollgrasp.load_measurements("fixtures/figure6.measurements.ron")
//! found = rollgrasp.localize(scene.object, scene.finger, scene.finger_bar, samples)
//! print(found.s0, found.s0_bar)
//! ```

mod arrays;
mod errors;
mod localize;
mod online;
mod scene;
mod shapes;

use pyo3::prelude::*;

/// The module `rollgrasp`.
#[pymodule]
fn rollgrasp(m: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::register(m)?;
    m.add_class::<shapes::Shape>()?;
    m.add_class::<shapes::Disk>()?;
    m.add_class::<shapes::Ellipse>()?;
    m.add_class::<shapes::ClosedSpline>()?;
    m.add_class::<localize::PyLocalization>()?;
    m.add_class::<online::PyOnlineLocalizer>()?;
    m.add_class::<online::Update>()?;
    m.add_class::<scene::PyScene>()?;
    m.add_function(wrap_pyfunction!(localize::localize, m)?)?;
    m.add_function(wrap_pyfunction!(localize::rust_localize_seconds, m)?)?;
    m.add_function(wrap_pyfunction!(scene::load_scene, m)?)?;
    m.add_function(wrap_pyfunction!(scene::save_scene, m)?)?;
    m.add_function(wrap_pyfunction!(scene::load_measurements, m)?)?;
    m.add_function(wrap_pyfunction!(scene::save_measurements, m)?)?;
    m.add_function(wrap_pyfunction!(scene::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(scene::run, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
