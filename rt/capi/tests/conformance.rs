//! A robot written from `docs/protocol.md` alone (`rt/python/reference_robot.py`: iceoryx2
//! from PyPI and ctypes, no slipguard code) against a real `slipguard sidecar`. It sends its
//! plan from its next tick on and executes the newest `Corrected` sample for now (the previous
//! one when the newest does not cover now, else its plan), as the page says.
//!
//! Task 2 on the Panda, 1024 samples 1 ms apart (the guard slows the plan down): after start-up
//! every tick comes from the guard's stream; every executed step is within the Panda's
//! v·Δt, a·Δt, j·Δt by backward differences; the executed trajectory, re-analysed from
//! scratch by `slipguard analyze`, keeps every margin ≤ 0; the run ends on the plan's last
//! pose. Before the guard kept samples before a full horizon, this robot fell back to its
//! plan on 100 ticks (the newest `Corrected` began after its tick), stepped (372× the
//! acceleration limit by backward differences) and ended as unsafe as the plan (+0.019).
//!
//! Needs `$SLIPGUARD_PYTHON` with iceoryx2 (`.ci/run` installs it, and sets
//! `SLIPGUARD_REQUIRE_PYTHON=1` so that the test cannot be skipped there).

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use slipguard::io::{joint_csv, write_text};
use slipguard::robot::panda;
use slipguard::scenario::{Task, scenario};
use slipguard_test_support::worst_backward_differences;

use common::{sidecar, sidecar_bin, tmp};

/// An interpreter with iceoryx2, or `None` (the test is skipped and says so) without one.
fn python() -> Option<String> {
    let py = std::env::var("SLIPGUARD_PYTHON").unwrap_or_else(|_| "python3".into());
    let ok = Command::new(&py)
        .args(["-c", "import iceoryx2"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok {
        assert!(
            std::env::var("SLIPGUARD_REQUIRE_PYTHON").is_err(),
            "SLIPGUARD_REQUIRE_PYTHON is set but {py} has no iceoryx2"
        );
        eprintln!("skipped: no Python with iceoryx2 (set SLIPGUARD_PYTHON)");
        return None;
    }
    Some(py)
}

/// The executed trajectory the reference robot logged: rows of q (rad).
fn read_q(path: &Path) -> Vec<[f64; 7]> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l.split(',').skip(1).map(|x| x.parse().unwrap()).collect();
            std::array::from_fn(|k| v[k])
        })
        .collect()
}

fn analyze(grasp: &Path, traj: &Path) -> f64 {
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
        "analyze: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    r["min_margin"].as_f64().unwrap()
}

#[test]
fn a_robot_written_from_the_protocol_page_holds_task2_with_its_lookahead_from_now() {
    let Some(py) = python() else {
        return;
    };
    let s = scenario(Task::Task2).unwrap();
    let (grasp, plan) = (tmp("ref_grasp.toml"), tmp("ref_plan.csv"));
    write_text(&grasp, s.grasp_toml).unwrap();
    write_text(&plan, &joint_csv(&s.trajectory, true)).unwrap();
    let plan_margin = analyze(&grasp, &plan);
    assert!(plan_margin > 0.0, "the plan does not slip: {plan_margin}");
    let prefix = format!("sg-ref-{}", std::process::id());
    let car = sidecar(&prefix, &grasp);
    let (log, sum): (PathBuf, PathBuf) = (tmp("ref_executed.csv"), tmp("ref_summary.json"));
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../python/reference_robot.py");
    let out = Command::new(&py)
        .arg(script)
        .args(["--prefix", &prefix, "--trajectory"])
        .arg(&plan)
        .arg("--log")
        .arg(&log)
        .arg("--summary")
        .arg(&sum)
        .stdin(Stdio::null())
        .output()
        .unwrap();
    drop(car);
    assert!(
        out.status.success(),
        "reference_robot.py: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&sum).unwrap()).unwrap();
    let q = read_q(&log);
    let l = panda::limits();
    let w = worst_backward_differences(&q, 1e-3, &l.dq_max, &l.ddq_max, &l.dddq_max);
    let margin = analyze(&grasp, &log);
    let end: [f64; 7] = {
        let p = s.trajectory.positions();
        std::array::from_fn(|k| p[p.len() - 7 + k])
    };
    let end_error = q
        .last()
        .unwrap()
        .iter()
        .zip(&end)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    println!(
        "reference robot, Task 2, lookahead from now: {summary}; worst v/a/j {w:.3?} of the limits, worst margin {margin:+.4} (plan {plan_margin:+.4}), end {end_error:.1e} rad"
    );
    assert!(summary["guard_seen"] == true, "{summary}");
    assert!(
        summary["lag_ns"].as_i64().is_some_and(|l| l > 0),
        "no slow-down: {summary}"
    );
    // Before the first `Corrected` the robot plays its plan (at rest here): a few ticks.
    assert!(
        summary["from_plan"].as_u64().is_some_and(|n| n <= 5),
        "ticks the guard's stream did not cover: {summary}"
    );
    assert!(w.iter().all(|x| *x <= 1.0), "a step past the limits: {w:?}");
    assert!(margin <= 0.0, "the executed trajectory slips: {margin:+.4}");
    assert!(
        end_error < 1e-6,
        "ends {end_error:e} rad off the plan's end"
    );
}
