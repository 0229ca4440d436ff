//! Scenes, their simulation, the measurements files and the whole procedure.

use crate::arrays;
use crate::errors;
use crate::localize::Search;
use crate::shapes::Shape;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rollgrasp_estimation::{Sample, Strategy};
use rollgrasp_geometry::{ShapeSpec, periodic_distance, wrap};
use rollgrasp_sim::{
    MeasurementSample, Measurements, Outcome, ProcedureOptions, SimError, kind_name, run_procedure,
    simulate as sim_simulate,
};
use serde_json::{Value, json};
use std::path::PathBuf;

/// A scene: the shapes, the contacts at `t = 0`, the motion, the sensing plan and the grasp
/// settings, as a scene file (RON) describes them.
#[pyclass(module = "rollgrasp", frozen, name = "Scene")]
#[derive(Debug, Clone)]
pub struct PyScene {
    scene: rollgrasp_sim::Scene,
    origin: String,
}

impl PyScene {
    fn shape(&self, py: Python<'_>, field: &'static str, spec: &ShapeSpec) -> PyResult<Py<Shape>> {
        let inner = spec.build().map_err(|error| {
            errors::sim(&SimError::Shape {
                origin: self.origin.clone(),
                field,
                error,
            })
        })?;
        Ok(Shape::object(py, inner)?.unbind())
    }

    fn experiment(&self) -> PyResult<rollgrasp_sim::Experiment> {
        self.scene
            .clone()
            .build(&self.origin)
            .map_err(|e| errors::sim(&e))
    }
}

#[pymethods]
impl PyScene {
    /// Parses a scene from RON text; `origin` names the text in error messages.
    #[staticmethod]
    #[pyo3(signature = (text, origin="scene"))]
    fn from_ron(text: &str, origin: &str) -> PyResult<Self> {
        let scene = rollgrasp_sim::Scene::parse(text, origin).map_err(|e| errors::sim(&e))?;
        Ok(Self {
            scene,
            origin: origin.to_string(),
        })
    }

    /// The scene as the RON text of a scene file.
    fn to_ron(&self) -> PyResult<String> {
        self.scene.to_ron_string().map_err(|e| errors::sim(&e))
    }

    /// The scene's name.
    #[getter]
    fn name(&self) -> &str {
        &self.scene.name
    }

    /// Where the scene came from (its file's path), as error messages name it.
    #[getter]
    fn origin(&self) -> &str {
        &self.origin
    }

    /// The object's shape.
    #[getter]
    fn object(&self, py: Python<'_>) -> PyResult<Py<Shape>> {
        self.shape(py, "object", &self.scene.object)
    }

    /// Finger 1's shape.
    #[getter]
    fn finger(&self, py: Python<'_>) -> PyResult<Py<Shape>> {
        self.shape(py, "fingers.0", &self.scene.fingers.0)
    }

    /// Finger 2's shape.
    #[getter]
    fn finger_bar(&self, py: Python<'_>) -> PyResult<Py<Shape>> {
        self.shape(py, "fingers.1", &self.scene.fingers.1)
    }

    /// The true contacts on the object at `t = 0`, `(s, s_bar)`.
    #[getter]
    fn initial(&self) -> (f64, f64) {
        (self.scene.initial.s, self.scene.initial.s_bar)
    }

    /// Checks every value of the scene (what `simulate` and `run` check first); raises
    /// `SimError` naming the field at fault.
    fn check(&self) -> PyResult<()> {
        self.experiment().map(|_| ())
    }

    fn __eq__(&self, other: &Self) -> bool {
        self.scene == other.scene
    }

    fn __repr__(&self) -> String {
        format!(
            "Scene(name={:?}, origin={:?})",
            self.scene.name, self.origin
        )
    }
}

/// Reads and parses a scene file.
#[pyfunction]
pub fn load_scene(path: PathBuf) -> PyResult<PyScene> {
    let scene = rollgrasp_sim::Scene::load(&path).map_err(|e| errors::sim(&e))?;
    Ok(PyScene {
        scene,
        origin: path.display().to_string(),
    })
}

/// Writes `text` to `path`, through a temporary file beside it so that a failed write never
/// leaves half a file.
fn write_text(path: &std::path::Path, text: &str) -> PyResult<()> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    std::fs::write(&tmp, text)
        .and_then(|()| std::fs::rename(&tmp, path))
        .map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            pyo3::exceptions::PyOSError::new_err(format!("cannot write {}: {e}", path.display()))
        })
}

/// Writes `scene` as a scene file.
#[pyfunction]
pub fn save_scene(scene: &PyScene, path: PathBuf) -> PyResult<()> {
    write_text(&path, &scene.to_ron()?)
}

/// Reads a measurements file as an `(n, 5)` or `(n, 7)` samples array (7 columns when a
/// sample has the measured finger offset, NaN in both offset columns of one without).
#[pyfunction]
pub fn load_measurements<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyAny>> {
    let m = Measurements::load(&path).map_err(|e| errors::sim(&e))?;
    Ok(arrays::samples_array(py, &m.estimation_samples())?.into_any())
}

fn measurements_of(samples: &[Sample]) -> Measurements {
    Measurements {
        samples: samples
            .iter()
            .map(|s| MeasurementSample {
                t: s.t,
                u: s.u,
                u_bar: s.u_bar,
                theta: s.theta,
                theta_bar: s.theta_bar,
                offset: s.offset,
            })
            .collect(),
    }
}

/// Writes an `(n, 5)` or `(n, 7)` samples array as a measurements file (RON), as `simulate`
/// on the command line writes it.
#[pyfunction]
pub fn save_measurements(path: PathBuf, samples: &Bound<'_, PyAny>) -> PyResult<()> {
    let samples = arrays::samples(samples, "samples")?;
    let text = measurements_of(&samples)
        .to_ron_string()
        .map_err(|e| errors::sim(&e))?;
    write_text(&path, &text)
}

/// Simulates the scene's sensing phase (see the stub for what it returns).
#[pyfunction]
pub fn simulate<'py>(py: Python<'py>, scene: &PyScene) -> PyResult<Bound<'py, PyDict>> {
    let experiment = scene.experiment()?;
    let out = py
        .detach(|| sim_simulate(&experiment))
        .map_err(|e| errors::sim(&e))?;
    let samples = out.measurements.estimation_samples();
    let column = |f: &dyn Fn(&Sample) -> f64| -> PyResult<Bound<'py, PyAny>> {
        let values: Vec<f64> = samples.iter().map(f).collect();
        let n = values.len();
        Ok(arrays::array(py, values, &[n])?.into_any())
    };
    let measurements = PyDict::new(py);
    measurements.set_item("t", column(&|s| s.t)?)?;
    measurements.set_item("u", column(&|s| s.u)?)?;
    measurements.set_item("u_bar", column(&|s| s.u_bar)?)?;
    measurements.set_item("theta", column(&|s| s.theta)?)?;
    measurements.set_item("theta_bar", column(&|s| s.theta_bar)?)?;
    if samples.iter().all(|s| s.offset.is_some()) && !samples.is_empty() {
        let values = samples
            .iter()
            .flat_map(|s| {
                let (x, y) = s.offset.unwrap_or((f64::NAN, f64::NAN));
                [x, y]
            })
            .collect();
        measurements.set_item("offset", arrays::array(py, values, &[samples.len(), 2])?)?;
    }
    let truth = PyDict::new(py);
    let ts = &out.truth.samples;
    let tcol = |f: &dyn Fn(&rollgrasp_sim::TruthSample) -> f64| -> PyResult<Bound<'py, PyAny>> {
        let values: Vec<f64> = ts.iter().map(f).collect();
        let n = values.len();
        Ok(arrays::array(py, values, &[n])?.into_any())
    };
    truth.set_item("perimeter", out.truth.perimeter)?;
    truth.set_item("t", tcol(&|s| s.t)?)?;
    truth.set_item("u", tcol(&|s| s.u)?)?;
    truth.set_item("u_bar", tcol(&|s| s.u_bar)?)?;
    truth.set_item("s", tcol(&|s| s.s)?)?;
    truth.set_item("s_bar", tcol(&|s| s.s_bar)?)?;
    truth.set_item("theta", tcol(&|s| s.theta)?)?;
    truth.set_item("theta_bar", tcol(&|s| s.theta_bar)?)?;
    truth.set_item("theta_object", tcol(&|s| s.theta_object)?)?;
    let result = PyDict::new(py);
    result.set_item("measurements", measurements)?;
    result.set_item("truth", truth)?;
    result.set_item("samples", arrays::samples_array(py, &samples)?)?;
    result.set_item(
        "warnings",
        out.warnings
            .iter()
            .map(ToString::to_string)
            .collect::<Vec<_>>(),
    )?;
    Ok(result)
}

/// A strategy as the command line's JSON documents give it: its name, the data it uses and
/// its parameters.
fn strategy_json(strategy: &Strategy) -> Value {
    let data = match strategy {
        Strategy::Fused(_) => "equation (12) + finger offsets",
        _ => "equation (12): readings and rotations",
    };
    match strategy {
        Strategy::SingleStart(o) => match o.guess {
            Some(g) => json!({ "data": data, "guess": initial(g), "name": "single" }),
            None => json!({ "data": data, "name": "single", "seed": o.seed }),
        },
        Strategy::MultiStart(o) => {
            json!({ "data": data, "name": "multi", "seed": o.seed, "starts": o.starts })
        }
        Strategy::Fused(_) => json!({ "data": data, "name": "fused" }),
        _ => json!({ "data": data, "name": "global" }),
    }
}

fn contacts((s, s_bar): (f64, f64)) -> Value {
    json!({ "s": s, "s_bar": s_bar })
}

fn initial((s0, s0_bar): (f64, f64)) -> Value {
    json!({ "s0": s0, "s0_bar": s0_bar })
}

/// The `localization`, `plan` and `grasp` parts of the command line's `report.json`, with its
/// keys, and its `perimeter` and `scene`.
fn report(outcome: &Outcome) -> Value {
    let l = outcome.perimeter;
    let loc = &outcome.localization;
    let plan = &outcome.plan;
    let run = &outcome.control;
    let check = &outcome.check;
    let solution = |p: &rollgrasp_estimation::Placement| json!({ "cost": p.cost, "s0": p.s0, "s0_bar": p.s0_bar });
    let chosen = plan.pairs.get(plan.pair_index);
    let noise = &outcome.scene.sensing.noise;
    // The pair's ends in the fingers' assignment: finger 1's is the one at its target.
    let assigned = chosen.map(|p| {
        if periodic_distance(p.s, plan.target.0, l) <= periodic_distance(p.s_bar, plan.target.0, l)
        {
            (p.s, p.s_bar)
        } else {
            (p.s_bar, p.s)
        }
    });
    json!({
        "grasp": {
            "check": {
                "cone_angles": [check.cone_angles.0, check.cone_angles.1],
                "friction_limit": check.friction_limit,
                "mu": check.mu,
                "normal_angle_error": check.normal_angle_error,
                "normal_tolerance": check.normal_tolerance,
                "reason": check.reason,
                "width": check.width,
            },
            "error": run.error,
            "final": contacts(run.final_contacts),
            "holds": check.holds,
            "law": kind_name(run.kind),
            "rate_hz": 1.0 / run.period,
            "relative_error": run.error / l,
            "target": contacts(outcome.grasp_target),
            "tau": run.tau,
        },
        "localization": {
            "certificate": loc.certificate.map(certificate_json),
            "cost": loc.cost,
            "equivalent": loc.equivalent,
            "error": outcome.localization_error,
            "grid_size": loc.grid_size,
            "relative_error": outcome.localization_error / l,
            "s0": loc.s0,
            "s0_bar": loc.s0_bar,
            "solutions": loc.solutions.iter().map(solution).collect::<Vec<_>>(),
            "noise": {
                "offset": noise.offset.unwrap_or(0.0),
                "source": "scene",
                "theta": noise.theta,
                "u": noise.u,
            },
            "std": loc.std.map(initial),
            "std_meaningful": loc.std_is_meaningful(),
            "strategy": strategy_json(&outcome.strategy),
            "symmetry_order": outcome.symmetry,
            "truth": initial((outcome.scene.initial.s, outcome.scene.initial.s_bar)),
            "truth_equivalents": outcome.truth_equivalents.iter().map(|&e| initial(e)).collect::<Vec<_>>(),
            "warnings": loc.warnings.iter().map(ToString::to_string).collect::<Vec<_>>(),
        },
        "perimeter": l,
        "plan": {
            "antipodal_pairs": plan.pairs.len(),
            "candidates": plan.candidates.len(),
            "delta": contacts(plan.delta),
            "feasible_candidates": plan.candidates.iter().filter(|c| c.feasible).count(),
            "omega_max": plan.omega_max,
            "omega_object_estimate": outcome.omega_object_estimate,
            "pair": {
                "index": plan.pair_index,
                "s": assigned.map(|p| p.0),
                "s_bar": assigned.map(|p| p.1),
                "width": plan.width,
            },
            "reason": plan.reason,
            "start": contacts((wrap(plan.start.0, l), wrap(plan.start.1, l))),
            "start_unwrapped": contacts(plan.start),
            "target": contacts(plan.target),
            "tau": plan.tau,
        },
        "scene": outcome.scene.name,
    })
}

/// Runs the whole procedure on the scene (see the stub for the parameters and the result).
#[pyfunction]
#[pyo3(signature = (scene, *, strategy=None, controller=None, compare_control=false, stop_when_certain=None))]
pub fn run<'py>(
    py: Python<'py>,
    scene: &PyScene,
    strategy: Option<&str>,
    controller: Option<&str>,
    compare_control: bool,
    stop_when_certain: Option<f64>,
) -> PyResult<Bound<'py, PyAny>> {
    let controller = match controller {
        None => None,
        Some("feedback") => Some(rollgrasp_control::ControlKind::Feedback),
        Some("open-loop") => Some(rollgrasp_control::ControlKind::OpenLoop),
        Some(other) => {
            return Err(errors::input(format!(
                "controller must be \"feedback\" or \"open-loop\" (as the command line's \
                 --controller), got {other:?}"
            )));
        }
    };
    let experiment = scene.experiment()?;
    let strategy = match strategy {
        None => None,
        Some(name) => {
            let search = Search {
                strategy: Some(name),
                starts: 20,
                seed: experiment.seed(),
                guess: None,
                noise_u: 0.0,
                noise_theta: 0.0,
                noise_offset: 0.0,
            };
            Some(search.strategy(&[])?.0)
        }
    };
    if let Some(t) = stop_when_certain
        && !(t.is_finite() && t > 0.0)
    {
        return Err(errors::input(format!(
            "stop_when_certain must be a finite positive 1-sigma tolerance, got {t}"
        )));
    }
    let options = ProcedureOptions {
        strategy,
        controller,
        compare_control,
        stop_when_certain,
    };
    let outcome = py
        .detach(|| run_procedure(&experiment, &options, &mut |_| {}))
        .map_err(|e| errors::procedure(&e))?;
    let text = serde_json::to_string(&report(&outcome))
        .map_err(|e| errors::input(format!("the report cannot be written as JSON: {e}")))?;
    py.import("json")?.getattr("loads")?.call1((text,))
}

/// The global search's certificate as the JSON documents write it (`lower_bound` `None`
/// when no cell was pruned).
fn certificate_json(c: rollgrasp_estimation::Certificate) -> Value {
    json!({
        "best_cost": c.best_cost,
        "cells": c.cells,
        "complete": c.complete,
        "lower_bound": c.lower_bound.is_finite().then_some(c.lower_bound),
        "optimal": c.optimal,
        "searched": c.searched,
        "threshold": c.threshold,
    })
}
