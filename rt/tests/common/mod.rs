//! Helpers shared by the command-line tests, and the in-process robot loop.
#![allow(dead_code)]

pub mod robot_loop;

use std::path::PathBuf;
use std::process::Command;

/// The lock of the tests of one test binary that must run one at a time (each measures its
/// own processes' timing on the machine's two cores, or counts shared-memory files the
/// others' would change): hold its guard for the test's length.
pub fn one_at_a_time() -> std::sync::MutexGuard<'static, ()> {
    static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());
    ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner())
}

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
