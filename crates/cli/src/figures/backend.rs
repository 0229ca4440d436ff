//! Rendering one figure to both SVG and PNG, atomically, with the bundled font.

use crate::output::{OutputError, write_all_atomic};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::fmt::Display;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// The font every figure uses, carried in the binary so that no system font is needed.
static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

/// The family name the figures ask plotters for.
pub(crate) const FAMILY: &str = "sans-serif";

/// What went wrong while writing a figure.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FigureError {
    /// The bundled font could not be loaded (a corrupt build).
    #[error("the bundled font could not be loaded by plotters")]
    Font,
    /// Plotters failed while drawing.
    #[error("drawing figure {figure:?} failed: {message}")]
    Draw {
        /// The figure's file stem.
        figure: String,
        /// Plotters' message.
        message: String,
    },
    /// The data cannot be drawn (empty, not finite, or inconsistent sizes).
    #[error("figure {figure:?} cannot be drawn: {message}")]
    Data {
        /// The figure's file stem.
        figure: String,
        /// What is wrong with the data.
        message: String,
    },
    /// A file could not be written.
    #[error(transparent)]
    Output(#[from] OutputError),
}

/// The two files one figure was written to.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Written {
    /// The SVG file.
    pub svg: PathBuf,
    /// The PNG file.
    pub png: PathBuf,
}

/// Registers the bundled font once per process; later calls return the first outcome.
pub(crate) fn ensure_font() -> Result<(), FigureError> {
    static DONE: OnceLock<bool> = OnceLock::new();
    let ok = *DONE.get_or_init(|| {
        plotters::style::register_font(FAMILY, FontStyle::Normal, FONT).is_ok()
            && plotters::style::register_font(FAMILY, FontStyle::Bold, FONT).is_ok()
    });
    if ok { Ok(()) } else { Err(FigureError::Font) }
}

/// A drawing failure inside a figure, converted from any plotters error by `?`.
pub(crate) struct DrawError(pub(crate) String);

impl<E: std::error::Error + Send + Sync> From<DrawingAreaErrorKind<E>> for DrawError {
    fn from(e: DrawingAreaErrorKind<E>) -> Self {
        DrawError(e.to_string())
    }
}

/// Something that can draw itself on any plotters backend.
pub(crate) trait Plot {
    /// The image size in pixels (the PNG's; the SVG has the same nominal size).
    fn size(&self) -> (u32, u32);
    /// Checks the data before anything is drawn; the message says what is wrong.
    fn check(&self) -> Result<(), String>;
    /// Draws the figure on `root` (already filled white).
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawError>;
}

/// One figure drawn in memory: where it goes and its two files' contents.
#[derive(Debug, Clone)]
pub struct Drawn {
    /// Where the files go.
    pub written: Written,
    /// The SVG text.
    pub svg: String,
    /// The PNG bytes.
    pub png: Vec<u8>,
}

impl Drawn {
    /// The two files, for [`write_all_atomic`] together with the other files of a command.
    pub fn files(self) -> [(std::path::PathBuf, Vec<u8>); 2] {
        [
            (self.written.svg, self.svg.into_bytes()),
            (self.written.png, self.png),
        ]
    }
}

/// Draws `plot` twice, to `dir/stem.svg` and `dir/stem.png`.
pub(crate) fn render<P: Plot>(plot: &P, dir: &Path, stem: &str) -> Result<Written, FigureError> {
    let drawn = draw(plot, dir, stem)?;
    let written = drawn.written.clone();
    write_all_atomic(&drawn.files())?;
    Ok(written)
}

/// Draws `plot` twice, as the SVG and the PNG that go to `dir/stem.svg` and `dir/stem.png`,
/// in memory.
pub(crate) fn draw<P: Plot>(plot: &P, dir: &Path, stem: &str) -> Result<Drawn, FigureError> {
    ensure_font()?;
    let draw_err = |e: DrawError| FigureError::Draw {
        figure: stem.to_string(),
        message: e.0,
    };
    plot.check().map_err(|message| FigureError::Data {
        figure: stem.to_string(),
        message,
    })?;
    let size = plot.size();

    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| draw_err(e.into()))?;
        plot.draw(&root).map_err(draw_err)?;
        root.present().map_err(|e| draw_err(e.into()))?;
    }
    let svg_path = dir.join(format!("{stem}.svg"));

    // The PNG is drawn into memory and encoded there, so that both files go through the one
    // atomic writer, all or nothing (with the other files of the command, where it wants).
    let (w, h) = size;
    let mut pixels = vec![0u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut pixels, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| draw_err(e.into()))?;
        plot.draw(&root).map_err(draw_err)?;
        root.present().map_err(|e| draw_err(e.into()))?;
    }
    let mut png = Vec::new();
    image::ImageEncoder::write_image(
        image::codecs::png::PngEncoder::new(&mut png),
        &pixels,
        w,
        h,
        image::ColorType::Rgb8,
    )
    .map_err(|e| draw_err(DrawError(format!("PNG encoding: {e}"))))?;
    let png_path = dir.join(format!("{stem}.png"));
    Ok(Drawn {
        written: Written {
            svg: svg_path,
            png: png_path,
        },
        svg,
        png,
    })
}

/// A text style in the bundled font.
pub(crate) fn font(size: f64) -> TextStyle<'static> {
    (FAMILY, size).into_font().into()
}

/// A bold text style in the bundled font (drawn with the regular face: only one is bundled).
pub(crate) fn title_font(size: f64) -> TextStyle<'static> {
    (FAMILY, size, FontStyle::Bold).into_font().into()
}

/// Checks that every coordinate is finite; `what` names the data in the message.
pub(crate) fn check_finite<'a>(
    what: impl Display,
    values: impl IntoIterator<Item = &'a f64>,
) -> Result<(), String> {
    for (i, v) in values.into_iter().enumerate() {
        if !v.is_finite() {
            return Err(format!("{what}: value {i} is {v}, not finite"));
        }
    }
    Ok(())
}
