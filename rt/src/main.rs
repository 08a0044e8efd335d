//! The `slipguard` command line.

mod analyze;
mod cli;

fn main() -> std::process::ExitCode {
    cli::run()
}
