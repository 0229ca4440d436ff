//! How long the fingers must roll before the online localizer is sure, against the paper's
//! fixed 3 seconds; and how much the measured finger offsets (fused localization) help.
//!
//! Run with `cargo run --profile test -p rollgrasp-sim --example online_study` (the test
//! profile is optimized, as timings need); it prints the tables of `docs/results.md` (section "Online localization").

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rollgrasp_estimation::{GridOptions, LocalizeOptions, Localizer, NoiseModel, Strategy};
use rollgrasp_geometry::periodic_distance;
use rollgrasp_sim::{Experiment, Scene, StopOptions, sense_until_certain, simulate};
use std::path::PathBuf;
use std::time::Instant;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn error_of(run: &rollgrasp_sim::OnlineRun) -> f64 {
    let (Some(e), Some(t)) = (run.estimate, run.truth.samples.first()) else {
        return f64::NAN;
    };
    let l = run.truth.perimeter;
    periodic_distance(e.s0, t.s, l).max(periodic_distance(e.s0_bar, t.s_bar, l))
}

/// Samples until certain, seconds, error, mean and max update time (microseconds).
fn study(
    experiment: &Experiment,
    tol: f64,
    offsets: bool,
) -> Option<(usize, f64, bool, f64, f64, f64)> {
    // The offsets' noise is the scene's `noise.offset` (exact scenes, exact offsets).
    let options = StopOptions {
        tolerance: tol,
        offsets,
        ..StopOptions::default()
    };
    let run = sense_until_certain(experiment, &options).ok()?;
    let n = run.samples();
    Some((
        n,
        run.seconds,
        run.certain,
        error_of(&run),
        run.total_update().as_secs_f64() * 1e6 / n as f64,
        run.max_update().as_secs_f64() * 1e6,
    ))
}

fn random_scene(rng: &mut ChaCha8Rng, index: usize, noisy: bool) -> Option<Experiment> {
    // Random phases; 6.28 rather than TAU keeps the published scenes (any spread would do).
    #[allow(clippy::approx_constant)]
    let (p1, p2): (f64, f64) = (rng.random::<f64>() * 6.28, rng.random::<f64>() * 6.28);
    let (a1, a2) = (0.05 + 0.15 * rng.random::<f64>(), 0.1 * rng.random::<f64>());
    let points: Vec<String> = (0..12)
        .map(|i| {
            let t = std::f64::consts::TAU * i as f64 / 12.0;
            let r = 1.8 * (1.0 + a1 * (2.0 * t + p1).cos() + a2 * (3.0 * t + p2).cos());
            format!("({}, {})", r * t.cos(), r * t.sin())
        })
        .collect();
    let sign = |rng: &mut ChaCha8Rng| if rng.random::<bool>() { 1.0 } else { -1.0 };
    let omega = sign(rng) * (0.5 + 1.5 * rng.random::<f64>());
    let omega_bar = sign(rng) * (0.5 + 4.0 * rng.random::<f64>());
    let omega_object = 0.8 * rng.random::<f64>() - 0.4;
    let noise = if noisy {
        "(u: 0.002, theta: 0.001, offset: 0.002)"
    } else {
        "(u: 0.0, theta: 0.0, offset: 0.0)"
    };
    let text = format!(
        "Scene(name: \"random{index}\", object: ClosedSpline(points: [{}]),
          fingers: (Disk(radius: 0.4), Disk(radius: 0.4)),
          initial: (s: 0.0, s_bar: 0.0, u: 0.0, u_bar: 0.0),
          motion: Prescribed(omega: Constant({omega}), omega_bar: Constant({omega_bar}), omega_object: Constant({omega_object})),
          sensing: (duration: 3.0, interval: 0.16666666666666666, noise: {noise}, seed: {index}))",
        points.join(", ")
    );
    let mut scene = Scene::parse(&text, "random").ok()?;
    let l = scene.clone().build("random").ok()?.perimeter();
    scene.initial.s = rng.random::<f64>() * l;
    scene.initial.s_bar = scene.initial.s + l * (0.35 + 0.3 * rng.random::<f64>());
    let experiment = scene.build("random").ok()?;
    // Only scenes whose whole 3 s can be simulated (contact kept, no collision).
    simulate(&experiment).ok()?;
    Some(experiment)
}

fn row(name: &str, noise: &str, tol: f64, scene: &Experiment) {
    for (label, offsets) in [("eq. (12)", false), ("fused", true)] {
        match study(scene, tol, offsets) {
            Some((n, s, certain, err, mean, max)) => println!(
                "| {name} | {noise} | {tol} | {label} | {} | {} | {err:.1e} | {mean:.0} | {max:.0} |",
                if certain {
                    n.to_string()
                } else {
                    format!("not by {n}")
                },
                if certain {
                    format!("{s:.2}")
                } else {
                    "> 3.00".to_string()
                },
            ),
            None => println!("| {name} | {noise} | {tol} | {label} | failed | | | | |"),
        }
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // The paper's Figure 6 scene, with a hand that also measures exact finger offsets, so
    // that both localizations can run on it.
    let mut exact = Scene::load(root().join("fixtures/figure6.ron"))?;
    exact.sensing.noise = exact.sensing.noise.clone().with_offsets(0.0);
    let figure6 = exact.build("figure6 with exact offsets")?;
    let noisy = Experiment::load(root().join("fixtures/figure6_fused.ron"))?;

    println!("## Figure 6 scene\n");
    println!(
        "| scene | noise | tol | localization | samples to certain | seconds | error | mean update (us) | max update (us) |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    row("figure6", "none (offsets exact)", 1e-3, &figure6);
    row(
        "figure6_fused",
        "u 0.002, theta 0.001, offset 0.002",
        0.02,
        &noisy,
    );
    row(
        "figure6_fused",
        "u 0.002, theta 0.001, offset 0.002",
        0.01,
        &noisy,
    );

    println!("\n## Random scenes (3 s at most, 19 samples)\n");
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    for (noisy, tol) in [(false, 1e-3), (true, 0.02)] {
        let mut stats = [(0usize, 0usize, 0.0f64, 0.0f64, 0.0f64, 0.0f64); 2];
        let mut scenes = 0;
        let mut attempts = 0;
        while scenes < 30 && attempts < 300 {
            attempts += 1;
            let Some(scene) = random_scene(&mut rng, attempts, noisy) else {
                continue;
            };
            scenes += 1;
            for (i, offsets) in [false, true].into_iter().enumerate() {
                if let Some((n, s, certain, _err, mean, max)) = study(&scene, tol, offsets) {
                    let st = &mut stats[i];
                    if certain {
                        st.0 += 1;
                        st.1 += n;
                        st.2 += s;
                    }
                    st.3 += mean;
                    st.4 = st.4.max(max);
                    st.5 += 1.0;
                }
            }
        }
        println!(
            "{} scenes ({} noise, tol {tol}):\n",
            scenes,
            if noisy {
                "u 0.002, theta 0.001, offset 0.002"
            } else {
                "no"
            }
        );
        println!(
            "| localization | certain within 3 s | mean samples to certain | mean seconds to certain | mean update (us) | max update (us) |"
        );
        println!("|---|---|---|---|---|---|");
        for (i, label) in ["eq. (12)", "fused"].into_iter().enumerate() {
            let st = stats[i];
            let c = st.0.max(1) as f64;
            println!(
                "| {label} | {}/{} | {:.1} | {:.2} | {:.0} | {:.0} |",
                st.0,
                st.5 as usize,
                st.1 as f64 / c,
                st.2 / c,
                st.3 / st.5.max(1.0),
                st.4
            );
        }
        println!();
    }

    println!("## Uncertainty on the Figure 6 scene, all 19 samples\n");
    let noise = noisy.noise();
    let options = LocalizeOptions::default().with_noise(NoiseModel::new(noise.u, noise.theta));
    let samples = simulate(&noisy)?.measurements.estimation_samples();
    let hand = noisy.hand();
    let timed = |mut strategy: Strategy| {
        if let Strategy::Fused(fused) = &mut strategy {
            fused.offset_noise = noise.offset.unwrap_or(0.0);
        }
        let t0 = Instant::now();
        let found = Localizer::new(options.with_strategy(strategy))
            .and_then(|mut localizer| localizer.localize(hand, &samples));
        (found, t0.elapsed())
    };
    let (plain, t_plain) = timed(Strategy::Global(GridOptions::default()));
    let (fused, t_fused) = timed(Strategy::for_samples(&samples));
    let (plain, fused) = (plain?, fused?);
    let (a, b) = plain.std.unwrap_or((f64::NAN, f64::NAN));
    let (fa, fb) = fused.std.unwrap_or((f64::NAN, f64::NAN));
    let l = plain.perimeter;
    let err = |s0: f64, sb: f64| {
        let initial = noisy.initial();
        periodic_distance(s0, initial.s, l).max(periodic_distance(sb, initial.s_bar, l))
    };
    println!("| localization | sigma s0 | sigma s0_bar | error | time (us) |");
    println!("|---|---|---|---|---|");
    println!(
        "| eq. (12) | {a:.2e} | {b:.2e} | {:.1e} | {:.0} |",
        err(plain.s0, plain.s0_bar),
        t_plain.as_secs_f64() * 1e6
    );
    println!(
        "| fused | {fa:.2e} | {fb:.2e} | {:.1e} | {:.0} |",
        err(fused.s0, fused.s0_bar),
        t_fused.as_secs_f64() * 1e6
    );
    println!("\nshrink factors: s0 {:.1}x, s0_bar {:.1}x", a / fa, b / fb);
    Ok(())
}
