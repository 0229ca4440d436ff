//! Criterion benchmarks of the online localizer with equation (12) alone on Figure 6's motion
//! sampled at a tactile sensor's rate (300 samples a second for three seconds, 901 samples):
//! the whole stream, reported per update, without and with a noise model; and the six kinds
//! of object of the localization benchmarks at the same rate, for their percentiles. Before
//! timing, each
//! stream is fed once with every update timed alone, and the 50th and 99th percentiles and the
//! largest update are printed, with the number of global searches and the same percentiles
//! of the updates that did not search globally.
//!
//! Run with `cargo bench -p rollgrasp-estimation --bench online`.

mod common;

use std::hint::black_box;
use std::time::Instant;

use criterion::measurement::Measurement;
use criterion::{Criterion, Throughput};
use rollgrasp_estimation::{
    GridOptions, LocalizeOptions, NoiseModel, OnlineLocalizer, OnlineOptions, Strategy,
};

fn options(noise: NoiseModel) -> OnlineOptions {
    OnlineOptions::default().with_localize(
        LocalizeOptions::new(Strategy::Global(GridOptions::default())).with_noise(noise),
    )
}

fn percentiles(label: &str, case: &common::Case, noise: NoiseModel) {
    let mut times = Vec::new();
    let mut local = Vec::new();
    let mut searches = 0;
    for _ in 0..5 {
        let mut online = OnlineLocalizer::new(&case.hand, options(noise)).expect("localizer");
        for s in &case.samples {
            let start = Instant::now();
            let update = online.push(*s).expect("update");
            let us = start.elapsed().as_secs_f64() * 1e6;
            times.push(us);
            if !update.global {
                local.push(us);
            }
            searches += usize::from(update.global);
        }
    }
    times.sort_by(f64::total_cmp);
    local.sort_by(f64::total_cmp);
    let at = |t: &[f64], q: f64| t[((t.len() - 1) as f64 * q).round() as usize];
    eprintln!(
        "online/{}: {} updates, p50 {:.1} us, p99 {:.1} us, max {:.1} us; {} global searches \
         per stream; without them p50 {:.1} us, p99 {:.1} us, max {:.1} us",
        label,
        case.samples.len(),
        at(&times, 0.5),
        at(&times, 0.99),
        at(&times, 1.0),
        searches / 5,
        at(&local, 0.5),
        at(&local, 0.99),
        at(&local, 1.0),
    );
}

fn benches<M: Measurement>(c: &mut Criterion<M>) {
    // Every kind of object of the localization benchmarks at the same rate: the percentiles
    // alone.
    for (sigma, noise) in [
        (0.0, NoiseModel::default()),
        (2e-3, NoiseModel::new(2e-3, 2e-3)),
    ] {
        for case in common::kind_streams(300.0, sigma) {
            let noisy = if sigma > 0.0 { "_noisy" } else { "" };
            percentiles(&format!("kinds/{}_300hz{noisy}", case.name), &case, noise);
        }
    }
    let mut g = common::group(c, "online");
    for (case, noise) in [
        (
            common::figure6_stream("figure6_300hz", 300.0, 0.0),
            NoiseModel::default(),
        ),
        (
            common::figure6_stream("figure6_300hz_noisy", 300.0, 2e-3),
            NoiseModel::new(2e-3, 2e-3),
        ),
    ] {
        percentiles(case.name, &case, noise);
        g.throughput(Throughput::Elements(case.samples.len() as u64));
        g.bench_function(format!("{}/per_update", case.name), |b| {
            b.iter(|| {
                let mut online =
                    OnlineLocalizer::new(&case.hand, options(noise)).expect("localizer");
                for s in &case.samples {
                    black_box(online.push(*s).expect("update"));
                }
            })
        });
    }
    g.finish();
}

fn main() {
    common::criterion_main_with_cpu_clock!(benches);
}
