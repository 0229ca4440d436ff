//! The `rollgrasp` command line (CONTRACT section 5). Everything happens in [`cli`].

mod cli;

fn main() -> std::process::ExitCode {
    cli::main()
}
