//! numpy arrays in and out: every array argument is checked here, with a message that names
//! the argument, the shape or dtype it has and the one it must have.

use crate::errors;
use numpy::{
    IxDyn, PyArray, PyArrayDescrMethods, PyArrayDyn, PyArrayMethods, PyUntypedArray,
    PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyFloat, PyInt};
use rollgrasp_estimation::Sample;

/// Real numbers from Python: one number, or an array of any shape.
#[derive(Debug, Clone, PartialEq)]
pub struct Reals {
    /// The values, in C order.
    pub values: Vec<f64>,
    /// The array's shape; `None` for one number.
    pub shape: Option<Vec<usize>>,
}

/// `obj` as float64 values: a Python number, a numpy array of dtype float64, or a sequence
/// that numpy turns into one. A numpy array of another dtype is refused (no silent casts).
pub fn reals(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Reals> {
    if obj.is_instance_of::<PyFloat>()
        || (obj.is_instance_of::<PyInt>() && !obj.is_instance_of::<PyBool>())
    {
        let value: f64 = obj.extract()?;
        return Ok(Reals {
            values: vec![value],
            shape: None,
        });
    }
    let array = float64_array(obj, name)?;
    let view = array.readonly();
    let view = view.as_array();
    Ok(Reals {
        values: view.iter().copied().collect(),
        shape: Some(view.shape().to_vec()),
    })
}

/// `obj` as a float64 numpy array: the array itself when it is one, else what
/// `numpy.asarray(obj, dtype=float64)` makes of a sequence.
pub fn float64_array<'py>(
    obj: &Bound<'py, PyAny>,
    name: &str,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let py = obj.py();
    let array = if let Ok(untyped) = obj.cast::<PyUntypedArray>() {
        let dtype = untyped.dtype();
        if !dtype.is_equiv_to(&numpy::dtype::<f64>(py)) {
            let found = dtype
                .str()
                .map_or_else(|_| "?".to_string(), |s| s.to_string());
            return Err(errors::input(format!(
                "{name} must be a float64 array, got dtype {found} (convert it with \
                 .astype(numpy.float64))"
            )));
        }
        untyped.clone().into_any()
    } else if obj.is_instance_of::<pyo3::types::PyString>() || obj.is_instance_of::<PyBool>() {
        return Err(errors::input(format!(
            "{name} must be a float64 array or a sequence of numbers, got {}",
            type_name(obj)
        )));
    } else {
        let numpy = py.import("numpy")?;
        let kwargs = pyo3::types::PyDict::new(py);
        kwargs.set_item("dtype", numpy.getattr("float64")?)?;
        numpy
            .getattr("asarray")?
            .call((obj,), Some(&kwargs))
            .map_err(|e| {
                errors::input(format!(
                    "{name} must be a float64 array or a sequence of numbers, got {} ({e})",
                    type_name(obj)
                ))
            })?
    };
    array
        .cast_into::<PyArrayDyn<f64>>()
        .map_err(|_| errors::input(format!("{name} must be a float64 array")))
}

fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type()
        .name()
        .map_or_else(|_| "?".to_string(), |n| n.to_string())
}

fn shape_text(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(ToString::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// The columns of a samples array, in order.
pub const SAMPLE_COLUMNS: [&str; 7] = [
    "t",
    "u",
    "u_bar",
    "theta",
    "theta_bar",
    "offset_x",
    "offset_y",
];

/// The samples of an `(n, 5)` or `(n, 7)` float64 array: `t, u, u_bar, theta, theta_bar` and
/// optionally the measured finger offset `offset_x, offset_y`. An offset of two NaNs is a
/// sample without an offset (as `load_measurements` writes it); any other value that is not
/// finite is refused, naming its row and column.
pub fn samples(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<Sample>> {
    let array = float64_array(obj, name)?;
    let view = array.readonly();
    let view = view.as_array();
    let shape = view.shape();
    if shape.len() != 2 || !(shape[1] == 5 || shape[1] == 7) {
        return Err(errors::input(format!(
            "{name} must be an (n, 5) or (n, 7) array of rows t, u, u_bar, theta, theta_bar \
             [, offset_x, offset_y], got shape {}",
            shape_text(shape)
        )));
    }
    let width = shape[1];
    let mut out = Vec::with_capacity(shape[0]);
    for (i, row) in view.outer_iter().enumerate() {
        let v: Vec<f64> = row.iter().copied().collect();
        let offset_missing = width == 7 && v[5].is_nan() && v[6].is_nan();
        for (j, x) in v.iter().enumerate() {
            let allowed = x.is_finite() || (j >= 5 && offset_missing);
            if !allowed {
                return Err(errors::input(format!(
                    "{name}[{i}, {j}] ({}) is not finite: {x}{}",
                    SAMPLE_COLUMNS[j],
                    if j >= 5 {
                        " (a sample without an offset has NaN in both offset columns)"
                    } else {
                        ""
                    }
                )));
            }
        }
        out.push(Sample {
            t: v[0],
            u: v[1],
            u_bar: v[2],
            theta: v[3],
            theta_bar: v[4],
            offset: if width == 7 && !offset_missing {
                Some((v[5], v[6]))
            } else {
                None
            },
        });
    }
    Ok(out)
}

/// One sample from a sequence of 5 or 7 numbers (the row of a samples array).
pub fn one_sample(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Sample> {
    let array = float64_array(obj, name)?;
    let len = array.len();
    if array.ndim() != 1 || !(len == 5 || len == 7) {
        return Err(errors::input(format!(
            "{name} must be 5 or 7 numbers t, u, u_bar, theta, theta_bar [, offset_x, \
             offset_y], got shape {}",
            shape_text(array.shape())
        )));
    }
    let row = array.reshape(vec![1, len])?;
    let mut one = samples(row.as_any(), name)?;
    one.pop()
        .ok_or_else(|| errors::input(format!("{name} is empty")))
}

/// The `(n, 5)` or `(n, 7)` array of `samples`: 7 columns when any sample has an offset, with
/// NaN in both offset columns of a sample without one.
pub fn samples_array<'py>(
    py: Python<'py>,
    samples: &[Sample],
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let width = if samples.iter().any(|s| s.offset.is_some()) {
        7
    } else {
        5
    };
    let mut values = Vec::with_capacity(samples.len() * width);
    for s in samples {
        values.extend([s.t, s.u, s.u_bar, s.theta, s.theta_bar]);
        if width == 7 {
            let (x, y) = s.offset.unwrap_or((f64::NAN, f64::NAN));
            values.extend([x, y]);
        }
    }
    array(py, values, &[samples.len(), width])
}

/// A float64 array of `shape` holding `values` (C order).
pub fn array<'py>(
    py: Python<'py>,
    values: Vec<f64>,
    shape: &[usize],
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    PyArray::from_vec(py, values).reshape(IxDyn(shape))
}

/// One value per position, shaped as the positions were: a float for one number.
pub fn shaped<'py>(py: Python<'py>, values: Vec<f64>, like: &Reals) -> PyResult<Bound<'py, PyAny>> {
    match &like.shape {
        None => Ok(PyFloat::new(py, values.first().copied().unwrap_or(f64::NAN)).into_any()),
        Some(shape) => Ok(array(py, values, shape)?.into_any()),
    }
}

/// Two values per position (a point), shaped as the positions with a last axis of 2.
pub fn shaped_pairs<'py>(
    py: Python<'py>,
    values: Vec<f64>,
    like: &Reals,
) -> PyResult<Bound<'py, PyAny>> {
    let mut shape = like.shape.clone().unwrap_or_default();
    shape.push(2);
    Ok(array(py, values, &shape)?.into_any())
}
