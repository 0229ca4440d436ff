//! Merging the rows of a study's shards into one stream in trial order.

use crate::error::StudyError;
use crate::rows::{Row, RowReader};
use std::io::Read;

/// Merges rows files, each in trial order (as one shard writes them), into one stream in trial
/// order, calling `sink` on every row: the same rows in the same order as one unsharded run.
/// A trial present in two inputs, or an input out of order, is an error.
pub fn merge_rows<R: Read>(
    mut inputs: Vec<RowReader<R>>,
    sink: &mut dyn FnMut(&Row) -> Result<(), StudyError>,
) -> Result<(), StudyError> {
    let mut heads: Vec<Option<Row>> = Vec::with_capacity(inputs.len());
    for r in &mut inputs {
        heads.push(r.next().transpose()?);
    }
    let mut last: Option<(u64, usize)> = None;
    loop {
        let Some(k) = heads
            .iter()
            .enumerate()
            .filter_map(|(k, h)| h.as_ref().map(|h| (h.trial, k)))
            .min()
            .map(|(_, k)| k)
        else {
            return Ok(());
        };
        // Take every row of this trial from input k (a trial's rows are contiguous).
        let trial = heads[k].as_ref().map_or(0, |h| h.trial);
        if let Some((t, from)) = last
            && (trial < t || (trial == t && from != k))
        {
            return Err(StudyError::BadRow {
                origin: inputs[k].origin.clone(),
                line: inputs[k].line,
                reason: format!(
                    "trial {trial} is out of order or also in {}",
                    inputs[from].origin
                ),
            });
        }
        while let Some(row) = heads[k].take() {
            if row.trial != trial {
                heads[k] = Some(row);
                break;
            }
            sink(&row)?;
            heads[k] = inputs[k].next().transpose()?;
        }
        last = Some((trial, k));
    }
}
