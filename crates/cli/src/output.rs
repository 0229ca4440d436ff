//! Writing outputs so that no reader ever sees a half-written file: every file the command
//! line writes (reports, data files, tables, figures) goes through this module.
//!
//! Each output is first written to a temporary file in the destination's own directory (so the
//! final rename stays on one file system and is atomic), flushed to disk, and only then renamed
//! over the destination. If anything fails, the temporary files are removed and the
//! destinations are left as they were.

use std::io::Write;
use std::path::{Path, PathBuf};

/// An output directory or file could not be created or written. Nothing half-written is left
/// behind.
#[derive(Debug, thiserror::Error)]
#[error("cannot write {}: {error}", path.display())]
pub struct OutputError {
    /// The directory or file.
    pub path: PathBuf,
    /// The operating system's reason.
    pub error: std::io::Error,
}

/// Creates `dir` and its parents if needed, naming it in the error.
pub fn create_output_dir(dir: &Path) -> Result<(), OutputError> {
    std::fs::create_dir_all(dir).map_err(|error| OutputError {
        path: dir.to_path_buf(),
        error,
    })?;
    if !dir.is_dir() {
        return Err(OutputError {
            path: dir.to_path_buf(),
            error: std::io::Error::other("exists but is not a directory"),
        });
    }
    Ok(())
}

/// Writes `contents` to `path` atomically: readers see either the old file or the whole new
/// one, never a part. The parent directory must exist.
pub fn write_atomic(path: &Path, contents: &[u8]) -> Result<(), OutputError> {
    write_all_atomic(&[(path.to_path_buf(), contents.to_vec())])
}

/// Writes several files, all or nothing as far as the file system allows: every file is
/// written and flushed to a temporary file first, and the renames happen only when all of them
/// succeeded. (A rename itself failing midway, which needs the directory to change under us,
/// can still leave the earlier files renamed; each file is whole either way.)
pub fn write_all_atomic(files: &[(PathBuf, Vec<u8>)]) -> Result<(), OutputError> {
    let mut staged = Vec::with_capacity(files.len());
    for (path, contents) in files {
        // On error, `staged` drops here and each NamedTempFile deletes itself.
        staged.push((path, stage(path, contents)?));
    }
    let mut dirs = Vec::new();
    for (path, temp) in staged {
        temp.persist(path).map_err(|e| OutputError {
            path: path.clone(),
            error: e.error,
        })?;
        if let Some(dir) = parent_dir(path) {
            if !dirs.contains(&dir) {
                dirs.push(dir);
            }
        }
    }
    for dir in dirs {
        sync_dir(&dir);
    }
    Ok(())
}

/// A file written line by line as results come (a study's rows), whole or not at all: the
/// lines go to a temporary file beside `path`, which [`StreamingFile::commit`] flushes and
/// renames into place; dropped without a commit (an error on the way), it deletes itself.
#[derive(Debug)]
pub struct StreamingFile {
    path: PathBuf,
    temp: Option<std::io::BufWriter<tempfile::NamedTempFile>>,
}

impl StreamingFile {
    /// Starts `path` with its first line `header`.
    pub fn create(path: &Path, header: &str) -> Result<StreamingFile, OutputError> {
        let mut file = StreamingFile {
            path: path.to_path_buf(),
            temp: Some(std::io::BufWriter::new(stage(path, b"")?)),
        };
        file.line(header)?;
        Ok(file)
    }

    /// Appends `text` and a newline.
    pub fn line(&mut self, text: &str) -> Result<(), OutputError> {
        if let Some(out) = &mut self.temp {
            out.write_all(text.as_bytes())
                .and_then(|()| out.write_all(b"\n"))
                .map_err(|error| OutputError {
                    path: self.path.clone(),
                    error,
                })?;
        }
        Ok(())
    }

    /// Flushes the file to disk and renames it into place.
    pub fn commit(mut self) -> Result<(), OutputError> {
        let err = |path: &Path, error| OutputError {
            path: path.to_path_buf(),
            error,
        };
        let Some(out) = self.temp.take() else {
            return Ok(());
        };
        let temp = out
            .into_inner()
            .map_err(|e| err(&self.path, e.into_error()))?;
        temp.as_file().sync_all().map_err(|e| err(&self.path, e))?;
        temp.persist(&self.path)
            .map_err(|e| err(&self.path, e.error))?;
        if let Some(dir) = parent_dir(&self.path) {
            sync_dir(&dir);
        }
        Ok(())
    }
}

/// The builder of every temporary output file: created with mode `0o666` less the user's
/// umask, as any file the user creates, so that the renamed result has the permissions a
/// plain write would give it (tempfile's own default is `0o600`).
fn temp_builder<'a, 'b>() -> tempfile::Builder<'a, 'b> {
    let mut builder = tempfile::Builder::new();
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    builder
}

fn parent_dir(path: &Path) -> Option<PathBuf> {
    match path.parent() {
        Some(p) if p.as_os_str().is_empty() => Some(PathBuf::from(".")),
        Some(p) => Some(p.to_path_buf()),
        None => None,
    }
}

fn stage(path: &Path, contents: &[u8]) -> Result<tempfile::NamedTempFile, OutputError> {
    let err = |error| OutputError {
        path: path.to_path_buf(),
        error,
    };
    let dir = parent_dir(path).unwrap_or_else(|| PathBuf::from("."));
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let mut temp = temp_builder()
        .prefix(&format!(".{name}."))
        .suffix(".tmp")
        .tempfile_in(&dir)
        .map_err(err)?;
    temp.write_all(contents).map_err(err)?;
    temp.as_file().sync_all().map_err(err)?;
    Ok(temp)
}

/// Makes the renames durable. Not every platform can open a directory for syncing, and the
/// files are already whole, so a failure here is not an error.
fn sync_dir(dir: &Path) {
    if let Ok(d) = std::fs::File::open(dir) {
        let _ = d.sync_all();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_and_replaces_whole_files_without_leftovers() {
        let dir = tempfile::tempdir().expect("tempdir");
        let a = dir.path().join("a.ron");
        let b = dir.path().join("b.ron");
        write_all_atomic(&[
            (a.clone(), b"first".to_vec()),
            (b.clone(), b"second".to_vec()),
        ])
        .expect("writes");
        write_atomic(&a, b"replaced").expect("replaces");
        assert_eq!(std::fs::read(&a).expect("a"), b"replaced");
        assert_eq!(std::fs::read(&b).expect("b"), b"second");
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .expect("list")
            .map(|e| e.expect("entry").file_name())
            .collect();
        assert_eq!(names.len(), 2, "{names:?}");
    }

    #[test]
    fn a_failing_file_leaves_the_others_untouched() {
        let dir = tempfile::tempdir().expect("tempdir");
        let good = dir.path().join("good.ron");
        std::fs::write(&good, b"old").expect("seed");
        let bad = dir.path().join("missing-dir").join("bad.ron");
        let e = write_all_atomic(&[
            (good.clone(), b"new".to_vec()),
            (bad.clone(), b"x".to_vec()),
        ])
        .expect_err("missing directory");
        assert!(e.to_string().contains("missing-dir"), "{e}");
        assert_eq!(std::fs::read(&good).expect("good"), b"old");
        let count = std::fs::read_dir(dir.path()).expect("list").count();
        assert_eq!(count, 1, "a temporary file was left behind");
    }

    #[cfg(unix)]
    #[test]
    fn files_get_the_permissions_of_a_plain_write() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().expect("tempdir");
        // What the process's umask gives a file created the ordinary way.
        let plain = dir.path().join("plain");
        std::fs::write(&plain, b"x").expect("write");
        let expected = std::fs::metadata(&plain)
            .expect("meta")
            .permissions()
            .mode()
            & 0o777;
        let atomic = dir.path().join("atomic");
        write_atomic(&atomic, b"x").expect("writes");
        let streamed = dir.path().join("streamed");
        let mut file = StreamingFile::create(&streamed, "h").expect("creates");
        file.line("1").expect("line");
        file.commit().expect("commits");
        for path in [atomic, streamed] {
            let mode = std::fs::metadata(&path).expect("meta").permissions().mode() & 0o777;
            assert_eq!(mode, expected, "{}", path.display());
        }
    }

    #[test]
    fn an_output_dir_that_is_a_file_is_an_error_naming_it() {
        let dir = tempfile::tempdir().expect("tempdir");
        let file = dir.path().join("plain");
        std::fs::write(&file, b"").expect("seed");
        let e = create_output_dir(&file).expect_err("a file");
        assert!(e.to_string().contains("plain"), "{e}");
    }
}
