//! The exceptions: `RollgraspError` and one subclass per kind of error of the library
//! (`GeometryError`, `KinematicsError`, `LocalizationError`, `ControlError`, `SimError`,
//! `ProcedureError`, and `InputError` for what only Python can get wrong), each carrying the
//! library's message (the text the command line prints) and its `code`.
//!
//! The classes are made with Python's `type` when the module is imported, because
//! `InputError` derives from both `RollgraspError` and `ValueError`, which the exception
//! macros of pyo3 cannot express.

use pyo3::exceptions::{PyException, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyTuple, PyType};

/// The exception classes, made once per process.
struct Classes {
    base: Py<PyType>,
    input: Py<PyType>,
    geometry: Py<PyType>,
    localization: Py<PyType>,
    sim: Py<PyType>,
    procedure: Py<PyType>,
    kinematics: Py<PyType>,
    control: Py<PyType>,
}

static CLASSES: PyOnceLock<Classes> = PyOnceLock::new();

/// One kind of error, as the bindings raise it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// An argument of a Python call is unusable (wrong shape, dtype, value).
    Input,
    /// `GeometryError` of the geometry layer.
    Geometry,
    /// `LocalizationError` of the estimation layer.
    Localization,
    /// `SimError` of the simulation layer (scene and data files, simulated motion).
    Sim,
    /// `ProcedureError` of the simulation layer (the whole procedure).
    Procedure,
    /// `KinematicsError` of the kinematics layer: a simulated motion that cannot be carried
    /// out (the sensing motion, or the controlled rolling of `run`).
    Kinematics,
    /// `ControlError` of the control layer: planning, a control law, the grasp check.
    Control,
}

fn make(
    py: Python<'_>,
    name: &str,
    bases: Vec<Bound<'_, PyAny>>,
    doc: &str,
) -> PyResult<Py<PyType>> {
    let namespace = PyDict::new(py);
    namespace.set_item("__module__", "rollgrasp")?;
    namespace.set_item("__doc__", doc)?;
    namespace.set_item("code", "error")?;
    let class = py
        .get_type::<PyType>()
        .call1((name, PyTuple::new(py, bases)?, namespace))?;
    Ok(class.cast_into::<PyType>()?.unbind())
}

fn classes(py: Python<'_>) -> PyResult<&Classes> {
    CLASSES.get_or_try_init(py, || {
        let base = make(
            py,
            "RollgraspError",
            vec![py.get_type::<PyException>().into_any()],
            "The base of every error rollgrasp raises. `str(e)` is the library's message (the \
             text the command line prints) and `e.code` its stable machine-readable code.",
        )?;
        let sub =
            |name: &str, doc: &str| make(py, name, vec![base.bind(py).clone().into_any()], doc);
        Ok::<_, PyErr>(Classes {
            kinematics: base.clone_ref(py),
            control: base.clone_ref(py),
            input: make(
                py,
                "InputError",
                vec![
                    base.bind(py).clone().into_any(),
                    py.get_type::<PyValueError>().into_any(),
                ],
                "An argument is unusable: an array of the wrong shape or dtype, a value that is \
                 not finite, an unknown name. Also a ValueError.",
            )?,
            geometry: sub(
                "GeometryError",
                "A shape cannot be built or queried (the geometry layer's GeometryError).",
            )?,
            localization: sub(
                "LocalizationError",
                "The fingers cannot be localized from these samples (the estimation layer's \
                 LocalizationError).",
            )?,
            sim: sub(
                "SimError",
                "A scene or data file cannot be read or is invalid, or its motion cannot be \
                 carried out (the simulation layer's SimError).",
            )?,
            procedure: sub(
                "ProcedureError",
                "A stage of the whole procedure failed (the simulation layer's ProcedureError); \
                 `code` names the stage.",
            )?,
            base,
        })
        .and_then(|mut c| {
            // A motion fails in `simulate` (a SimError) and in `run` (a ProcedureError); a
            // plan or a control law only in `run`. The finer classes derive from those, so
            // that code catching the coarser ones keeps working.
            c.kinematics = make(
                py,
                "KinematicsError",
                vec![
                    c.sim.bind(py).clone().into_any(),
                    c.procedure.bind(py).clone().into_any(),
                ],
                "A simulated motion cannot be carried out: a contact lost, a collision, a motion \
                 too fast to follow (the kinematics layer's KinematicsError). Also a SimError \
                 and a ProcedureError.",
            )?;
            c.control = make(
                py,
                "ControlError",
                vec![c.procedure.bind(py).clone().into_any()],
                "No grasp can be planned, a control law refuses its input, or the grasp check \
                 cannot be evaluated (the control layer's ControlError). Also a ProcedureError.",
            )?;
            Ok(c)
        })
    })
}

/// Adds the classes to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    let c = classes(py)?;
    for class in [
        &c.base,
        &c.input,
        &c.geometry,
        &c.localization,
        &c.sim,
        &c.procedure,
        &c.kinematics,
        &c.control,
    ] {
        let class = class.bind(py);
        m.add(class.name()?, class)?;
    }
    Ok(())
}

/// An exception of `kind` with `message` and `code`.
pub fn error(kind: Kind, code: &str, message: impl Into<String>) -> PyErr {
    Python::attach(|py| match build(py, kind, code, message.into()) {
        Ok(e) | Err(e) => e,
    })
}

fn build(py: Python<'_>, kind: Kind, code: &str, message: String) -> Result<PyErr, PyErr> {
    let c = classes(py)?;
    let class = match kind {
        Kind::Input => &c.input,
        Kind::Geometry => &c.geometry,
        Kind::Localization => &c.localization,
        Kind::Sim => &c.sim,
        Kind::Procedure => &c.procedure,
        Kind::Kinematics => &c.kinematics,
        Kind::Control => &c.control,
    };
    let value = class.bind(py).call1((message,))?;
    value.setattr("code", code)?;
    Ok(PyErr::from_value(value))
}

/// An [`Kind::Input`] error with code `invalid_input`.
pub fn input(message: impl Into<String>) -> PyErr {
    error(Kind::Input, "invalid_input", message)
}

/// The Python exception of a geometry error.
pub fn geometry(e: &rollgrasp_geometry::GeometryError) -> PyErr {
    error(Kind::Geometry, e.code(), e.to_string())
}

/// The Python exception of a localization error.
pub fn localization(e: &rollgrasp_estimation::LocalizationError) -> PyErr {
    error(Kind::Localization, e.code(), e.to_string())
}

/// The Python exception of a simulation error: a `KinematicsError` for a motion that cannot
/// be carried out, else a `SimError`.
pub fn sim(e: &rollgrasp_sim::SimError) -> PyErr {
    let kind = match e {
        rollgrasp_sim::SimError::Motion { .. } => Kind::Kinematics,
        _ => Kind::Sim,
    };
    error(kind, e.code(), e.to_string())
}

/// The Python exception of a procedure error: the layer's own class where one failed (a
/// motion: `KinematicsError`; planning, a control law, the check: `ControlError`), else a
/// `ProcedureError`.
pub fn procedure(e: &rollgrasp_sim::ProcedureError) -> PyErr {
    use rollgrasp_sim::{ProcedureError as P, SimError};
    let kind = match e {
        P::Sim(SimError::Motion { .. }) | P::Motion { .. } => Kind::Kinematics,
        P::RateEstimate { .. } | P::Planning { .. } | P::Law { .. } | P::Check { .. } => {
            Kind::Control
        }
        _ => Kind::Procedure,
    };
    error(kind, e.code(), e.to_string())
}
