//! The `slipguard` command line.

mod analyze;
mod cli;
mod demo;
mod demo_online;
mod gsfs;
mod optimize;
mod plot;
mod scenario;
mod text;

fn main() -> std::process::ExitCode {
    cli::run()
}
