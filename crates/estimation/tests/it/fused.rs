//! Fused localization (equation 12 plus the measured finger offsets) on data from the exact
//! kinematics: the symmetries it keeps, its uncertainty, and the offsets it takes from the
//! samples. (The fused problem's Jacobian and the search against a dense scan are unit tests
//! of the crate, which see the problem itself.)

use crate::common::rolled;
use rollgrasp_estimation::{
    FusedOptions, GridOptions, Localization, LocalizationError, LocalizationWarning,
    LocalizeOptions, Localizer, NoiseModel, Sample, Strategy,
};
use rollgrasp_geometry::periodic_distance;

fn close(a: (f64, f64), b: (f64, f64), l: f64) -> bool {
    periodic_distance(a.0, b.0, l) < 1e-8 * l && periodic_distance(a.1, b.1, l) < 1e-8 * l
}

/// The fused strategy with `offset_noise` on each offset coordinate.
fn fused(offset_noise: f64) -> Strategy {
    Strategy::Fused(FusedOptions::default().with_offset_noise(offset_noise))
}

/// Equation (12)'s global search with its default settings.
fn global() -> Strategy {
    Strategy::Global(GridOptions::default())
}

/// `options` on the ellipse's hand and `samples`.
fn run(
    d: &rolled::Rolled,
    samples: &[Sample],
    options: LocalizeOptions,
) -> Result<Localization, LocalizationError> {
    Localizer::new(options)?.localize(&d.hand, samples)
}

#[test]
fn fused_keeps_only_the_true_symmetries_of_an_ellipse() {
    let d = rolled::ellipse();
    let plain = run(&d, &d.samples, LocalizeOptions::new(global())).expect("localizes");
    let l = plain.perimeter;
    // Equation (12) alone fits four (each contact ambiguous by L/2 on its own), two of them
    // with both fingers on one side, impossible and discarded.
    assert_eq!(plain.equivalent, 2, "{:?}", plain.solutions);
    assert!(
        plain
            .warnings
            .contains(&LocalizationWarning::ImpossibleDiscarded { count: 2 }),
        "{:?}",
        plain.warnings
    );
    let fused = run(&d, &d.with_offsets(), LocalizeOptions::new(fused(0.0))).expect("localizes");
    assert_eq!(fused.equivalent, 2, "{:?}", fused.solutions);
    let (s, sb) = d.truth;
    let images = [(s, sb), (s + 0.5 * l, sb + 0.5 * l)];
    for image in images {
        assert!(
            fused
                .equivalents()
                .iter()
                .any(|p| close((p.s0, p.s0_bar), image, l)),
            "{image:?} missing from {:?}",
            fused.equivalents()
        );
    }
    // The two placements eq. (12) cannot tell apart but the offsets can: one finger moved by
    // half the perimeter. Their fused cost is far above the best.
    for bad in [(s + 0.5 * l, sb), (s, sb + 0.5 * l)] {
        if let Some(p) = fused
            .solutions
            .iter()
            .find(|p| close((p.s0, p.s0_bar), bad, l))
        {
            assert!(p.cost > 1e3 * (fused.cost + 1e-12), "{p:?}");
        }
    }
}

#[test]
fn offsets_shrink_the_uncertainty() {
    let d = rolled::ellipse();
    let noise = NoiseModel::new(0.002, 0.001);
    let plain = run(
        &d,
        &d.samples,
        LocalizeOptions::new(global()).with_noise(noise),
    )
    .expect("localizes");
    let fused = run(
        &d,
        &d.with_offsets(),
        LocalizeOptions::new(fused(0.002)).with_noise(noise),
    )
    .expect("localizes");
    let (a, b) = plain.std.expect("plain std");
    let (fa, fb) = fused.std.expect("fused std");
    // More independent equations about the same two unknowns: never less certain.
    assert!(fa < a && fb < b, "plain {a:e} {b:e}, fused {fa:e} {fb:e}");
}

#[test]
fn fused_refuses_samples_one_offset_short() {
    let d = rolled::ellipse();
    let mut samples = d.with_offsets();
    let last = samples.len() - 1;
    samples[last].offset = None;
    let e = run(&d, &samples, LocalizeOptions::new(fused(0.0))).expect_err("one offset short");
    assert_eq!(e, LocalizationError::MissingOffset { index: last });
    assert!(e.to_string().contains("offset"), "{e}");
}

#[test]
fn fused_takes_the_offsets_from_the_samples() {
    let d = rolled::ellipse();
    let samples = d.with_offsets();
    let noise = NoiseModel::new(0.002, 0.001);
    assert_eq!(
        Strategy::for_samples(&samples),
        Strategy::Fused(FusedOptions::default())
    );
    assert_eq!(Strategy::for_samples(&d.samples), global());
    let options = LocalizeOptions::new(fused(0.002)).with_noise(noise);
    let found = run(&d, &samples, options).expect("localizes");
    assert_eq!(found.equivalent, 2);
    // The same localizer once more gives the same answer (its buffers carry nothing over).
    let mut localizer = Localizer::new(options).expect("options");
    assert_eq!(localizer.localize(&d.hand, &samples).expect("again"), found);
    assert_eq!(localizer.localize(&d.hand, &samples).expect("again"), found);
    // The other strategies ignore the offsets: equation (12) alone, four answers again, two of
    // them impossible.
    let plain = run(&d, &samples, options.with_strategy(global())).expect("localizes");
    assert_eq!(plain.equivalent, 2);
    assert!(
        plain
            .warnings
            .contains(&LocalizationWarning::ImpossibleDiscarded { count: 2 })
    );
    // The warm start of a fused localizer solves the fused problem from the guess.
    let near = localizer
        .localize_near(&d.hand, &samples, (found.s0 + 0.05, found.s0_bar - 0.05))
        .expect("warm start");
    assert!(close(
        (near.s0, near.s0_bar),
        (found.s0, found.s0_bar),
        near.perimeter
    ));
    assert_eq!(near.reports.len(), 1);
}

#[test]
fn fused_names_the_first_sample_without_an_offset() {
    let d = rolled::ellipse();
    let mut samples = d.with_offsets();
    samples[5].offset = None;
    samples[9].offset = None;
    let options = LocalizeOptions::new(fused(0.0));
    let e = run(&d, &samples, options).expect_err("sample 5 has no offset");
    assert_eq!(e, LocalizationError::MissingOffset { index: 5 });
    assert!(e.to_string().contains("sample 5"), "{e}");
    assert_eq!(Strategy::for_samples(&samples), global());
    samples[5].offset = Some((f64::NAN, 0.0));
    let e = run(&d, &samples, options).expect_err("NaN offset");
    assert!(
        e.to_string().contains("sample 5") && e.to_string().contains("offset.x"),
        "{e}"
    );
    let e = Localizer::new(LocalizeOptions::new(fused(-1.0))).expect_err("negative offset noise");
    assert!(e.to_string().contains("noise.offset"), "{e}");
}

#[test]
fn offsets_in_only_some_samples_are_said_to_be_unused() {
    let d = rolled::ellipse();
    let mut samples = d.with_offsets();
    samples[3].offset = None;
    let total = samples.len();
    let found = run(&d, &samples, LocalizeOptions::new(global())).expect("localizes");
    assert!(
        found
            .warnings
            .contains(&LocalizationWarning::OffsetsUnused {
                with: total - 1,
                total,
                first_without: 3,
            }),
        "{:?}",
        found.warnings
    );
    // Offsets in every sample, or in none, say nothing of the kind.
    for samples in [d.with_offsets(), d.samples.clone()] {
        let found = run(&d, &samples, LocalizeOptions::new(global())).expect("localizes");
        assert!(
            !found
                .warnings
                .iter()
                .any(|w| matches!(w, LocalizationWarning::OffsetsUnused { .. })),
            "{:?}",
            found.warnings
        );
    }
}
