//! The figures of a localization from readings alone (`localize --out`): the cost map and the
//! residuals as `run` draws them, and the object with the estimated contacts and the contact
//! paths the readings imply.

use super::run::{configuration, cost_map_of, p2, residuals_of, wrapped};
use super::{FigureError, GraspPicture, ScenePanel, Written};
use nalgebra::Isometry2;
use rollgrasp_estimation::{Localization, LocalizationProblem, NoiseModel, Strategy};
use rollgrasp_geometry::{Curve, Hand, shortest_step};
use rollgrasp_sim::{MeasurementSample, Measurements};
use std::path::Path;

/// The file stems of the figures, in the order [`write_localize_figures`] writes them.
pub const LOCALIZE_STEMS: [&str; 3] = ["estimate", "cost", "residuals"];

/// The estimated contacts on the object at every sample: finger 1's `s0 - (u_k - u_0)` and
/// finger 2's `s0_bar - (u_bar_k - u_bar_0)` (rolling without slipping covers equal arc
/// lengths), with the readings unwrapped the short way from sample to sample.
pub fn sensed_paths(
    hand: &Hand,
    found: &Localization,
    samples: &[MeasurementSample],
) -> [Vec<f64>; 2] {
    let periods = [hand.finger.perimeter(), hand.finger_bar.perimeter()];
    let starts = [found.s0, found.s0_bar];
    [0, 1].map(|i| {
        let reading = |m: &MeasurementSample| if i == 0 { m.u } else { m.u_bar };
        let mut du = 0.0;
        let mut out = Vec::with_capacity(samples.len());
        for (k, m) in samples.iter().enumerate() {
            if k > 0 {
                du += shortest_step(reading(&samples[k - 1]), reading(m), periods[i]);
            }
            out.push(starts[i] - du);
        }
        out
    })
}

/// The object in its own frame with both fingers at the estimated contacts of the first sample
/// and, as dots, the estimated contact paths of every sample.
pub fn estimate_picture(
    name: &str,
    hand: &Hand,
    found: &Localization,
    samples: &[MeasurementSample],
) -> GraspPicture {
    let pose = Isometry2::identity();
    let first = samples.first().copied();
    let (u0, u0_bar) = first.map(|m| (m.u, m.u_bar)).unwrap_or((0.0, 0.0));
    let config = configuration(hand, &pose, [(u0, found.s0), (u0_bar, found.s0_bar)]);
    let paths = sensed_paths(hand, found, samples);
    let traces = [0, 1].map(|i| paths[i].iter().map(|s| p2(hand.object.point(*s))).collect());
    let l = found.perimeter;
    let span = |p: &[f64]| {
        let (lo, hi) = p
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(*v), b.max(*v))
            });
        if lo.is_finite() { hi - lo } else { 0.0 }
    };
    GraspPicture {
        title: format!("Scene \"{name}\": the estimated contacts and the sensed contact paths"),
        panel: ScenePanel {
            title: format!(
                "estimate at the first sample: s0 = {:.4}, s0_bar = {:.4}",
                found.s0, found.s0_bar
            ),
            subtitle: format!(
                "object in its own frame, perimeter L = {l:.4}; dots: the contacts over the {} samples",
                samples.len()
            ),
            config,
            traces,
            ..Default::default()
        },
        caption: wrapped(
            vec![format!(
                "The contact paths follow from the estimate and the tactile readings alone (rolling without slipping): F1 covers {:.4} ({:.3} L) of the boundary, F2 {:.4} ({:.3} L). The fingers are drawn where the estimate puts them at the first sample.",
                span(&paths[0]),
                span(&paths[0]) / l,
                span(&paths[1]),
                span(&paths[1]) / l
            )],
            130,
        ),
    }
}

/// What the figures of a localization from readings alone are drawn from.
#[derive(Debug, Clone, Copy)]
pub struct LocalizeData<'a> {
    /// The scene's name, for the titles.
    pub name: &'a str,
    /// The three shapes.
    pub hand: &'a Hand,
    /// The localization.
    pub found: &'a Localization,
    /// The strategy that ran.
    pub strategy: &'a Strategy,
    /// The noise model of the localization (the residuals' 1-sigma).
    pub noise: &'a NoiseModel,
    /// The readings.
    pub measurements: &'a Measurements,
}

/// Writes the figures of a localization from readings alone into `dir`: the estimate with the
/// sensed contact paths, the cost map with every minimum found, and the residuals with their
/// 1-sigma band; returns the files in the order of [`LOCALIZE_STEMS`].
pub fn write_localize_figures(
    data: &LocalizeData<'_>,
    dir: &Path,
) -> Result<Vec<Written>, FigureError> {
    let samples = data.measurements.estimation_samples();
    let problem = LocalizationProblem::new(data.hand, &samples).map_err(|e| FigureError::Data {
        figure: "localize".into(),
        message: e.to_string(),
    })?;
    let readings = &data.measurements.samples;
    Ok(vec![
        estimate_picture(data.name, data.hand, data.found, readings)
            .write(dir, LOCALIZE_STEMS[0])?,
        cost_map_of(data.name, &problem, data.found, data.strategy, &[])
            .write(dir, LOCALIZE_STEMS[1])?,
        residuals_of(data.name, problem, data.found, readings, data.noise)
            .write(dir, LOCALIZE_STEMS[2])?,
    ])
}
