//! Pictures of the hand: the paper's Figure 6 panels and the grasp with its friction cones.

use super::FigureError;
use super::P2;
use super::backend::{DrawError, Plot, Written, check_finite, font, render, title_font};
use super::color::{BAD, FINGER, GOOD, OBJECT, OBJECT_FILL, REFERENCE, SPOKE};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::ops::Range;
use std::path::Path;

/// One configuration of the object and both fingers, every point in the world frame.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Configuration {
    /// The object's boundary, a closed polyline (the last point joins the first).
    pub object: Vec<P2>,
    /// A spoke from the object's frame origin to its boundary's origin point (`s = 0`), which
    /// shows how far the object has turned.
    pub object_mark: Option<[P2; 2]>,
    /// Each finger's boundary, closed polylines.
    pub fingers: [Vec<P2>; 2],
    /// A spoke from each finger's frame origin to its boundary's origin point (`u = 0`), which
    /// shows how far the finger has turned.
    pub finger_marks: [Option<[P2; 2]>; 2],
    /// The two contact points.
    pub contacts: [P2; 2],
}

impl Configuration {
    fn points(&self) -> impl Iterator<Item = &P2> {
        self.object
            .iter()
            .chain(self.fingers.iter().flatten())
            .chain(self.contacts.iter())
            .chain(self.object_mark.iter().flatten())
            .chain(self.finger_marks.iter().flatten().flatten())
    }

    fn check(&self, what: &str) -> Result<(), String> {
        if self.object.len() < 3 {
            return Err(format!(
                "{what}: the object outline has fewer than 3 points"
            ));
        }
        for (i, f) in self.fingers.iter().enumerate() {
            if f.len() < 3 {
                return Err(format!(
                    "{what}: finger {}'s outline has fewer than 3 points",
                    i + 1
                ));
            }
        }
        check_finite(what, self.points().flatten())
    }
}

/// A friction cone at one contact: the set of directions within `half_angle` of the inward
/// normal, along which the finger can push without slipping.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cone {
    /// The contact point (the cone's apex).
    pub apex: P2,
    /// The object's inward unit normal at the contact (the cone's axis).
    pub axis: P2,
    /// `atan(mu)` for the friction coefficient `mu`, radians.
    pub half_angle: f64,
    /// Whether the chord to the other contact lies inside this cone.
    pub contains_chord: bool,
}

/// One picture of the hand: a configuration, optionally drawn over a dashed reference (the
/// truth under an estimate), with the contacts collected so far and optional friction cones.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ScenePanel {
    /// The panel's title, e.g. `"(a) initial configuration"`.
    pub title: String,
    /// Smaller lines under the title (separated by `\n`): the numbers a reader needs.
    pub subtitle: String,
    /// The configuration drawn solid.
    pub config: Configuration,
    /// A configuration drawn dashed underneath (the truth, when `config` is an estimate).
    pub reference: Option<Configuration>,
    /// The legend's words for the dashed reference (empty: `"truth (dashed)"`).
    pub reference_label: String,
    /// Contact points collected on the object so far, per finger, drawn as small dots.
    pub traces: [Vec<P2>; 2],
    /// Friction cones at the two contacts, with the chord between them.
    pub cones: Option<[Cone; 2]>,
    /// Marks along the object's boundary (arc-length ticks), each a short line with a label
    /// at its outer end.
    pub ticks: Vec<Tick>,
}

/// A labelled mark on the object's boundary: a short line from `at` (on the boundary) to
/// `end` (outside it), the label written beyond `end`.
#[derive(Debug, Clone, PartialEq)]
pub struct Tick {
    /// The point on the boundary.
    pub at: P2,
    /// The line's outer end.
    pub end: P2,
    /// Where the label's centre goes.
    pub label_at: P2,
    /// The label, e.g. `"2.48"`.
    pub label: String,
}

impl ScenePanel {
    fn points(&self) -> impl Iterator<Item = &P2> {
        self.config
            .points()
            .chain(self.reference.iter().flat_map(|r| r.points()))
            .chain(self.traces.iter().flatten())
            .chain(self.ticks.iter().flat_map(|t| [&t.at, &t.end, &t.label_at]))
    }

    fn check(&self) -> Result<(), String> {
        self.config.check(&self.title)?;
        check_finite(
            &self.title,
            self.ticks
                .iter()
                .flat_map(|t| t.at.iter().chain(&t.end).chain(&t.label_at)),
        )?;
        if let Some(r) = &self.reference {
            r.check(&format!("{} (reference)", self.title))?;
        }
        check_finite(&self.title, self.traces.iter().flatten().flatten())?;
        if let Some(cones) = &self.cones {
            for c in cones {
                check_finite(&self.title, c.apex.iter().chain(c.axis.iter()))?;
                if !(c.half_angle.is_finite() && c.half_angle >= 0.0 && c.half_angle < 1.58) {
                    return Err(format!(
                        "{}: friction cone half-angle {} is not in [0, pi/2)",
                        self.title, c.half_angle
                    ));
                }
            }
        }
        Ok(())
    }
}

/// The paper's Figure 6 for one run: four panels in one image, sharing one view.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Figure6 {
    /// The figure's title.
    pub title: String,
    /// (a) initial configuration, (b) after sensing, (c) one random initial guess, (d) the
    /// estimate over the dashed truth.
    pub panels: [ScenePanel; 4],
    /// Lines of explanation printed under the panels (the motion, the sampling, the errors).
    pub caption: Vec<String>,
}

/// One configuration in one picture with a caption: the grasp with the friction cones at both
/// contacts (`run`), or the start of a scene with arc-length ticks and the contact paths
/// (`check`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct GraspPicture {
    /// The figure's title.
    pub title: String,
    /// The configuration (usually with [`ScenePanel::cones`] set, and the target configuration
    /// as the dashed reference).
    pub panel: ScenePanel,
    /// Lines of explanation printed under the picture (the grasp check's numbers).
    pub caption: Vec<String>,
}

impl Figure6 {
    /// Writes the figure as `dir/stem.svg` and `dir/stem.png`.
    pub fn write(&self, dir: &Path, stem: &str) -> Result<Written, FigureError> {
        render(self, dir, stem)
    }
}

impl GraspPicture {
    /// Writes the figure as `dir/stem.svg` and `dir/stem.png`.
    pub fn write(&self, dir: &Path, stem: &str) -> Result<Written, FigureError> {
        render(self, dir, stem)
    }
}

impl Plot for Figure6 {
    fn size(&self) -> (u32, u32) {
        (1200, 1080 + 22 * self.caption.len() as u32)
    }

    fn check(&self) -> Result<(), String> {
        self.panels.iter().try_for_each(ScenePanel::check)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawError> {
        let area = root.titled(&self.title, title_font(26.0))?;
        let h_px = area.dim_in_pixel().1;
        let bottom = 44 + 22 * self.caption.len() as u32;
        let (grid, foot) = area.split_vertically(h_px.saturating_sub(bottom));
        let bounds = bounds(self.panels.iter().flat_map(ScenePanel::points));
        for (panel, cell) in self.panels.iter().zip(grid.split_evenly((2, 2))) {
            draw_panel(&cell, panel, bounds)?;
        }
        let top = draw_legend(&foot, &legend_for(self.panels.iter()))?;
        draw_caption(&foot, &self.caption, top)?;
        Ok(())
    }
}

impl Plot for GraspPicture {
    fn size(&self) -> (u32, u32) {
        // Room for a second row of legend entries, which this width needs.
        (1100, 926 + 22 * self.caption.len() as u32)
    }

    fn check(&self) -> Result<(), String> {
        self.panel.check()
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawError> {
        let area = root.titled(&self.title, title_font(24.0))?;
        let h_px = area.dim_in_pixel().1;
        let bottom = 70 + 22 * self.caption.len() as u32;
        let (top, foot) = area.split_vertically(h_px.saturating_sub(bottom));
        let mut pts: Vec<P2> = self.panel.points().copied().collect();
        pts.extend(
            self.panel
                .cones
                .iter()
                .flatten()
                .flat_map(|c| cone_triangle(c, cone_length(&self.panel))),
        );
        draw_panel(&top, &self.panel, bounds(pts.iter()))?;
        let top = draw_legend(&foot, &legend_for(std::iter::once(&self.panel)))?;
        draw_caption(&foot, &self.caption, top)?;
        Ok(())
    }
}

/// The bounding box `(xmin, xmax, ymin, ymax)` of some points.
fn bounds<'a>(points: impl Iterator<Item = &'a P2>) -> [f64; 4] {
    let mut b = [
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ];
    for p in points {
        b[0] = b[0].min(p[0]);
        b[1] = b[1].max(p[0]);
        b[2] = b[2].min(p[1]);
        b[3] = b[3].max(p[1]);
    }
    if !(b[0] <= b[1] && b[2] <= b[3]) {
        return [-1.0, 1.0, -1.0, 1.0];
    }
    b
}

/// Ranges covering `b` with a margin, stretched so that one unit is as long in x as in y on a
/// plotting area of `w` by `h` pixels: shapes must not look squashed.
fn equal_aspect(b: [f64; 4], w: u32, h: u32) -> (Range<f64>, Range<f64>) {
    let (cx, cy) = (0.5 * (b[0] + b[1]), 0.5 * (b[2] + b[3]));
    let (mut dx, mut dy) = (
        (b[1] - b[0]).max(1e-9) * 1.08,
        (b[3] - b[2]).max(1e-9) * 1.08,
    );
    let (w, h) = (w.max(1) as f64, h.max(1) as f64);
    if dx / dy > w / h {
        dy = dx * h / w;
    } else {
        dx = dy * w / h;
    }
    (cx - 0.5 * dx..cx + 0.5 * dx, cy - 0.5 * dy..cy + 0.5 * dy)
}

const MARGIN: u32 = 8;
const X_LABELS: u32 = 34;
const Y_LABELS: u32 = 48;

fn closed(points: &[P2]) -> Vec<(f64, f64)> {
    let mut v: Vec<(f64, f64)> = points.iter().map(|p| (p[0], p[1])).collect();
    if let Some(&first) = v.first() {
        v.push(first);
    }
    v
}

/// The length the friction cones are drawn with: a third of the chord, so they stay readable
/// whatever the object's size.
fn cone_length(panel: &ScenePanel) -> f64 {
    let [a, b] = panel.config.contacts;
    (0.35 * ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()).max(1e-6)
}

fn cone_triangle(c: &Cone, len: f64) -> [P2; 3] {
    let side = |sign: f64| {
        let (s, co) = (sign * c.half_angle).sin_cos();
        let d = [
            c.axis[0] * co - c.axis[1] * s,
            c.axis[0] * s + c.axis[1] * co,
        ];
        [c.apex[0] + len * d[0], c.apex[1] + len * d[1]]
    };
    [c.apex, side(1.0), side(-1.0)]
}

fn draw_panel<DB: DrawingBackend>(
    cell: &DrawingArea<DB, Shift>,
    panel: &ScenePanel,
    view: [f64; 4],
) -> Result<(), DrawError> {
    let area = cell.titled(&panel.title, title_font(19.0))?;
    let mut area = area;
    for line in panel.subtitle.lines().filter(|l| !l.is_empty()) {
        area = area.titled(line, font(14.0))?;
    }
    let (w, h) = area.dim_in_pixel();
    let (xr, yr) = equal_aspect(
        view,
        w.saturating_sub(2 * MARGIN + Y_LABELS),
        h.saturating_sub(2 * MARGIN + X_LABELS),
    );
    let mut chart = ChartBuilder::on(&area)
        .margin(MARGIN)
        .x_label_area_size(X_LABELS)
        .y_label_area_size(Y_LABELS)
        .build_cartesian_2d(xr, yr)?;
    chart
        .configure_mesh()
        .light_line_style(WHITE)
        .bold_line_style(RGBColor(235, 235, 235))
        .x_desc("x (world)")
        .y_desc("y (world)")
        .label_style(font(12.0))
        .axis_desc_style(font(13.0))
        .x_labels(7)
        .y_labels(7)
        .draw()?;

    let c = &panel.config;
    chart.draw_series(std::iter::once(Polygon::new(
        closed(&c.object),
        OBJECT_FILL.filled(),
    )))?;
    for (i, f) in c.fingers.iter().enumerate() {
        chart.draw_series(std::iter::once(Polygon::new(
            closed(f),
            FINGER[i].mix(0.12).filled(),
        )))?;
    }
    chart.draw_series(std::iter::once(PathElement::new(
        closed(&c.object),
        OBJECT.stroke_width(2),
    )))?;
    if let Some([a, b]) = c.object_mark {
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(a[0], a[1]), (b[0], b[1])],
            SPOKE.stroke_width(1),
        )))?;
        chart.draw_series(std::iter::once(Circle::new(
            (b[0], b[1]),
            3,
            OBJECT.filled(),
        )))?;
    }
    for (i, f) in c.fingers.iter().enumerate() {
        chart.draw_series(std::iter::once(PathElement::new(
            closed(f),
            FINGER[i].stroke_width(2),
        )))?;
        if let Some([a, b]) = c.finger_marks[i] {
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(a[0], a[1]), (b[0], b[1])],
                FINGER[i].stroke_width(1),
            )))?;
        }
    }
    // The reference (the truth) dashed on top of the configuration, so that it stays visible
    // where the estimate covers it; its contacts ring the estimate's.
    if let Some(r) = &panel.reference {
        chart.draw_series(DashedLineSeries::new(
            closed(&r.object),
            7,
            5,
            REFERENCE.stroke_width(2),
        ))?;
        for (i, f) in r.fingers.iter().enumerate() {
            chart.draw_series(DashedLineSeries::new(
                closed(f),
                7,
                5,
                FINGER[i].mix(0.6).stroke_width(2),
            ))?;
        }
        for (i, m) in r.finger_marks.iter().enumerate() {
            if let Some([a, b]) = m {
                chart.draw_series(DashedLineSeries::new(
                    [(a[0], a[1]), (b[0], b[1])],
                    5,
                    4,
                    FINGER[i].mix(0.6).stroke_width(1),
                ))?;
            }
        }
        for p in &r.contacts {
            chart.draw_series(std::iter::once(Circle::new(
                (p[0], p[1]),
                9,
                REFERENCE.stroke_width(2),
            )))?;
        }
    }
    for tick in &panel.ticks {
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(tick.at[0], tick.at[1]), (tick.end[0], tick.end[1])],
            OBJECT.stroke_width(2),
        )))?;
        chart.draw_series(std::iter::once(Text::new(
            tick.label.clone(),
            (tick.label_at[0], tick.label_at[1]),
            font(12.0)
                .color(&OBJECT)
                .pos(plotters::style::text_anchor::Pos::new(
                    plotters::style::text_anchor::HPos::Center,
                    plotters::style::text_anchor::VPos::Center,
                )),
        )))?;
    }
    for (i, trace) in panel.traces.iter().enumerate() {
        chart.draw_series(
            trace
                .iter()
                .map(|p| Circle::new((p[0], p[1]), 3, FINGER[i].filled())),
        )?;
    }
    if let Some(cones) = &panel.cones {
        let len = cone_length(panel);
        let [a, b] = c.contacts;
        chart.draw_series(DashedLineSeries::new(
            [(a[0], a[1]), (b[0], b[1])],
            8,
            5,
            BLACK.stroke_width(2),
        ))?;
        for cone in cones {
            let color = if cone.contains_chord { GOOD } else { BAD };
            let tri: Vec<(f64, f64)> = cone_triangle(cone, len)
                .iter()
                .map(|p| (p[0], p[1]))
                .collect();
            chart.draw_series(std::iter::once(Polygon::new(
                tri.clone(),
                color.mix(0.25).filled(),
            )))?;
            chart.draw_series(std::iter::once(PathElement::new(
                closed(&cone_triangle(cone, len)),
                color.stroke_width(2),
            )))?;
        }
    }
    for (i, p) in c.contacts.iter().enumerate() {
        chart.draw_series(std::iter::once(Circle::new(
            (p[0], p[1]),
            6,
            FINGER[i].filled(),
        )))?;
        chart.draw_series(std::iter::once(Circle::new(
            (p[0], p[1]),
            6,
            BLACK.stroke_width(1),
        )))?;
    }
    // Name the fingers next to their outlines, away from the object's centre.
    for (i, f) in c.fingers.iter().enumerate() {
        let n = f.len().max(1) as f64;
        let cx = f.iter().map(|p| p[0]).sum::<f64>() / n;
        let cy = f.iter().map(|p| p[1]).sum::<f64>() / n;
        chart.draw_series(std::iter::once(Text::new(
            format!("F{}", i + 1),
            (cx, cy),
            font(16.0)
                .color(&FINGER[i])
                .pos(plotters::style::text_anchor::Pos::new(
                    plotters::style::text_anchor::HPos::Center,
                    plotters::style::text_anchor::VPos::Center,
                )),
        )))?;
    }
    Ok(())
}

/// What a legend entry's sample looks like.
#[derive(Clone, Copy)]
enum Swatch {
    Fill(RGBColor),
    Line(RGBColor),
    Dashed(RGBColor),
    Dot(RGBColor, i32),
}

fn legend_for<'a>(panels: impl Iterator<Item = &'a ScenePanel> + Clone) -> Vec<(Swatch, String)> {
    let mut v = vec![
        (Swatch::Fill(OBJECT_FILL), "object".to_string()),
        (Swatch::Line(FINGER[0]), "finger F1 (contact s)".to_string()),
        (
            Swatch::Line(FINGER[1]),
            "finger F2 (contact s_bar)".to_string(),
        ),
        (Swatch::Dot(BLACK, 6), "contacts now".to_string()),
    ];
    if panels
        .clone()
        .any(|p| p.traces.iter().any(|t| !t.is_empty()))
    {
        v.push((Swatch::Dot(FINGER[0], 3), "sensed contacts".to_string()));
    }
    let mut labels: Vec<String> = Vec::new();
    for p in panels.clone().filter(|p| p.reference.is_some()) {
        let label = if p.reference_label.is_empty() {
            "truth (dashed)".to_string()
        } else {
            p.reference_label.clone()
        };
        if !labels.contains(&label) {
            labels.push(label);
        }
    }
    for label in labels {
        v.push((Swatch::Dashed(REFERENCE), label));
    }
    if panels.clone().any(|p| p.cones.is_some()) {
        v.push((Swatch::Fill(GOOD), "friction cone".to_string()));
        v.push((Swatch::Dashed(BLACK), "chord".to_string()));
    }
    v.push((Swatch::Line(SPOKE), "spoke (rotation)".to_string()));
    v
}

/// The legend entries across the top of `area`, in as many rows as its width needs (an entry
/// never runs past the right edge); returns the height it took, where the caption starts.
fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[(Swatch, String)],
) -> Result<i32, DrawError> {
    let style = font(14.0);
    let width = i32::try_from(area.dim_in_pixel().0).unwrap_or(i32::MAX);
    let mut text_widths = Vec::with_capacity(entries.len());
    for (_, text) in entries {
        let (tw, _) = area.estimate_text_size(text, &style)?;
        text_widths.push(i32::try_from(tw).unwrap_or(i32::MAX / 2));
    }
    let places = legend_places(&text_widths, width);
    let mut bottom = 18 + 22;
    for ((swatch, text), &(mut x, y)) in entries.iter().zip(&places) {
        bottom = y + 22;
        match *swatch {
            Swatch::Fill(c) => {
                area.draw(&Rectangle::new([(x, y - 7), (x + 22, y + 7)], c.filled()))?;
                area.draw(&Rectangle::new(
                    [(x, y - 7), (x + 22, y + 7)],
                    OBJECT.stroke_width(1),
                ))?;
            }
            Swatch::Line(c) => area.draw(&PathElement::new(
                vec![(x, y), (x + 22, y)],
                c.stroke_width(3),
            ))?,
            Swatch::Dashed(c) => {
                for k in 0..3 {
                    area.draw(&PathElement::new(
                        vec![(x + 8 * k, y), (x + 8 * k + 5, y)],
                        c.stroke_width(2),
                    ))?;
                }
            }
            Swatch::Dot(c, r) => area.draw(&Circle::new((x + 11, y), r, c.filled()))?,
        }
        x += 28;
        area.draw_text(
            text,
            &style.pos(plotters::style::text_anchor::Pos::new(
                plotters::style::text_anchor::HPos::Left,
                plotters::style::text_anchor::VPos::Center,
            )),
            (x, y),
        )?;
    }
    Ok(bottom)
}

/// Where each legend entry starts, `(x, y)`, for entries whose texts are `text_widths` wide in
/// an area `width` wide: left to right, a new row when the next entry (its swatch, 28 pixels,
/// and its text) would run past the right edge.
fn legend_places(text_widths: &[i32], width: i32) -> Vec<(i32, i32)> {
    let (mut x, mut y) = (16i32, 18i32);
    let mut places = Vec::with_capacity(text_widths.len());
    for &tw in text_widths {
        if x > 16 && x.saturating_add(28).saturating_add(tw) > width - 8 {
            x = 16;
            y += LEGEND_ROW;
        }
        places.push((x, y));
        x = x.saturating_add(28 + tw + 22);
    }
    places
}

/// The height of one more row of legend entries.
const LEGEND_ROW: i32 = 26;

/// Splits `text` into lines of at most `width` characters at spaces (a word longer than that
/// keeps its own line), so that captions fit the figure.
pub(crate) fn wrap_words(text: &str, width: usize) -> Vec<String> {
    let mut lines = Vec::new();
    let mut line = String::new();
    for word in text.split_whitespace() {
        if !line.is_empty() && line.chars().count() + 1 + word.chars().count() > width {
            lines.push(std::mem::take(&mut line));
        }
        if !line.is_empty() {
            line.push(' ');
        }
        line.push_str(word);
    }
    if !line.is_empty() {
        lines.push(line);
    }
    lines
}

/// Lines of text, left-aligned, starting `top` pixels down `area`.
pub(crate) fn draw_caption<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    lines: &[String],
    top: i32,
) -> Result<(), DrawError> {
    let style = font(15.0);
    for (i, line) in lines.iter().enumerate() {
        area.draw_text(line, &style, (16, top + 22 * i as i32))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn legend_entries_wrap_instead_of_running_past_the_edge() {
        let widths = [60, 150, 170, 100, 220, 100, 40, 120];
        let places = legend_places(&widths, 1100);
        assert_eq!(places[0], (16, 18));
        for (&(x, _), &w) in places.iter().zip(&widths) {
            assert!(
                x + 28 + w <= 1100 - 8,
                "entry at {x} of width {w} runs past the edge"
            );
        }
        assert!(
            places.iter().any(|&(_, y)| y > 18),
            "these entries need two rows"
        );
        // Wide enough: one row.
        assert!(legend_places(&widths, 2000).iter().all(|&(_, y)| y == 18));
    }

    #[test]
    fn words_wrap_at_spaces_within_the_width() {
        let lines = wrap_words("aa bb cc dddddddd e", 5);
        assert_eq!(lines, vec!["aa bb", "cc", "dddddddd", "e"]);
        assert!(wrap_words("", 5).is_empty());
    }

    #[test]
    fn equal_aspect_keeps_units_square_and_covers_the_box() {
        for (b, w, h) in [
            ([0.0, 4.0, 0.0, 1.0], 400, 400),
            ([-1.0, 1.0, -3.0, 5.0], 900, 300),
        ] {
            let (xr, yr) = equal_aspect(b, w, h);
            let px_per_unit_x = w as f64 / (xr.end - xr.start);
            let px_per_unit_y = h as f64 / (yr.end - yr.start);
            assert!((px_per_unit_x / px_per_unit_y - 1.0).abs() < 1e-12);
            assert!(xr.start < b[0] && xr.end > b[1] && yr.start < b[2] && yr.end > b[3]);
        }
    }

    #[test]
    fn cone_sides_make_the_half_angle_with_the_axis() {
        let c = Cone {
            apex: [1.0, 2.0],
            axis: [0.0, 1.0],
            half_angle: 0.3,
            contains_chord: true,
        };
        let [apex, l, r] = cone_triangle(&c, 2.0);
        for p in [l, r] {
            let d = [p[0] - apex[0], p[1] - apex[1]];
            let len = (d[0] * d[0] + d[1] * d[1]).sqrt();
            assert!((len - 2.0).abs() < 1e-12);
            assert!(((d[1] / len).acos() - 0.3).abs() < 1e-12);
        }
        assert!(l[0] * r[0] < 1.0 * 1.0 + 1e-9 && (l[0] - 1.0) * (r[0] - 1.0) < 0.0);
    }
}
