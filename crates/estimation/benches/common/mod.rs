//! What the localization benchmarks share: the scenes (Figure 6 and the ellipse of the fused
//! tests, made by the exact kinematics, with the finger offsets a hand would
//! measure) and a criterion measurement of this thread's CPU time.
#![allow(dead_code)] // each benchmark uses its own part

use std::f64::consts::PI;

use criterion::measurement::{Measurement, ValueFormatter, WallTime};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rollgrasp_estimation::Sample;
use rollgrasp_geometry::Hand;
use rollgrasp_geometry::{Curve, FIGURE6_POINTS, ShapeSpec, wrap};
use rollgrasp_kinematics::{Initial, Motion, Profile, Rolling, RollingOptions};

/// One benchmark scene: the hand, samples with offsets, the noise level of the data and the
/// true contacts at the first sample.
pub struct Case {
    pub name: &'static str,
    pub hand: Hand,
    pub samples: Vec<Sample>,
    pub sigma: f64,
    pub truth: (f64, f64),
}

fn normal(rng: &mut ChaCha8Rng) -> f64 {
    // Box-Muller: the benchmarks need no distribution crate.
    let (a, b): (f64, f64) = (rng.random(), rng.random());
    (-2.0 * (1.0 - a).ln()).sqrt() * (2.0 * PI * b).cos()
}

/// A scene rolled under constant angular velocities `rates = (omega, omega_bar,
/// omega_object)`, sampled at `times`, with Gaussian noise of `sigma` on every reading,
/// rotation after the first sample and offset coordinate.
#[allow(clippy::too_many_arguments)] // one scene's description
fn case(
    name: &'static str,
    object: ShapeSpec,
    fingers: (ShapeSpec, ShapeSpec),
    initial: Initial,
    rates: (f64, f64, f64),
    times: Vec<f64>,
    sigma: f64,
) -> Case {
    let motion = Motion::Prescribed {
        omega: Profile::Constant(rates.0),
        omega_bar: Profile::Constant(rates.1),
        omega_object: Profile::Constant(rates.2),
    };
    case_with(name, object, fingers, initial, motion, times, sigma)
}

/// [`case`] under any motion model.
fn case_with(
    name: &'static str,
    object: ShapeSpec,
    fingers: (ShapeSpec, ShapeSpec),
    initial: Initial,
    motion: Motion,
    times: Vec<f64>,
    sigma: f64,
) -> Case {
    let hand = Hand {
        object: object.build().expect("object"),
        finger: fingers.0.build().expect("finger"),
        finger_bar: fingers.1.build().expect("finger"),
    };
    let rolling =
        Rolling::new(hand.clone(), initial, motion, RollingOptions::default()).expect("scene");
    let states = rolling
        .exact(&times)
        .unwrap_or_else(|e| panic!("{name} does not roll: {e:?}"));
    let (l1, l2) = (hand.finger.perimeter(), hand.finger_bar.perimeter());
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let samples = states
        .iter()
        .enumerate()
        .map(|(k, s)| {
            let o = rolling.offset(s);
            let turn = if k == 0 { 0.0 } else { sigma };
            Sample {
                t: s.t,
                u: wrap(s.u + sigma * normal(&mut rng), l1),
                u_bar: wrap(s.u_bar + sigma * normal(&mut rng), l2),
                theta: s.theta - states[0].theta + turn * normal(&mut rng),
                theta_bar: s.theta_bar - states[0].theta_bar + turn * normal(&mut rng),
                offset: Some((
                    o.x + sigma * normal(&mut rng),
                    o.y + sigma * normal(&mut rng),
                )),
            }
        })
        .collect();
    Case {
        name,
        hand,
        samples,
        sigma,
        truth: (initial.s, initial.s_bar),
    }
}

/// The Figure 6 scene of the paper (section 5): the spline object, two disk fingers of radius
/// 0.4, 19 samples 1/6 s apart (18 equations), with noise `sigma`.
pub fn figure6(name: &'static str, sigma: f64) -> Case {
    figure6_sampled(name, 6.0, sigma)
}

/// Figure 6's motion sampled `rate` times a second for its three seconds, as a tactile sensor
/// reports it, with noise `sigma` and without offsets (equation (12) alone).
pub fn figure6_stream(name: &'static str, rate: f64, sigma: f64) -> Case {
    let mut c = figure6_sampled(name, rate, sigma);
    for s in &mut c.samples {
        s.offset = None;
    }
    c
}

/// Figure 6's motion sampled `rate` times a second for its three seconds, with offsets.
fn figure6_sampled(name: &'static str, rate: f64, sigma: f64) -> Case {
    let count = (3.0 * rate).round() as usize;
    case(
        name,
        ShapeSpec::ClosedSpline {
            points: FIGURE6_POINTS.to_vec(),
        },
        (
            ShapeSpec::Disk { radius: 0.4 },
            ShapeSpec::Disk { radius: 0.4 },
        ),
        Initial {
            s: 2.44,
            s_bar: 6.41,
            u: 0.0,
            u_bar: 0.0,
            theta_object: 0.0,
        },
        (PI / 4.0, 1.5 * PI, -0.4),
        (0..=count).map(|k| k as f64 / rate).collect(),
        sigma,
    )
}

/// The ellipse of the fused tests (semi-axes 2 and 1.2, a disk and an elliptic finger): 17
/// exact samples 1/8 s apart. Equation (12) alone fits four placements
/// equally well, two of them physically impossible.
pub fn ellipse() -> Case {
    case(
        "ellipse",
        ShapeSpec::Ellipse { a: 2.0, b: 1.2 },
        (
            ShapeSpec::Disk { radius: 0.4 },
            ShapeSpec::Ellipse { a: 0.5, b: 0.35 },
        ),
        Initial {
            s: 1.0,
            s_bar: 6.0,
            u: 0.0,
            u_bar: 0.3,
            theta_object: 0.3,
        },
        (0.6, 1.1, -0.3),
        (0..=16).map(|k| k as f64 * 0.125).collect(),
        0.0,
    )
}

/// One noise-free scene of each kind the global search meets: an ellipse, a convex and a
/// concave spline, unequal disk fingers, an ellipse-shaped finger, and the gripper motion
/// model (the object's rotation follows from the kinematics) beside the prescribed one; 19
/// samples over three seconds each.
pub fn kinds() -> Vec<Case> {
    kinds_sampled((0..=18).map(|k| k as f64 / 6.0).collect(), 0.0)
}

/// The scenes of [`kinds`] sampled `rate` times a second for their three seconds, as a
/// tactile sensor reports them, with noise `sigma` and without offsets (equation (12)
/// alone).
pub fn kind_streams(rate: f64, sigma: f64) -> Vec<Case> {
    let count = (3.0 * rate).round() as usize;
    let mut cases = kinds_sampled((0..=count).map(|k| k as f64 / rate).collect(), sigma);
    for case in &mut cases {
        for s in &mut case.samples {
            s.offset = None;
        }
    }
    cases
}

/// The scenes of [`kinds`] sampled at `times` with noise `sigma`.
fn kinds_sampled(times: Vec<f64>, sigma: f64) -> Vec<Case> {
    let start = |s: f64, s_bar: f64| Initial {
        s,
        s_bar,
        u: 0.0,
        u_bar: 0.0,
        theta_object: 0.0,
    };
    let figure6 = || ShapeSpec::ClosedSpline {
        points: FIGURE6_POINTS.to_vec(),
    };
    let disk = |radius: f64| ShapeSpec::Disk { radius };
    // An uneven three-lobed outline with concave waists between the lobes.
    let concave = ShapeSpec::ClosedSpline {
        points: (0..15)
            .map(|i| {
                let t = 2.0 * PI * i as f64 / 15.0;
                let r = 1.5 + 0.25 * (3.0 * t).cos() + 0.12 * (2.0 * t + 0.5).cos();
                (r * t.cos(), r * t.sin())
            })
            .collect(),
    };
    vec![
        case(
            "ellipse",
            ShapeSpec::Ellipse { a: 2.0, b: 1.2 },
            (disk(0.4), disk(0.4)),
            start(1.0, 6.0),
            (0.6, 1.1, -0.3),
            times.clone(),
            sigma,
        ),
        case(
            "convex_spline",
            figure6(),
            (disk(0.4), disk(0.4)),
            start(2.44, 6.41),
            (PI / 4.0, 1.5 * PI, -0.4),
            times.clone(),
            sigma,
        ),
        case(
            "concave_spline",
            concave,
            (disk(0.2), disk(0.2)),
            start(0.5, 5.4),
            (0.9, 0.5, -0.2),
            times.clone(),
            sigma,
        ),
        case(
            "unequal_fingers",
            figure6(),
            (disk(0.3), disk(0.5)),
            start(2.44, 6.41),
            (PI / 4.0, PI, -0.4),
            times.clone(),
            sigma,
        ),
        case(
            "ellipse_finger",
            figure6(),
            (disk(0.4), ShapeSpec::Ellipse { a: 0.5, b: 0.35 }),
            start(2.44, 6.41),
            (PI / 4.0, 1.5 * PI, -0.4),
            times.clone(),
            sigma,
        ),
        case_with(
            "gripper_motion",
            figure6(),
            (disk(0.4), disk(0.4)),
            start(2.44, 6.41),
            Motion::Gripper {
                omega: Profile::Constant(0.6),
                omega_bar: Profile::Constant(-0.5),
            },
            times,
            sigma,
        ),
    ]
}

/// This thread's CPU time in nanoseconds (`/proc/thread-self/schedstat`, Linux only; 0
/// elsewhere).
pub fn thread_cpu_ns() -> u64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|t| t.split_whitespace().next().and_then(|v| v.parse().ok()))
        .unwrap_or(0)
}

/// True when `ROLLGRASP_BENCH_CPU` is set: criterion then measures [`ThreadCpuTime`], for a
/// machine shared with other work.
pub fn cpu_clock() -> bool {
    std::env::var_os("ROLLGRASP_BENCH_CPU").is_some()
}

/// A benchmark group named `name`, sampled flat when the CPU clock is measured: equal, long
/// samples, since that clock only advances at scheduler ticks.
pub fn group<'a, M: Measurement>(
    c: &'a mut criterion::Criterion<M>,
    name: &str,
) -> criterion::BenchmarkGroup<'a, M> {
    let mut g = c.benchmark_group(name);
    if cpu_clock() {
        g.sampling_mode(criterion::SamplingMode::Flat);
    }
    g
}

/// Benchmarks `residuals+jacobian`: both at a slightly different point near `truth` each
/// time, so that no cache can answer.
pub fn residuals_and_jacobian<M: Measurement>(
    g: &mut criterion::BenchmarkGroup<'_, M>,
    problem: &mut rollgrasp_estimation::LocalizationProblem<'_>,
    truth: (f64, f64),
) {
    use rollgrasp_estimation::LeastSquaresProblem;
    let mut r = vec![0.0; problem.num_residuals()];
    let mut j = faer::Mat::<f64>::zeros(problem.num_residuals(), 2);
    let mut k = 0u32;
    g.bench_function("residuals+jacobian", |b| {
        b.iter(|| {
            k = k.wrapping_add(1);
            let x = [truth.0 + 1e-9 * f64::from(k % 1024), truth.1];
            problem.residuals(std::hint::black_box(&x), &mut r);
            problem.jacobian(&x, j.as_mut());
            std::hint::black_box((r[0], j[(0, 0)]))
        })
    });
}

/// This thread's CPU time as a criterion measurement (accurate to a scheduler tick per
/// sample: use flat sampling with long samples).
pub struct ThreadCpuTime;

static WALL: WallTime = WallTime;

impl Measurement for ThreadCpuTime {
    type Intermediate = u64;
    type Value = std::time::Duration;

    fn start(&self) -> u64 {
        thread_cpu_ns()
    }
    fn end(&self, start: u64) -> std::time::Duration {
        std::time::Duration::from_nanos(thread_cpu_ns().saturating_sub(start))
    }
    fn add(&self, a: &std::time::Duration, b: &std::time::Duration) -> std::time::Duration {
        *a + *b
    }
    fn zero(&self) -> std::time::Duration {
        std::time::Duration::ZERO
    }
    fn to_f64(&self, value: &std::time::Duration) -> f64 {
        value.as_nanos() as f64
    }
    fn formatter(&self) -> &dyn ValueFormatter {
        WALL.formatter()
    }
}

/// Runs `benches` under criterion, measuring CPU time when [`cpu_clock`] says so.
macro_rules! criterion_main_with_cpu_clock {
    ($benches:ident) => {
        if common::cpu_clock() {
            let mut c = criterion::Criterion::default()
                .with_measurement(common::ThreadCpuTime)
                .configure_from_args();
            $benches(&mut c);
            c.final_summary();
        } else {
            let mut c = criterion::Criterion::default().configure_from_args();
            $benches(&mut c);
            c.final_summary();
        }
    };
}
pub(crate) use criterion_main_with_cpu_clock;
