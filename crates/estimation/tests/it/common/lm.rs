//! Reference problems for the LM solver, shared by the `lm_*` tests and `benches/lm.rs`
//! (included there with `#[path]`), and an adapter that runs any of them through the
//! `levenberg-marquardt` crate (a MINPACK port) for comparison.
//!
//! To compare another problem in the benchmark, implement
//! [`rollgrasp_estimation::LeastSquaresProblem`] for it and hand it to [`Minpack::new`].
#![allow(dead_code)]

use std::cell::RefCell;
use std::path::PathBuf;

use faer::MatMut;
use nalgebra::{DMatrix, DVector, Dyn, U1, VecStorage};
use rollgrasp_estimation::LeastSquaresProblem;

/// Rosenbrock's function as residuals `(10 (x2 - x1^2), 1 - x1)`, minimum 0 at `(1, 1)`;
/// standard start `(-1.2, 1)`.
#[derive(Debug, Clone, Copy, Default)]
pub struct Rosenbrock;

impl LeastSquaresProblem for Rosenbrock {
    fn num_params(&self) -> usize {
        2
    }
    fn num_residuals(&self) -> usize {
        2
    }
    fn residuals(&mut self, x: &[f64], out: &mut [f64]) {
        out[0] = 10.0 * (x[1] - x[0] * x[0]);
        out[1] = 1.0 - x[0];
    }
    fn jacobian(&mut self, x: &[f64], mut out: MatMut<'_, f64>) {
        out[(0, 0)] = -20.0 * x[0];
        out[(0, 1)] = 10.0;
        out[(1, 0)] = -1.0;
        out[(1, 1)] = 0.0;
    }
}

/// Powell's singular function (Moré, Garbow, Hillstrom 1981, problem 13): minimum 0 at the
/// origin, where the Jacobian is singular; standard start `(3, -1, 0, 1)`.
#[derive(Debug, Clone, Copy, Default)]
pub struct PowellSingular;

impl LeastSquaresProblem for PowellSingular {
    fn num_params(&self) -> usize {
        4
    }
    fn num_residuals(&self) -> usize {
        4
    }
    fn residuals(&mut self, x: &[f64], out: &mut [f64]) {
        out[0] = x[0] + 10.0 * x[1];
        out[1] = 5f64.sqrt() * (x[2] - x[3]);
        out[2] = (x[1] - 2.0 * x[2]).powi(2);
        out[3] = 10f64.sqrt() * (x[0] - x[3]).powi(2);
    }
    fn jacobian(&mut self, x: &[f64], mut out: MatMut<'_, f64>) {
        let a = x[1] - 2.0 * x[2];
        let b = x[0] - x[3];
        out[(0, 0)] = 1.0;
        out[(0, 1)] = 10.0;
        out[(1, 2)] = 5f64.sqrt();
        out[(1, 3)] = -(5f64.sqrt());
        out[(2, 1)] = 2.0 * a;
        out[(2, 2)] = -4.0 * a;
        out[(3, 0)] = 2.0 * 10f64.sqrt() * b;
        out[(3, 3)] = -2.0 * 10f64.sqrt() * b;
    }
}

/// The model of a NIST StRD problem.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NistModel {
    /// `b1 (1 - exp(-b2 x))`
    Misra1a,
    /// `(b1 + b2 x + b3 x^2 + b4 x^3) / (1 + b5 x + b6 x^2 + b7 x^3)`
    Thurber,
    /// `b1 (x^2 + x b2) / (x^2 + x b3 + b4)`
    Mgh09,
    /// `b1 exp(b2 / (x + b3))` (Meyer's function)
    Mgh10,
    /// `b1 (1 - exp(-b2 x))`, Misra1a's model on data that determine it poorly
    BoxBod,
}

impl NistModel {
    pub fn file(self) -> &'static str {
        match self {
            NistModel::Misra1a => "Misra1a.dat",
            NistModel::Thurber => "Thurber.dat",
            NistModel::Mgh09 => "MGH09.dat",
            NistModel::Mgh10 => "MGH10.dat",
            NistModel::BoxBod => "BoxBOD.dat",
        }
    }

    fn value_and_gradient(self, b: &[f64], x: f64, grad: Option<&mut [f64]>) -> f64 {
        match self {
            NistModel::Misra1a | NistModel::BoxBod => {
                let e = (-b[1] * x).exp();
                if let Some(g) = grad {
                    g[0] = 1.0 - e;
                    g[1] = b[0] * x * e;
                }
                b[0] * (1.0 - e)
            }
            NistModel::Thurber => {
                let (x2, x3) = (x * x, x * x * x);
                let num = b[0] + b[1] * x + b[2] * x2 + b[3] * x3;
                let den = 1.0 + b[4] * x + b[5] * x2 + b[6] * x3;
                let f = num / den;
                if let Some(g) = grad {
                    g[0] = 1.0 / den;
                    g[1] = x / den;
                    g[2] = x2 / den;
                    g[3] = x3 / den;
                    g[4] = -f * x / den;
                    g[5] = -f * x2 / den;
                    g[6] = -f * x3 / den;
                }
                f
            }
            NistModel::Mgh09 => {
                let p = x * x + x * b[1];
                let q = x * x + x * b[2] + b[3];
                if let Some(g) = grad {
                    g[0] = p / q;
                    g[1] = b[0] * x / q;
                    g[2] = -b[0] * p * x / (q * q);
                    g[3] = -b[0] * p / (q * q);
                }
                b[0] * p / q
            }
            NistModel::Mgh10 => {
                let t = 1.0 / (x + b[2]);
                let e = (b[1] * t).exp();
                if let Some(g) = grad {
                    g[0] = e;
                    g[1] = b[0] * e * t;
                    g[2] = -b[0] * e * b[1] * t * t;
                }
                b[0] * e
            }
        }
    }
}

/// A NIST StRD nonlinear regression problem, read from `tests/data`. Residuals are
/// `model(x_i) - y_i`, so the cost is NIST's residual sum of squares.
#[derive(Debug, Clone)]
pub struct Nist {
    pub name: &'static str,
    pub model: NistModel,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub start1: Vec<f64>,
    pub start2: Vec<f64>,
    pub certified: Vec<f64>,
    pub certified_sd: Vec<f64>,
    pub certified_rss: f64,
    grad: Vec<f64>,
}

impl Nist {
    /// Loads a data set; panics with a message naming the file and line on a malformed file
    /// (test data, not user input).
    pub fn load(model: NistModel) -> Self {
        let path: PathBuf = [env!("CARGO_MANIFEST_DIR"), "tests", "data", model.file()]
            .iter()
            .collect();
        let text = std::fs::read_to_string(&path)
            .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
        let mut out = Nist {
            name: model.file().trim_end_matches(".dat"),
            model,
            x: Vec::new(),
            y: Vec::new(),
            start1: Vec::new(),
            start2: Vec::new(),
            certified: Vec::new(),
            certified_sd: Vec::new(),
            certified_rss: f64::NAN,
            grad: Vec::new(),
        };
        let mut in_data = false;
        for (lineno, line) in text.lines().enumerate() {
            let line = line.split('#').next().unwrap_or("").trim();
            if line.is_empty() {
                continue;
            }
            let mut words = line.split_whitespace();
            let parse = |w: &str| -> f64 {
                w.parse().unwrap_or_else(|e| {
                    panic!("{}:{}: bad number {w:?}: {e}", path.display(), lineno + 1)
                })
            };
            if in_data {
                let nums: Vec<f64> = words.map(parse).collect();
                assert_eq!(
                    nums.len(),
                    2,
                    "{}:{}: want 'y x'",
                    path.display(),
                    lineno + 1
                );
                out.y.push(nums[0]);
                out.x.push(nums[1]);
                continue;
            }
            let key = words.next().unwrap_or("");
            let nums: Vec<f64> = words.map(parse).collect();
            match key {
                "start1" => out.start1 = nums,
                "start2" => out.start2 = nums,
                "certified" => out.certified = nums,
                "certified_sd" => out.certified_sd = nums,
                "certified_rss" => out.certified_rss = nums[0],
                "data" => in_data = true,
                other => panic!("{}:{}: unknown key {other:?}", path.display(), lineno + 1),
            }
        }
        let n = out.certified.len();
        assert!(n > 0 && out.start1.len() == n && out.start2.len() == n);
        assert!(out.certified_sd.len() == n && out.certified_rss.is_finite());
        assert!(!out.x.is_empty());
        out.grad = vec![0.0; n];
        out
    }

    pub fn starts(&self) -> [(&'static str, &[f64]); 2] {
        [("start 1", &self.start1), ("start 2", &self.start2)]
    }
}

impl LeastSquaresProblem for Nist {
    fn num_params(&self) -> usize {
        self.certified.len()
    }
    fn num_residuals(&self) -> usize {
        self.x.len()
    }
    fn residuals(&mut self, b: &[f64], out: &mut [f64]) {
        for ((o, &x), &y) in out.iter_mut().zip(&self.x).zip(&self.y) {
            *o = self.model.value_and_gradient(b, x, None) - y;
        }
    }
    fn jacobian(&mut self, b: &[f64], mut out: MatMut<'_, f64>) {
        for (i, &x) in self.x.iter().enumerate() {
            self.model.value_and_gradient(b, x, Some(&mut self.grad));
            for (j, &g) in self.grad.iter().enumerate() {
                out[(i, j)] = g;
            }
        }
    }
}

/// Runs a [`LeastSquaresProblem`] through the `levenberg-marquardt` crate (dynamic nalgebra
/// storage). Its objective is `0.5 |r|^2`; [`Minpack::solve`] converts back to `|r|^2`.
pub struct Minpack<P> {
    problem: RefCell<P>,
    x: DVector<f64>,
}

impl<P: LeastSquaresProblem> Minpack<P> {
    pub fn new(problem: P, x0: &[f64]) -> Self {
        Self {
            problem: RefCell::new(problem),
            x: DVector::from_column_slice(x0),
        }
    }

    /// Minimizes with the crate's default settings (tolerances `30 eps`); returns the solution,
    /// the cost `|r|^2` and whether the crate reported success.
    pub fn solve(problem: P, x0: &[f64]) -> (Vec<f64>, f64, bool) {
        let out = Self::run(problem, x0);
        (out.x, out.cost, out.converged)
    }

    /// As [`Minpack::solve`], with the crate's count of residual evaluations and its reason to
    /// stop.
    pub fn run(problem: P, x0: &[f64]) -> MinpackOutcome {
        Self::run_with(levenberg_marquardt::LevenbergMarquardt::new(), problem, x0)
    }

    /// As [`Minpack::run`], with the crate configured by the caller.
    pub fn run_with(
        solver: levenberg_marquardt::LevenbergMarquardt<f64>,
        problem: P,
        x0: &[f64],
    ) -> MinpackOutcome {
        let (done, report) = solver.minimize(Self::new(problem, x0));
        MinpackOutcome {
            x: done.x.as_slice().to_vec(),
            cost: 2.0 * report.objective_function,
            converged: report.termination.was_successful(),
            evaluations: report.number_of_evaluations,
            termination: format!("{:?}", report.termination),
        }
    }
}

/// The outcome of one solve by the `levenberg-marquardt` crate.
#[derive(Debug, Clone)]
pub struct MinpackOutcome {
    /// The parameters it returned.
    pub x: Vec<f64>,
    /// The cost `|r|^2` there (the crate reports half of it).
    pub cost: f64,
    /// Whether the crate reported success.
    pub converged: bool,
    /// Its residual evaluations, the starting point included (MINPACK's `nfev`).
    pub evaluations: usize,
    /// Its termination reason, as text.
    pub termination: String,
}

impl<P: LeastSquaresProblem> levenberg_marquardt::LeastSquaresProblem<f64, Dyn, Dyn>
    for Minpack<P>
{
    type ResidualStorage = VecStorage<f64, Dyn, U1>;
    type JacobianStorage = VecStorage<f64, Dyn, Dyn>;
    type ParameterStorage = VecStorage<f64, Dyn, U1>;

    fn set_params(&mut self, x: &DVector<f64>) {
        self.x.copy_from(x);
    }
    fn params(&self) -> DVector<f64> {
        self.x.clone()
    }
    fn residuals(&self) -> Option<DVector<f64>> {
        let mut p = self.problem.borrow_mut();
        let mut r = DVector::zeros(p.num_residuals());
        p.residuals(self.x.as_slice(), r.as_mut_slice());
        Some(r)
    }
    fn jacobian(&self) -> Option<DMatrix<f64>> {
        let mut p = self.problem.borrow_mut();
        let (m, n) = (p.num_residuals(), p.num_params());
        let mut j = DMatrix::zeros(m, n);
        p.jacobian(
            self.x.as_slice(),
            MatMut::from_column_major_slice_mut(j.as_mut_slice(), m, n),
        );
        Some(j)
    }
}
