//! The fit of equation (12) at the estimate: measured and predicted turning, and residuals.

use super::FigureError;
use super::backend::{DrawError, Plot, Written, check_finite, font, render, title_font};
use super::color::{FINGER, OBJECT};
use super::scene::draw_caption;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Equation (11)'s two sides per sample at the estimate, and their difference.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ResidualPlot {
    /// The figure's title.
    pub title: String,
    /// The sample times `t_i`, seconds.
    pub t: Vec<f64>,
    /// The measured side `d_i` (from the fingers' readings and rotations), radians; may be
    /// empty, then only the residuals are drawn.
    pub measured: Vec<f64>,
    /// The predicted side `f_i(s0, s0_bar)` at the estimate, radians; empty or as long as `t`.
    pub predicted: Vec<f64>,
    /// The residuals `r_i = f_i - d_i`, radians, as long as `t`.
    pub residual: Vec<f64>,
    /// Each residual's 1-sigma under the noise model, radians, drawn as the band `+-sigma_i`
    /// around zero; empty or as long as `t`.
    pub sigma: Vec<f64>,
    /// Lines of explanation printed under the plots.
    pub caption: Vec<String>,
}

impl ResidualPlot {
    /// Writes the figure as `dir/stem.svg` and `dir/stem.png`.
    pub fn write(&self, dir: &Path, stem: &str) -> Result<Written, FigureError> {
        render(self, dir, stem)
    }

    fn has_sides(&self) -> bool {
        !self.measured.is_empty() || !self.predicted.is_empty()
    }
}

fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (a, b) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    if a.is_nan() || b.is_nan() || a > b {
        return (-1.0, 1.0);
    }
    // Residuals of a noise-free fit are near rounding: keep a visible, symmetric scale.
    let pad = ((b - a) * 0.1).max(1e-15).max(1e-3 * a.abs().max(b.abs()));
    (a - pad, b + pad)
}

impl Plot for ResidualPlot {
    fn size(&self) -> (u32, u32) {
        (
            1000,
            if self.has_sides() { 860 } else { 520 } + 22 * self.caption.len() as u32,
        )
    }

    fn check(&self) -> Result<(), String> {
        let n = self.t.len();
        if n == 0 {
            return Err("no samples".to_string());
        }
        if self.residual.len() != n {
            return Err(format!(
                "{} residuals for {n} sample times",
                self.residual.len()
            ));
        }
        for (name, v) in [
            ("measured", &self.measured),
            ("predicted", &self.predicted),
            ("sigma", &self.sigma),
        ] {
            if !v.is_empty() && v.len() != n {
                return Err(format!("{} {name} values for {n} sample times", v.len()));
            }
            check_finite(name, v.iter())?;
        }
        check_finite("t", self.t.iter())?;
        check_finite("residual", self.residual.iter())
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawError> {
        let area = root.titled(&self.title, title_font(24.0))?;
        let h = area.dim_in_pixel().1;
        let bottom = 12 + 22 * self.caption.len() as u32;
        let (plots, foot) = area.split_vertically(h.saturating_sub(bottom));
        let (t0, t1) = range(self.t.iter().copied());
        let (upper, lower) = if self.has_sides() {
            let (a, b) = plots.split_vertically(plots.dim_in_pixel().1 / 2);
            (Some(a), b)
        } else {
            (None, plots)
        };

        if let Some(upper) = upper {
            let (y0, y1) = range(self.measured.iter().chain(self.predicted.iter()).copied());
            let mut chart = ChartBuilder::on(&upper)
                .caption("both sides of equation (11) per sample", title_font(17.0))
                .margin(10)
                .x_label_area_size(40)
                .y_label_area_size(72)
                .build_cartesian_2d(t0..t1, y0..y1)?;
            chart
                .configure_mesh()
                .light_line_style(RGBColor(240, 240, 240))
                .x_desc("sample time t_i (s)")
                .y_desc("turning (rad)")
                .label_style(font(13.0))
                .axis_desc_style(font(14.0))
                .draw()?;
            let blue = FINGER[0].stroke_width(2);
            if !self.predicted.is_empty() {
                chart
                    .draw_series(LineSeries::new(
                        self.t.iter().zip(&self.predicted).map(|(t, v)| (*t, *v)),
                        blue,
                    ))?
                    .label("predicted f_i at the estimate")
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], blue));
            }
            if !self.measured.is_empty() {
                let red = FINGER[1];
                chart
                    .draw_series(
                        self.t
                            .iter()
                            .zip(&self.measured)
                            .map(|(t, v)| Circle::new((*t, *v), 4, red.filled())),
                    )?
                    .label("measured d_i")
                    .legend(move |(x, y)| Circle::new((x + 10, y), 4, red.filled()));
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperLeft)
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font(font(14.0))
                .draw()?;
        }

        let (y0, y1) = range(
            self.residual
                .iter()
                .copied()
                .chain([0.0])
                .chain(self.sigma.iter().flat_map(|s| [*s, -*s])),
        );
        let mut chart = ChartBuilder::on(&lower)
            .caption(
                "residuals r_i = f_i - d_i at the estimate",
                title_font(17.0),
            )
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(72)
            .build_cartesian_2d(t0..t1, y0..y1)?;
        chart
            .configure_mesh()
            .light_line_style(RGBColor(240, 240, 240))
            .x_desc("sample time t_i (s)")
            .y_desc("residual (rad)")
            .y_label_formatter(&|v| {
                // Ticks at rounding-level distance from zero are zero.
                if v.abs() < 1e-9 * (y1 - y0) {
                    "0".to_string()
                } else {
                    format!("{v:.1e}")
                }
            })
            .label_style(font(13.0))
            .axis_desc_style(font(14.0))
            .draw()?;
        if !self.sigma.is_empty() {
            // The band +-sigma_i: upper edge forwards, lower edge back.
            let band: Vec<(f64, f64)> = self
                .t
                .iter()
                .zip(&self.sigma)
                .map(|(t, s)| (*t, *s))
                .chain(self.t.iter().zip(&self.sigma).rev().map(|(t, s)| (*t, -*s)))
                .collect();
            let grey = RGBColor(200, 200, 200);
            chart
                .draw_series(std::iter::once(Polygon::new(band, grey.mix(0.6).filled())))?
                .label("1-sigma of each residual under the noise model")
                .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 20, y + 5)], grey.filled()));
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperLeft)
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font(font(14.0))
                .draw()?;
        }
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(t0, 0.0), (t1, 0.0)],
            OBJECT.stroke_width(1),
        )))?;
        chart.draw_series(self.t.iter().zip(&self.residual).map(|(t, r)| {
            PathElement::new(vec![(*t, 0.0), (*t, *r)], FINGER[0].stroke_width(2))
        }))?;
        chart.draw_series(
            self.t
                .iter()
                .zip(&self.residual)
                .map(|(t, r)| Circle::new((*t, *r), 4, FINGER[0].filled())),
        )?;
        draw_caption(&foot, &self.caption, 4)?;
        Ok(())
    }
}
