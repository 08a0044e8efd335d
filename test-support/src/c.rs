//! Compiling and running C against the project's headers, for the layout tests.

use std::path::Path;
use std::process::{Command, Output};

/// Compiles `src` against the header folder `include` with the system C compiler (`$CC`,
/// else `cc`; C11, every warning an error) into `exe`, runs it, and returns what it
/// printed. Panics with the compiler's message when it does not build, or when it fails.
pub fn compile_and_run(include: &Path, src: &Path, exe: &Path) -> Output {
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let out = Command::new(&cc)
        .args(["-std=c11", "-Wall", "-Wextra", "-Werror", "-I"])
        .arg(include)
        .arg(src)
        .arg("-o")
        .arg(exe)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let run = Command::new(exe).output().unwrap();
    assert!(
        run.status.success(),
        "{} failed: {}",
        src.display(),
        run.status
    );
    run
}
