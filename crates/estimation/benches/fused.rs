//! Criterion benchmarks of the fused localization (equation 12 plus the measured finger
//! offsets) against equation (12)'s global search on the same data: the Figure 6 scene (19
//! samples, exact and with noise 0.003 on every reading, rotation and offset coordinate, as in
//! the study) and the ellipse of `tests/fused.rs` (17 samples, exact).
//!
//! Run with `cargo bench -p rollgrasp-estimation --bench fused`. With `ROLLGRASP_BENCH_CPU=1`
//! criterion measures this thread's CPU time (from `/proc/thread-self/schedstat`, Linux only)
//! instead of wall time, for a machine shared with other work. With
//! `ROLLGRASP_BENCH_LOOP=N` it skips criterion and prints this thread's CPU time per solve
//! over `N` solves of each case (the figures in `docs/online.md`; the solves run on this
//! thread alone); `ROLLGRASP_BENCH_CASE=NAME` keeps one case.

mod common;

use std::hint::black_box;

use common::Case;
use criterion::Criterion;
use criterion::measurement::Measurement;
use rollgrasp_estimation::{
    FusedOptions, LocalizeOptions, Localizer, NoiseModel, Strategy, localize_fused,
};

fn cases() -> Vec<Case> {
    vec![
        common::figure6("figure6", 0.0),
        common::figure6("figure6_noisy", 0.003),
        common::ellipse(),
    ]
}

fn options(sigma: f64) -> LocalizeOptions {
    LocalizeOptions {
        noise: NoiseModel {
            u: sigma,
            theta: sigma,
        },
        offset_noise: sigma,
        ..LocalizeOptions::default()
    }
}

/// One fused solve through the public entry point that every version of the crate has.
fn fused(c: &Case) -> Option<f64> {
    let offsets: Vec<(f64, f64)> = c.samples.iter().filter_map(|s| s.offset).collect();
    localize_fused(
        &c.object,
        &c.finger,
        &c.finger_bar,
        &c.samples,
        &offsets,
        &FusedOptions {
            offset_noise: c.sigma,
        },
        &options(c.sigma),
    )
    .ok()
    .map(|l| l.s0)
}

fn global(localizer: &mut Localizer, c: &Case) -> Option<f64> {
    localizer
        .localize(
            &c.object,
            &c.finger,
            &c.finger_bar,
            &c.samples,
            &Strategy::Global,
        )
        .ok()
        .map(|l| l.s0)
}

fn benches<M: Measurement>(c: &mut Criterion<M>) {
    let mut g = common::group(c, "fused");
    for case in cases() {
        let mut localizer = Localizer::new(options(case.sigma)).expect("options");
        g.bench_function(format!("{}/global", case.name), |b| {
            b.iter(|| black_box(global(&mut localizer, &case)))
        });
        g.bench_function(format!("{}/fused", case.name), |b| {
            b.iter(|| black_box(fused(&case)))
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
            let mut localizer = Localizer::new(options(case.sigma)).expect("options");
            let start = cpu_seconds();
            for _ in 0..n {
                black_box(global(&mut localizer, &case));
            }
            let g = (cpu_seconds() - start) / n as f64;
            let start = cpu_seconds();
            for _ in 0..n {
                black_box(fused(&case));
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
