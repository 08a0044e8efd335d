//! The Python example client (`rt/python/client.py`, iceoryx2 from PyPI) exchanges messages
//! with the Rust sidecar: it publishes joint states and lookaheads, and reads `Corrected`
//! and `Status` back.
//!
//! The interpreter is `$SLIPGUARD_PYTHON` (`.ci/run` creates a virtual environment with
//! `iceoryx2` and sets it, together with `SLIPGUARD_REQUIRE_PYTHON=1`, so that in CI this
//! test cannot be skipped). Without it, `python3` is used if it can import `iceoryx2`;
//! otherwise the test says so and does nothing.

mod common;

use std::process::{Command, Stdio};

use common::{bin, data};

fn python() -> Option<String> {
    if let Ok(p) = std::env::var("SLIPGUARD_PYTHON") {
        return Some(p);
    }
    let ok = Command::new("python3")
        .args(["-c", "import iceoryx2"])
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    ok.then(|| "python3".to_string())
}

#[test]
fn python_client_talks_to_the_rust_sidecar() {
    let Some(py) = python() else {
        assert!(
            std::env::var("SLIPGUARD_REQUIRE_PYTHON").is_err(),
            "SLIPGUARD_REQUIRE_PYTHON is set but no Python with iceoryx2 was found"
        );
        eprintln!("skipped: no Python with the iceoryx2 package (set SLIPGUARD_PYTHON)");
        return;
    };
    let prefix = format!("slipguard_py_{}", std::process::id());
    let mut sidecar = bin()
        .args(["sidecar", "--quiet", "--prefix", &prefix, "--grasp"])
        .arg(data("task1_cube.toml"))
        .stdin(Stdio::null())
        .spawn()
        .unwrap();
    let script = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("python/client.py");
    let out = Command::new(&py)
        .arg(&script)
        .args(["--prefix", &prefix, "--cycles", "300"])
        .output()
        .unwrap();
    let alive = sidecar.try_wait().unwrap().is_none();
    let _ = sidecar.kill();
    let _ = sidecar.wait();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "client failed: {}\n{text}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(alive, "the sidecar died");
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["ok"], true);
    assert!(v["states"]["OK"].as_u64().unwrap() > 0, "{v}");
    assert!(v["corrected_matching_plan"].as_u64().unwrap() > 0, "{v}");
    assert_eq!(v["last_status"]["rejected_inputs"], 0, "{v}");
    // Layout version 2's field, read through the Python module: a robot holding still is
    // never slowed down, so it runs on the plan clock.
    assert_eq!(v["last_status"]["lag_ns"], 0, "{v}");
    assert_eq!(v["last_status"]["version"], 2, "{v}");
    assert_eq!(v["last_corrected"]["lag_ns"], 0, "{v}");
    println!("{text}");
}
