//! The shapes: `Disk`, `Ellipse` and `ClosedSpline`, subclasses of `Shape`, whose queries take
//! one arc-length position or an array of them.

use crate::arrays::{self, Reals};
use crate::errors;
use numpy::PyArrayDyn;
use pyo3::prelude::*;
use rollgrasp_geometry::{Curve, ShapeSpec, antipodal_pairs};

/// A closed curve addressed by arc length (the base of `Disk`, `Ellipse`, `ClosedSpline`).
#[pyclass(module = "rollgrasp", frozen, subclass)]
#[derive(Debug, Clone)]
pub struct Shape {
    /// The built curve.
    pub inner: rollgrasp_geometry::Shape,
}

/// Positions from Python, each finite.
fn positions(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Reals> {
    let r = arrays::reals(obj, name)?;
    if let Some((i, x)) = r.values.iter().enumerate().find(|(_, x)| !x.is_finite()) {
        let at = if r.shape.is_some() {
            format!("{name} (flat index {i})")
        } else {
            name.to_string()
        };
        return Err(errors::input(format!(
            "{at} is not finite: {x}; positions are finite arc lengths"
        )));
    }
    Ok(r)
}

impl Shape {
    /// Builds `spec` as the Python object of its class.
    pub fn object(py: Python<'_>, inner: rollgrasp_geometry::Shape) -> PyResult<Bound<'_, Shape>> {
        let spec = inner.spec();
        let base = PyClassInitializer::from(Shape { inner });
        let object = match spec {
            ShapeSpec::Disk { .. } => Bound::new(py, base.add_subclass(Disk))?.into_any(),
            ShapeSpec::Ellipse { .. } => Bound::new(py, base.add_subclass(Ellipse))?.into_any(),
            ShapeSpec::ClosedSpline { .. } => {
                Bound::new(py, base.add_subclass(ClosedSpline))?.into_any()
            }
        };
        Ok(object.cast_into::<Shape>()?)
    }

    fn build(spec: ShapeSpec) -> PyResult<Shape> {
        spec.build()
            .map(|inner| Shape { inner })
            .map_err(|e| errors::geometry(&e))
    }
}

#[pymethods]
impl Shape {
    /// The perimeter `L`.
    #[getter]
    fn perimeter(&self) -> f64 {
        self.inner.perimeter()
    }

    /// The point at each arc-length position `s` (a number or an array): an array of shape
    /// `s.shape + (2,)`, `(2,)` for one number.
    fn point<'py>(&self, py: Python<'py>, s: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let s = positions(s, "s")?;
        let mut out = Vec::with_capacity(2 * s.values.len());
        for &x in &s.values {
            let p = self.inner.point(x);
            out.extend([p.x, p.y]);
        }
        arrays::shaped_pairs(py, out, &s)
    }

    /// The lifted tangent angle `phi(s)` at each position (`phi(s + L) = phi(s) + 2 pi`).
    fn tangent_angle<'py>(
        &self,
        py: Python<'py>,
        s: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let s = positions(s, "s")?;
        let out = s
            .values
            .iter()
            .map(|&x| self.inner.tangent_angle(x))
            .collect();
        arrays::shaped(py, out, &s)
    }

    /// The signed curvature at each position (positive where convex).
    fn curvature<'py>(
        &self,
        py: Python<'py>,
        s: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let s = positions(s, "s")?;
        let out = s.values.iter().map(|&x| self.inner.curvature(x)).collect();
        arrays::shaped(py, out, &s)
    }

    /// The total curvature `Phi(s0, s1) = phi(s1) - phi(s0)` of each arc, laps counted. `s0`
    /// and `s1` are numbers or arrays of one shape (a number goes with every element).
    fn total_curvature<'py>(
        &self,
        py: Python<'py>,
        s0: &Bound<'py, PyAny>,
        s1: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let a = positions(s0, "s0")?;
        let b = positions(s1, "s1")?;
        let like = match (&a.shape, &b.shape) {
            (Some(x), Some(y)) if x != y => {
                return Err(errors::input(format!(
                    "s0 and s1 must have one shape (or one be a number), got {x:?} and {y:?}"
                )));
            }
            (Some(_), _) => &a,
            _ => &b,
        };
        let n = like.values.len();
        let at = |r: &Reals, i: usize| {
            if r.shape.is_some() {
                r.values[i]
            } else {
                r.values[0]
            }
        };
        let out = (0..n)
            .map(|i| self.inner.total_curvature(at(&a, i), at(&b, i)))
            .collect();
        arrays::shaped(py, out, like)
    }

    /// Every antipodal pair: an `(k, 3)` array of rows `s, s_bar, width` (`s < s_bar`, both in
    /// `[0, L)`). A disk, with its continuum of pairs, raises `GeometryError`.
    fn antipodal_pairs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let inner = &self.inner;
        let pairs = py
            .detach(|| antipodal_pairs(inner))
            .map_err(|e| errors::geometry(&e))?;
        let values = pairs.iter().flat_map(|p| [p.s, p.s_bar, p.width]).collect();
        arrays::array(py, values, &[pairs.len(), 3])
    }

    /// Whether the curvature is nowhere negative.
    #[getter]
    fn is_convex(&self) -> bool {
        self.inner.is_convex()
    }

    /// The smallest and largest curvature along the curve.
    #[getter]
    fn curvature_range(&self) -> (f64, f64) {
        self.inner.curvature_range()
    }

    /// The shape as a scene file writes it, e.g. `Disk(radius: 0.4)`.
    fn __repr__(&self) -> String {
        match self.inner.spec() {
            ShapeSpec::Disk { radius } => format!("Disk({radius:?})"),
            ShapeSpec::Ellipse { a, b } => format!("Ellipse({a:?}, {b:?})"),
            ShapeSpec::ClosedSpline { points } => {
                format!("ClosedSpline(<{} points>)", points.len())
            }
        }
    }
}

/// A disk of radius `radius` (finite, positive).
#[pyclass(module = "rollgrasp", frozen, extends = Shape)]
#[derive(Debug)]
pub struct Disk;

#[pymethods]
impl Disk {
    #[new]
    fn new(radius: f64) -> PyResult<PyClassInitializer<Self>> {
        Ok(PyClassInitializer::from(Shape::build(ShapeSpec::Disk { radius })?).add_subclass(Disk))
    }

    /// The radius.
    #[getter]
    fn radius(self_: PyRef<'_, Self>) -> f64 {
        match self_.as_super().inner.spec() {
            ShapeSpec::Disk { radius } => radius,
            _ => f64::NAN,
        }
    }
}

/// An ellipse with semi-axes `a` (along x) and `b` (along y), both finite and positive.
#[pyclass(module = "rollgrasp", frozen, extends = Shape)]
#[derive(Debug)]
pub struct Ellipse;

#[pymethods]
impl Ellipse {
    #[new]
    fn new(a: f64, b: f64) -> PyResult<PyClassInitializer<Self>> {
        Ok(
            PyClassInitializer::from(Shape::build(ShapeSpec::Ellipse { a, b })?)
                .add_subclass(Ellipse),
        )
    }

    /// The semi-axes `(a, b)`.
    #[getter]
    fn axes(self_: PyRef<'_, Self>) -> (f64, f64) {
        match self_.as_super().inner.spec() {
            ShapeSpec::Ellipse { a, b } => (a, b),
            _ => (f64::NAN, f64::NAN),
        }
    }
}

/// A periodic cubic spline through `points`, an `(n, 2)` float64 array of at least three
/// distinct points in counter-clockwise order.
#[pyclass(module = "rollgrasp", frozen, extends = Shape)]
#[derive(Debug)]
pub struct ClosedSpline;

#[pymethods]
impl ClosedSpline {
    #[new]
    fn new(points: &Bound<'_, PyAny>) -> PyResult<PyClassInitializer<Self>> {
        let r = arrays::reals(points, "points")?;
        let shape = r.shape.clone().unwrap_or_default();
        if shape.len() != 2 || shape[1] != 2 {
            return Err(errors::input(format!(
                "points must be an (n, 2) array of x, y, got {}",
                if r.shape.is_none() {
                    "a number".to_string()
                } else {
                    format!("shape {shape:?}")
                }
            )));
        }
        let points = r.values.chunks_exact(2).map(|p| (p[0], p[1])).collect();
        Ok(
            PyClassInitializer::from(Shape::build(ShapeSpec::ClosedSpline { points })?)
                .add_subclass(ClosedSpline),
        )
    }

    /// The interpolated points, an `(n, 2)` array.
    #[getter]
    fn points<'py>(self_: PyRef<'py, Self>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let py = self_.py();
        let points = match self_.as_super().inner.spec() {
            ShapeSpec::ClosedSpline { points } => points,
            _ => Vec::new(),
        };
        let n = points.len();
        arrays::array(
            py,
            points.into_iter().flat_map(|(x, y)| [x, y]).collect(),
            &[n, 2],
        )
    }
}
