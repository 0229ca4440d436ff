//! The pieces several JSON documents share, as `Serialize` types, and the one way the tool
//! turns a document into text.
//!
//! Every JSON document the tool prints or writes is a `#[derive(Serialize)]` type of this
//! crate, built from the library's values at the edge: the library's types are not the file
//! format, so a library change cannot change a document by accident, and a document's shape is
//! read off one type. The documents are [`report::ReportJson`](crate::report::ReportJson)
//! (`report.json`, `run --format json`) and one type per command beside the command.
//!
//! The documents' keys are in alphabetical order, and each type declares its fields in that
//! order (serde writes them as declared); a key renamed with `#[serde(rename)]` is placed by
//! its written name. Every document the tool prints or writes also carries `schema` (the
//! version of the documents' shapes, [`SCHEMA`]) and `tool_version` (the version of the tool
//! that wrote it), added by [`document`]. `docs/formats.md` describes every document.

use serde::Serialize;
use serde_json::Value;

/// The version of the JSON documents' shapes: raised whenever a key changes its meaning or
/// shape, or disappears.
pub const SCHEMA: u32 = 2;

/// `doc` as the JSON value the tool writes: its keys, with `schema` and `tool_version` added
/// (a map's keys stay in alphabetical order: `serde_json` sorts them).
pub fn document(doc: &impl Serialize) -> serde_json::Result<Value> {
    let mut value = serde_json::to_value(doc)?;
    if let Value::Object(map) = &mut value {
        map.insert("schema".into(), SCHEMA.into());
        map.insert("tool_version".into(), env!("CARGO_PKG_VERSION").into());
    }
    Ok(value)
}

/// A document as one compact line (the `track` stream), with `schema` and `tool_version`.
pub fn line(doc: &impl Serialize) -> serde_json::Result<String> {
    serde_json::to_string(&document(doc)?)
}

/// Positions on the object `{"s": .., "s_bar": ..}`: finger 1's and finger 2's.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Contacts {
    /// Finger 1's.
    pub s: f64,
    /// Finger 2's.
    pub s_bar: f64,
}

impl From<(f64, f64)> for Contacts {
    fn from((s, s_bar): (f64, f64)) -> Contacts {
        Contacts { s, s_bar }
    }
}

/// Contacts at `t_0`, or a quantity per contact at `t_0`, `{"s0": .., "s0_bar": ..}`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct InitialContacts {
    /// Finger 1's.
    pub s0: f64,
    /// Finger 2's.
    pub s0_bar: f64,
}

impl From<(f64, f64)> for InitialContacts {
    fn from((s0, s0_bar): (f64, f64)) -> InitialContacts {
        InitialContacts { s0, s0_bar }
    }
}

/// One local minimum of the localization cost: `{"cost", "s0", "s0_bar"}`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Solution {
    /// The cost (12) there.
    pub cost: f64,
    /// Finger 1's contact at `t_0`.
    pub s0: f64,
    /// Finger 2's contact at `t_0`.
    pub s0_bar: f64,
}

impl From<&rollgrasp_estimation::Placement> for Solution {
    fn from(p: &rollgrasp_estimation::Placement) -> Solution {
        Solution {
            cost: p.cost,
            s0: p.s0,
            s0_bar: p.s0_bar,
        }
    }
}

/// The warnings of a library value as the messages the tool prints for them.
pub fn messages<W: std::fmt::Display>(warnings: &[W]) -> Vec<String> {
    warnings.iter().map(ToString::to_string).collect()
}

/// A document as the tool prints and writes it: pretty-printed (two-space indentation), with
/// `schema` and `tool_version`, and ending in a newline.
pub fn pretty(doc: &impl Serialize) -> serde_json::Result<String> {
    let mut text = serde_json::to_string_pretty(&document(doc)?)?;
    text.push('\n');
    Ok(text)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// `document` serializes with its keys in alphabetical order at every level, as the
    /// module documents: written directly and through `serde_json::Value` (whose maps are
    /// sorted) it gives the same text.
    pub(crate) fn assert_keys_sorted(document: &impl Serialize) {
        let direct = serde_json::to_string_pretty(document).expect("serializes");
        let value = serde_json::to_value(document).expect("serializes");
        let sorted = serde_json::to_string_pretty(&value).expect("serializes");
        assert_eq!(direct, sorted, "a type declares its fields out of order");
    }

    #[test]
    fn the_shared_pieces_keep_their_keys_sorted() {
        assert_keys_sorted(&Contacts::from((1.0, 2.0)));
        assert_keys_sorted(&InitialContacts::from((1.0, 2.0)));
        assert_keys_sorted(&Solution {
            cost: 0.5,
            s0: 1.0,
            s0_bar: 2.0,
        });
    }

    #[test]
    fn a_document_is_pretty_printed_with_its_schema_and_a_final_newline() {
        let text = pretty(&Contacts::from((1.0, f64::NAN))).expect("serializes");
        assert_eq!(
            text,
            format!(
                "{{\n  \"s\": 1.0,\n  \"s_bar\": null,\n  \"schema\": {SCHEMA},\n  \"tool_version\": \"{}\"\n}}\n",
                env!("CARGO_PKG_VERSION")
            )
        );
        let compact = line(&Contacts::from((1.0, 2.0))).expect("serializes");
        assert!(
            compact.starts_with("{\"s\":1.0,\"s_bar\":2.0,\"schema\":"),
            "{compact}"
        );
    }
}

/// The certificate of the global search, as every JSON document writes it (keys in
/// alphabetical order; `lower_bound` is `null` when no cell was pruned or left).
#[derive(Debug, Clone, Copy, Serialize)]
pub struct CertificateJson {
    /// The best cost found, equation (12).
    pub best_cost: f64,
    /// Cells bounded.
    pub cells: usize,
    /// Whether every cell was pruned above the threshold, covered by an answer or searched:
    /// the equally good answers are all there are.
    pub complete: bool,
    /// The least cost anywhere but the answers' neighbourhoods and the searched cells.
    pub lower_bound: Option<f64>,
    /// Whether `lower_bound` reaches `best_cost`: no placement fits better than the answer.
    pub optimal: bool,
    /// Cells from which a local solve ran.
    pub searched: usize,
    /// The best cost plus the tolerance of equally good answers.
    pub threshold: f64,
}

impl From<rollgrasp_estimation::Certificate> for CertificateJson {
    fn from(c: rollgrasp_estimation::Certificate) -> Self {
        CertificateJson {
            best_cost: c.best_cost,
            cells: c.cells,
            complete: c.complete,
            lower_bound: c.lower_bound.is_finite().then_some(c.lower_bound),
            optimal: c.optimal,
            searched: c.searched,
            threshold: c.threshold,
        }
    }
}
