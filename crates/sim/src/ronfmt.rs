//! RON reading and writing in the layout of the scene, measurements and truth files.
//!
//! The files name only the outer struct (`Scene(...)`, `Truth(...)`), not the
//! nested ones (`initial: (s: ..)`). ron's `struct_names` option names either all or none, so
//! the outer name is written here and the body is serialized without names.
//!
//! An optional number is written as a plain number (`tau: 4.0`, `offset: (0.1, 0.2)`), and
//! read either way (`tau: 4.0` or `tau: Some(4.0)`; `None` or a missing field for none): ron's
//! `implicit_some` extension, on for every file without a `#![enable(...)]` line.

use crate::error::SimError;
use ron::extensions::Extensions;
use ron::ser::PrettyConfig;
use serde::Serialize;
use serde::de::DeserializeOwned;

/// The RON options of every file: optional values written and read without `Some(...)`.
fn options() -> ron::Options {
    ron::Options::default().with_default_extension(Extensions::IMPLICIT_SOME)
}

/// Parses `text` as RON with the files' options.
pub(crate) fn from_str<T: DeserializeOwned>(text: &str) -> Result<T, ron::error::SpannedError> {
    options().from_str(text)
}

/// `name` followed by the pretty RON of `value`, ending with a newline: one item per line down
/// to nesting depth `depth`, each deeper value on one line (`(s: 2.44, s_bar: 6.41)`).
pub(crate) fn named_pretty<T: Serialize>(
    name: &str,
    value: &T,
    depth: usize,
    what: &'static str,
) -> Result<String, SimError> {
    let config = PrettyConfig::new()
        .indentor("    ")
        .new_line("\n")
        .depth_limit(depth);
    let body = options()
        .to_string_pretty(value, config)
        .map_err(|e| format_error(what, e))?;
    Ok(format!("{name}{body}\n"))
}

fn format_error(what: &'static str, e: ron::Error) -> SimError {
    SimError::Format {
        what,
        message: e.to_string(),
    }
}
