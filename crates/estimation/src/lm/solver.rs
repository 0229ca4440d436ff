//! The Levenberg-Marquardt iteration (see the [module documentation](crate::lm) for the
//! algorithm and its termination tests).

use faer::MatMut;

use super::dense::{
    FaerScratch, NormalSolver, cholesky_solve, damped_qr_solve, dot, normal_equations,
};
use super::{LeastSquaresProblem, LmError, Loss};

/// Default relative tolerance on the cost reduction, see [`LevenbergMarquardt::with_ftol`].
pub const DEFAULT_FTOL: f64 = 1e-14;
/// Default relative tolerance on the scaled step, see [`LevenbergMarquardt::with_xtol`].
pub const DEFAULT_XTOL: f64 = 1e-12;
/// Default tolerance on the gradient cosine, see [`LevenbergMarquardt::with_gtol`].
pub const DEFAULT_GTOL: f64 = 1e-12;
/// Default Marquardt damping factor at the start, see
/// [`LevenbergMarquardt::with_initial_damping`].
pub const DEFAULT_INITIAL_DAMPING: f64 = 1e-3;
/// Default evaluation budget per parameter: `max_evaluations = 200 * (n + 1)` unless set.
pub const DEFAULT_EVALUATIONS_PER_PARAM: usize = 200;

/// Damping above which no step can reduce the cost any more: the step is then about `1e-16`
/// of a steepest-descent step scaled by `diag(J^T J)`, below the rounding of any sensible `x`.
const MAX_DAMPING: f64 = 1e16;
/// Lower clamp of the damping: repeated 1/3 reductions would otherwise underflow to zero and
/// leave a rank-deficient `J^T J` undamped.
const MIN_DAMPING: f64 = 1e-200;
/// Relative floor of the Marquardt scaling, so that a column of `J` that has always been zero
/// still gets a positive (if tiny) damping and the damped matrix stays positive definite.
const DIAG_FLOOR: f64 = 1e-30;

/// Why the solver stopped. [`Termination::is_converged`] tells convergence from failure; misuse
/// is reported as an [`LmError`] instead.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Termination {
    /// Every residual is exactly zero: an exact solution.
    ResidualsZero,
    /// Both the actual and the predicted relative reduction of the cost were at most `ftol`.
    CostConverged,
    /// The scaled step was at most `xtol` times the scaled parameter vector.
    StepConverged,
    /// The residual vector is orthogonal to every column of the Jacobian up to `gtol` (the
    /// cosine of the angle between them), a scale-free form of "the gradient is zero".
    GradientConverged,
    /// The budget of residual evaluations was spent before any convergence test passed.
    MaxEvaluations,
    /// No step reduced the cost although the damping grew until steps were negligible. Usually
    /// the tolerances are tighter than the rounding noise of the cost; the returned point is the
    /// best one found.
    NoImprovement,
}

impl Termination {
    /// `true` if a convergence test passed (the point is a local minimum to the tolerances).
    #[must_use]
    pub fn is_converged(self) -> bool {
        matches!(
            self,
            Termination::ResidualsZero
                | Termination::CostConverged
                | Termination::StepConverged
                | Termination::GradientConverged
        )
    }
}

impl core::fmt::Display for Termination {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let s = match self {
            Termination::ResidualsZero => "converged: residuals are zero",
            Termination::CostConverged => "converged: relative cost reduction below ftol",
            Termination::StepConverged => "converged: relative step below xtol",
            Termination::GradientConverged => "converged: gradient cosine below gtol",
            Termination::MaxEvaluations => "not converged: evaluation budget exhausted",
            Termination::NoImprovement => "not converged: no step reduces the cost",
        };
        f.write_str(s)
    }
}

/// What happened during a solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Report {
    /// Accepted steps.
    pub iterations: usize,
    /// Calls of [`LeastSquaresProblem::residuals`], the starting point included.
    pub residual_evaluations: usize,
    /// Calls of [`LeastSquaresProblem::jacobian`].
    pub jacobian_evaluations: usize,
    /// Cost `sum rho(r_i^2)` at the starting point (`sum r_i^2` with [`Loss::Squared`]).
    pub initial_cost: f64,
    /// Cost at the returned point.
    pub final_cost: f64,
    /// Why the iteration stopped.
    pub termination: Termination,
}

/// The result of a solve: the best point found and the report.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    /// Parameters at the end (the lowest cost seen).
    pub x: Vec<f64>,
    /// How the solve went.
    pub report: Report,
}

/// Buffers of one solve, kept between solves so that repeated solves of problems of the same
/// size do not allocate (see [`LevenbergMarquardt::minimize_in_place`]).
#[derive(Debug)]
pub struct Workspace {
    m: usize,
    n: usize,
    x_trial: Vec<f64>,
    r: Vec<f64>,
    r_trial: Vec<f64>,
    r_weighted: Vec<f64>,
    jac: Vec<f64>,
    jtj: Vec<f64>,
    a: Vec<f64>,
    g: Vec<f64>,
    step: Vec<f64>,
    diag: Vec<f64>,
    aug: Vec<f64>,
    rhs: Vec<f64>,
    scratch: FaerScratch,
}

impl Default for Workspace {
    fn default() -> Self {
        Self::new()
    }
}

impl Workspace {
    /// An empty workspace; it grows to the problem size on first use.
    #[must_use]
    pub fn new() -> Self {
        Self {
            m: 0,
            n: 0,
            x_trial: Vec::new(),
            r: Vec::new(),
            r_trial: Vec::new(),
            r_weighted: Vec::new(),
            jac: Vec::new(),
            jtj: Vec::new(),
            a: Vec::new(),
            g: Vec::new(),
            step: Vec::new(),
            diag: Vec::new(),
            aug: Vec::new(),
            rhs: Vec::new(),
            scratch: FaerScratch::new(),
        }
    }

    /// A workspace already sized for `num_residuals x num_params` problems.
    #[must_use]
    pub fn with_size(num_residuals: usize, num_params: usize) -> Self {
        let mut ws = Self::new();
        ws.resize(num_residuals, num_params);
        ws
    }

    fn resize(&mut self, m: usize, n: usize) {
        if self.m == m && self.n == n {
            return;
        }
        self.m = m;
        self.n = n;
        self.x_trial.resize(n, 0.0);
        self.r.resize(m, 0.0);
        self.r_trial.resize(m, 0.0);
        self.r_weighted.resize(m, 0.0);
        self.jac.resize(m * n, 0.0);
        self.jtj.resize(n * n, 0.0);
        self.a.resize(n * n, 0.0);
        self.g.resize(n, 0.0);
        self.step.resize(n, 0.0);
        self.diag.resize(n, 0.0);
        self.aug.resize((m + n) * n, 0.0);
        self.rhs.resize(m + n, 0.0);
    }

    /// The residuals at the point returned by the last solve (length `num_residuals`).
    #[must_use]
    pub fn residuals(&self) -> &[f64] {
        &self.r
    }
}

/// A Levenberg-Marquardt solver, configured by a builder; cheap to copy and reuse.
///
/// ```
/// use rollgrasp_estimation::{LeastSquaresProblem, LevenbergMarquardt};
///
/// /// Fit y = a * exp(b t) to three exact points.
/// struct Exp;
/// const T: [f64; 3] = [0.0, 1.0, 2.0];
/// impl LeastSquaresProblem for Exp {
///     fn num_params(&self) -> usize { 2 }
///     fn num_residuals(&self) -> usize { 3 }
///     fn residuals(&mut self, x: &[f64], out: &mut [f64]) {
///         for (o, t) in out.iter_mut().zip(T) {
///             *o = x[0] * (x[1] * t).exp() - 2.0 * (0.5 * t).exp();
///         }
///     }
///     fn jacobian(&mut self, x: &[f64], mut out: faer::MatMut<'_, f64>) {
///         for (i, t) in T.into_iter().enumerate() {
///             out[(i, 0)] = (x[1] * t).exp();
///             out[(i, 1)] = x[0] * t * (x[1] * t).exp();
///         }
///     }
/// }
///
/// let solution = LevenbergMarquardt::new().with_ftol(1e-14).minimize(&mut Exp, &[1.0, 0.0])?;
/// assert!(solution.report.termination.is_converged());
/// assert!((solution.x[0] - 2.0).abs() < 1e-8 && (solution.x[1] - 0.5).abs() < 1e-8);
/// # Ok::<(), rollgrasp_estimation::LmError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LevenbergMarquardt {
    ftol: f64,
    xtol: f64,
    gtol: f64,
    max_evaluations: Option<usize>,
    initial_damping: f64,
    loss: Loss,
    normal_solver: NormalSolver,
}

impl Default for LevenbergMarquardt {
    fn default() -> Self {
        Self::new()
    }
}

impl LevenbergMarquardt {
    /// A solver with the default tolerances ([`DEFAULT_FTOL`], [`DEFAULT_XTOL`],
    /// [`DEFAULT_GTOL`]), [`DEFAULT_INITIAL_DAMPING`], `200 (n + 1)` evaluations, squared loss.
    #[must_use]
    pub fn new() -> Self {
        Self {
            ftol: DEFAULT_FTOL,
            xtol: DEFAULT_XTOL,
            gtol: DEFAULT_GTOL,
            max_evaluations: None,
            initial_damping: DEFAULT_INITIAL_DAMPING,
            loss: Loss::Squared,
            normal_solver: NormalSolver::Auto,
        }
    }

    /// Stop when both the actual and the predicted reduction of the cost in one step are at most
    /// `ftol` times the cost ([`Termination::CostConverged`]). Must be `>= 0`.
    #[must_use]
    pub fn with_ftol(self, ftol: f64) -> Self {
        Self { ftol, ..self }
    }

    /// Stop when the step, scaled by `sqrt(diag(J^T J))`, is at most `xtol` times the equally
    /// scaled parameter vector ([`Termination::StepConverged`]). Must be `>= 0`.
    #[must_use]
    pub fn with_xtol(self, xtol: f64) -> Self {
        Self { xtol, ..self }
    }

    /// Stop when `|J_j . r| <= gtol |J_j| |r|` for every column `J_j`
    /// ([`Termination::GradientConverged`]). Must be `>= 0`.
    #[must_use]
    pub fn with_gtol(self, gtol: f64) -> Self {
        Self { gtol, ..self }
    }

    /// Budget of residual evaluations (the starting point counts); must be at least 1.
    /// Default `200 (n + 1)`.
    #[must_use]
    pub fn with_max_evaluations(self, max_evaluations: usize) -> Self {
        Self {
            max_evaluations: Some(max_evaluations),
            ..self
        }
    }

    /// Initial Marquardt factor `lambda` in `(J^T J + lambda D) dx = -J^T r`, `D` the scaling
    /// `diag(J^T J)`: dimensionless, positive. Small values (1e-3) trust Gauss-Newton from the
    /// start; large values (1) start with short gradient-like steps.
    #[must_use]
    pub fn with_initial_damping(self, initial_damping: f64) -> Self {
        Self {
            initial_damping,
            ..self
        }
    }

    /// Robust loss (default [`Loss::Squared`]).
    #[must_use]
    pub fn with_loss(self, loss: Loss) -> Self {
        Self { loss, ..self }
    }

    /// Implementation of the normal equations (default [`NormalSolver::Auto`]).
    #[must_use]
    pub fn with_normal_solver(self, normal_solver: NormalSolver) -> Self {
        Self {
            normal_solver,
            ..self
        }
    }

    /// The configured loss.
    #[must_use]
    pub fn loss(&self) -> Loss {
        self.loss
    }

    fn validate(&self) -> Result<(), LmError> {
        let check = |setting: &'static str, value: f64| {
            if value.is_finite() && value >= 0.0 {
                Ok(())
            } else {
                Err(LmError::InvalidConfig {
                    setting,
                    value,
                    reason: "must be finite and non-negative",
                })
            }
        };
        check("ftol", self.ftol)?;
        check("xtol", self.xtol)?;
        check("gtol", self.gtol)?;
        if !(self.initial_damping.is_finite() && self.initial_damping > 0.0) {
            return Err(LmError::InvalidConfig {
                setting: "initial_damping",
                value: self.initial_damping,
                reason: "must be positive and finite",
            });
        }
        if self.max_evaluations == Some(0) {
            return Err(LmError::InvalidConfig {
                setting: "max_evaluations",
                value: 0.0,
                reason: "must be at least 1",
            });
        }
        self.loss.validate()
    }

    /// Minimizes the cost of `problem` from `x0`, allocating a fresh [`Workspace`].
    ///
    /// # Errors
    /// [`LmError`] on misuse: invalid settings, `x0.len() != num_params()`, an empty problem, a
    /// non-finite start or starting residual, or a non-finite Jacobian entry where the residuals
    /// are finite. Not converging is not an error: see [`Report::termination`].
    pub fn minimize<P: LeastSquaresProblem + ?Sized>(
        &self,
        problem: &mut P,
        x0: &[f64],
    ) -> Result<Solution, LmError> {
        let mut ws = Workspace::new();
        self.minimize_with(problem, x0, &mut ws)
    }

    /// As [`minimize`](Self::minimize), reusing the caller's workspace (the only allocation is
    /// the returned `x`).
    ///
    /// # Errors
    /// As [`minimize`](Self::minimize).
    pub fn minimize_with<P: LeastSquaresProblem + ?Sized>(
        &self,
        problem: &mut P,
        x0: &[f64],
        ws: &mut Workspace,
    ) -> Result<Solution, LmError> {
        let mut x = x0.to_vec();
        let report = self.minimize_in_place(problem, &mut x, ws)?;
        Ok(Solution { x, report })
    }

    /// Minimizes in place: `x` holds the start on entry and the result on return. With a
    /// workspace of the right size this does not allocate at all.
    ///
    /// # Errors
    /// As [`minimize`](Self::minimize); on error `x` is unchanged unless the error is a
    /// non-finite Jacobian, which can happen after some steps were accepted.
    pub fn minimize_in_place<P: LeastSquaresProblem + ?Sized>(
        &self,
        problem: &mut P,
        x: &mut [f64],
        ws: &mut Workspace,
    ) -> Result<Report, LmError> {
        self.validate()?;
        let n = problem.num_params();
        let m = problem.num_residuals();
        if n == 0 || m == 0 {
            return Err(LmError::EmptyProblem {
                num_params: n,
                num_residuals: m,
            });
        }
        if x.len() != n {
            return Err(LmError::DimensionMismatch {
                what: "x0",
                expected: n,
                found: x.len(),
            });
        }
        if let Some((index, &value)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(LmError::NonFiniteStart { index, value });
        }
        ws.resize(m, n);
        let max_evaluations = self
            .max_evaluations
            .unwrap_or(DEFAULT_EVALUATIONS_PER_PARAM * (n + 1));
        let small = self.normal_solver.use_small(n);
        let robust = !matches!(self.loss, Loss::Squared);

        problem.residuals(x, &mut ws.r);
        let mut residual_evaluations = 1;
        let mut jacobian_evaluations = 0;
        if let Some((index, &value)) = ws.r.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(LmError::NonFiniteInitialResidual { index, value });
        }
        let mut cost = self.cost_of(&ws.r);
        let initial_cost = cost;
        let mut lambda = self.initial_damping;
        let mut nu = 2.0;
        let mut iterations = 0;
        ws.diag.fill(0.0);

        let termination = 'outer: loop {
            if ws.r.iter().all(|&v| v == 0.0) {
                break Termination::ResidualsZero;
            }
            // Jacobian at the current point, whose residuals are the last ones evaluated.
            ws.jac.fill(0.0);
            problem.jacobian(x, MatMut::from_column_major_slice_mut(&mut ws.jac, m, n));
            jacobian_evaluations += 1;
            if let Some(k) = ws.jac.iter().position(|v| !v.is_finite()) {
                return Err(LmError::NonFiniteJacobian {
                    row: k % m,
                    col: k / m,
                    value: ws.jac[k],
                    iteration: iterations,
                });
            }
            let rw: &[f64] = if robust {
                // IRLS: scale row i of J and residual i by sqrt(rho'(r_i^2)).
                for i in 0..m {
                    let w = self.loss.weight(ws.r[i]).sqrt();
                    ws.r_weighted[i] = w * ws.r[i];
                    for j in 0..n {
                        ws.jac[i + j * m] *= w;
                    }
                }
                &ws.r_weighted
            } else {
                &ws.r
            };
            normal_equations(small, &ws.jac, m, n, rw, &mut ws.jtj, &mut ws.g);

            // Marquardt scaling, kept as the running maximum over iterations (Moré 1978) so that
            // a column that momentarily loses its sensitivity is not left undamped.
            let mut dmax = 0.0f64;
            for j in 0..n {
                ws.diag[j] = ws.diag[j].max(ws.jtj[j + j * n]);
                dmax = dmax.max(ws.diag[j]);
            }
            let floor = (dmax * DIAG_FLOOR).max(f64::MIN_POSITIVE);

            let rnorm = dot(rw, rw).sqrt();
            let mut gcos = 0.0f64;
            for j in 0..n {
                let cnorm2 = ws.jtj[j + j * n];
                if cnorm2 > 0.0 {
                    gcos = gcos.max(ws.g[j].abs() / (cnorm2.sqrt() * rnorm));
                }
            }
            if gcos <= self.gtol {
                break Termination::GradientConverged;
            }

            loop {
                let solved = if small {
                    damped_qr_solve(
                        &ws.jac,
                        rw,
                        &ws.diag,
                        lambda,
                        floor,
                        m,
                        n,
                        &mut ws.aug,
                        &mut ws.rhs,
                        &mut ws.step,
                    )
                } else {
                    for j in 0..n {
                        for k in j..n {
                            ws.a[k + j * n] = ws.jtj[k + j * n];
                        }
                        ws.a[j + j * n] += lambda * ws.diag[j].max(floor);
                        ws.step[j] = -ws.g[j];
                    }
                    cholesky_solve(&mut ws.a, n, &mut ws.step, &mut ws.scratch)
                };
                if !solved {
                    lambda *= nu;
                    nu *= 2.0;
                    if lambda > MAX_DAMPING {
                        break 'outer Termination::NoImprovement;
                    }
                    continue;
                }
                if residual_evaluations >= max_evaluations {
                    break 'outer Termination::MaxEvaluations;
                }
                let mut dstep2 = 0.0;
                let mut dx2 = 0.0;
                for (((xt, &xj), &sj), &dj) in ws
                    .x_trial
                    .iter_mut()
                    .zip(x.iter())
                    .zip(&ws.step)
                    .zip(&ws.diag)
                {
                    let d = dj.max(floor);
                    *xt = xj + sj;
                    dstep2 += d * sj * sj;
                    dx2 += d * xj * xj;
                }
                problem.residuals(&ws.x_trial, &mut ws.r_trial);
                residual_evaluations += 1;
                // A trial point where the model is undefined is a failed step, not an error:
                // the damping grows and the next step is shorter.
                let cost_trial = if ws.r_trial.iter().all(|v| v.is_finite()) {
                    self.cost_of(&ws.r_trial)
                } else {
                    f64::INFINITY
                };
                // Reduction predicted by the linear model, for cost = |r|^2:
                // |r|^2 - |r + J dx|^2 = -2 g.dx - dx.JtJ.dx = -g.dx + lambda dx.D.dx.
                let predicted = -dot(&ws.g, &ws.step) + lambda * dstep2;
                let actual = cost - cost_trial;
                let cost_converged =
                    predicted <= self.ftol * cost && actual.abs() <= self.ftol * cost;
                let step_converged = dstep2.sqrt() <= self.xtol * dx2.sqrt();
                if actual > 0.0 {
                    let rho = if predicted > 0.0 {
                        actual / predicted
                    } else {
                        0.0
                    };
                    x.copy_from_slice(&ws.x_trial);
                    core::mem::swap(&mut ws.r, &mut ws.r_trial);
                    cost = cost_trial;
                    iterations += 1;
                    // Nielsen's update: a smooth function of the gain ratio, no thresholds.
                    let t = 2.0 * rho - 1.0;
                    lambda = (lambda * (1.0 / 3.0f64).max(1.0 - t * t * t)).max(MIN_DAMPING);
                    nu = 2.0;
                    if cost_converged {
                        break 'outer Termination::CostConverged;
                    }
                    if step_converged {
                        break 'outer Termination::StepConverged;
                    }
                    continue 'outer;
                }
                if cost_converged {
                    break 'outer Termination::CostConverged;
                }
                if step_converged {
                    break 'outer Termination::StepConverged;
                }
                lambda *= nu;
                nu *= 2.0;
                if lambda > MAX_DAMPING {
                    break 'outer Termination::NoImprovement;
                }
            }
        };
        Ok(Report {
            iterations,
            residual_evaluations,
            jacobian_evaluations,
            initial_cost,
            final_cost: cost,
            termination,
        })
    }

    fn cost_of(&self, r: &[f64]) -> f64 {
        match self.loss {
            Loss::Squared => dot(r, r),
            loss => r.iter().map(|&v| loss.cost(v)).sum(),
        }
    }
}
