//! Reading input files with a size cap and errors that name the file.

use crate::error::SimError;
use std::path::Path;

/// The largest input file read: above any scene or measurements file within the sample cap,
/// and a bound on memory for anything else (`/dev/zero` included).
const MAX_INPUT_BYTES: u64 = 256 << 20;

/// Reads a whole text file of at most 256 MiB, naming it in the error. A UTF-8 byte-order
/// mark at the start (some editors write one) is dropped, so the parsers never see it.
pub fn read_text(path: &Path) -> Result<String, SimError> {
    use std::io::Read as _;
    let read = || -> std::io::Result<String> {
        let mut text = String::new();
        // One byte more than the cap tells a file at the cap from a larger one.
        std::fs::File::open(path)?
            .take(MAX_INPUT_BYTES + 1)
            .read_to_string(&mut text)?;
        if text.len() as u64 > MAX_INPUT_BYTES {
            return Err(std::io::Error::other(format!(
                "larger than {} MiB, too large for a scene or measurements file",
                MAX_INPUT_BYTES >> 20
            )));
        }
        if text.starts_with('\u{feff}') {
            text.drain(..'\u{feff}'.len_utf8());
        }
        if text.trim().is_empty() {
            return Err(std::io::Error::other(
                "the file is empty (a scene or measurements file holds one RON value)",
            ));
        }
        Ok(text)
    };
    read().map_err(|error| SimError::Read {
        path: path.to_path_buf(),
        error,
    })
}
