//! The Figure 6 sensing phase (3 s, 19 samples, all checks along the motion): the exact path
//! (target: at most 200 us median) and the ODE path beside it.

use criterion::{Criterion, criterion_group, criterion_main};
use rollgrasp_kinematics::{Initial, Motion, Profile, Rolling, RollingOptions};
use rollgrasp_test_support::hands::{self, FIGURE6_START};
use std::f64::consts::PI;
use std::hint::black_box;

/// The Figure 6 scene, hand included (what `figure6_build` measures).
fn figure6() -> Option<Rolling> {
    let hand = hands::figure6();
    let (s, s_bar) = FIGURE6_START;
    let initial = Initial {
        s,
        s_bar,
        u: 0.0,
        u_bar: 0.0,
        theta_object: 0.0,
    };
    let motion = Motion::Prescribed {
        omega: Profile::Constant(PI / 4.0),
        omega_bar: Profile::Constant(3.0 * PI / 2.0),
        omega_object: Profile::Constant(-0.4),
    };
    Rolling::new(hand, initial, motion, RollingOptions::default()).ok()
}

fn bench(c: &mut Criterion) {
    let Some(rolling) = figure6() else {
        eprintln!("the Figure 6 scene does not build");
        return;
    };
    let times: Vec<f64> = (0..=18).map(|k| k as f64 / 6.0).collect();
    c.bench_function("figure6_sensing_exact", |b| {
        b.iter(|| black_box(rolling.exact(black_box(&times))))
    });
    c.bench_function("figure6_sensing_ode_1e-10", |b| {
        b.iter(|| black_box(rolling.integrate(black_box(&times), 1e-10, 1e-10)))
    });
    c.bench_function("figure6_sensing_ode_1e-12", |b| {
        b.iter(|| black_box(rolling.integrate(black_box(&times), 1e-12, 1e-12)))
    });
    c.bench_function("figure6_build", |b| b.iter(|| black_box(figure6())));
}

criterion_group!(benches, bench);
criterion_main!(benches);
