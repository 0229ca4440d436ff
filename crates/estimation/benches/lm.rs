//! Criterion benchmark of the LM solver against the `levenberg-marquardt` crate (a MINPACK
//! port) on the reference problems, plus the two normal-equation paths of this solver.
//!
//! Run with `cargo bench -p rollgrasp-estimation --bench lm`; with `ROLLGRASP_BENCH_CPU=1`
//! criterion measures this thread's CPU time instead of wall-clock time (see
//! `benches/common`), for a machine shared with other work. To add a problem, implement
//! `LeastSquaresProblem` for it and call [`compare`] from `benches` below;
//! `tests/it/lm_reference.rs` and `tests/it/lm_nist.rs` check both solvers' answers on the
//! problems benchmarked here.
//!
//! On BoxBOD from NIST's first start the two do not do the same work: the MINPACK port stops
//! after a few evaluations on a plateau with nine times the certified residual sum of squares,
//! where this solver reaches the minimum.

mod common;
#[path = "../tests/it/common/lm.rs"]
mod lm_common;

use std::hint::black_box;

use criterion::Criterion;
use criterion::measurement::Measurement;
use lm_common::{Minpack, Nist, NistModel, Rosenbrock};
use rollgrasp_estimation::{
    LeastSquaresProblem, LevenbergMarquardt, NormalSolver, StepControl, Workspace,
};

/// Benchmarks one problem from one start with this solver (reusing a workspace, as a caller
/// solving many problems would), by default (`rollgrasp`, the trust region) and with Nielsen's
/// damping (`rollgrasp-nielsen`), and with the MINPACK port, in a group named `group`.
pub fn compare<P: LeastSquaresProblem + Clone, M: Measurement>(
    c: &mut Criterion<M>,
    group: &str,
    problem: &P,
    x0: &[f64],
) {
    let mut g = common::group(c, group);
    for (label, lm) in [
        ("rollgrasp", LevenbergMarquardt::new()),
        (
            "rollgrasp-nielsen",
            LevenbergMarquardt::new().with_step_control(StepControl::Nielsen),
        ),
    ] {
        let mut ws = Workspace::new();
        let mut p = problem.clone();
        let mut x = x0.to_vec();
        g.bench_function(label, |b| {
            b.iter(|| {
                x.copy_from_slice(x0);
                let report = lm.minimize_in_place(&mut p, &mut x, &mut ws);
                black_box((x[0], report.map(|r| r.final_cost).unwrap_or(f64::NAN)))
            })
        });
    }
    g.bench_function("levenberg-marquardt", |b| {
        b.iter(|| black_box(Minpack::solve(problem.clone(), x0)))
    });
    g.finish();
}

/// This solver with Nielsen's damping and each normal-equation implementation (the trust
/// region always uses its QR).
fn normal_solvers<P: LeastSquaresProblem + Clone, M: Measurement>(
    c: &mut Criterion<M>,
    name: &str,
    problem: &P,
    x0: &[f64],
) {
    let mut g = common::group(c, &format!("normal_solver/{name}"));
    for (label, solver) in [
        ("small_qr", NormalSolver::Small),
        ("faer_cholesky", NormalSolver::Faer),
    ] {
        let lm = LevenbergMarquardt::new()
            .with_step_control(StepControl::Nielsen)
            .with_normal_solver(solver);
        let mut ws = Workspace::new();
        let mut p = problem.clone();
        let mut x = x0.to_vec();
        g.bench_function(label, |b| {
            b.iter(|| {
                x.copy_from_slice(x0);
                black_box(
                    lm.minimize_in_place(&mut p, &mut x, &mut ws)
                        .map(|r| r.final_cost)
                        .ok(),
                )
            })
        });
    }
    g.finish();
}

fn benches<M: Measurement>(c: &mut Criterion<M>) {
    compare(c, "rosenbrock", &Rosenbrock, &[-1.2, 1.0]);
    let misra = Nist::load(NistModel::Misra1a);
    let thurber = Nist::load(NistModel::Thurber);
    let mgh10 = Nist::load(NistModel::Mgh10);
    let boxbod = Nist::load(NistModel::BoxBod);
    for p in [&misra, &thurber, &mgh10, &boxbod] {
        for (label, start) in p.starts() {
            let group = format!("{}/{}", p.name.to_lowercase(), label.replace(' ', ""));
            compare(c, &group, p, start);
        }
    }
    normal_solvers(c, "misra1a", &misra, &misra.start2);
    normal_solvers(c, "thurber", &thurber, &thurber.start2);
}

fn main() {
    common::criterion_main_with_cpu_clock!(benches);
}
