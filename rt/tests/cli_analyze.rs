//! `slipguard analyze` end to end: the binary on real files, good and bad.

use std::path::PathBuf;
use std::process::Output;

mod common;

use common::{bin, data};

fn tmp(name: &str) -> PathBuf {
    common::tmp("cli", name)
}

const READY: [f64; 7] = [
    0.0,
    -std::f64::consts::FRAC_PI_4,
    0.0,
    -3.0 * std::f64::consts::FRAC_PI_4,
    0.0,
    std::f64::consts::FRAC_PI_2,
    std::f64::consts::FRAC_PI_4,
];

/// A joint CSV: the ready pose with joint 1 turning by `amp` rad over one second along a
/// quintic (zero velocity and acceleration at both ends).
fn swing_csv(n: usize, amp: f64) -> String {
    let mut s = String::from("t,q1,q2,q3,q4,q5,q6,q7\n");
    for i in 0..n {
        let t = i as f64 * 0.001;
        let mut q = READY;
        q[0] += amp * t * t * t * (10.0 - 15.0 * t + 6.0 * t * t);
        let q: Vec<String> = q.iter().map(|v| v.to_string()).collect();
        s += &format!("{t},{}\n", q.join(","));
    }
    s
}

/// The built-in scenario `task` written into the scratch folder `tag`.
fn scenario_in(task: &str, tag: &str) -> PathBuf {
    let dir = tmp(tag);
    let s = bin()
        .args(["scenario", task, "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(s.status.success(), "{}", String::from_utf8_lossy(&s.stderr));
    dir
}

/// The JSON report `analyze` wrote to `json`, after checking that it succeeded.
fn report_of(out: &Output, json: &std::path::Path) -> serde_json::Value {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_str(&std::fs::read_to_string(json).unwrap()).unwrap()
}

fn analyze(traj_text: &str, name: &str) -> Output {
    let traj = tmp(name);
    std::fs::write(&traj, traj_text).unwrap();
    bin()
        .args(["analyze", "--grasp"])
        .arg(data("task1_cube.toml"))
        .arg("--trajectory")
        .arg(&traj)
        .output()
        .unwrap()
}

fn expect_bad_input(out: &Output, needles: &[&str]) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "stderr: {err}");
    for n in needles {
        assert!(err.contains(n), "`{n}` not in: {err}");
    }
}

#[test]
fn analyze_writes_the_report_series() {
    let traj = tmp("swing.csv");
    std::fs::write(&traj, swing_csv(1001, 0.5)).unwrap();
    let json = tmp("swing.json");
    let out = bin()
        .args(["analyze", "--grasp"])
        .arg(data("task1_cube.toml"))
        .arg("--trajectory")
        .arg(&traj)
        .arg("--json")
        .arg(&json)
        .output()
        .unwrap();
    let r = report_of(&out, &json);
    assert_eq!(r["version"], 1);
    assert_eq!(r["samples"], 1001);
    assert_eq!(r["dt"].as_f64().unwrap(), 0.001);
    let s = &r["series"];
    for k in ["t", "pose", "velocity", "wrench"] {
        assert_eq!(s[k].as_array().unwrap().len(), 1001, "{k}");
    }
    // A slow quarter turn: margins everywhere, all inside, no violation.
    assert_eq!(s["margin"].as_array().unwrap().len(), 1001);
    assert!(
        r["min_margin"].as_f64().unwrap() < -0.2,
        "{}",
        r["min_margin"]
    );
    assert!(r["first_violation"].is_null() && r["violations"].as_array().unwrap().is_empty());
    assert_eq!(r["facets"], 108);
    // At t = 0 the arm is at rest in the ready pose: the cube (level, B z up) needs its
    // weight. The finite-difference end stencils leave an O(dt²) acceleration (~1e-4 rad/s²
    // here), hence 1e-5 N.
    let w0: Vec<f64> = s["wrench"][0]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    let mg = 0.037 * 9.81;
    assert!(
        (w0[5] - mg).abs() < 1e-9 && w0[..5].iter().all(|x| x.abs() < 1e-5),
        "{w0:?}"
    );
    // Pose is [qw, qx, qy, qz, x, y, z] of B: 0.1284 m below the flange at the ready pose.
    let p0: Vec<f64> = s["pose"][0]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert!(
        (p0[6] - (0.5902820523028393 - 0.1284)).abs() < 1e-12,
        "{p0:?}"
    );
    // Mid-swing the base joint turns at 15/8 · 0.5 rad/s about the world z, which is z_B.
    let v: Vec<f64> = s["velocity"][500]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert!(
        (v[2] - 15.0 / 8.0 * 0.5).abs() < 1e-5 && v[0].abs() < 1e-9 && v[1].abs() < 1e-9,
        "{v:?}"
    );
}

#[test]
fn missing_column_exits_2_naming_it() {
    let text = swing_csv(10, 0.1).replace("t,q1,q2,q3,q4,q5,q6,q7", "t,q1,q2,q3,q4,q5,q6,x7");
    expect_bad_input(
        &analyze(&text, "missing.csv"),
        &["missing.csv", "line 1", "`x7`", "`q7`"],
    );
}

#[test]
fn time_going_back_exits_2_with_the_line() {
    let text = swing_csv(10, 0.1).replace("\n0.005,", "\n0.0035,");
    expect_bad_input(
        &analyze(&text, "time.csv"),
        &["time.csv", "line 7", "`t`", "time must increase"],
    );
}

#[test]
fn nan_exits_2_with_line_and_column() {
    let mut lines: Vec<String> = swing_csv(10, 0.1).lines().map(String::from).collect();
    let mut f: Vec<String> = lines[4].split(',').map(String::from).collect();
    f[6] = "nan".into();
    lines[4] = f.join(",");
    expect_bad_input(
        &analyze(&(lines.join("\n") + "\n"), "nan.csv"),
        &["nan.csv", "line 5", "`q6`", "finite"],
    );
}

#[test]
fn joint_past_its_limit_exits_2_and_is_not_clamped() {
    // Joint 1 swings by 3.5 rad from 0: past its 2.8973 rad limit near the end.
    let out = analyze(&swing_csv(1001, 3.5), "limit.csv");
    expect_bad_input(&out, &["limit.csv", "`q1`", "above the upper limit 2.8973"]);
}

#[test]
fn unknown_grasp_key_exits_2_naming_it() {
    let g = tmp("bad_grasp.toml");
    let text = std::fs::read_to_string(data("task1_cube.toml"))
        .unwrap()
        .replace("edges = 8", "edges = 8\nsides = 4");
    std::fs::write(&g, text).unwrap();
    let traj = tmp("ok.csv");
    std::fs::write(&traj, swing_csv(10, 0.1)).unwrap();
    let out = bin()
        .args(["analyze", "--grasp"])
        .arg(&g)
        .arg("--trajectory")
        .arg(&traj)
        .output()
        .unwrap();
    expect_bad_input(&out, &["bad_grasp.toml", "sides"]);
}

#[test]
fn missing_file_exits_2() {
    let out = bin()
        .args([
            "analyze",
            "--grasp",
            "/nonexistent/g.toml",
            "--trajectory",
            "/nonexistent/t.csv",
        ])
        .output()
        .unwrap();
    expect_bad_input(&out, &["/nonexistent/g.toml"]);
}

/// A Cartesian CSV: the flange at the ready pose (pointing down), moving 0.3 m along x in
/// 0.6 s on a quintic (peak acceleration 5.77·0.3/0.36 = 4.8 m/s², about 0.49 g).
fn lateral_csv() -> String {
    // Ready-pose flange orientation (reference: R = [[c, −c, 0], [−c, −c, 0], [0, 0, −1]]).
    let q = [0.0, 0.9238795325112867, -0.3826834323650898, 0.0];
    let mut s = String::from("t,x,y,z,qw,qx,qy,qz\n");
    for i in 0..=600 {
        let t = i as f64 * 0.001;
        let u = t / 0.6;
        let x = 0.3069 + 0.3 * u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
        s += &format!("{t},{x},0,0.59,{},{},{},{}\n", q[0], q[1], q[2], q[3]);
    }
    s
}

#[test]
fn sharp_lateral_move_predicts_slip_where_acceleration_peaks() {
    let traj = tmp("lateral.csv");
    std::fs::write(&traj, lateral_csv()).unwrap();
    let json = tmp("lateral.json");
    let out = bin()
        .args(["analyze", "--grasp"])
        .arg(data("task1_cube.toml"))
        .arg("--trajectory")
        .arg(&traj)
        .arg("--json")
        .arg(&json)
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("slip        predicted"), "{stdout}");
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let v = r["violations"].as_array().unwrap();
    // Acceleration and deceleration phases: two slips, peaks at u = 0.5 ∓ √3/6 (t ≈ 0.127 s,
    // 0.473 s); the middle of the move (no acceleration) is safe.
    assert_eq!(v.len(), 2, "{v:?}");
    let peak = |k: usize| v[k]["worst_t"].as_f64().unwrap();
    assert!(
        (peak(0) - 0.6 * (0.5 - 3f64.sqrt() / 6.0)).abs() < 0.01,
        "{}",
        peak(0)
    );
    assert!(
        (peak(1) - 0.6 * (0.5 + 3f64.sqrt() / 6.0)).abs() < 0.01,
        "{}",
        peak(1)
    );
    assert!(r["first_violation"].as_f64().unwrap() < peak(0));
    assert!(r["min_margin"].as_f64().unwrap() > 0.0);
}

#[test]
fn gsfs_command_stores_what_analyze_reads() {
    let g = tmp("task2.json");
    let out = bin()
        .arg("gsfs")
        .arg(data("task2_pinch.toml"))
        .arg("-o")
        .arg(&g)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains("facets      36")
            && stdout.contains("quality")
            && stdout.contains("build time"),
        "{stdout}"
    );
    let stored: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&g).unwrap()).unwrap();
    assert_eq!(stored["version"], 1);
    assert_eq!(stored["a"].as_array().unwrap().len(), 36);
    // analyze with the stored GSFS gives the same margins as with one built on the fly.
    let traj = tmp("swing2.csv");
    std::fs::write(&traj, swing_csv(200, 0.2)).unwrap();
    let (j1, j2) = (tmp("m1.json"), tmp("m2.json"));
    for (j, extra) in [(&j1, None), (&j2, Some(&g))] {
        let mut c = bin();
        c.args(["analyze", "--grasp"])
            .arg(data("task2_pinch.toml"))
            .arg("--trajectory")
            .arg(&traj)
            .arg("--json")
            .arg(j);
        if let Some(g) = extra {
            c.arg("--gsfs").arg(g);
        }
        assert!(c.output().unwrap().status.success());
    }
    let m = |p: &PathBuf| -> serde_json::Value {
        serde_json::from_str::<serde_json::Value>(&std::fs::read_to_string(p).unwrap()).unwrap()["series"]["margin"].clone()
    };
    assert_eq!(m(&j1), m(&j2));
}

#[test]
fn corrupt_gsfs_file_exits_2() {
    let g = tmp("bad_gsfs.json");
    std::fs::write(&g, r#"{"version": 1, "torque_scale": 0.02, "a": [[1,0,0,0,0,0.5]], "b": [1], "equalities": {"a": [], "b": []}, "vertices": 3}"#).unwrap();
    let traj = tmp("ok2.csv");
    std::fs::write(&traj, swing_csv(10, 0.1)).unwrap();
    let out = bin()
        .args(["analyze", "--grasp"])
        .arg(data("task1_cube.toml"))
        .arg("--trajectory")
        .arg(&traj)
        .arg("--gsfs")
        .arg(&g)
        .output()
        .unwrap();
    expect_bad_input(&out, &["bad_gsfs.json", "a[0]", "unit-norm"]);
}

/// `--exact` on the paper's Task 2: at every checked sample the exact cones need no more
/// friction than the inscribed pyramids (each pyramid lies inside its cone), and the
/// pyramid's answer agrees with the GSFS margin (κ > 1 exactly where the margin is > 0:
/// the LP on the generators against the H-representation, two independent routes).
#[test]
fn exact_cone_check_bounds_the_pyramid_and_agrees_with_the_margin() {
    let dir = scenario_in("task2", "exact");
    let json = dir.join("exact.json");
    let o = bin()
        .arg("analyze")
        .arg("--grasp")
        .arg(dir.join("grasp.toml"))
        .arg("--trajectory")
        .arg(dir.join("trajectory.csv"))
        .arg("--exact")
        .arg("--json")
        .arg(&json)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{stdout}");
    assert!(
        stdout.contains("exact cones") && stdout.contains("more friction"),
        "{stdout}"
    );
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let checks = r["exact"].as_array().unwrap();
    assert!(checks.len() >= 30, "{} checked", checks.len());
    let mut flagged = 0;
    for c in checks {
        let (m, kp, ke) = (
            c["margin"].as_f64().unwrap(),
            c["kappa_pyramid"].as_f64().unwrap(),
            c["kappa_exact"].as_f64().unwrap(),
        );
        assert!(ke <= kp + 1e-6, "exact {ke} > pyramid {kp} at {c}");
        if m.abs() > 1e-4 {
            assert_eq!(kp > 1.0, m > 0.0, "margin {m}, κ pyramid {kp}");
        }
        flagged += usize::from(m > 0.0);
    }
    assert!(flagged > 0, "the slip's samples are among those checked");
}

/// A grasp file with friction ranges: `analyze` prints the margin at the ranges' bottoms (what
/// the guard keeps) and at their tops, and the friction factor the whole trajectory needs;
/// the JSON report carries both. On Task 1's plan (which slips at μ 0.35) with
/// μ ∈ [0.25, 0.35]: worse at the bottom than at the top, and the factor on the bottoms
/// asks for the same μ as the factor on the exact 0.35 does (`factor × μ` is the friction
/// the trajectory needs, whatever the file says).
#[test]
fn friction_ranges_are_reported_at_both_ends_with_the_factor_the_trajectory_needs() {
    let dir = scenario_in("task1", "range_task1");
    let exact = std::fs::read_to_string(dir.join("grasp.toml")).unwrap();
    let range = exact.replace("\nmu = 0.35", "\nmu = [0.25, 0.35]");
    assert_ne!(exact, range);
    let report = |name: &str, text: &str| {
        let (grasp, json) = (
            dir.join(format!("{name}.toml")),
            dir.join(format!("{name}.json")),
        );
        std::fs::write(&grasp, text).unwrap();
        let out = bin()
            .args(["analyze", "--grasp"])
            .arg(&grasp)
            .arg("--trajectory")
            .arg(dir.join("trajectory.csv"))
            .arg("--json")
            .arg(&json)
            .output()
            .unwrap();
        let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
        println!("{stdout}");
        (stdout, report_of(&out, &json))
    };
    let (text_e, e) = report("exact", &exact);
    let (text_r, r) = report("range", &range);
    assert!(!text_e.contains("at μ top") && e.get("min_margin_top").is_none());
    assert!(
        text_r.contains("at μ top") && text_r.contains("friction    needs"),
        "{text_r}"
    );
    let (bottom, top) = (
        r["min_margin"].as_f64().unwrap(),
        r["min_margin_top"].as_f64().unwrap(),
    );
    assert!(bottom > top && top > 0.0, "{bottom} {top}");
    // The top is the exact file's μ: the same margin.
    assert!((top - e["min_margin"].as_f64().unwrap()).abs() < 1e-12);
    let (k_e, k_r) = (
        e["friction_needed"].as_f64().unwrap(),
        r["friction_needed"].as_f64().unwrap(),
    );
    assert!(k_e > 1.0, "{k_e}");
    assert!(
        (k_r * 0.25 - k_e * 0.35).abs() < 1e-4,
        "{k_r} × 0.25 against {k_e} × 0.35"
    );
}
