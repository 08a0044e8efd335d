//! The `slipguard` command line.

mod analyze;
mod cli;
mod gsfs;

fn main() -> std::process::ExitCode {
    cli::run()
}
