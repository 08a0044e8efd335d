//! What the tests of the robot-side library share: the workspace's binaries and library,
//! a scratch folder, child processes killed when dropped, a sidecar.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// The workspace's target folder for this profile (`target/release`).
pub fn target_dir() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    exe.parent().and_then(Path::parent).unwrap().to_path_buf()
}

pub fn sidecar_bin() -> PathBuf {
    let p = target_dir().join("slipguard");
    assert!(
        p.exists(),
        "{} is missing: run the workspace's tests (cargo test --workspace)",
        p.display()
    );
    p
}

/// The shared library. `cargo test` builds this package's library only as an rlib, so the
/// test asks cargo for the cdylib (a no-op when it is up to date).
pub fn library() -> PathBuf {
    static BUILT: std::sync::Once = std::sync::Once::new();
    BUILT.call_once(|| {
        let release = target_dir().ends_with("release");
        let mut c = Command::new(env!("CARGO"));
        c.args(["build", "--quiet", "-p", "slipguard-capi", "--lib"])
            .current_dir(env!("CARGO_MANIFEST_DIR"));
        if release {
            c.arg("--release");
        }
        let st = c.status().unwrap();
        assert!(st.success(), "cargo build -p slipguard-capi: {st}");
    });
    let p = target_dir().join("libslipguard_robot.so");
    assert!(p.exists(), "{} is missing", p.display());
    p
}

pub fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("slipguard-capi-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

pub use slipguard_test_support::Proc;

pub fn sidecar(prefix: &str, grasp: &Path) -> Proc {
    Proc(
        Command::new(sidecar_bin())
            .args(["sidecar", "--quiet", "--prefix", prefix, "--grasp"])
            .arg(grasp)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .spawn()
            .unwrap(),
    )
}

/// The joint positions (rad) of a joint CSV a robot loop logged (`t,q1..qN[,dq..,ddq..]`,
/// N = 6 or 7): one row per cycle, in 7 slots (a 6-joint arm's seventh 0).
pub fn read_joint_log(path: &Path) -> Vec<[f64; 7]> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let head = lines.next().unwrap_or_default();
    let dof = head
        .split(',')
        .filter(|h| h.trim().starts_with('q'))
        .count();
    assert!(
        dof == 6 || dof == 7,
        "{}: line 1: expected 6 or 7 q columns, found `{head}`",
        path.display()
    );
    lines
        .map(|l| {
            let v: Vec<f64> = l.split(',').skip(1).map(|x| x.parse().unwrap()).collect();
            std::array::from_fn(|k| if k < dof { v[k] } else { 0.0 })
        })
        .collect()
}

/// `slipguard analyze`'s worst margin of `traj` on `grasp`, re-analysed from scratch.
pub fn analyze(grasp: &Path, traj: &Path) -> f64 {
    let json = traj.with_extension("report.json");
    let out = Command::new(sidecar_bin())
        .args(["analyze", "--grasp"])
        .arg(grasp)
        .arg("--trajectory")
        .arg(traj)
        .arg("--json")
        .arg(&json)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "analyze {}: {}",
        traj.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    r["min_margin"].as_f64().unwrap()
}
