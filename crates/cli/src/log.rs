//! Reading a hand's recorded samples: the measurements file of `simulate` (RON), a CSV log with
//! a header row, or JSON lines (the `track` input). `localize` takes any of the three, chosen
//! by the file's extension or by `--input-format`.
//!
//! * **CSV**: a header row naming the columns `t`, `u`, `u_bar`, `theta`, `theta_bar` (any
//!   order), and optionally `offset_x` and `offset_y` (both or neither); other columns are
//!   ignored, and a warning names them once. Then one sample per row.
//! * **JSON lines**: one object per line, `{"t", "u", "u_bar", "theta", "theta_bar"}` and
//!   optionally `"offset": [x, y]`; blank lines are skipped, other fields are errors.
//! * **RON**: the measurements file (`docs/formats.md`).
//!
//! Units are those of the measurements file: seconds, arc length along each finger (the
//! readings, wrapped or not), radians (the rotations since the first sample), and the scene's
//! length unit for the offsets. Errors name the file, the line and the column.

use rollgrasp_sim::{MeasurementSample, Measurements};
use std::path::Path;

/// The formats of a samples file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum InputFormat {
    /// The measurements file `simulate` writes.
    Ron,
    /// A CSV log with a header row.
    Csv,
    /// One JSON object per line, as `track` reads them.
    Jsonl,
}

/// A samples file that cannot be read, with the place and what is allowed.
#[derive(Debug, thiserror::Error)]
pub enum LogError {
    /// The file cannot be read.
    #[error("{path}: cannot read: {error}")]
    Read {
        /// The file.
        path: String,
        /// Why.
        error: std::io::Error,
    },
    /// A file whose extension names no format was read as RON, and is not.
    #[error(
        "{error} (read as a RON measurements file, since its extension is not .csv, .jsonl \
         or .ndjson; --input-format csv|jsonl reads the other formats)"
    )]
    NotRon {
        /// The RON error.
        error: rollgrasp_sim::SimError,
    },
    /// Something at a place in the file is wrong.
    #[error("{path}:{line}:{column}: {message}")]
    At {
        /// The file.
        path: String,
        /// 1-based line.
        line: u64,
        /// 1-based column (for CSV, the field's number).
        column: u64,
        /// What is wrong and what is allowed.
        message: String,
    },
    /// The header lacks a column, or has only one of the two offset columns.
    #[error("{path}:1: {message}")]
    Header {
        /// The file.
        path: String,
        /// What is missing.
        message: String,
    },
    /// A RON measurements file did not parse.
    #[error(transparent)]
    Ron(#[from] rollgrasp_sim::SimError),
}

/// The samples of `path` in `format`, or in the format its extension names; with the
/// warnings a user should see (ignored CSV columns).
pub fn read_samples(
    path: &Path,
    format: Option<InputFormat>,
) -> Result<(Measurements, Vec<String>), LogError> {
    let shown = path.display().to_string();
    let format = match format {
        Some(f) => f,
        None => match path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .as_deref()
        {
            Some("csv") => InputFormat::Csv,
            Some("jsonl" | "ndjson") => InputFormat::Jsonl,
            Some("ron") => InputFormat::Ron,
            // Measurements files of any name are RON, as they always were; a hint says how
            // to read another format when such a file does not parse.
            _ => {
                return Measurements::load(path)
                    .map(|m| (m, Vec::new()))
                    .map_err(|error| LogError::NotRon { error });
            }
        },
    };
    if format == InputFormat::Ron {
        return Ok((Measurements::load(path)?, Vec::new()));
    }
    let text = rollgrasp_sim::read_text(path).map_err(|e| match e {
        rollgrasp_sim::SimError::Read { error, .. } => LogError::Read {
            path: shown.clone(),
            error,
        },
        other => LogError::Ron(other),
    })?;
    match format {
        InputFormat::Csv => parse_csv(&text, &shown),
        _ => parse_jsonl(&text, &shown).map(|m| (m, Vec::new())),
    }
}

const REQUIRED: [&str; 5] = ["t", "u", "u_bar", "theta", "theta_bar"];

/// Parses a CSV log (see the module documentation); `path` names it in errors.
pub fn parse_csv(text: &str, path: &str) -> Result<(Measurements, Vec<String>), LogError> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let header_error = |message: String| LogError::Header {
        path: path.to_string(),
        message,
    };
    let headers = reader
        .headers()
        .map_err(|e| header_error(format!("cannot read the header row: {e}")))?
        .clone();
    let find = |name: &str| headers.iter().position(|h| h == name);
    let mut columns = [0usize; 5];
    for (k, name) in REQUIRED.iter().enumerate() {
        columns[k] = find(name).ok_or_else(|| {
            header_error(format!(
                "the header has no column `{name}`; it must name t, u, u_bar, theta, theta_bar \
                 (and optionally offset_x, offset_y), got: {}",
                shorten(&headers.iter().collect::<Vec<_>>().join(", "))
            ))
        })?;
    }
    let offset = match (find("offset_x"), find("offset_y")) {
        (Some(x), Some(y)) => Some((x, y)),
        (None, None) => None,
        _ => {
            return Err(header_error(
                "the header has only one of offset_x, offset_y: give both or neither".into(),
            ));
        }
    };
    let known: Vec<usize> = columns
        .iter()
        .copied()
        .chain(offset.into_iter().flat_map(|(x, y)| [x, y]))
        .collect();
    let ignored: Vec<&str> = headers
        .iter()
        .enumerate()
        .filter(|(i, _)| !known.contains(i))
        .map(|(_, h)| h)
        .collect();
    let mut warnings = Vec::new();
    if !ignored.is_empty() {
        warnings.push(format!(
            "{path}: columns ignored: {} (only t, u, u_bar, theta, theta_bar, offset_x, offset_y \
             are read)",
            ignored.join(", ")
        ));
    }
    let mut samples = Vec::new();
    for record in reader.records() {
        let record = record.map_err(|e| {
            let line = e.position().map_or(0, csv::Position::line);
            LogError::At {
                path: path.to_string(),
                line,
                column: 1,
                message: format!("not a CSV row: {e}"),
            }
        })?;
        let line = record.position().map_or(0, csv::Position::line);
        let number = |index: usize, name: &str| -> Result<f64, LogError> {
            let at = |message: String| LogError::At {
                path: path.to_string(),
                line,
                column: index as u64 + 1,
                message,
            };
            let field = record
                .get(index)
                .ok_or_else(|| at(format!("the row has no `{name}` (column {})", index + 1)))?;
            match field.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                Ok(v) => Err(at(format!("`{name}` must be a finite number, got {v}"))),
                Err(_) => Err(at(format!("`{name}` is not a number: `{field}`"))),
            }
        };
        let [t, u, u_bar, theta, theta_bar] = [0, 1, 2, 3, 4].map(|k| (columns[k], REQUIRED[k]));
        samples.push(MeasurementSample {
            t: number(t.0, t.1)?,
            u: number(u.0, u.1)?,
            u_bar: number(u_bar.0, u_bar.1)?,
            theta: number(theta.0, theta.1)?,
            theta_bar: number(theta_bar.0, theta_bar.1)?,
            offset: match offset {
                Some((x, y)) => Some((number(x, "offset_x")?, number(y, "offset_y")?)),
                None => None,
            },
        });
    }
    Ok((Measurements { samples }, warnings))
}

/// One JSON line of a samples log.
#[derive(Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct JsonSample {
    t: f64,
    u: f64,
    u_bar: f64,
    theta: f64,
    theta_bar: f64,
    #[serde(default)]
    offset: Option<[f64; 2]>,
}

/// Parses JSON lines (see the module documentation); `path` names it in errors.
pub fn parse_jsonl(text: &str, path: &str) -> Result<Measurements, LogError> {
    let mut samples = Vec::new();
    for (index, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let at = |column: u64, message: String| LogError::At {
            path: path.to_string(),
            line: index as u64 + 1,
            column,
            message,
        };
        let s: JsonSample = serde_json::from_str(line)
            .map_err(|e| at(e.column() as u64, format!("not a sample: {e}")))?;
        let values = [s.t, s.u, s.u_bar, s.theta, s.theta_bar];
        let offsets = s.offset.unwrap_or([0.0, 0.0]);
        if let Some(bad) = values.iter().chain(&offsets).find(|v| !v.is_finite()) {
            return Err(at(1, format!("every number must be finite, got {bad}")));
        }
        samples.push(MeasurementSample {
            t: s.t,
            u: s.u,
            u_bar: s.u_bar,
            theta: s.theta,
            theta_bar: s.theta_bar,
            offset: s.offset.map(|[x, y]| (x, y)),
        });
    }
    Ok(Measurements { samples })
}

/// At most 200 characters of `text`, with `...` when it was longer: what an error message
/// quotes of a file (an unbalanced quote can make the whole file one header cell).
fn shorten(text: &str) -> String {
    const MAX: usize = 200;
    match text.char_indices().nth(MAX) {
        Some((cut, _)) => format!("{}...", text[..cut].replace('\n', " ")),
        None => text.replace('\n', " "),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_columns_in_any_order_extra_ones_named_once() {
        let text = "theta_bar, t,u,note,u_bar,theta\n0,0,0.1,a,0.2,0\n0.5,0.5,0.3,b,0.4,0.25\n";
        let (m, warnings) = parse_csv(text, "log.csv").expect("parses");
        assert_eq!(m.samples.len(), 2);
        let s = m.samples[1];
        assert_eq!(
            (s.t, s.u, s.u_bar, s.theta, s.theta_bar),
            (0.5, 0.3, 0.4, 0.25, 0.5)
        );
        assert!(s.offset.is_none());
        assert_eq!(warnings.len(), 1);
        assert!(warnings[0].contains("note"), "{warnings:?}");
    }

    /// An unbalanced quote makes the whole file one header cell: the message quotes at most
    /// 200 characters of it, on one line.
    #[test]
    fn a_runaway_header_is_quoted_short() {
        let mut text = String::from("\"t,u,u_bar,theta,theta_bar\n");
        for k in 0..20_000 {
            text += &format!("{k}.0,0.0,0.3,0.0,0.0\n");
        }
        let e = parse_csv(&text, "log.csv")
            .expect_err("no column t")
            .to_string();
        assert!(e.len() < 600, "{} characters: {}", e.len(), &e[..600]);
        assert!(!e.contains('\n') && e.ends_with("..."), "{e}");
    }

    #[test]
    fn csv_offsets_come_in_pairs() {
        let text = "t,u,u_bar,theta,theta_bar,offset_x,offset_y\n0,0,0,0,0,1.5,-2\n";
        let (m, w) = parse_csv(text, "log.csv").expect("parses");
        assert_eq!(m.samples[0].offset, Some((1.5, -2.0)));
        assert!(w.is_empty());
        let e = parse_csv(
            "t,u,u_bar,theta,theta_bar,offset_x\n0,0,0,0,0,1\n",
            "log.csv",
        )
        .expect_err("half an offset");
        assert!(e.to_string().contains("both or neither"), "{e}");
    }

    #[test]
    fn csv_errors_name_line_column_and_field() {
        let e = parse_csv("t,u,u_bar,theta\n0,0,0,0\n", "log.csv").expect_err("no theta_bar");
        assert!(
            e.to_string().starts_with("log.csv:1: ") && e.to_string().contains("theta_bar"),
            "{e}"
        );
        let e = parse_csv(
            "t,u,u_bar,theta,theta_bar\n0,0,0,0,0\n0.1,x,0,0,0\n",
            "log.csv",
        )
        .expect_err("not a number");
        assert_eq!(e.to_string(), "log.csv:3:2: `u` is not a number: `x`");
        let e =
            parse_csv("t,u,u_bar,theta,theta_bar\n0,0,0,0,inf\n", "log.csv").expect_err("infinite");
        assert!(
            e.to_string()
                .starts_with("log.csv:2:5: `theta_bar` must be a finite number"),
            "{e}"
        );
        let e = parse_csv("t,u,u_bar,theta,theta_bar\n0,0,0\n", "log.csv").expect_err("short");
        assert!(e.to_string().starts_with("log.csv:2:"), "{e}");
    }

    #[test]
    fn json_lines_are_the_track_format() {
        let text = "{\"t\":0,\"u\":0,\"u_bar\":0,\"theta\":0,\"theta_bar\":0,\"offset\":[1,2]}\n\n\
                    {\"t\":0.5,\"u\":0.1,\"u_bar\":0.2,\"theta\":0.3,\"theta_bar\":0.4}\n";
        let m = parse_jsonl(text, "log.jsonl").expect("parses");
        assert_eq!(m.samples.len(), 2);
        assert_eq!(m.samples[0].offset, Some((1.0, 2.0)));
        let e = parse_jsonl(
            "{\"t\":0,\"u\":0,\"u_bar\":0,\"theta\":0,\"theta_bar\":0,\"ofset\":[1,2]}",
            "l.jsonl",
        )
        .expect_err("misspelt");
        assert!(
            e.to_string().starts_with("l.jsonl:1:") && e.to_string().contains("ofset"),
            "{e}"
        );
    }

    #[test]
    fn a_file_of_another_extension_is_read_as_ron_with_a_hint() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("data.txt");
        std::fs::write(&path, "t,u,u_bar,theta,theta_bar\n0,0,0,0,0\n").expect("write");
        let e = read_samples(&path, None).expect_err("not RON");
        assert!(e.to_string().contains("--input-format csv|jsonl"), "{e}");
        let (m, _) = read_samples(&path, Some(InputFormat::Csv)).expect("as CSV");
        assert_eq!(m.samples.len(), 1);
    }
}
