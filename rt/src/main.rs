//! The `slipguard` command line (the commands live in `cli/`; the real-time library in
//! `lib.rs` does not depend on them).

mod cli;

fn main() -> std::process::ExitCode {
    cli::run()
}
