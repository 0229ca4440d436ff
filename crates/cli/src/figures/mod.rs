//! Figures of one run of the procedure, each written as SVG and PNG.
//!
//! The figures take plain data (polylines in the world frame, time series, a cost grid), not
//! the solver's or the simulator's types, so that they can be drawn and tested without running
//! the procedure, and so that this module knows nothing about how the numbers were made.
//!
//! | figure | type | what it shows |
//! |---|---|---|
//! | the paper's Figure 6 | [`Figure6`] | (a) initial configuration, (b) after sensing, (c) one random initial guess, (d) the estimate over the dashed truth |
//! | the grasp | [`GraspPicture`] | the configuration at the end of the controlled rolling, with both friction cones and the chord |
//! | a scene's start (`check`) | [`GraspPicture`] by [`check_picture`] | the object with arc-length ticks every `L/12`, both fingers at `t = 0`, the contact paths of the sensing motion |
//! | contact history | [`ContactHistory`] | each finger's contact position along the object boundary over both phases, with its target |
//! | localization cost | [`CostMap`] | the cost (12) over `[0, L)^2`, log colour scale, every minimum found and the truth marked |
//! | residuals | [`ResidualPlot`] | measured and predicted turning and the residuals `f_i - d_i` at the estimate, with each residual's 1-sigma band |
//! | a localization's estimate (`localize --out`) | [`GraspPicture`] by [`estimate_picture`] | the object with both fingers at the estimated contacts and the contact paths the readings imply |
//! | the animation | [`animation::Animation`] | the whole run in the world frame, sensing then rolling to the grasp (SVG only, animated) |
//!
//! Every figure is written by its `write(dir, stem)` method as `dir/stem.svg` and
//! `dir/stem.png`, each through a temporary file in `dir` renamed into place, so that a failed
//! run never leaves a half-written figure behind.
//!
//! Text is rendered with the DejaVu Sans font bundled in the binary (plotters' `ab_glyph`
//! feature), so drawing needs no system fonts.

pub mod animation;
mod backend;
mod check;
mod color;
mod cost;
mod history;
mod localize;
mod residuals;
mod run;
mod scene;
mod study;

pub use backend::{Drawn, FigureError, Written};
pub use check::{CHECK_STEM, check_picture};
pub use cost::CostMap;
pub use history::{ContactHistory, FingerHistory, Phase, Series};
pub use localize::{
    LOCALIZE_STEMS, LocalizeData, estimate_picture, sensed_paths, write_localize_figures,
};
pub use residuals::ResidualPlot;
pub use run::{FIGURE_STEMS, draw_run_figures, run_animation};
pub use scene::{Cone, Configuration, Figure6, GraspPicture, ScenePanel, Tick};
pub use study::{BarChart, Line, LinePlot};

/// A point `[x, y]` in the world frame (or in a plot's data coordinates).
pub type P2 = [f64; 2];

#[cfg(test)]
mod tests;
