//! The set-up of the suites: the solver's reference problems ([`lm`]), the generator of
//! tactile data for localization ([`scenes`]) and exact data from the kinematics layer with
//! the finger offsets ([`rolled`]).

pub mod lm;
pub mod rolled;
pub mod scenes;
