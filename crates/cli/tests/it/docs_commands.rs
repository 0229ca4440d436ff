//! Every shell command of README.md and docs/guide.md runs as written and prints something:
//! the documentation is what the tool does. Each file's `sh` blocks run in order in one fresh
//! folder (where `fixtures` is the repository's), with the built `rollgrasp` first on `PATH`,
//! under `bash -o pipefail` so that a pipeline fails when any part fails. `cargo` and `pip`
//! lines (the build, the test suite and the Python install, CI's own steps) are left out.

use crate::common::root;
use std::process::Command;

/// The commands of `text`'s `sh` blocks, continuation lines joined.
fn commands(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut inside = false;
    let mut pending = String::new();
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            inside = !inside && line.trim_start().trim_start_matches('`').trim() == "sh";
            continue;
        }
        if !inside {
            continue;
        }
        let line = line.trim_end();
        if let Some(head) = line.strip_suffix('\\') {
            pending += head;
            pending.push(' ');
            continue;
        }
        pending += line;
        let command = std::mem::take(&mut pending);
        let command = command.trim();
        // `cargo` builds and tests the workspace itself and `pip` installs the Python module:
        // both are CI's own steps (the Python suite runs the README's Python example).
        let skipped = ["cargo ", "pip ", "python"];
        if !command.is_empty()
            && !skipped.iter().any(|s| command.starts_with(s))
            && !command.starts_with('#')
        {
            out.push(command.to_string());
        }
    }
    out
}

#[test]
fn the_block_parser_joins_continuations_and_skips_cargo() {
    let text = "x\n```sh\ncargo test\npip install .\na \\\n  | b\n```\n```ron\nnot sh\n```\n";
    assert_eq!(commands(text), ["a    | b"]);
}

#[test]
fn every_documented_command_runs_and_prints() {
    let binary = std::path::PathBuf::from(env!("CARGO_BIN_EXE_rollgrasp"));
    let bin_dir = binary.parent().expect("the binary's folder");
    let path = format!(
        "{}:{}",
        bin_dir.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    for doc in ["README.md", "docs/guide.md"] {
        let text = std::fs::read_to_string(root().join(doc)).expect("doc");
        let commands = commands(&text);
        assert!(!commands.is_empty(), "{doc} has no commands");
        let dir = tempfile::tempdir().expect("tempdir");
        std::os::unix::fs::symlink(root().join("fixtures"), dir.path().join("fixtures"))
            .expect("symlink");
        for command in commands {
            let out = Command::new("bash")
                .args(["-o", "pipefail", "-c", &command])
                .current_dir(dir.path())
                .env("PATH", &path)
                .output()
                .expect("bash runs");
            assert!(
                out.status.success(),
                "{doc}: `{command}` failed: {}",
                String::from_utf8_lossy(&out.stderr)
            );
            assert!(
                !out.stdout.is_empty(),
                "{doc}: `{command}` printed nothing; stderr: {}",
                String::from_utf8_lossy(&out.stderr)
            );
        }
    }
}
