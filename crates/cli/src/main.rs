//! The `rollgrasp` command line; everything happens in the `rollgrasp_cli` library.

fn main() -> std::process::ExitCode {
    rollgrasp_cli::main()
}
