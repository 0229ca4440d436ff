//! Fused localization: equation (12) plus the finger offsets that the hand's joints measure.
//! The method, the residuals and the pruned search (and why it is as rigorous as equation
//! (12)'s) are documented at [`FusedOptions`](crate::FusedOptions), where rustdoc shows them.
//!
//! `problem` holds the residuals, their Jacobian and their sensitivities to the measurements;
//! `grid` the fused cost on equation (12)'s grid; `search` the search and the finish.

mod grid;
mod problem;
mod search;
#[cfg(test)]
mod tests;

pub(crate) use grid::FusedGrid;
pub(crate) use problem::FusedProblem;
