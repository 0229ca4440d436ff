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

/// An output folder held for one command: while it lives, no other `rollgrasp` command can
/// write into the same folder (an advisory lock on the folder itself, released when the
/// command ends, however it ends; no lock file is left behind).
#[derive(Debug)]
#[must_use = "the folder is locked only while this value lives"]
pub struct OutputDir {
    _lock: Option<std::fs::File>,
    /// The folder, when this command created it: removed again if the command ends with
    /// nothing written into it (a failure), so that no empty folder is left behind.
    created: Option<PathBuf>,
}

impl Drop for OutputDir {
    fn drop(&mut self) {
        if let Some(dir) = self.created.take() {
            // Fails, and keeps the folder, when it holds anything.
            let _ = std::fs::remove_dir(&dir);
            if let Ok(mut list) = CREATED.lock() {
                list.retain(|p| p != &dir);
            }
        }
    }
}

/// The output folders created by this command, removed on SIGINT and SIGTERM while empty.
static CREATED: std::sync::Mutex<Vec<PathBuf>> = std::sync::Mutex::new(Vec::new());

/// Creates `dir` and its parents if needed, naming it in the error, and locks it against a
/// second command writing into it at the same time (two runs into one folder would leave a
/// mix of both). Where the file system cannot lock, the folder is used unlocked.
pub fn create_output_dir(dir: &Path) -> Result<OutputDir, OutputError> {
    let err = |error| OutputError {
        path: dir.to_path_buf(),
        error,
    };
    if dir.exists() && !dir.is_dir() {
        return Err(err(std::io::Error::other(
            "exists and is not a folder: --out must name a folder",
        )));
    }
    let created = (!dir.exists()).then(|| dir.to_path_buf());
    std::fs::create_dir_all(dir).map_err(err)?;
    if let (Some(path), Ok(mut list)) = (&created, CREATED.lock()) {
        list.push(path.clone());
    }
    if !dir.is_dir() {
        return Err(err(std::io::Error::other(
            "exists and is not a folder: --out must name a folder",
        )));
    }
    let lock = std::fs::File::open(dir).ok();
    if let Some(file) = &lock
        && let Err(std::fs::TryLockError::WouldBlock) = file.try_lock()
    {
        return Err(err(std::io::Error::other(
            "another rollgrasp command is writing into this folder; wait for it to finish \
                 or choose another --out",
        )));
    }
    Ok(OutputDir {
        _lock: lock,
        created,
    })
}

/// The temporary files of outputs being written, removed by [`remove_temporaries`] when the
/// user interrupts the command.
static TEMPORARIES: std::sync::Mutex<Vec<PathBuf>> = std::sync::Mutex::new(Vec::new());

fn register(path: &Path) {
    if let Ok(mut list) = TEMPORARIES.lock() {
        list.push(path.to_path_buf());
    }
}

fn unregister(path: &Path) {
    if let Ok(mut list) = TEMPORARIES.lock() {
        list.retain(|p| p != path);
    }
}

/// Removes every temporary output file still being written; the finished outputs are whole
/// and stay. Called on SIGINT and SIGTERM, before the process exits.
pub fn remove_temporaries() {
    if let Ok(list) = TEMPORARIES.lock() {
        for path in list.iter() {
            let _ = std::fs::remove_file(path);
        }
    }
    // The folders this command created, if nothing was written into them yet.
    if let Ok(list) = CREATED.lock() {
        for dir in list.iter() {
            let _ = std::fs::remove_dir(dir);
        }
    }
}

/// Installs the handler that, on SIGINT or SIGTERM, removes the temporary output files and
/// exits with status 130, so that an interrupted command leaves no partial output behind.
pub fn remove_temporaries_on_interrupt() {
    let _ = ctrlc::set_handler(|| {
        remove_temporaries();
        eprintln_interrupted();
        std::process::exit(130);
    });
}

fn eprintln_interrupted() {
    use std::io::Write as _;
    let _ = writeln!(
        std::io::stderr(),
        "interrupted: the outputs finished so far are whole, nothing half-written is left"
    );
}

/// A temporary output file, registered for removal on an interrupt while it lives.
#[derive(Debug)]
struct Staged {
    temp: Option<tempfile::NamedTempFile>,
    path: PathBuf,
}

impl Staged {
    fn new(temp: tempfile::NamedTempFile) -> Staged {
        let path = temp.path().to_path_buf();
        register(&path);
        Staged {
            temp: Some(temp),
            path,
        }
    }

    /// Renames the file to `path`.
    fn persist(mut self, path: &Path) -> Result<(), OutputError> {
        match self.temp.take() {
            Some(temp) => temp.persist(path).map(|_| ()).map_err(|e| OutputError {
                path: path.to_path_buf(),
                error: e.error,
            }),
            None => Ok(()),
        }
    }
}

impl Drop for Staged {
    fn drop(&mut self) {
        // Persisted, or deleted by the NamedTempFile's own drop after this.
        unregister(&self.path);
    }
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
    // A destination that is a folder would fail its rename after the others succeeded.
    for (path, _) in files {
        if path.is_dir() {
            return Err(OutputError {
                path: path.clone(),
                error: std::io::Error::other(
                    "is a folder, where this file is to be written; move it away",
                ),
            });
        }
    }
    let mut staged = Vec::with_capacity(files.len());
    for (path, contents) in files {
        // On error, `staged` drops here and each temporary file deletes itself.
        staged.push((path, Staged::new(stage(path, contents)?)));
    }
    let mut dirs = Vec::new();
    for (path, temp) in staged {
        temp.persist(path)?;
        if let Some(dir) = parent_dir(path)
            && !dirs.contains(&dir)
        {
            dirs.push(dir);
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
    /// The temporary file's own path, registered for removal on an interrupt.
    temp_path: PathBuf,
}

impl Drop for StreamingFile {
    fn drop(&mut self) {
        unregister(&self.temp_path);
    }
}

impl StreamingFile {
    /// Starts `path` with its first line `header`.
    pub fn create(path: &Path, header: &str) -> Result<StreamingFile, OutputError> {
        let temp = stage(path, b"")?;
        let temp_path = temp.path().to_path_buf();
        register(&temp_path);
        let mut file = StreamingFile {
            path: path.to_path_buf(),
            temp: Some(std::io::BufWriter::new(temp)),
            temp_path,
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
        assert!(e.to_string().contains("--out must name a folder"), "{e}");
    }

    #[test]
    fn a_second_writer_into_one_folder_is_refused_until_the_first_ends() {
        let dir = tempfile::tempdir().expect("tempdir");
        let out = dir.path().join("out");
        let first = create_output_dir(&out).expect("first");
        let e = create_output_dir(&out).expect_err("locked");
        assert!(e.to_string().contains("another rollgrasp command"), "{e}");
        drop(first);
        let _again = create_output_dir(&out).expect("free again");
        // The lock leaves no file behind.
        assert_eq!(std::fs::read_dir(&out).expect("dir").count(), 0);
    }

    #[test]
    fn a_destination_that_is_a_folder_fails_before_any_file_is_replaced() {
        let dir = tempfile::tempdir().expect("tempdir");
        let a = dir.path().join("a.txt");
        let b = dir.path().join("b.txt");
        std::fs::write(&a, b"old").expect("seed");
        std::fs::create_dir(&b).expect("a folder in the way");
        let e = write_all_atomic(&[(a.clone(), b"new".to_vec()), (b.clone(), b"x".to_vec())])
            .expect_err("b is a folder");
        assert!(e.to_string().contains("b.txt"), "{e}");
        assert_eq!(std::fs::read(&a).expect("a"), b"old", "a was replaced");
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .expect("dir")
            .map(|e| e.expect("entry").file_name())
            .collect();
        assert_eq!(names.len(), 2, "a temporary file was left: {names:?}");
    }

    /// The removal itself (which would remove other tests' temporaries too) is tested on the
    /// binary, in `streams::an_interrupted_study_leaves_no_temporary_file_and_exits_130`.
    #[test]
    fn temporaries_are_registered_while_they_live() {
        let registered = |p: &Path| TEMPORARIES.lock().map(|l| l.iter().any(|q| q == p));
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("rows.csv");
        let mut rows = StreamingFile::create(&path, "a,b").expect("create");
        rows.line("1,2").expect("line");
        let temp = rows.temp_path.clone();
        assert!(temp.exists());
        assert_eq!(registered(&temp).ok(), Some(true));
        rows.commit().expect("commit");
        assert_eq!(
            registered(&temp).ok(),
            Some(false),
            "committed files are not"
        );
        let staged = Staged::new(stage(&path, b"x").expect("stage"));
        let staged_path = staged.path.clone();
        assert_eq!(registered(&staged_path).ok(), Some(true));
        drop(staged);
        assert_eq!(
            registered(&staged_path).ok(),
            Some(false),
            "dropped files are not"
        );
        assert!(!staged_path.exists());
    }
}
