//! Figures of a Monte Carlo study: success rates as bars, and curves over a logarithmic x axis
//! (cumulative error distributions, RMSE against the Cramer-Rao bound).
//!
//! Both take plain numbers, so the study's tables and these figures share nothing but data.

use super::FigureError;
use super::backend::{DrawError, Plot, Written, check_finite, font, render, title_font};
use super::color::{FINGER, GOOD, REFERENCE, TARGET};
use super::scene::draw_caption;
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use std::path::Path;

/// The colours of successive series.
const SERIES: [RGBColor; 6] = [
    FINGER[0],
    FINGER[1],
    GOOD,
    TARGET,
    REFERENCE,
    RGBColor(255, 127, 14),
];

fn series_color(i: usize) -> RGBColor {
    SERIES[i % SERIES.len()]
}

/// A drawing area in pixels.
type Area<DB> = DrawingArea<DB, Shift>;

/// The title on top, the plot area, and a foot tall enough for `caption`'s lines.
fn layout<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    caption: &[String],
) -> Result<(Area<DB>, Area<DB>), DrawError> {
    let area = root.titled(title, title_font(24.0))?;
    let h = area.dim_in_pixel().1;
    Ok(area.split_vertically(h.saturating_sub(12 + 22 * caption.len() as u32)))
}

/// The legend at `position` and the caption in the foot: the same on every study figure.
fn finish<'a, DB: DrawingBackend + 'a>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    position: SeriesLabelPosition,
    foot: &DrawingArea<DB, Shift>,
    caption: &[String],
) -> Result<(), DrawError> {
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font(font(14.0))
        .draw()?;
    draw_caption(foot, caption, 4)
}

/// Grouped bars: one group per category (a strategy), one bar per series (exact, noisy data),
/// values in `[0, 1]` drawn as percentages.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BarChart {
    /// The figure's title.
    pub title: String,
    /// The y axis' description.
    pub y_desc: String,
    /// The categories along the x axis.
    pub categories: Vec<String>,
    /// `(legend, one value per category)`; NaN leaves a bar out.
    pub series: Vec<(String, Vec<f64>)>,
    /// Lines of explanation under the plot.
    pub caption: Vec<String>,
}

impl BarChart {
    /// Writes the figure as `dir/stem.svg` and `dir/stem.png`.
    pub fn write(&self, dir: &Path, stem: &str) -> Result<Written, FigureError> {
        render(self, dir, stem)
    }
}

impl Plot for BarChart {
    fn size(&self) -> (u32, u32) {
        (1000, 560 + 22 * self.caption.len() as u32)
    }

    fn check(&self) -> Result<(), String> {
        if self.categories.is_empty() || self.series.is_empty() {
            return Err("no bars".into());
        }
        for (name, v) in &self.series {
            if v.len() != self.categories.len() {
                return Err(format!(
                    "series {name:?} has {} values for {} categories",
                    v.len(),
                    self.categories.len()
                ));
            }
            if v.iter().any(|x| x.is_infinite()) {
                return Err(format!("series {name:?} has an infinite value"));
            }
        }
        Ok(())
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawError> {
        let (plot, foot) = layout(root, &self.title, &self.caption)?;
        let n = self.categories.len();
        let k = self.series.len() as f64;
        let mut chart = ChartBuilder::on(&plot)
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(64)
            // Headroom above 100 % for the legend, which then covers no bar.
            .build_cartesian_2d(0.0..n as f64, 0.0..128.0)?;
        let categories = self.categories.clone();
        chart
            .configure_mesh()
            .disable_x_mesh()
            .light_line_style(RGBColor(240, 240, 240))
            .x_labels(n * 2 + 1)
            .x_label_formatter(&|x| {
                // Labels only at the group centres.
                let i = x.floor();
                if (x - i - 0.5).abs() < 1e-6 && i >= 0.0 {
                    categories.get(i as usize).cloned().unwrap_or_default()
                } else {
                    String::new()
                }
            })
            .y_label_formatter(&|y| {
                if *y <= 100.0 + 1e-9 {
                    format!("{y:.0}")
                } else {
                    String::new()
                }
            })
            .y_desc(self.y_desc.as_str())
            .label_style(font(14.0))
            .axis_desc_style(font(15.0))
            .draw()?;
        let width = 0.8 / k;
        for (s, (name, values)) in self.series.iter().enumerate() {
            let color = series_color(s);
            let x0 = |i: usize| i as f64 + 0.1 + s as f64 * width;
            chart
                .draw_series(
                    values
                        .iter()
                        .enumerate()
                        .filter(|(_, v)| v.is_finite())
                        .map(|(i, v)| {
                            Rectangle::new(
                                [(x0(i), 0.0), (x0(i) + 0.92 * width, 100.0 * v)],
                                color.filled(),
                            )
                        }),
                )?
                .label(name.as_str())
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 6), (x + 14, y + 6)], color.filled())
                });
            chart.draw_series(
                values
                    .iter()
                    .enumerate()
                    .filter(|(_, v)| v.is_finite())
                    .map(|(i, v)| {
                        Text::new(
                            format!("{:.1} %", 100.0 * v),
                            (x0(i), 100.0 * v + 1.5),
                            font(12.0),
                        )
                    }),
            )?;
        }
        finish(
            &mut chart,
            SeriesLabelPosition::UpperRight,
            &foot,
            &self.caption,
        )
    }
}

/// One curve of a [`LinePlot`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Line {
    /// The legend.
    pub label: String,
    /// Points `(x, y)`; `x` (and `y` when [`LinePlot::log_y`]) must be positive.
    pub points: Vec<(f64, f64)>,
    /// Dashed (a reference such as a bound) rather than solid.
    pub dashed: bool,
    /// Also mark every point.
    pub markers: bool,
}

/// Curves over a logarithmic x axis (and optionally a logarithmic y axis), drawn in decades.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LinePlot {
    /// The figure's title.
    pub title: String,
    /// The x axis' description.
    pub x_desc: String,
    /// The y axis' description.
    pub y_desc: String,
    /// Logarithmic y axis.
    pub log_y: bool,
    /// The curves; the colour follows the index (two lines with the same `label` prefix before
    /// a colon share a colour).
    pub lines: Vec<Line>,
    /// Lines of explanation under the plot.
    pub caption: Vec<String>,
}

impl LinePlot {
    /// Writes the figure as `dir/stem.svg` and `dir/stem.png`.
    pub fn write(&self, dir: &Path, stem: &str) -> Result<Written, FigureError> {
        render(self, dir, stem)
    }

    fn color_of(&self, i: usize) -> RGBColor {
        let key = |l: &Line| l.label.split(':').next().unwrap_or("").to_string();
        let mut keys: Vec<String> = Vec::new();
        for l in &self.lines {
            let k = key(l);
            if !keys.contains(&k) {
                keys.push(k);
            }
        }
        let k = key(&self.lines[i]);
        series_color(keys.iter().position(|x| *x == k).unwrap_or(0))
    }
}

fn decades(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (a, b) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    if !(a.is_finite() && b.is_finite()) {
        return (0.0, 1.0);
    }
    let (a, b) = (a.floor(), b.ceil());
    if a == b { (a - 0.5, b + 0.5) } else { (a, b) }
}

fn power_label(v: f64) -> String {
    if (v - v.round()).abs() < 1e-9 {
        format!("1e{}", v.round() as i64)
    } else {
        String::new()
    }
}

impl Plot for LinePlot {
    fn size(&self) -> (u32, u32) {
        (1000, 600 + 22 * self.caption.len() as u32)
    }

    fn check(&self) -> Result<(), String> {
        if self.lines.iter().all(|l| l.points.is_empty()) {
            return Err("no points".into());
        }
        for l in &self.lines {
            check_finite(&l.label, l.points.iter().flat_map(|p| [&p.0, &p.1]))?;
            if l.points
                .iter()
                .any(|p| p.0 <= 0.0 || (self.log_y && p.1 <= 0.0))
            {
                return Err(format!(
                    "line {:?}: a value on a logarithmic axis is not positive",
                    l.label
                ));
            }
        }
        Ok(())
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawError> {
        let (plot, foot) = layout(root, &self.title, &self.caption)?;
        let ty = |y: f64| if self.log_y { y.log10() } else { y };
        let all = || self.lines.iter().flat_map(|l| l.points.iter());
        let (x0, x1) = decades(all().map(|p| p.0.log10()));
        let (y0, y1) = if self.log_y {
            decades(all().map(|p| p.1.log10()))
        } else {
            let top = all().map(|p| p.1).fold(0.0f64, f64::max);
            (0.0, if top > 0.0 { top * 1.05 } else { 1.0 })
        };
        let mut chart = ChartBuilder::on(&plot)
            .margin(14)
            .x_label_area_size(44)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        let log_y = self.log_y;
        chart
            .configure_mesh()
            .light_line_style(RGBColor(240, 240, 240))
            .x_labels(((x1 - x0) as usize + 1).min(20))
            .x_label_formatter(&|v| power_label(*v))
            .y_label_formatter(&|v| {
                if log_y {
                    power_label(*v)
                } else {
                    format!("{v:.2}")
                }
            })
            .x_desc(self.x_desc.as_str())
            .y_desc(self.y_desc.as_str())
            .label_style(font(14.0))
            .axis_desc_style(font(15.0))
            .draw()?;
        for (i, line) in self.lines.iter().enumerate() {
            let color = self.color_of(i);
            let pts: Vec<(f64, f64)> = line.points.iter().map(|p| (p.0.log10(), ty(p.1))).collect();
            let style = color.stroke_width(if line.dashed { 2 } else { 3 });
            let drawn = if line.dashed {
                chart.draw_series(DashedLineSeries::new(pts.clone(), 8, 6, style))?
            } else {
                chart.draw_series(LineSeries::new(pts.clone(), style))?
            };
            let dashed = line.dashed;
            drawn.label(line.label.as_str()).legend(move |(x, y)| {
                if dashed {
                    PathElement::new(
                        vec![(x, y), (x + 8, y), (x + 14, y), (x + 22, y)],
                        color.stroke_width(1),
                    )
                } else {
                    PathElement::new(vec![(x, y), (x + 22, y)], color.stroke_width(3))
                }
            });
            if line.markers {
                chart.draw_series(pts.iter().map(|p| Circle::new(*p, 5, color.filled())))?;
            }
        }
        finish(
            &mut chart,
            SeriesLabelPosition::UpperLeft,
            &foot,
            &self.caption,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_figures_write_valid_files_and_refuse_bad_data() {
        let dir = tempfile::tempdir().expect("tempdir");
        let bars = BarChart {
            title: "success".into(),
            y_desc: "%".into(),
            categories: vec!["A".into(), "B".into()],
            series: vec![
                ("exact".into(), vec![0.5, 1.0]),
                ("noisy".into(), vec![0.25, f64::NAN]),
            ],
            caption: vec!["a caption".into()],
        };
        let w = bars.write(dir.path(), "bars").expect("writes");
        let png = std::fs::read(&w.png).expect("png");
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
        let lines = LinePlot {
            title: "cdf".into(),
            x_desc: "x".into(),
            y_desc: "y".into(),
            log_y: true,
            lines: vec![
                Line {
                    label: "A: rmse".into(),
                    points: vec![(1e-3, 1e-4), (1e-2, 1e-3)],
                    dashed: false,
                    markers: true,
                },
                Line {
                    label: "A: bound".into(),
                    points: vec![(1e-3, 2e-4), (1e-2, 2e-3)],
                    dashed: true,
                    markers: false,
                },
            ],
            caption: vec![],
        };
        let w = lines.write(dir.path(), "lines").expect("writes");
        assert!(
            std::fs::read_to_string(&w.svg)
                .expect("svg")
                .contains("<svg")
        );
        let bad = LinePlot {
            lines: vec![Line {
                label: "neg".into(),
                points: vec![(0.0, 1.0)],
                ..Line::default()
            }],
            ..lines
        };
        let e = bad
            .write(dir.path(), "bad")
            .expect_err("x = 0 on a log axis");
        assert!(e.to_string().contains("not positive"), "{e}");
        let e = BarChart {
            series: vec![("x".into(), vec![1.0])],
            ..bars
        }
        .write(dir.path(), "bad2")
        .expect_err("length mismatch");
        assert!(e.to_string().contains("categories"), "{e}");
    }
}
