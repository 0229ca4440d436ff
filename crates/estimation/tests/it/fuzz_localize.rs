//! Fuzzing the localization entry points ([`Localizer::localize`] with every strategy,
//! including [`Strategy::Fused`](Search::Fused) with wild offset noise,
//! [`Localizer::localize_near`] and [`OnlineLocalizer::push`]) with arbitrary samples: NaN and
//! infinite values, huge values, repeated and decreasing times, readings that jump by many
//! perimeters between samples, missing, partial or wild finger offsets, arbitrary guesses,
//! start counts and noise levels. Every call must return within a time bound without
//! panicking; an `Ok` answer must hold finite positions in `[0, L]` and a cost that is not NaN.
//!
//! The number of cases per property comes from `PROPTEST_CASES` (default 48 here, so that CI
//! stays fast); run e.g. `PROPTEST_CASES=20000 cargo test -p rollgrasp-estimation --release
//! --test it fuzz_localize` for a longer session.

use proptest::prelude::*;
use rollgrasp_estimation::{
    Estimate, FusedOptions, GridOptions, Localization, LocalizationError, LocalizeOptions,
    Localizer, MultiStartOptions, NoiseModel, OnlineLocalizer, OnlineOptions, Sample,
    SingleStartOptions, Strategy as Search,
};
use rollgrasp_geometry::{Curve, Hand, ShapeSpec};
use rollgrasp_test_support::hands::{self, disk, shape};
use std::sync::{OnceLock, mpsc};
use std::time::Duration;

/// Generous on a loaded machine; a hang is orders of magnitude longer.
const TIMEOUT: Duration = Duration::from_secs(60);

fn cases() -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(48)
}

/// The hands: a spline, an ellipse and a disk object (the last one must always be refused),
/// disk and elliptic fingers.
fn hands() -> &'static [Hand] {
    static HANDS: OnceLock<Vec<Hand>> = OnceLock::new();
    HANDS.get_or_init(|| {
        vec![
            hands::figure6(),
            Hand {
                finger_bar: shape(ShapeSpec::Ellipse { a: 0.5, b: 0.35 }),
                ..hands::ellipse()
            },
            hands::disk_hand(disk(1.5)),
        ]
    })
}

/// Runs `f` on its own thread: `Err` if it panics or does not finish within [`TIMEOUT`].
fn bounded<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> Result<T, String> {
    let (send, receive) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = send.send(f());
    });
    match receive.recv_timeout(TIMEOUT) {
        Ok(value) => Ok(value),
        Err(mpsc::RecvTimeoutError::Timeout) => Err(format!("no answer within {TIMEOUT:?}")),
        Err(mpsc::RecvTimeoutError::Disconnected) => Err("panicked".to_string()),
    }
}

/// Any f64 at all, weighted towards the values that break naive code.
fn wild() -> impl Strategy<Value = f64> {
    prop_oneof![
        3 => -10.0..10.0f64,
        1 => any::<f64>(),
        1 => prop::sample::select(vec![
            f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e300, -1e300, 1e-300, 0.0, -0.0,
            f64::MAX, f64::MIN_POSITIVE, 1e15, -1e15,
        ]),
    ]
}

/// An offset that is absent, plausible (a few object sizes), or wild.
fn offset() -> impl Strategy<Value = Option<(f64, f64)>> {
    prop_oneof![
        2 => Just(None),
        2 => (-5.0..5.0f64, -5.0..5.0f64).prop_map(Some),
        1 => (wild(), wild()).prop_map(Some),
    ]
}

fn wild_samples() -> impl Strategy<Value = Vec<Sample>> {
    prop::collection::vec(
        (wild(), wild(), wild(), wild(), wild(), offset()).prop_map(
            |(t, u, u_bar, theta, theta_bar, offset)| Sample {
                t,
                u,
                u_bar,
                theta,
                theta_bar,
                offset,
            },
        ),
        0..30,
    )
}

/// Samples that look like data (increasing times, readings that drift, rotations that grow)
/// with damage: repeated times, jumps of many perimeters, and now and then one wild value.
fn messy_samples() -> impl Strategy<Value = Vec<Sample>> {
    (
        3usize..40,
        prop::collection::vec(
            (
                prop_oneof![8 => 0.01..0.5f64, 1 => Just(0.0), 1 => -0.1..0.0f64],
                -0.5..0.5f64,
                -0.5..0.5f64,
                -1.0..1.0f64,
                -1.0..1.0f64,
                prop_oneof![9 => Just(0i32), 1 => -1_000_000i32..1_000_000],
                prop_oneof![19 => Just(None), 1 => (0usize..7, wild()).prop_map(Some)],
                (-0.05..0.05f64, -0.05..0.05f64),
            ),
            40,
        ),
        // Offsets on every sample, on none, or on some (which Fused must refuse or skip).
        prop_oneof![Just(0u8), Just(1u8), Just(2u8)],
    )
        .prop_map(|(n, steps, offsets)| {
            let mut out = Vec::with_capacity(n);
            let (mut t, mut u, mut u_bar, mut theta, mut theta_bar) = (0.0, 0.3, 1.1, 0.0, 0.0);
            let (mut ox, mut oy) = (0.1, 2.8);
            for (k, &(dt, du, dub, dth, dthb, laps, damage, (dox, doy))) in
                steps.iter().take(n).enumerate()
            {
                if k > 0 {
                    t += dt;
                    u += du;
                    u_bar += dub;
                    theta += dth;
                    theta_bar += dthb;
                    ox += dox;
                    oy += doy;
                }
                let offset = match offsets {
                    0 => None,
                    1 => Some((ox, oy)),
                    _ => (k % 3 != 1).then_some((ox, oy)),
                };
                let mut sample = Sample {
                    t,
                    // A reading wrapped by any number of finger perimeters (2.51 is a disk
                    // of radius 0.4's): only the shortest step between readings counts.
                    u: u + f64::from(laps) * 2.513_274_122_871_834_6,
                    u_bar,
                    theta,
                    theta_bar,
                    offset,
                };
                if let Some((field, value)) = damage {
                    match field {
                        0 => sample.t = value,
                        1 => sample.u = value,
                        2 => sample.u_bar = value,
                        3 => sample.theta = value,
                        4 => sample.theta_bar = value,
                        5 => sample.offset = Some((value, oy)),
                        _ => sample.offset = Some((ox, value)),
                    }
                }
                out.push(sample);
            }
            out
        })
}

fn strategy() -> impl Strategy<Value = Search> {
    prop_oneof![
        2 => Just(Search::Global(GridOptions::default())),
        1 => (prop::option::of((wild(), wild())), any::<u64>())
            .prop_map(|(guess, seed)| Search::SingleStart(SingleStartOptions::new(guess, seed))),
        1 => (0usize..6, any::<u64>())
            .prop_map(|(starts, seed)| Search::MultiStart(MultiStartOptions::new(starts, seed))),
        2 => Just(Search::Fused(FusedOptions::default())),
    ]
}

fn noise() -> impl Strategy<Value = NoiseModel> {
    prop_oneof![
        3 => Just(NoiseModel::default()),
        1 => (0.0..0.1f64, 0.0..0.1f64).prop_map(|(u, theta)| NoiseModel::new(u, theta)),
        1 => (wild(), wild()).prop_map(|(u, theta)| NoiseModel::new(u, theta)),
    ]
}

/// What an answer must satisfy, whatever the input.
fn check(
    result: Result<Localization, LocalizationError>,
    perimeter: f64,
    object: usize,
) -> Result<(), String> {
    match result {
        Err(e) => {
            if e.to_string().is_empty() {
                return Err("an error with no message".into());
            }
            Ok(())
        }
        Ok(_) if object == 2 => Err("a disk object was localized".into()),
        Ok(found) => {
            for (name, v) in [("s0", found.s0), ("s0_bar", found.s0_bar)] {
                if !(v.is_finite() && (0.0..=perimeter).contains(&v)) {
                    return Err(format!("{name} = {v} is not in [0, {perimeter}]"));
                }
            }
            if found.cost.is_nan() {
                return Err("the cost is NaN".into());
            }
            Ok(())
        }
    }
}

fn run(
    object: usize,
    samples: Vec<Sample>,
    strategy: Search,
    noise: NoiseModel,
) -> Result<(), String> {
    bounded(move || {
        let hand = &hands()[object];
        let options = LocalizeOptions::new(strategy).with_noise(noise);
        check(
            Localizer::new(options).and_then(|mut localizer| localizer.localize(hand, &samples)),
            hand.object.perimeter(),
            object,
        )
    })
    .and_then(|r| r)
}

/// What an online estimate must satisfy, whatever the input.
fn check_estimate(estimate: &Estimate, object: usize) -> Result<(), String> {
    if object == 2 {
        return Err("a disk object was localized online".into());
    }
    let l = estimate.perimeter;
    for (name, v) in [("s0", estimate.s0), ("s0_bar", estimate.s0_bar)] {
        if !(v.is_finite() && (0.0..=l).contains(&v)) {
            return Err(format!("online {name} = {v} is not in [0, {l}]"));
        }
    }
    if estimate.cost.is_nan() {
        return Err("the online cost is NaN".into());
    }
    if let Some((a, b)) = estimate.std
        && (a.is_nan() || b.is_nan())
    {
        return Err(format!("the online std is NaN: ({a}, {b})"));
    }
    Ok(())
}

/// Feeds `samples` one by one; a refused sample must leave the stream usable and unchanged.
fn run_online(object: usize, samples: Vec<Sample>, options: OnlineOptions) -> Result<(), String> {
    bounded(move || {
        let hand = &hands()[object];
        let mut online = match OnlineLocalizer::new(hand, options) {
            Ok(online) => online,
            Err(e) if e.to_string().is_empty() => return Err("an error with no message".into()),
            Err(_) => return Ok(()),
        };
        if object == 2 {
            return Err("an online localizer was built for a disk object".into());
        }
        for sample in samples {
            let before = online.samples().len();
            match online.push(sample) {
                Ok(update) => {
                    if update.samples != before + 1 || online.samples().len() != before + 1 {
                        return Err(format!("{before} samples + 1 gave {}", update.samples));
                    }
                    if let Some(estimate) = &update.estimate {
                        check_estimate(estimate, object)?;
                    }
                }
                Err(e) => {
                    if e.to_string().is_empty() {
                        return Err("an error with no message".into());
                    }
                    if online.samples().len() != before {
                        return Err(format!("a refused sample was kept ({e})"));
                    }
                }
            }
        }
        Ok(())
    })
    .and_then(|r| r)
}

fn online_options() -> impl Strategy<Value = OnlineOptions> {
    (
        prop_oneof![3 => Just(0.01), 1 => wild()],
        prop_oneof![3 => Just(10usize), 1 => 0usize..4],
        prop_oneof![3 => Just(5usize), 1 => 0usize..8],
        // Offsets used, ignored, or a strategy the online localizer refuses.
        prop_oneof![
            3 => Just(Search::Fused(FusedOptions::default())),
            3 => Just(Search::Global(GridOptions::default())),
            1 => Just(Search::MultiStart(MultiStartOptions::default())),
        ],
        noise(),
    )
        .prop_map(|(tolerance, recheck_every, min_samples, strategy, noise)| {
            OnlineOptions::default()
                .with_tolerance(tolerance)
                .with_recheck_every(recheck_every)
                .with_min_samples(min_samples)
                .with_localize(LocalizeOptions::new(strategy).with_noise(noise))
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), rng_seed: proptest::test_runner::RngSeed::Fixed(0x5eed_0e57), ..ProptestConfig::default() })]

    #[test]
    fn wild_samples_never_panic_or_hang(
        object in 0..3usize,
        samples in wild_samples(),
        strategy in strategy(),
        noise in noise(),
    ) {
        prop_assert_eq!(run(object, samples, strategy, noise), Ok(()));
    }

    #[test]
    fn messy_data_never_panics_or_hangs(
        object in 0..3usize,
        samples in messy_samples(),
        strategy in strategy(),
        noise in noise(),
    ) {
        prop_assert_eq!(run(object, samples, strategy, noise), Ok(()));
    }

    #[test]
    fn fused_localization_never_panics_or_hangs(
        object in 0..3usize,
        samples in messy_samples(),
        offsets in prop::collection::vec((wild(), wild()), 0..42),
        offset_noise in prop_oneof![3 => Just(0.0), 1 => wild()],
        near in prop::option::of((wild(), wild())),
    ) {
        let outcome = bounded(move || {
            let hand = &hands()[object];
            // Wild offsets in place of the samples' own, as many as there are (the samples
            // past the end have none).
            let samples: Vec<Sample> = samples
                .iter()
                .enumerate()
                .map(|(k, s)| Sample { offset: offsets.get(k).copied(), ..*s })
                .collect();
            let fused = FusedOptions::default().with_offset_noise(offset_noise);
            let result = Localizer::new(LocalizeOptions::new(Search::Fused(fused))).and_then(
                |mut localizer| match near {
                    Some(near) => localizer.localize_near(hand, &samples, near),
                    None => localizer.localize(hand, &samples),
                },
            );
            check(result, hand.object.perimeter(), object)
        });
        prop_assert_eq!(outcome.and_then(|r| r), Ok(()));
    }

    #[test]
    fn online_updates_never_panic_or_hang(
        object in 0..3usize,
        samples in prop_oneof![3 => messy_samples(), 1 => wild_samples()],
        options in online_options(),
    ) {
        prop_assert_eq!(run_online(object, samples, options), Ok(()));
    }
}

#[test]
fn the_generators_produce_the_damage_they_promise() {
    // A sanity check of the test itself: among a few hundred generated data sets there are
    // repeated or decreasing times and non-finite values, so the properties above exercise
    // the error paths, not only clean data.
    use proptest::strategy::ValueTree;
    use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
    let mut runner = TestRunner::new_with_rng(
        Config::default(),
        TestRng::from_seed(RngAlgorithm::ChaCha, &[7; 32]),
    );
    let (mut unordered, mut nonfinite) = (0, 0);
    for _ in 0..300 {
        let samples = messy_samples()
            .new_tree(&mut runner)
            .expect("tree")
            .current();
        if samples
            .windows(2)
            .any(|w| w[1].t.partial_cmp(&w[0].t) != Some(std::cmp::Ordering::Greater))
        {
            unordered += 1;
        }
        if samples.iter().any(|s| {
            let (ox, oy) = s.offset.unwrap_or((0.0, 0.0));
            ![s.t, s.u, s.u_bar, s.theta, s.theta_bar, ox, oy]
                .iter()
                .all(|v| v.is_finite())
        }) {
            nonfinite += 1;
        }
    }
    assert!(unordered > 10, "{unordered}");
    assert!(nonfinite > 10, "{nonfinite}");
}
