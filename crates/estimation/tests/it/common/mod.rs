//! The set-up of the suites: the solver's reference problems ([`lm`]) and the generator of
//! tactile data for localization ([`scenes`]).

pub mod lm;
pub mod scenes;
