//! Helpers shared by the command-line tests, and the in-process robot loop.
#![allow(dead_code)]

pub mod robot_loop;

use std::path::PathBuf;
use std::process::Command;

/// The `slipguard` binary under test.
pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_slipguard"))
}

/// A file under `tests/data` of the workspace.
pub fn data(name: &str) -> PathBuf {
    slipguard_test_support::data_file(name)
}

/// A path in this test process's own scratch folder (`suite` keeps test binaries apart).
pub fn tmp(suite: &str, name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("slipguard-{suite}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}
