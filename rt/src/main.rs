//! The `slipguard` command line.

mod analyze;
mod cli;
mod gsfs;
mod optimize;
mod plot;
mod scenario;

fn main() -> std::process::ExitCode {
    cli::run()
}
