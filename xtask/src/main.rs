//! `cargo xtask <task>`: see the library documentation for the tasks.

use std::process::ExitCode;

const USAGE: &str = "usage: cargo xtask fixtures [--check]
       cargo xtask layers
       cargo xtask proptest [--cases N]";

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    match args.as_slice() {
        ["fixtures"] => fixtures(false),
        ["fixtures", "--check"] => fixtures(true),
        ["layers"] => layers(),
        ["proptest"] => proptest(None),
        ["proptest", "--cases", n] => match n.parse::<u32>() {
            Ok(n) if n > 0 => proptest(Some(n)),
            _ => usage(&format!("--cases needs a positive whole number, got {n:?}")),
        },
        ["help" | "--help" | "-h"] => {
            println!("{USAGE}");
            ExitCode::SUCCESS
        }
        _ => usage(&format!("unknown arguments {args:?}")),
    }
}

fn usage(message: &str) -> ExitCode {
    eprintln!("error: {message}\n{USAGE}");
    ExitCode::from(2)
}

fn fixtures(check: bool) -> ExitCode {
    let root = xtask::workspace_root();
    let result = if check {
        xtask::fixtures::check(&root).map(|n| format!("fixtures are up to date ({n} files)"))
    } else {
        xtask::fixtures::write(&root).map(|n| format!("wrote {n} fixture files"))
    };
    match result {
        Ok(message) => {
            eprintln!("{message}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn layers() -> ExitCode {
    match xtask::layers::check(&xtask::workspace_root()) {
        Ok(summary) => {
            eprint!("{summary}");
            eprintln!("the dependencies match the layers of docs/architecture.md");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprint!("error: {e}");
            if !e.to_string().ends_with('\n') {
                eprintln!();
            }
            ExitCode::FAILURE
        }
    }
}

fn proptest(cases: Option<u32>) -> ExitCode {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let mut command = std::process::Command::new(cargo);
    command.current_dir(xtask::workspace_root()).args([
        // The dev profile is optimized (root Cargo.toml), and `--workspace` resolves the same
        // features as `cargo test --workspace`, so the suite reuses the test build instead of
        // compiling the tree again. The filter selects the suite, which lives in the
        // kinematics crate's `it` binary; the other crates' `it` binaries run nothing.
        "test",
        "--workspace",
        "--test",
        "it",
        "--",
        "eq10::",
    ]);
    if let Some(n) = cases {
        command.env("PROPTEST_CASES", n.to_string());
    }
    match command.status() {
        Ok(status) if status.success() => ExitCode::SUCCESS,
        // Pass the suite's failure code through; a signal (no code) is a failure too.
        Ok(status) => ExitCode::from(
            status
                .code()
                .and_then(|c| u8::try_from(c).ok())
                .filter(|&c| c != 0)
                .unwrap_or(1),
        ),
        Err(e) => {
            eprintln!("error: cannot run cargo: {e}");
            ExitCode::FAILURE
        }
    }
}
