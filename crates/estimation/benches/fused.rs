//! Criterion benchmarks of the fused localization (equation 12 plus the measured finger
//! offsets) against equation (12)'s global search on the same data: the Figure 6 scene (19
//! samples, exact and with noise 0.003 on every reading, rotation and offset coordinate, as in
//! the study) and the ellipse of the fused tests (17 samples, exact).
//!
//! Run with `cargo bench -p rollgrasp-estimation --bench fused`. With `ROLLGRASP_BENCH_CPU=1`
//! criterion measures this thread's CPU time (from `/proc/thread-self/schedstat`, Linux only)
//! instead of wall time, for a machine shared with other work. With
//! `ROLLGRASP_BENCH_LOOP=N` it skips criterion and prints this thread's CPU time per solve
//! over `N` solves of each case (the figures in `docs/results.md`, "Speed of the fused global search"; the solves run on this
//! thread alone); `ROLLGRASP_BENCH_CASE=NAME` keeps one case.

mod common;

use std::hint::black_box;

use common::Case;
use criterion::Criterion;
use criterion::measurement::Measurement;
use rollgrasp_estimation::{
    FusedOptions, GridOptions, LocalizeOptions, Localizer, NoiseModel, Strategy,
};

fn cases() -> Vec<Case> {
    vec![
        common::figure6("figure6", 0.0),
        common::figure6("figure6_noisy", 0.003),
        common::ellipse(),
    ]
}

/// The localizers of a case with noise `sigma` (a noise model of `sigma` on every reading,
/// rotation and offset coordinate): equation (12)'s global search, and the fused one.
fn localizers(sigma: f64) -> (Localizer, Localizer) {
    let noise = NoiseModel::new(sigma, sigma);
    let global = LocalizeOptions::new(Strategy::Global(GridOptions::default())).with_noise(noise);
    let fused = global.with_strategy(Strategy::Fused(
        FusedOptions::default().with_offset_noise(sigma),
    ));
    (
        Localizer::new(global).expect("options"),
        Localizer::new(fused).expect("options"),
    )
}

/// One solve of `localizer` on the case.
fn solve(localizer: &mut Localizer, c: &Case) -> Option<f64> {
    localizer.localize(&c.hand, &c.samples).ok().map(|l| l.s0)
}

fn benches<M: Measurement>(c: &mut Criterion<M>) {
    let mut g = common::group(c, "fused");
    for case in cases() {
        let (mut global, mut fused) = localizers(case.sigma);
        g.bench_function(format!("{}/global", case.name), |b| {
            b.iter(|| black_box(solve(&mut global, &case)))
        });
        g.bench_function(format!("{}/fused", case.name), |b| {
            b.iter(|| black_box(solve(&mut fused, &case)))
        });
    }
    g.finish();
}

/// CPU time of this thread, seconds.
fn cpu_seconds() -> f64 {
    common::thread_cpu_ns() as f64 * 1e-9
}

fn main() {
    if let Some(n) = std::env::var("ROLLGRASP_BENCH_LOOP")
        .ok()
        .and_then(|v| v.parse::<usize>().ok())
    {
        let only = std::env::var("ROLLGRASP_BENCH_CASE").ok();
        for case in cases() {
            if only.as_deref().is_some_and(|o| o != case.name) {
                continue;
            }
            let (mut global, mut fused) = localizers(case.sigma);
            let start = cpu_seconds();
            for _ in 0..n {
                black_box(solve(&mut global, &case));
            }
            let g = (cpu_seconds() - start) / n as f64;
            let start = cpu_seconds();
            for _ in 0..n {
                black_box(solve(&mut fused, &case));
            }
            let f = (cpu_seconds() - start) / n as f64;
            println!(
                "{:<14} global {:>9.1} us  fused {:>9.1} us  ratio {:.1}",
                case.name,
                g * 1e6,
                f * 1e6,
                f / g
            );
        }
        return;
    }
    common::criterion_main_with_cpu_clock!(benches);
}
