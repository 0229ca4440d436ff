//! The contact positions along the object's boundary over time, one panel per finger.

use super::backend::{DrawError, Plot, Written, check_finite, font, render, title_font};
use super::color::{FINGER, TARGET};
use super::scene::draw_caption;
use super::{FigureError, P2};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// One curve of a panel: `(t, position)` points.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Series {
    /// The legend text.
    pub label: String,
    /// `[t, value]` points in time order.
    pub points: Vec<P2>,
    /// Drawn dashed (used for estimates, against the solid truth).
    pub dashed: bool,
}

/// One finger's panel.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FingerHistory {
    /// The panel's title.
    pub title: String,
    /// The y axis's description.
    pub y_label: String,
    /// The curves; the first is drawn in the finger's colour, the others in neutral colours.
    pub series: Vec<Series>,
    /// A horizontal target line: its legend text and value.
    pub target: Option<(String, f64)>,
}

/// A named time span (a phase of the procedure), shaded in both panels.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Phase {
    /// The phase's name, printed at the top of its span.
    pub name: String,
    /// Start time, seconds.
    pub start: f64,
    /// End time, seconds.
    pub end: f64,
}

/// Both contacts' positions along the object's boundary over the whole run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ContactHistory {
    /// The figure's title.
    pub title: String,
    /// The object's perimeter `L`: faint lines at its multiples show where a position wraps.
    pub perimeter: f64,
    /// Finger 1's and finger 2's panels.
    pub fingers: [FingerHistory; 2],
    /// The phases, shaded.
    pub phases: Vec<Phase>,
    /// Lines of explanation printed under the panels.
    pub caption: Vec<String>,
}

impl ContactHistory {
    /// Writes the figure as `dir/stem.svg` and `dir/stem.png`.
    pub fn write(&self, dir: &Path, stem: &str) -> Result<Written, FigureError> {
        render(self, dir, stem)
    }
}

const PHASE_FILL: [RGBColor; 3] = [
    RGBColor(255, 244, 214),
    RGBColor(222, 238, 255),
    RGBColor(228, 245, 228),
];
const OTHER: [RGBColor; 3] = [
    RGBColor(0, 0, 0),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
];

impl Plot for ContactHistory {
    fn size(&self) -> (u32, u32) {
        (1100, 900 + 22 * self.caption.len() as u32)
    }

    fn check(&self) -> Result<(), String> {
        if !(self.perimeter.is_finite() && self.perimeter > 0.0) {
            return Err(format!("perimeter {} is not positive", self.perimeter));
        }
        for f in &self.fingers {
            if f.series.iter().all(|s| s.points.is_empty()) {
                return Err(format!("{}: no points to draw", f.title));
            }
            for s in &f.series {
                check_finite(
                    format!("{}, {}", f.title, s.label),
                    s.points.iter().flatten(),
                )?;
            }
            if let Some((label, v)) = &f.target {
                check_finite(label, [v])?;
            }
        }
        for p in &self.phases {
            check_finite(&p.name, [&p.start, &p.end])?;
        }
        Ok(())
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawError> {
        let area = root.titled(&self.title, title_font(24.0))?;
        let h = area.dim_in_pixel().1;
        let bottom = 12 + 22 * self.caption.len() as u32;
        let (plots, foot) = area.split_vertically(h.saturating_sub(bottom));
        let cells = plots.split_evenly((2, 1));

        let all_t = self
            .fingers
            .iter()
            .flat_map(|f| f.series.iter().flat_map(|s| s.points.iter().map(|p| p[0])))
            .chain(self.phases.iter().flat_map(|p| [p.start, p.end]));
        let (t0, t1) = all_t.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), t| {
            (a.min(t), b.max(t))
        });
        let t1 = if t1 > t0 { t1 } else { t0 + 1.0 };

        for (i, (finger, cell)) in self.fingers.iter().zip(cells.iter()).enumerate() {
            let values = finger
                .series
                .iter()
                .flat_map(|s| s.points.iter().map(|p| p[1]))
                .chain(finger.target.iter().map(|t| t.1));
            let (y0, y1) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            });
            let pad = ((y1 - y0) * 0.08).max(0.05 * self.perimeter);
            let (y0, y1) = (y0 - pad, y1 + pad);

            let mut chart = ChartBuilder::on(cell)
                .caption(&finger.title, title_font(18.0))
                .margin(10)
                .x_label_area_size(40)
                .y_label_area_size(64)
                .build_cartesian_2d(t0..t1, y0..y1)?;
            for (k, p) in self.phases.iter().enumerate() {
                chart.draw_series(std::iter::once(Rectangle::new(
                    [(p.start, y0), (p.end, y1)],
                    PHASE_FILL[k % PHASE_FILL.len()].filled(),
                )))?;
            }
            chart
                .configure_mesh()
                .light_line_style(RGBColor(240, 240, 240))
                .bold_line_style(RGBColor(220, 220, 220))
                .x_desc("time t (s)")
                .y_desc(finger.y_label.as_str())
                .label_style(font(13.0))
                .axis_desc_style(font(14.0))
                .draw()?;
            for p in &self.phases {
                chart.draw_series(std::iter::once(Text::new(
                    p.name.clone(),
                    (p.start + 0.01 * (t1 - t0), y1 - 0.02 * (y1 - y0)),
                    font(14.0),
                )))?;
            }
            // Multiples of the perimeter: where the position passes the boundary's origin point.
            let (k0, k1) = (
                (y0 / self.perimeter).ceil() as i64,
                (y1 / self.perimeter).floor() as i64,
            );
            if k1 - k0 < 50 {
                for k in k0..=k1 {
                    let y = k as f64 * self.perimeter;
                    chart.draw_series(std::iter::once(PathElement::new(
                        vec![(t0, y), (t1, y)],
                        RGBColor(170, 170, 170).stroke_width(1),
                    )))?;
                    chart.draw_series(std::iter::once(Text::new(
                        format!("{k} L"),
                        (t1 - 0.04 * (t1 - t0), y),
                        font(12.0).color(&RGBColor(120, 120, 120)),
                    )))?;
                }
            }
            if let Some((label, v)) = &finger.target {
                let style = TARGET.stroke_width(2);
                chart
                    .draw_series(DashedLineSeries::new([(t0, *v), (t1, *v)], 10, 6, style))?
                    .label(label.as_str())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
            }
            for (k, s) in finger.series.iter().enumerate() {
                let color = if k == 0 {
                    FINGER[i]
                } else {
                    OTHER[(k - 1) % OTHER.len()]
                };
                let style = color.stroke_width(2);
                let pts = s.points.iter().map(|p| (p[0], p[1]));
                let anno = if s.dashed {
                    chart.draw_series(DashedLineSeries::new(pts, 8, 5, style))?
                } else {
                    chart.draw_series(LineSeries::new(pts, style))?
                };
                anno.label(s.label.as_str())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::LowerRight)
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font(font(14.0))
                .draw()?;
        }
        draw_caption(&foot, &self.caption, 4)?;
        Ok(())
    }
}
