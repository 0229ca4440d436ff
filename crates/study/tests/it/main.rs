//! The integration tests of rollgrasp-study, one binary: configuration and shards, the draw of
//! random scenes, the rows file, summaries and tables, merging shards, and whole trials run
//! alone and on a pool of threads.

mod config;
mod draw;
mod merge;
mod rows;
mod scene;
mod summary;
mod trials;

use rollgrasp_study::{ObjectKind, Record, Row};

/// A row of made-up numbers: a failure (`ok` false) carries the reason `contact_lost`.
pub fn row(trial: u64, record: Record, label: &str, noise: f64, ok: bool, error: f64) -> Row {
    Row {
        trial,
        record,
        object: ObjectKind::Spline,
        perimeter: 10.0,
        noise,
        label: label.into(),
        ok,
        error,
        e0: error,
        e1: -0.5 * error,
        var0: 0.01,
        var1: 0.04,
        time_us: 12.5,
        detail: if ok {
            String::new()
        } else {
            "contact_lost".into()
        },
    }
}

/// The CSV line of `row`, which must format.
pub fn line(row: &Row) -> String {
    row.to_csv().unwrap_or_else(|e| panic!("{e}"))
}
