//! The rows file: one CSV line per result of a trial, written and read with serde.
//!
//! The columns are [`ROW_HEADER`]'s. Numbers are written in Rust's shortest exponent form
//! (`8.701929800085367e0`, `3e-3`, `NaN`), which reads back to the same value, so tables
//! computed from re-read rows are exact; `time_us` has two decimals and `ok` is `1` or `0`.

use crate::draw::{ObjectKind, TrialScene};
use crate::error::StudyError;
use serde::{Deserialize, Serialize};
use std::io::{Read, Write};

/// What a row describes; in rows, `scene`, `localization` or `grasp`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Record {
    /// The trial's scene: `ok` when the simulator accepted it, else `detail` says why not.
    Scene,
    /// One localization: `label` is the strategy, `noise` 0 for exact data.
    Localization,
    /// One controlled rolling to the grasp: `label` is the law, `ok` whether the grasp holds.
    Grasp,
}

/// The columns of a rows file, in order.
pub const ROW_COLUMNS: [&str; 14] = [
    "trial",
    "record",
    "object",
    "perimeter",
    "noise",
    "label",
    "ok",
    "error",
    "e0",
    "e1",
    "var0",
    "var1",
    "time_us",
    "detail",
];

/// The header line of a rows file.
pub const ROW_HEADER: &str =
    "trial,record,object,perimeter,noise,label,ok,error,e0,e1,var0,var1,time_us,detail";

/// One result of one trial: a line of the rows file (its fields are the columns, in order).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// The trial's index.
    pub trial: u64,
    /// What the row describes.
    pub record: Record,
    /// The trial's object kind.
    pub object: ObjectKind,
    /// The object's perimeter `L` (NaN when the object could not be built).
    #[serde(with = "exponent")]
    pub perimeter: f64,
    /// The noise level of the data (0 for a localization from exact data).
    #[serde(with = "exponent")]
    pub noise: f64,
    /// The strategy or the law; empty for a scene row.
    pub label: String,
    /// Scene accepted / localization succeeded / grasp holds.
    #[serde(with = "flag")]
    pub ok: bool,
    /// Localization or grasp error, arc length (NaN when the step failed).
    #[serde(with = "exponent")]
    pub error: f64,
    /// Localization: signed error of `s0` to the nearest equivalent of the truth; grasp: the
    /// localization error of that run.
    #[serde(with = "exponent")]
    pub e0: f64,
    /// Localization: signed error of `s0_bar`.
    #[serde(with = "exponent")]
    pub e1: f64,
    /// Localization: reported variance of `s0` (NaN when none).
    #[serde(with = "exponent")]
    pub var0: f64,
    /// Localization: reported variance of `s0_bar`.
    #[serde(with = "exponent")]
    pub var1: f64,
    /// Wall-clock time of the step, microseconds (the only column that differs between runs).
    #[serde(with = "hundredths")]
    pub time_us: f64,
    /// Why a step failed or a scene was rejected: error codes such as `contact_lost` or
    /// `planning-no_feasible_grasp` (the stage's code, a dash, the cause's code), or
    /// `ambiguous`; empty otherwise.
    pub detail: String,
}

/// `{:e}`: the shortest exponent form that reads back to the same value (the `csv` crate's
/// own float format is plain decimal, which the rows file does not use).
mod exponent {
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(value: &f64, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&format!("{value:e}"))
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        f64::deserialize(d)
    }
}

/// `{:.2}`: microseconds to the hundredth.
mod hundredths {
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(value: &f64, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&format!("{value:.2}"))
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        f64::deserialize(d)
    }
}

/// `1` for true, `0` for false: the `ok` column (named in the error, which the CSV reader
/// does not locate for a message of ours).
mod flag {
    use serde::{Deserialize, Deserializer, Serializer, de::Error};

    pub fn serialize<S: Serializer>(value: &bool, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(if *value { "1" } else { "0" })
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<bool, D::Error> {
        let text = String::deserialize(d)?;
        match text.as_str() {
            "1" => Ok(true),
            "0" => Ok(false),
            other => Err(D::Error::custom(format!(
                "column ok: {other:?} is not 0 or 1"
            ))),
        }
    }
}

impl Row {
    /// A row of `trial` that records nothing yet: not ok, every number NaN but the noise (0)
    /// and the time (0).
    pub(crate) fn new(trial: &TrialScene, record: Record, perimeter: f64) -> Row {
        Row {
            trial: trial.index,
            record,
            object: trial.object,
            perimeter,
            noise: 0.0,
            label: String::new(),
            ok: false,
            error: f64::NAN,
            e0: f64::NAN,
            e1: f64::NAN,
            var0: f64::NAN,
            var1: f64::NAN,
            time_us: 0.0,
            detail: String::new(),
        }
    }

    /// The row as one CSV line (without the newline), as [`RowWriter`] writes it.
    pub fn to_csv(&self) -> Result<String, StudyError> {
        let mut writer = RowWriter::lines(Vec::with_capacity(256));
        writer.write(self)?;
        let mut bytes = writer.into_inner()?;
        if bytes.last() == Some(&b'\n') {
            bytes.pop();
        }
        String::from_utf8(bytes).map_err(|e| format_error(e.to_string()))
    }

    /// The CSV line without its timing column: what must agree between two runs of a study.
    pub fn to_csv_untimed(&self) -> Result<String, StudyError> {
        let mut r = self.clone();
        r.time_us = 0.0;
        r.to_csv()
    }

    /// Parses a line written by [`to_csv`](Self::to_csv); the error says which column.
    pub fn parse_csv(line: &str) -> Result<Row, String> {
        let mut reader = csv_reader(line.as_bytes());
        let mut record = csv::StringRecord::new();
        match reader.read_record(&mut record) {
            Ok(true) => parse_record(&record),
            Ok(false) => Err(format!("expected {} fields, found 0", ROW_COLUMNS.len())),
            Err(e) => Err(e.to_string()),
        }
    }
}

fn format_error(reason: String) -> StudyError {
    StudyError::Format {
        what: "a row",
        reason,
    }
}

/// The reader of every rows file: no header handling (the reader checks it), records of any
/// length (a wrong length is reported with the line).
fn csv_reader<R: Read>(input: R) -> csv::Reader<R> {
    csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .from_reader(input)
}

/// A record as a row, or what is wrong with it, naming the column.
fn parse_record(record: &csv::StringRecord) -> Result<Row, String> {
    if record.len() != ROW_COLUMNS.len() {
        return Err(format!(
            "expected {} fields, found {}",
            ROW_COLUMNS.len(),
            record.len()
        ));
    }
    record.deserialize(None).map_err(|e| match e.kind() {
        csv::ErrorKind::Deserialize { err, .. } => {
            let column = err
                .field()
                .and_then(|i| usize::try_from(i).ok())
                .and_then(|i| ROW_COLUMNS.get(i));
            match column {
                Some(name) => format!("column {name}: {}", err.kind()),
                None => err.kind().to_string(),
            }
        }
        _ => e.to_string(),
    })
}

/// Writes rows as CSV: the header line, then one line per row.
#[derive(Debug)]
pub struct RowWriter<W: Write> {
    csv: csv::Writer<W>,
}

impl<W: Write> RowWriter<W> {
    /// A writer of a whole rows file into `output`, starting with the [`ROW_HEADER`] line.
    pub fn new(output: W) -> Result<RowWriter<W>, StudyError> {
        let mut writer = RowWriter::lines(output);
        writer
            .csv
            .write_record(ROW_COLUMNS)
            .map_err(|e| format_error(e.to_string()))?;
        Ok(writer)
    }

    /// A writer of rows without the header.
    fn lines(output: W) -> RowWriter<W> {
        RowWriter {
            csv: csv::WriterBuilder::new()
                .has_headers(false)
                .terminator(csv::Terminator::Any(b'\n'))
                .buffer_capacity(256)
                .from_writer(output),
        }
    }

    /// Appends one row.
    pub fn write(&mut self, row: &Row) -> Result<(), StudyError> {
        self.csv
            .serialize(row)
            .map_err(|e| format_error(e.to_string()))
    }

    /// Flushes the rows and gives the output back.
    pub fn into_inner(self) -> Result<W, StudyError> {
        self.csv
            .into_inner()
            .map_err(|e| format_error(e.error().to_string()))
    }
}

/// Reads a rows file row by row, checking its header first.
#[derive(Debug)]
pub struct RowReader<R> {
    csv: csv::Reader<R>,
    record: csv::StringRecord,
    pub(crate) origin: String,
    pub(crate) line: usize,
    /// With [`RowReader::of_shard`]: the shard and the study's trial count every row must
    /// belong to.
    shard: Option<(crate::Shard, u64)>,
}

impl<R: Read> RowReader<R> {
    /// A reader of `input` (whose first line must be [`ROW_HEADER`]); `origin` names it in
    /// messages.
    pub fn new(input: R, origin: &str) -> Result<RowReader<R>, StudyError> {
        let mut reader = RowReader {
            csv: csv_reader(input),
            record: csv::StringRecord::new(),
            origin: origin.to_string(),
            line: 1,
            shard: None,
        };
        let bad_header = |reason: String| StudyError::BadRow {
            origin: origin.into(),
            line: 1,
            reason,
        };
        match reader.read_record() {
            Ok(true) => {}
            Ok(false) => return Err(bad_header("empty file (no header)".into())),
            Err(e) => return Err(e),
        }
        if reader.record.iter().ne(ROW_COLUMNS) {
            let found: Vec<&str> = reader.record.iter().collect();
            return Err(bad_header(format!(
                "expected the header {ROW_HEADER:?}, found {:?}",
                found.join(",")
            )));
        }
        Ok(reader)
    }

    /// The same reader, checking that every row belongs to `shard` of a study of `trials`
    /// trials (its trial index below `trials` and equal to the shard's index modulo its
    /// count): a row of another shard or study is an error naming its line.
    #[must_use]
    pub fn of_shard(mut self, shard: crate::Shard, trials: u64) -> RowReader<R> {
        self.shard = Some((shard, trials));
        self
    }

    /// Reads the next record into `self.record`, keeping its line number; `false` at the end.
    fn read_record(&mut self) -> Result<bool, StudyError> {
        let read = self.csv.read_record(&mut self.record);
        if let Some(position) = self.record.position() {
            self.line = usize::try_from(position.line()).unwrap_or(usize::MAX);
        }
        read.map_err(|e| {
            let line = e
                .position()
                .and_then(|p| usize::try_from(p.line()).ok())
                .unwrap_or(self.line);
            let reason = e.to_string();
            match e.into_kind() {
                csv::ErrorKind::Io(source) => StudyError::Io {
                    path: self.origin.clone(),
                    source,
                },
                _ => StudyError::BadRow {
                    origin: self.origin.clone(),
                    line,
                    reason,
                },
            }
        })
    }
}

impl<R: Read> Iterator for RowReader<R> {
    type Item = Result<Row, StudyError>;

    fn next(&mut self) -> Option<Self::Item> {
        match self.read_record() {
            Ok(false) => None,
            Err(e) => Some(Err(e)),
            Ok(true) => Some(
                parse_record(&self.record)
                    .and_then(|row| match self.shard {
                        Some((shard, trials))
                            if row.trial >= trials || row.trial % shard.count != shard.index =>
                        {
                            Err(format!(
                                "trial {} does not belong to shard {shard} of a study of {trials} \
                                 trials",
                                row.trial
                            ))
                        }
                        _ => Ok(row),
                    })
                    .map_err(|reason| StudyError::BadRow {
                        origin: self.origin.clone(),
                        line: self.line,
                        reason,
                    }),
            ),
        }
    }
}
