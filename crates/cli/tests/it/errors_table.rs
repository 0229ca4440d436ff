//! Every row of `docs/errors.md` run against the built binary: the documented exit status, the
//! documented words on stderr, and nothing written into the output folder. The table is parsed
//! from the document itself, so the document and the program cannot drift apart.

use crate::common::{files_in, root};
use std::process::{Command, Output, Stdio};
use std::sync::mpsc;
use std::time::Duration;

/// No bad input may hang the program; a row that runs this long has failed.
const TIMEOUT: Duration = Duration::from_secs(300);

/// The folder the table's `B/` stands for, relative to the repository root.
const BAD_INPUTS: &str = "crates/cli/tests/bad_inputs/";

/// One row of the table.
#[derive(Debug)]
struct Row {
    case: String,
    input: String,
    command: String,
    exit: i32,
    message: String,
}

/// The text of a code span: `` `x` `` or ``` `` x `` ``` (the latter when `x` holds backticks).
fn code_span(cell: &str) -> Option<String> {
    let cell = cell.trim();
    if let Some(inner) = cell.strip_prefix("``").and_then(|c| c.strip_suffix("``")) {
        return Some(inner.trim().to_string());
    }
    let inner = cell.strip_prefix('`')?.strip_suffix('`')?;
    (!inner.contains('`')).then(|| inner.to_string())
}

/// The rows of the table whose header starts with `| case |`.
fn rows(doc: &str) -> Vec<Row> {
    let mut lines = doc.lines().skip_while(|l| !l.starts_with("| case |"));
    let header = lines.next().expect("docs/errors.md has a `| case |` table");
    assert_eq!(
        header, "| case | input | command | exit | message contains |",
        "the table's columns changed; update this test"
    );
    lines
        .skip(1) // the |---| line
        .take_while(|l| l.starts_with('|'))
        .map(|line| {
            // Cells are separated by " | "; a message may contain a bare `|` only inside its
            // code span, which the five-way split keeps whole because it splits from the left.
            let inner = line
                .strip_prefix("| ")
                .and_then(|l| l.strip_suffix(" |"))
                .unwrap_or_else(|| panic!("malformed row: {line}"));
            let cells: Vec<&str> = inner.splitn(5, " | ").collect();
            assert_eq!(cells.len(), 5, "row needs 5 cells: {line}");
            Row {
                case: cells[0].trim().to_string(),
                input: cells[1].trim().to_string(),
                command: code_span(cells[2])
                    .unwrap_or_else(|| panic!("command is not a code span: {line}")),
                exit: cells[3]
                    .trim()
                    .parse()
                    .unwrap_or_else(|e| panic!("exit is not a number ({e}): {line}")),
                message: code_span(cells[4])
                    .unwrap_or_else(|| panic!("message is not a code span: {line}")),
            }
        })
        .collect()
}

/// The stand-in for "stdout closed" in [`run`]'s `stdout`.
const CLOSED: &str = ">&-";

/// Runs `args` from the repository root with `stdin` (a file relative to the root) as its
/// standard input, or none, and `stdout` (a file) as its standard output when given, giving
/// up after [`TIMEOUT`].
fn run(args: Vec<String>, stdin: Option<String>, stdout: Option<String>, case: &str) -> Output {
    let (send, receive) = mpsc::channel();
    std::thread::spawn(move || {
        let input = match &stdin {
            Some(file) => std::fs::File::open(root().join(file))
                .map(Stdio::from)
                .unwrap_or_else(|e| panic!("stdin file {file}: {e}")),
            None => Stdio::null(),
        };
        let mut command = Command::new(env!("CARGO_BIN_EXE_rollgrasp"));
        command.args(&args).stdin(input).current_dir(root());
        if let Some(file) = &stdout {
            let closed = file == CLOSED;
            let file = if closed { "/dev/null" } else { file.as_str() };
            let sink = std::fs::OpenOptions::new()
                .read(closed)
                .write(true)
                .open(file)
                .unwrap_or_else(|e| panic!("stdout file {file}: {e}"));
            command.stdout(sink);
        }
        let out = command.output();
        let _ = send.send(out);
    });
    receive
        .recv_timeout(TIMEOUT)
        .unwrap_or_else(|_| panic!("{case}: no answer within {TIMEOUT:?} (a hang)"))
        .expect("the binary starts")
}

fn doc() -> String {
    std::fs::read_to_string(root().join("docs/errors.md")).expect("docs/errors.md")
}

#[test]
fn every_documented_bad_input_gives_the_documented_exit_status_and_message() {
    let rows = rows(&doc());
    assert!(rows.len() >= 30, "only {} rows found", rows.len());
    let mut failures = Vec::new();
    for row in &rows {
        let out_dir = tempfile::tempdir().expect("tempdir");
        let out = out_dir.path().join("out");
        // `< FILE` at the end of a command feeds FILE to its stdin (for `track`).
        // `> FILE` at the end sends stdout there (`/dev/full`: a result that cannot be written).
        // `>&-` at the end closes stdout: the binary then finds `/dev/null` open for reading
        // and writing on descriptor 1, as Rust's runtime leaves a closed descriptor.
        let (command, stdout) = match row.command.split_once(" > ") {
            _ if row.command.ends_with(" >&-") => (
                row.command.trim_end_matches(" >&-").to_string(),
                Some(CLOSED.to_string()),
            ),
            Some((command, file)) => (command.to_string(), Some(file.trim().to_string())),
            None => (row.command.clone(), None),
        };
        let (command, stdin) = match command.split_once(" < ") {
            Some((command, file)) => (command, Some(file.trim().replace("B/", BAD_INPUTS))),
            None => (command.as_str(), None),
        };
        let args: Vec<String> = command
            .split_whitespace()
            .map(|w| {
                let w = w.replace("B/", BAD_INPUTS);
                if w == "OUT" {
                    out.display().to_string()
                } else {
                    w
                }
            })
            .collect();
        assert_eq!(
            args[0], "rollgrasp",
            "{}: commands start with rollgrasp",
            row.case
        );
        // An input that says `OUT` is being written by another command: this test holds the
        // folder's lock, as that command would, while the row's command runs.
        let _held = row
            .input
            .contains("another command writing into `OUT`")
            .then(|| {
                std::fs::create_dir_all(&out).expect("OUT");
                let folder = std::fs::File::open(&out).expect("OUT opens");
                folder.lock().expect("OUT locks");
                folder
            });
        let output = run(args[1..].to_vec(), stdin, stdout, &row.case);
        let stderr = String::from_utf8_lossy(&output.stderr);
        let code = output.status.code();
        if code != Some(row.exit) {
            failures.push(format!(
                "{}: exit {code:?}, documented {}; stderr: {stderr}",
                row.case, row.exit
            ));
            continue;
        }
        if !stderr.contains(&row.message) {
            failures.push(format!(
                "{}: stderr lacks `{}`; it says: {stderr}",
                row.case, row.message
            ));
        }
        if stderr.contains("panicked") {
            failures.push(format!("{}: panicked: {stderr}", row.case));
        }
        if row.exit == 1 {
            // The message is one `error:` line, not a panic or a backtrace.
            if !stderr.starts_with("error: ") || stderr.contains("panicked") {
                failures.push(format!("{}: not a plain error message: {stderr}", row.case));
            }
            let left = files_in(&out);
            if !left.is_empty() {
                failures.push(format!("{}: left files behind in OUT: {left:?}", row.case));
            }
            // A folder the command created for its output goes again when it fails.
            if _held.is_none() && out.exists() {
                failures.push(format!("{}: left an empty OUT folder behind", row.case));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn every_bad_input_file_is_in_the_table_and_every_named_file_exists() {
    let doc = doc();
    let rows = rows(&doc);
    let dir = root().join(BAD_INPUTS);
    for name in files_in(&dir) {
        assert!(
            rows.iter()
                .any(|r| r.command.contains(&format!("B/{name}"))),
            "{name} in {BAD_INPUTS} is used by no row of docs/errors.md"
        );
    }
    for row in &rows {
        for word in row.command.split_whitespace() {
            let Some(name) = word.strip_prefix("B/") else {
                continue;
            };
            // The rows about missing files name files that must stay missing.
            let missing = row.case.starts_with("missing") && row.case.ends_with("file");
            assert_eq!(
                dir.join(name).exists(),
                !missing,
                "{}: {name} should {}exist",
                row.case,
                if missing { "not " } else { "" }
            );
        }
    }
}

#[test]
fn the_table_parser_reads_both_kinds_of_code_span() {
    assert_eq!(code_span(" `a b` ").as_deref(), Some("a b"));
    assert_eq!(code_span("`` a `b` c ``").as_deref(), Some("a `b` c"));
    assert_eq!(code_span("plain"), None);
    let table = "| case | input | command | exit | message contains |\n|---|---|---|---|---|\n| x | y | `rollgrasp z` | 2 | `` m `n` `` |\n\nafter";
    let rows = rows(table);
    assert_eq!(rows.len(), 1);
    assert_eq!(rows[0].exit, 2);
    assert_eq!(rows[0].command, "rollgrasp z");
    assert_eq!(rows[0].message, "m `n`");
}
