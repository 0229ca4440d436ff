//! The geometry layer's integration tests, one binary: the curves against independent
//! references (`curves`), antipodal pairs against a brute-force search (`antipodal`), shape
//! queries against closed forms and brute force (`query`), and the refusal of invalid input
//! (`validation`).

mod antipodal;
mod common;
mod curves;
mod query;
mod validation;
