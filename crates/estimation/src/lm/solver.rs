//! The Levenberg-Marquardt iteration (see the [module documentation](crate::lm) for the
//! algorithm and its termination tests).

use faer::MatMut;

use super::dense::{
    FaerScratch, NormalSolver, cholesky_solve, damped_qr_solve, dot, normal_equations,
};
use super::trust::{DampingScratch, Factored, damping_for_region, qr_factor, scaled_norm};
use super::{LeastSquaresProblem, LmError, Loss};

/// Default relative tolerance on the cost reduction, see [`LevenbergMarquardt::with_ftol`].
pub const DEFAULT_FTOL: f64 = 1e-14;
/// Default relative tolerance on the scaled step, see [`LevenbergMarquardt::with_xtol`].
pub const DEFAULT_XTOL: f64 = 1e-12;
/// Default tolerance on the gradient cosine, see [`LevenbergMarquardt::with_gtol`].
pub const DEFAULT_GTOL: f64 = 1e-12;
/// Default Marquardt damping factor at the start of Nielsen's update, see
/// [`LevenbergMarquardt::with_initial_damping`].
pub const DEFAULT_INITIAL_DAMPING: f64 = 1e-3;
/// Default evaluation budget per parameter: `max_evaluations = 200 * (n + 1)` unless set.
pub const DEFAULT_EVALUATIONS_PER_PARAM: usize = 200;
/// Default first trust-region radius, as a multiple of the scaled start `|D x0|` (MINPACK's
/// `factor`), see [`LevenbergMarquardt::with_initial_step_bound`].
pub const DEFAULT_INITIAL_STEP_BOUND: f64 = 1.0;

/// A point is stationary when the full Gauss-Newton step would reduce `|r|^2` by at most this
/// fraction (or `ftol`, if larger): the cosine between `r` and the range of `J` is at most
/// `1e-5`. Tighter would be below the rounding of the cost on problems whose residuals are
/// small against the data (NIST's Thurber: `4e-14` at its certified minimum).
const STATIONARY_REDUCTION: f64 = 1e-10;
/// The plateau search gives up when the longest step that left the cost unchanged and the
/// shortest that raised it are within this factor of each other.
const PLATEAU_BRACKET: f64 = 1.1;
/// A trust-region step is taken when it achieves at least this fraction of the reduction the
/// linear model predicts (MINPACK's `1e-4`).
const ACCEPT_RATIO: f64 = 1e-4;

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
///
/// [`Termination::CostConverged`] and [`Termination::StepConverged`] are claimed only at a
/// stationary point: where the full Gauss-Newton step would reduce `|r|^2` by at most
/// `max(ftol, 1e-10)` of it, or is at most `xtol` times the scaled parameters long. A small
/// reduction or a short step alone is not enough: both also happen where the damping, not a minimum, keeps the steps short (a
/// plateau of the cost), and the iteration goes on there.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Termination {
    /// Every residual is exactly zero: an exact solution.
    ResidualsZero,
    /// Both the actual and the predicted relative reduction of the cost were at most `ftol`,
    /// at a stationary point.
    CostConverged,
    /// The scaled step (with the trust region: its radius) was at most `xtol` times the scaled
    /// parameter vector, at a stationary point.
    StepConverged,
    /// The residual vector is orthogonal to every column of the Jacobian up to `gtol` (the
    /// cosine of the angle between them), a scale-free form of "the gradient is zero".
    GradientConverged,
    /// The budget of residual evaluations was spent before any convergence test passed.
    MaxEvaluations,
    /// No step reduced the cost, the steps became negligible (or the search along a plateau
    /// closed) and the point is not stationary to the tolerances: a plateau that the steps
    /// cannot leave, or tolerances tighter than the rounding noise of the cost. The returned
    /// point is the best one found.
    NoImprovement,
}

impl Termination {
    /// `true` if a convergence test passed (the point is stationary to the tolerances).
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

/// How the solver chooses the damping `lambda` of each step in
/// `min |J dx + r|^2 + lambda |D^1/2 dx|^2`, `D = diag(J^T J)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum StepControl {
    /// Moré's trust region (MINPACK's `lmder`): a bound on the scaled step length, and the
    /// damping that makes the step fit it.
    #[default]
    TrustRegion,
    /// Nielsen's update of the damping itself from the gain ratio, one linear solve per trial.
    Nielsen,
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
    /// The QR factorization of the trust region: `max(m, n) x n`.
    qr: Vec<f64>,
    /// Residuals rotated by `Q^T`: `max(m, n)`.
    qr_rhs: Vec<f64>,
    /// Column permutation of the QR factorization.
    ipvt: Vec<usize>,
    /// Vectors of length `n` of the trust region (see [`TrScratch`]).
    tr: Vec<f64>,
    scratch: FaerScratch,
}

/// The `n`-vectors of the trust region, carved out of one buffer.
struct TrScratch<'a> {
    scale: &'a mut [f64],
    qtr: &'a mut [f64],
    rdiag: &'a mut [f64],
    norms: &'a mut [f64],
    sdiag: &'a mut [f64],
    dl: &'a mut [f64],
    w1: &'a mut [f64],
    w2: &'a mut [f64],
    keep: &'a mut [f64],
    acnorm: &'a mut [f64],
}

/// Number of `n`-vectors in [`TrScratch`].
const TR_VECTORS: usize = 10;

fn tr_scratch(buf: &mut [f64], n: usize) -> TrScratch<'_> {
    let (scale, rest) = buf.split_at_mut(n);
    let (qtr, rest) = rest.split_at_mut(n);
    let (rdiag, rest) = rest.split_at_mut(n);
    let (norms, rest) = rest.split_at_mut(n);
    let (sdiag, rest) = rest.split_at_mut(n);
    let (dl, rest) = rest.split_at_mut(n);
    let (w1, rest) = rest.split_at_mut(n);
    let (w2, rest) = rest.split_at_mut(n);
    let (keep, rest) = rest.split_at_mut(n);
    let (acnorm, _) = rest.split_at_mut(n);
    TrScratch {
        scale,
        qtr,
        rdiag,
        norms,
        sdiag,
        dl,
        w1,
        w2,
        keep,
        acnorm,
    }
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
            qr: Vec::new(),
            qr_rhs: Vec::new(),
            ipvt: Vec::new(),
            tr: Vec::new(),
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
        let rows = m.max(n);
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
        self.qr.resize(rows * n, 0.0);
        self.qr_rhs.resize(rows, 0.0);
        self.ipvt.resize(n, 0);
        self.tr.resize(TR_VECTORS * n, 0.0);
    }

    /// The residuals at the point returned by the last solve (length `num_residuals`).
    #[must_use]
    pub fn residuals(&self) -> &[f64] {
        &self.r
    }

    /// Factors `J` (in `jac`, weighted for a robust loss) with the residuals `rw` into `qr`:
    /// `J P = Q R`, `Q^T rw` into `tr`'s `qtr`, `J`'s column norms into its `acnorm`.
    fn factor(&mut self, weighted: bool) {
        let (m, n) = (self.m, self.n);
        let rows = m.max(n);
        for j in 0..n {
            let col = &mut self.qr[j * rows..(j + 1) * rows];
            col[..m].copy_from_slice(&self.jac[j * m..(j + 1) * m]);
            col[m..].fill(0.0);
        }
        let rw = if weighted { &self.r_weighted } else { &self.r };
        self.qr_rhs[..m].copy_from_slice(rw);
        self.qr_rhs[m..].fill(0.0);
        let t = tr_scratch(&mut self.tr, n);
        qr_factor(
            &mut self.qr,
            rows,
            n,
            &mut self.qr_rhs,
            t.rdiag,
            t.norms,
            &mut self.ipvt,
            t.qtr,
            t.acnorm,
        );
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
    initial_step_bound: f64,
    step_control: StepControl,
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
    /// [`DEFAULT_GTOL`]), the trust region ([`StepControl::TrustRegion`], first radius
    /// [`DEFAULT_INITIAL_STEP_BOUND`]), `200 (n + 1)` evaluations, squared loss.
    #[must_use]
    pub fn new() -> Self {
        Self {
            ftol: DEFAULT_FTOL,
            xtol: DEFAULT_XTOL,
            gtol: DEFAULT_GTOL,
            max_evaluations: None,
            initial_damping: DEFAULT_INITIAL_DAMPING,
            initial_step_bound: DEFAULT_INITIAL_STEP_BOUND,
            step_control: StepControl::TrustRegion,
            loss: Loss::Squared,
            normal_solver: NormalSolver::Auto,
        }
    }

    /// Stop when both the actual and the predicted reduction of the cost in one step are at most
    /// `ftol` times the cost ([`Termination::CostConverged`]), at a stationary point. Must be
    /// `>= 0`; values below the machine epsilon act as the epsilon.
    #[must_use]
    pub fn with_ftol(self, ftol: f64) -> Self {
        Self { ftol, ..self }
    }

    /// Stop when the step (with the trust region: the region's radius), scaled by
    /// `sqrt(diag(J^T J))`, is at most `xtol` times the equally scaled parameter vector
    /// ([`Termination::StepConverged`]), at a stationary point. Must be `>= 0`.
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
    /// `diag(J^T J)`, of [`StepControl::Nielsen`]: dimensionless, positive. Small values (1e-3)
    /// trust Gauss-Newton from the start; large values (1) start with short gradient-like
    /// steps. The trust region chooses its damping itself and ignores this setting.
    #[must_use]
    pub fn with_initial_damping(self, initial_damping: f64) -> Self {
        Self {
            initial_damping,
            ..self
        }
    }

    /// First radius of the trust region, as a multiple of the scaled start `|D^1/2 x0|` (or
    /// the radius itself when `x0 = 0`), MINPACK's `factor`: positive. MINPACK's
    /// documentation recommends 0.1 to 100 (its default is 100); smaller values keep the first
    /// steps near the start, which keeps an exponential model out of the regions where it is
    /// flat. Only [`StepControl::TrustRegion`] uses it.
    #[must_use]
    pub fn with_initial_step_bound(self, initial_step_bound: f64) -> Self {
        Self {
            initial_step_bound,
            ..self
        }
    }

    /// How the damping of each step is chosen (default [`StepControl::TrustRegion`]).
    #[must_use]
    pub fn with_step_control(self, step_control: StepControl) -> Self {
        Self {
            step_control,
            ..self
        }
    }

    /// Robust loss (default [`Loss::Squared`]).
    #[must_use]
    pub fn with_loss(self, loss: Loss) -> Self {
        Self { loss, ..self }
    }

    /// Implementation of the normal equations of [`StepControl::Nielsen`] (default
    /// [`NormalSolver::Auto`]); the trust region always factors `J` by Householder QR with
    /// column pivoting, as MINPACK does.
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
        if !(self.initial_step_bound.is_finite() && self.initial_step_bound > 0.0) {
            return Err(LmError::InvalidConfig {
                setting: "initial_step_bound",
                value: self.initial_step_bound,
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

        problem.residuals(x, &mut ws.r);
        if let Some((index, &value)) = ws.r.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(LmError::NonFiniteInitialResidual { index, value });
        }
        let cost = self.cost_of(&ws.r);
        let mut pr = Progress {
            iterations: 0,
            residual_evaluations: 1,
            jacobian_evaluations: 0,
            cost,
            max_evaluations,
        };
        ws.diag.fill(0.0);
        let termination = match self.step_control {
            StepControl::TrustRegion => self.trust_region(problem, x, ws, &mut pr)?,
            StepControl::Nielsen => self.nielsen(problem, x, ws, &mut pr)?,
        };
        Ok(Report {
            iterations: pr.iterations,
            residual_evaluations: pr.residual_evaluations,
            jacobian_evaluations: pr.jacobian_evaluations,
            initial_cost: cost,
            final_cost: pr.cost,
            termination,
        })
    }

    /// `ftol` as the tests use it: never below the rounding of the cost.
    fn ftol_eff(&self) -> f64 {
        self.ftol.max(f64::EPSILON)
    }

    /// Evaluates the Jacobian at `x` (whose residuals are `ws.r`) into `ws.jac`; for a robust
    /// loss, weights its rows and the residuals (into `ws.r_weighted`) by `sqrt(rho')`.
    /// Then `ws.g = J^T r` and the diagonal of `ws.jtj` (all of it when `full`), and the
    /// running maximum of that diagonal in `ws.diag`. Returns `(|r|^2, the gradient cosine,
    /// the floor of the scaling)` for the weighted residuals.
    fn linearize<P: LeastSquaresProblem + ?Sized>(
        &self,
        problem: &mut P,
        x: &[f64],
        ws: &mut Workspace,
        pr: &mut Progress,
        full: bool,
    ) -> Result<(f64, f64, f64), LmError> {
        self.evaluate_jacobian(problem, x, ws, pr)?;
        let (m, n) = (ws.m, ws.n);
        let robust = self.is_robust();
        let rw: &[f64] = if robust { &ws.r_weighted } else { &ws.r };
        normal_equations(!full, &ws.jac, m, n, rw, &mut ws.jtj, &mut ws.g);
        let rnorm2 = dot(rw, rw);
        let (gcos, floor) = update_scaling(
            &mut ws.diag,
            (0..n).map(|j| (ws.g[j], ws.jtj[j + j * n])),
            rnorm2,
        );
        Ok((rnorm2, gcos, floor))
    }

    /// Evaluates the Jacobian at `x` (whose residuals are `ws.r`) into `ws.jac`; for a robust
    /// loss, weights its rows and the residuals (into `ws.r_weighted`) by `sqrt(rho')`.
    fn evaluate_jacobian<P: LeastSquaresProblem + ?Sized>(
        &self,
        problem: &mut P,
        x: &[f64],
        ws: &mut Workspace,
        pr: &mut Progress,
    ) -> Result<(), LmError> {
        let (m, n) = (ws.m, ws.n);
        ws.jac.fill(0.0);
        problem.jacobian(x, MatMut::from_column_major_slice_mut(&mut ws.jac, m, n));
        pr.jacobian_evaluations += 1;
        if let Some(k) = ws.jac.iter().position(|v| !v.is_finite()) {
            return Err(LmError::NonFiniteJacobian {
                row: k % m,
                col: k / m,
                value: ws.jac[k],
                iteration: pr.iterations,
            });
        }
        let robust = self.is_robust();
        if robust {
            // IRLS: scale row i of J and residual i by sqrt(rho'(r_i^2)).
            for i in 0..m {
                let w = self.loss.weight(ws.r[i]).sqrt();
                ws.r_weighted[i] = w * ws.r[i];
                for j in 0..n {
                    ws.jac[i + j * m] *= w;
                }
            }
        }
        Ok(())
    }

    fn is_robust(&self) -> bool {
        !matches!(self.loss, Loss::Squared)
    }

    /// Moré's trust region (MINPACK's `lmder`), with convergence claimed only at a stationary
    /// point.
    fn trust_region<P: LeastSquaresProblem + ?Sized>(
        &self,
        problem: &mut P,
        x: &mut [f64],
        ws: &mut Workspace,
        pr: &mut Progress,
    ) -> Result<Termination, LmError> {
        let (m, n) = (ws.m, ws.n);
        let rows = m.max(n);
        let robust = self.is_robust();
        let ftol = self.ftol_eff();
        let mut delta = 0.0;
        let mut lambda = 0.0;
        let mut xnorm = 0.0;
        // Steps at the current point, in the scaled norm, that changed the cost by less than
        // the tolerance away from a stationary point (the longest) and that raised it (the
        // shortest): the region is then searched between them, see `Termination`.
        let mut flat_len = 0.0f64;
        let mut rise_len = f64::INFINITY;

        loop {
            if ws.r.iter().all(|&v| v == 0.0) {
                return Ok(Termination::ResidualsZero);
            }
            self.evaluate_jacobian(problem, x, ws, pr)?;
            ws.factor(robust);
            let t = tr_scratch(&mut ws.tr, n);
            // J^T r = P R^T Q^T r and the column norms, from the factorization.
            let rnorm2 = if robust {
                dot(&ws.r_weighted, &ws.r_weighted)
            } else {
                dot(&ws.r, &ws.r)
            };
            for k in 0..n {
                let col = &ws.qr[k * rows..k * rows + k + 1];
                t.w1[ws.ipvt[k]] = dot(col, &t.qtr[..=k]);
            }
            let (gcos, floor) = update_scaling(
                &mut ws.diag,
                (0..n).map(|j| (t.w1[j], t.acnorm[j] * t.acnorm[j])),
                rnorm2,
            );
            if gcos <= self.gtol {
                return Ok(Termination::GradientConverged);
            }
            for (d, &dj) in t.scale.iter_mut().zip(&ws.diag) {
                *d = dj.max(floor).sqrt();
            }
            if pr.jacobian_evaluations == 1 {
                xnorm = scaled_norm(x, t.scale);
                delta = if xnorm > 0.0 {
                    self.initial_step_bound * xnorm
                } else {
                    self.initial_step_bound
                };
            }
            let mut f = Factored {
                a: &mut ws.qr,
                rows,
                n,
                ipvt: &mut ws.ipvt,
                qtr: t.qtr,
            };
            // The reduction of the linear model's full Gauss-Newton step: at most ftol of the
            // cost means that no step can reduce the cost by more, to first order.
            let cost_stationary =
                f.gauss_newton_reduction() <= ftol.max(STATIONARY_REDUCTION) * rnorm2;

            loop {
                let region = damping_for_region(
                    &mut f,
                    t.scale,
                    delta,
                    lambda,
                    &mut ws.step,
                    DampingScratch {
                        sdiag: &mut *t.sdiag,
                        dl: &mut *t.dl,
                        w1: &mut *t.w1,
                        w2: &mut *t.w2,
                        keep: &mut *t.keep,
                    },
                );
                lambda = region.lambda;
                for v in ws.step.iter_mut() {
                    *v = -*v;
                }
                let pnorm = scaled_norm(&ws.step, t.scale);
                if pr.iterations == 0 {
                    delta = delta.min(pnorm);
                }
                let stationary = cost_stationary || region.gauss_newton_norm <= self.xtol * xnorm;
                if pr.residual_evaluations >= pr.max_evaluations {
                    return Ok(Termination::MaxEvaluations);
                }
                for ((xt, &xj), &sj) in ws.x_trial.iter_mut().zip(x.iter()).zip(&ws.step) {
                    *xt = xj + sj;
                }
                let no_step = pnorm.is_nan() || pnorm == 0.0;
                if no_step || ws.x_trial.iter().zip(x.iter()).all(|(a, b)| a == b) {
                    // The step is below the rounding of every parameter: no shorter step can
                    // be represented.
                    return Ok(if stationary {
                        Termination::StepConverged
                    } else {
                        Termination::NoImprovement
                    });
                }
                problem.residuals(&ws.x_trial, &mut ws.r_trial);
                pr.residual_evaluations += 1;
                // A trial point where the model is undefined is a failed step, not an error:
                // the region shrinks and the next step is shorter.
                let cost_trial = if ws.r_trial.iter().all(|v| v.is_finite()) {
                    self.cost_of(&ws.r_trial)
                } else {
                    f64::INFINITY
                };
                let cost = pr.cost;
                // MINPACK's scaled reductions, relative to the cost (a rise beyond a factor
                // of 100 counts as -1).
                let actred = if cost_trial < 100.0 * cost {
                    (cost - cost_trial) / cost
                } else {
                    -1.0
                };
                let model = f.model_norm(&ws.step, t.w1);
                let temp1 = model * model / rnorm2;
                let temp2 = lambda * pnorm * pnorm / rnorm2;
                let prered = temp1 + 2.0 * temp2;
                let dirder = -(temp1 + temp2);
                let ratio = if prered > 0.0 { actred / prered } else { 0.0 };
                let cost_small = actred.abs() <= ftol && prered <= ftol && ratio <= 2.0;

                if cost_small && actred >= 0.0 && !stationary {
                    // The step was too short to change the cost, although the linear model
                    // promises a reduction: a plateau. The region grows, and once a longer
                    // step has failed, is bisected (geometrically) between the two.
                    flat_len = flat_len.max(pnorm);
                    if rise_len <= PLATEAU_BRACKET * flat_len {
                        return Ok(Termination::NoImprovement);
                    }
                    delta = if rise_len.is_finite() {
                        (flat_len * rise_len).sqrt()
                    } else {
                        10.0 * flat_len.max(delta)
                    };
                    lambda *= 0.1;
                } else if ratio <= 0.25 {
                    if flat_len > 0.0 && pnorm > flat_len {
                        rise_len = rise_len.min(pnorm);
                        if rise_len <= PLATEAU_BRACKET * flat_len {
                            return Ok(Termination::NoImprovement);
                        }
                        delta = (flat_len * rise_len).sqrt();
                    } else {
                        let mut shrink = if actred >= 0.0 {
                            0.5
                        } else {
                            0.5 * dirder / (dirder + 0.5 * actred)
                        };
                        let blown = cost_trial.is_nan() || cost_trial >= 100.0 * cost;
                        if blown || shrink.is_nan() || shrink < 0.1 {
                            shrink = 0.1;
                        }
                        delta = shrink * delta.min(10.0 * pnorm);
                        lambda /= shrink;
                    }
                } else if lambda == 0.0 || ratio >= 0.75 {
                    delta = 2.0 * pnorm;
                    lambda *= 0.5;
                }

                let xtol = self.xtol.max(f64::EPSILON);
                let negligible =
                    ws.step
                        .iter()
                        .zip(x.iter())
                        .zip(t.scale.iter())
                        .all(|((&s, &xj), &d)| {
                            s.abs() <= xtol * xj.abs() || (xj == 0.0 && d * s.abs() <= xtol * xnorm)
                        });
                let accepted = ratio >= ACCEPT_RATIO;
                if accepted {
                    x.copy_from_slice(&ws.x_trial);
                    core::mem::swap(&mut ws.r, &mut ws.r_trial);
                    pr.cost = cost_trial;
                    pr.iterations += 1;
                    xnorm = scaled_norm(x, t.scale);
                    flat_len = 0.0;
                    rise_len = f64::INFINITY;
                }
                if stationary {
                    if cost_small {
                        return Ok(Termination::CostConverged);
                    }
                    if delta <= xtol * xnorm {
                        return Ok(Termination::StepConverged);
                    }
                } else if negligible {
                    // The step moved no parameter by more than xtol of itself (the scaled norm
                    // would hide a parameter whose column has lost its influence), and shorter
                    // steps will not either.
                    return Ok(Termination::NoImprovement);
                }
                if accepted {
                    break;
                }
            }
        }
    }

    /// Whether the point where `ws.jac` and the (weighted) residuals were taken is stationary
    /// to the tolerances: the full Gauss-Newton step would reduce `|r|^2` by at most `ftol`
    /// of it, or is at most `xtol |D^1/2 x|` long.
    fn is_stationary(&self, ws: &mut Workspace, x: &[f64], rnorm2: f64, floor: f64) -> bool {
        let n = ws.n;
        let rows = ws.m.max(n);
        ws.factor(self.is_robust());
        let t = tr_scratch(&mut ws.tr, n);
        for (d, &dj) in t.scale.iter_mut().zip(&ws.diag) {
            *d = dj.max(floor).sqrt();
        }
        let f = Factored {
            a: &mut ws.qr,
            rows,
            n,
            ipvt: &mut ws.ipvt,
            qtr: t.qtr,
        };
        f.gauss_newton_reduction() <= self.ftol_eff().max(STATIONARY_REDUCTION) * rnorm2
            || f.gauss_newton_norm(t.scale, t.w1, t.w2) <= self.xtol * scaled_norm(x, t.scale)
    }

    /// Nielsen's damping update, with convergence claimed only at a stationary point.
    fn nielsen<P: LeastSquaresProblem + ?Sized>(
        &self,
        problem: &mut P,
        x: &mut [f64],
        ws: &mut Workspace,
        pr: &mut Progress,
    ) -> Result<Termination, LmError> {
        let (m, n) = (ws.m, ws.n);
        let small = self.normal_solver.use_small(n);
        let robust = self.is_robust();
        let mut lambda = self.initial_damping;
        let mut nu = 2.0;

        let termination = 'outer: loop {
            if ws.r.iter().all(|&v| v == 0.0) {
                break Termination::ResidualsZero;
            }
            let (rnorm2, gcos, floor) = self.linearize(problem, x, ws, pr, !small)?;
            if gcos <= self.gtol {
                break Termination::GradientConverged;
            }
            // Computed once per Jacobian, when a cost or step test first passes.
            let mut stationary: Option<bool> = None;

            loop {
                let rw: &[f64] = if robust { &ws.r_weighted } else { &ws.r };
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
                if pr.residual_evaluations >= pr.max_evaluations {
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
                pr.residual_evaluations += 1;
                // A trial point where the model is undefined is a failed step, not an error:
                // the damping grows and the next step is shorter.
                let cost_trial = if ws.r_trial.iter().all(|v| v.is_finite()) {
                    self.cost_of(&ws.r_trial)
                } else {
                    f64::INFINITY
                };
                let cost = pr.cost;
                // Reduction predicted by the linear model, for cost = |r|^2:
                // |r|^2 - |r + J dx|^2 = -2 g.dx - dx.JtJ.dx = -g.dx + lambda dx.D.dx.
                let predicted = -dot(&ws.g, &ws.step) + lambda * dstep2;
                let actual = cost - cost_trial;
                let cost_converged =
                    predicted <= self.ftol * cost && actual.abs() <= self.ftol * cost;
                let step_converged = dstep2.sqrt() <= self.xtol * dx2.sqrt();
                let converged = (cost_converged || step_converged)
                    && *stationary.get_or_insert_with(|| self.is_stationary(ws, x, rnorm2, floor));
                if actual > 0.0 {
                    let rho = if predicted > 0.0 {
                        actual / predicted
                    } else {
                        0.0
                    };
                    x.copy_from_slice(&ws.x_trial);
                    core::mem::swap(&mut ws.r, &mut ws.r_trial);
                    pr.cost = cost_trial;
                    pr.iterations += 1;
                    // Nielsen's update: a smooth function of the gain ratio, no thresholds.
                    let t = 2.0 * rho - 1.0;
                    lambda = (lambda * (1.0 / 3.0f64).max(1.0 - t * t * t)).max(MIN_DAMPING);
                    nu = 2.0;
                    if converged {
                        break 'outer if cost_converged {
                            Termination::CostConverged
                        } else {
                            Termination::StepConverged
                        };
                    }
                    continue 'outer;
                }
                if converged {
                    break 'outer if cost_converged {
                        Termination::CostConverged
                    } else {
                        Termination::StepConverged
                    };
                }
                lambda *= nu;
                nu *= 2.0;
                if lambda > MAX_DAMPING {
                    break 'outer Termination::NoImprovement;
                }
            }
        };
        Ok(termination)
    }

    fn cost_of(&self, r: &[f64]) -> f64 {
        match self.loss {
            Loss::Squared => dot(r, r),
            loss => r.iter().map(|&v| loss.cost(v)).sum(),
        }
    }
}

/// Updates the Marquardt scaling `diag` (the running maximum of `|J_j|^2` over iterations,
/// Moré 1978, so that a column that momentarily loses its sensitivity is not left undamped)
/// from `(J_j . r, |J_j|^2)` per column. Returns the gradient cosine
/// `max_j |J_j . r| / (|J_j| |r|)` and the floor of the scaling.
fn update_scaling(
    diag: &mut [f64],
    columns: impl Iterator<Item = (f64, f64)>,
    rnorm2: f64,
) -> (f64, f64) {
    let rnorm = rnorm2.sqrt();
    let mut gcos = 0.0f64;
    let mut dmax = 0.0f64;
    for (d, (g, cnorm2)) in diag.iter_mut().zip(columns) {
        if cnorm2 > 0.0 {
            gcos = gcos.max(g.abs() / (cnorm2.sqrt() * rnorm));
        }
        *d = d.max(cnorm2);
        dmax = dmax.max(*d);
    }
    (gcos, (dmax * DIAG_FLOOR).max(f64::MIN_POSITIVE))
}

/// Counters and the current cost of a solve.
struct Progress {
    iterations: usize,
    residual_evaluations: usize,
    jacobian_evaluations: usize,
    cost: f64,
    max_evaluations: usize,
}
