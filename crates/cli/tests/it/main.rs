//! The command line's tests: the built `rollgrasp` binary on the fixtures and on bad inputs.
//! One test binary, one module per command (and one for the error table of `docs/errors.md`),
//! with the shared set-up in [`common`].

mod browser;
mod check;
mod common;
mod docs_commands;
mod errors_table;
mod json_documents;
mod localize;
mod robust;
mod run;
mod simulate;
mod streams;
mod study;
