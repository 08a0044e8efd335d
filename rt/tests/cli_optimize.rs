//! `slipguard scenario` and `slipguard optimize` end to end.

use std::path::{Path, PathBuf};
use std::process::Output;

mod common;

use common::bin;

fn tmp(name: &str) -> PathBuf {
    common::tmp("opt", name)
}

fn scenario(task: &str) -> PathBuf {
    let dir = tmp(task);
    let out = bin()
        .args(["scenario", task, "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    dir
}

fn optimize(dir: &Path, extra: &[&str], out: &Path) -> Output {
    bin()
        .arg("optimize")
        .arg("--grasp")
        .arg(dir.join("grasp.toml"))
        .arg("--trajectory")
        .arg(dir.join("trajectory.csv"))
        .arg("-o")
        .arg(out)
        .args(extra)
        .output()
        .unwrap()
}

#[test]
fn task1_optimizes_and_the_result_analyzes_clean() {
    let dir = scenario("task1");
    let out = tmp("task1_opt.csv");
    let json = tmp("task1_opt.json");
    let o = optimize(&dir, &["--json", json.to_str().unwrap()], &out);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{stdout}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(
        stdout.contains("correction  t = ") && stdout.contains("duration    2 s → 2 s"),
        "{stdout}"
    );
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert!(
        r["first_violation"].is_null()
            && r["limits_ok"] == true
            && r["unresolved"].as_array().unwrap().is_empty()
    );
    assert_eq!(r["duration_before"], r["duration_after"]);
    assert!(!r["corrections"].as_array().unwrap().is_empty());
    // The written file is read back by analyze (joint limits enforced) and is clean.
    let a = bin()
        .arg("analyze")
        .arg("--grasp")
        .arg(dir.join("grasp.toml"))
        .arg("--trajectory")
        .arg(&out)
        .output()
        .unwrap();
    let astdout = String::from_utf8_lossy(&a.stdout);
    assert!(
        a.status.success() && astdout.contains("slip        none predicted"),
        "{astdout}\n{}",
        String::from_utf8_lossy(&a.stderr)
    );
}

#[test]
fn unsaveable_grasp_exits_1_and_writes_no_trajectory() {
    let dir = scenario("task2");
    // A 0.5 kg object in the same weak pinch: no orientation, no speed saves it.
    let g = std::fs::read_to_string(dir.join("grasp.toml"))
        .unwrap()
        .replace("mass = 0.037", "mass = 0.5");
    std::fs::write(dir.join("grasp.toml"), g).unwrap();
    let out = tmp("heavy_opt.csv");
    let o = optimize(&dir, &[], &out);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(1), "{stdout}");
    assert!(
        stdout.contains("unresolved") && stdout.contains("nothing written"),
        "{stdout}"
    );
    assert!(!out.exists() && !out.with_extension("slowed.csv").exists());
}

#[test]
fn orientation_limit_falls_back_to_a_slower_trajectory_and_exits_1() {
    let dir = scenario("task2");
    let out = tmp("slow_opt.csv");
    let o = optimize(&dir, &["--max-angle-deg", "20"], &out);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(1), "{stdout}");
    assert!(stdout.contains("slowed down"), "{stdout}");
    assert!(!out.exists() && out.with_extension("slowed.csv").exists());
}

#[test]
fn bad_optimize_input_exits_2_with_a_clear_message() {
    let dir = scenario("task1");
    // Unknown grasp field.
    let g = std::fs::read_to_string(dir.join("grasp.toml"))
        .unwrap()
        .replace("[gsfs]", "[gsfs]\nfriction = 1");
    let bad = tmp("bad_grasp.toml");
    std::fs::write(&bad, g).unwrap();
    let o = bin()
        .arg("optimize")
        .arg("--grasp")
        .arg(&bad)
        .arg("--trajectory")
        .arg(dir.join("trajectory.csv"))
        .arg("-o")
        .arg(tmp("x.csv"))
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        o.status.code() == Some(2) && e.contains("friction") && e.contains("bad_grasp.toml"),
        "{e}"
    );
    // Non-uniform time.
    let t = std::fs::read_to_string(dir.join("trajectory.csv"))
        .unwrap()
        .replacen("\n0.003,", "\n0.0031,", 1);
    let badt = tmp("bad_time.csv");
    std::fs::write(&badt, t).unwrap();
    let o = bin()
        .arg("optimize")
        .arg("--grasp")
        .arg(dir.join("grasp.toml"))
        .arg("--trajectory")
        .arg(&badt)
        .arg("-o")
        .arg(tmp("y.csv"))
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        o.status.code() == Some(2) && e.contains("line 5") && e.contains("non-uniform"),
        "{e}"
    );
    // A bad option value.
    let o = optimize(&dir, &["--limit-factor", "1.5"], &tmp("z.csv"));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        o.status.code() == Some(2) && e.contains("--limit-factor"),
        "{e}"
    );
}

#[test]
fn plots_are_written_as_png_and_svg() {
    let dir = scenario("task1");
    for ext in ["png", "svg"] {
        let fig = tmp(&format!("fig.{ext}"));
        let o = optimize(
            &dir,
            &["--plot", fig.to_str().unwrap()],
            &tmp(&format!("o_{ext}.csv")),
        );
        assert_eq!(
            o.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
        let bytes = std::fs::read(&fig).unwrap();
        assert!(bytes.len() > 50_000, "{ext}: {} bytes", bytes.len());
        match ext {
            "png" => assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n"),
            _ => assert!(String::from_utf8_lossy(&bytes[..200]).contains("<svg")),
        }
    }
    let a = bin()
        .arg("analyze")
        .arg("--grasp")
        .arg(dir.join("grasp.toml"))
        .arg("--trajectory")
        .arg(dir.join("trajectory.csv"))
        .arg("--plot")
        .arg(tmp("a.gif"))
        .output()
        .unwrap();
    assert_eq!(a.status.code(), Some(2));
}

#[test]
fn demo_runs_the_main_job_and_reports_clean() {
    let o = bin().arg("demo").output().unwrap();
    let s = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{s}");
    assert!(
        s.contains("slip predicted   0.8")
            && s.contains("corrected")
            && s.contains("result           clean"),
        "{s}"
    );
    let o = bin().args(["demo", "task3"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn unreachable_cartesian_input_exits_2_naming_the_line() {
    let dir = scenario("task1");
    let mut s = String::from("t,x,y,z,qw,qx,qy,qz\n");
    for i in 0..10 {
        let x = if i == 6 { 2.5 } else { 0.4 };
        s += &format!(
            "{},{x},0,0.5,0,0.9238795325112867,-0.3826834323650898,0\n",
            i as f64 * 0.001
        );
    }
    let t = tmp("far.csv");
    std::fs::write(&t, s).unwrap();
    let o = bin()
        .arg("optimize")
        .arg("--grasp")
        .arg(dir.join("grasp.toml"))
        .arg("--trajectory")
        .arg(&t)
        .arg("-o")
        .arg(tmp("far_out.csv"))
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        o.status.code() == Some(2)
            && e.contains("far.csv")
            && e.contains("line 8")
            && e.contains("not reachable"),
        "{e}"
    );
}
