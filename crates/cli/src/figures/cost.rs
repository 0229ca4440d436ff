//! The localization cost over the torus of initial contact pairs, as a heat map.

use super::backend::{DrawError, Plot, Written, check_finite, font, render, title_font};
use super::color::viridis;
use super::scene::draw_caption;
use super::{FigureError, P2};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// The cost (12) on an `n` by `n` grid over `[0, L)^2`, with the minima and the truth.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CostMap {
    /// The figure's title.
    pub title: String,
    /// The object's perimeter `L`.
    pub perimeter: f64,
    /// Cells per axis.
    pub n: usize,
    /// `cost[j * n + i]` is the cost at the centre of cell `(i, j)`:
    /// `s0 = (i + 0.5) L / n`, `s0_bar = (j + 0.5) L / n`.
    pub cost: Vec<f64>,
    /// Every local minimum the localization reported, `[s0, s0_bar]`.
    pub minima: Vec<P2>,
    /// The true `[s0, s0_bar]` and its equally good equivalents (symmetric objects).
    pub truth: Vec<P2>,
    /// The chosen estimate `[s0, s0_bar]`.
    pub estimate: P2,
    /// Lines of explanation printed under the map.
    pub caption: Vec<String>,
}

impl CostMap {
    /// Writes the figure as `dir/stem.svg` and `dir/stem.png`.
    pub fn write(&self, dir: &Path, stem: &str) -> Result<Written, FigureError> {
        render(self, dir, stem)
    }

    /// The log10 colour range: from the smallest positive cost (but at most 16 decades below
    /// the largest, so that an exact zero at the truth does not stretch the scale forever) to
    /// the largest.
    fn log_range(&self) -> (f64, f64) {
        let max = self.cost.iter().copied().fold(0.0f64, f64::max);
        let min_pos = self
            .cost
            .iter()
            .copied()
            .filter(|c| *c > 0.0)
            .fold(f64::INFINITY, f64::min);
        if max.is_nan() || max <= 0.0 {
            return (-1.0, 0.0);
        }
        let lo = min_pos.max(max * 1e-16).log10();
        let hi = max.log10();
        if hi > lo { (lo, hi) } else { (lo - 1.0, hi) }
    }
}

/// The whole decades within `[lo, hi]` (log10 of the cost) to label on the colour bar: at most
/// 10 of them, evenly spaced, each once; the nearest decade when the range holds none.
fn decade_labels(lo: f64, hi: f64) -> Vec<i32> {
    let (first, last) = (lo.ceil(), hi.floor());
    if !(first.is_finite() && last.is_finite()) {
        return Vec::new();
    }
    if first > last {
        return vec![((lo + hi) / 2.0).round() as i32];
    }
    let (first, last) = (first as i32, last as i32);
    let count = last - first + 1;
    let step = ((count + 9) / 10).max(1);
    (first..=last).step_by(step as usize).collect()
}

/// Colour levels: fine enough to look continuous, coarse enough that runs of equal colour can
/// be merged into one rectangle, which keeps the SVG small.
const LEVELS: f64 = 96.0;

impl Plot for CostMap {
    fn size(&self) -> (u32, u32) {
        (1000, 880 + 22 * self.caption.len() as u32)
    }

    fn check(&self) -> Result<(), String> {
        if !(self.perimeter.is_finite() && self.perimeter > 0.0) {
            return Err(format!("perimeter {} is not positive", self.perimeter));
        }
        if self.n == 0 || self.cost.len() != self.n * self.n {
            return Err(format!(
                "the grid holds {} values, expected n^2 = {} for n = {}",
                self.cost.len(),
                self.n * self.n,
                self.n
            ));
        }
        if let Some(i) = self.cost.iter().position(|c| !(c.is_finite() && *c >= 0.0)) {
            return Err(format!(
                "cost value {i} is {}, not a finite non-negative number",
                self.cost[i]
            ));
        }
        check_finite("minima", self.minima.iter().flatten())?;
        check_finite("truth", self.truth.iter().flatten())?;
        check_finite("estimate", self.estimate.iter())
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawError> {
        let area = root.titled(&self.title, title_font(24.0))?;
        let (w, h) = area.dim_in_pixel();
        let bottom = 40 + 22 * self.caption.len() as u32;
        let (top, foot) = area.split_vertically(h.saturating_sub(bottom));
        let (map_area, bar_area) = top.split_horizontally(w.saturating_sub(170));
        let l = self.perimeter;
        let (lo, hi) = self.log_range();
        let level = |c: f64| {
            let v = if c > 0.0 { c.log10() } else { lo };
            (((v - lo) / (hi - lo)).clamp(0.0, 1.0) * (LEVELS - 1.0)).round() as i32
        };
        let color_of = |k: i32| viridis(k as f64 / (LEVELS - 1.0));

        let mut chart = ChartBuilder::on(&map_area)
            .margin(12)
            .x_label_area_size(44)
            .y_label_area_size(64)
            .build_cartesian_2d(0.0..l, 0.0..l)?;
        let n = self.n;
        let cell = l / n as f64;
        let mut rects = Vec::new();
        for j in 0..n {
            let row = &self.cost[j * n..(j + 1) * n];
            let mut i = 0;
            while i < n {
                let k = level(row[i]);
                let mut e = i + 1;
                while e < n && level(row[e]) == k {
                    e += 1;
                }
                rects.push(Rectangle::new(
                    [
                        (i as f64 * cell, j as f64 * cell),
                        (e as f64 * cell, (j + 1) as f64 * cell),
                    ],
                    color_of(k).filled(),
                ));
                i = e;
            }
        }
        chart.draw_series(rects)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("s0: finger F1's initial contact on the object (arc length)")
            .y_desc("s0_bar: finger F2's initial contact (arc length)")
            .label_style(font(13.0))
            .axis_desc_style(font(15.0))
            .draw()?;
        let white = WHITE.stroke_width(2);
        chart
            .draw_series(
                self.minima
                    .iter()
                    .map(|m| Circle::new((m[0], m[1]), 8, white)),
            )?
            .label("local minima found")
            .legend(move |(x, y)| Circle::new((x + 10, y), 6, white));
        let e = self.estimate;
        chart
            .draw_series(std::iter::once(TriangleMarker::new(
                (e[0], e[1]),
                12,
                WHITE.filled(),
            )))?
            .label("chosen estimate")
            .legend(move |(x, y)| TriangleMarker::new((x + 10, y), 7, BLACK.filled()));
        // The truth on top, so that an estimate on it leaves it visible.
        let red = RGBColor(230, 30, 30);
        chart
            .draw_series(
                self.truth
                    .iter()
                    .map(|t| Cross::new((t[0], t[1]), 9, red.stroke_width(3))),
            )?
            .label("truth (and equally good equivalents)")
            .legend(move |(x, y)| Cross::new((x + 10, y), 6, red.stroke_width(3)));
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(font(14.0))
            .draw()?;

        // Colour bar: log10 of the cost, labelled at whole decades (drawn here: the mesh's own
        // labels fall between decades and print the same rounded decade twice).
        let mut bar = ChartBuilder::on(&bar_area)
            .margin_top(12)
            .margin_bottom(56)
            .margin_right(4)
            .y_label_area_size(30)
            .build_cartesian_2d(0.0..2.4, lo..hi)?;
        let steps = 128;
        bar.draw_series((0..steps).map(|k| {
            let a = lo + (hi - lo) * k as f64 / steps as f64;
            let b = lo + (hi - lo) * (k + 1) as f64 / steps as f64;
            Rectangle::new(
                [(0.0, a), (1.0, b)],
                viridis(k as f64 / (steps - 1) as f64).filled(),
            )
        }))?;
        bar.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_desc("cost (log scale)")
            .label_style(font(13.0))
            .axis_desc_style(font(14.0))
            .y_label_formatter(&|_| String::new())
            .draw()?;
        for d in decade_labels(lo, hi) {
            let y = f64::from(d);
            bar.draw_series(std::iter::once(PathElement::new(
                vec![(1.0, y), (1.25, y)],
                BLACK.stroke_width(1),
            )))?;
            bar.draw_series(std::iter::once(Text::new(
                format!("1e{d}"),
                (1.35, y),
                font(13.0).pos(plotters::style::text_anchor::Pos::new(
                    plotters::style::text_anchor::HPos::Left,
                    plotters::style::text_anchor::VPos::Center,
                )),
            )))?;
        }
        draw_caption(&foot, &self.caption, 4)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_colour_bar_labels_distinct_whole_decades_inside_its_range() {
        for (lo, hi) in [
            (-4.3, 0.4),
            (-16.0, 2.7),
            (-0.6, -0.1),
            (-28.9, -27.2),
            (3.2, 3.9),
        ] {
            let labels = decade_labels(lo, hi);
            assert!(
                !labels.is_empty() && labels.len() <= 10,
                "{lo}..{hi}: {labels:?}"
            );
            assert!(labels.windows(2).all(|w| w[0] < w[1]), "{labels:?}");
            if hi - lo >= 1.0 {
                assert!(
                    labels
                        .iter()
                        .all(|&d| lo <= f64::from(d) && f64::from(d) <= hi),
                    "{lo}..{hi}: {labels:?}"
                );
            }
        }
        assert_eq!(decade_labels(-4.3, 0.4), [-4, -3, -2, -1, 0]);
        assert_eq!(decade_labels(-16.0, 2.7).len(), 10);
    }

    #[test]
    fn log_range_survives_an_exact_zero() {
        let map = CostMap {
            perimeter: 1.0,
            n: 2,
            cost: vec![0.0, 1e-3, 1.0, 10.0],
            ..Default::default()
        };
        let (lo, hi) = map.log_range();
        assert!((hi - 1.0).abs() < 1e-12);
        assert!((lo + 3.0).abs() < 1e-12);
        let zeros = CostMap {
            perimeter: 1.0,
            n: 1,
            cost: vec![0.0],
            ..Default::default()
        };
        let (lo, hi) = zeros.log_range();
        assert!(lo < hi);
    }
}
