//! RON writing in the layout of the scene, measurements and truth files.
//!
//! The files name only the outer struct (`Scene(...)`, `Truth(...)`), not the
//! nested ones (`initial: (s: ..)`). ron's `struct_names` option names either all or none, so
//! the outer name is written here and the body is serialized without names.

use crate::error::SimError;
use ron::ser::PrettyConfig;
use serde::Serialize;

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
    let body = ron::ser::to_string_pretty(value, config).map_err(|e| format_error(what, e))?;
    Ok(format!("{name}{body}\n"))
}

fn format_error(what: &'static str, e: ron::Error) -> SimError {
    SimError::Format {
        what,
        message: e.to_string(),
    }
}
