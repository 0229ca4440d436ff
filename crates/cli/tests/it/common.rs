//! What every test of the built binary shares: where the repository and its fixtures are, and
//! how the binary is run and its output read.

use serde_json::Value;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

/// The repository's root; the binary runs there, so `fixtures/...` paths work as in the docs.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The absolute path of `fixtures/<name>`.
pub fn fixture(name: &str) -> PathBuf {
    root().join("fixtures").join(name)
}

/// The `rollgrasp` binary with `args`, run from the repository root without input.
pub fn rollgrasp(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rollgrasp"))
        .args(args)
        .current_dir(root())
        .stdin(Stdio::null())
        .output()
        .expect("the binary runs")
}

/// The `rollgrasp` binary with `args`, run from the repository root with `input` on stdin.
pub fn rollgrasp_with_stdin(args: &[&str], input: &str) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_rollgrasp"))
        .args(args)
        .current_dir(root())
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawns");
    child
        .stdin
        .take()
        .expect("stdin")
        .write_all(input.as_bytes())
        .expect("writes");
    child.wait_with_output().expect("finishes")
}

/// The exit code (the process exited normally, not by a signal).
pub fn code(out: &Output) -> i32 {
    out.status.code().expect("exited normally, not by a signal")
}

/// Standard error as text.
pub fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// The process exited with one of `codes`; the message shows its stderr.
pub fn assert_exit(out: &Output, codes: &[i32]) {
    assert!(
        out.status.code().is_some_and(|c| codes.contains(&c)),
        "exit {:?}, expected one of {codes:?}; stderr: {}",
        out.status.code(),
        stderr(out)
    );
}

/// Standard output as one JSON document, whatever the exit code.
pub fn stdout_json(out: &Output) -> Value {
    serde_json::from_slice(&out.stdout)
        .unwrap_or_else(|e| panic!("stdout is not JSON ({e}); stderr: {}", stderr(out)))
}

/// Standard output as one JSON document of a command that succeeded.
pub fn json(out: &Output) -> Value {
    assert_eq!(code(out), 0, "{}", stderr(out));
    stdout_json(out)
}

/// The names of the entries of `dir`; none when it does not exist.
pub fn files_in(dir: &Path) -> Vec<String> {
    match std::fs::read_dir(dir) {
        Ok(entries) => entries
            .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
            .collect(),
        Err(_) => Vec::new(),
    }
}
