//! A robot written from `docs/protocol.md` alone (`rt/python/reference_robot.py`: iceoryx2
//! from PyPI and ctypes, no slipguard code) against a real `slipguard sidecar`. It sends its
//! plan from its next tick on and executes the newest `Corrected` sample for now (the previous
//! one when the newest does not cover now, else its plan), as the page says.
//!
//! Cases: Task 2 on the Panda (the guard slows the plan down) and Task 1 (it reorients the
//! object), each with 1024 and 512 lookahead samples 1 ms apart; the FR3's Task 1 (slowed);
//! the Panda's Task 1 with the sidecar SIGKILLed and restarted mid-run, and with each fault
//! class of the failure table (`docs/online.md`) injected by the robot while the guard corrects (a
//! NaN, a limit, a bad `len` in the lookahead, its `seq` back and ahead, the joint state's
//! time ahead, no lookahead for 50 ticks, a NaN in the joint state). Each: after start-up
//! every tick comes from the guard's stream; every executed step is within the robot's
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

use slipguard::io::{joint_csv, read_grasp, write_text};
use slipguard::scenario::{Task, scenario};
use slipguard_test_support::worst_backward_differences;

use common::{analyze, read_joint_log as read_q, sidecar, tmp};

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

/// The arm of a case.
#[derive(Clone, Copy, PartialEq)]
enum Arm {
    Panda,
    Fr3,
    /// The UR5e swing (six joints, from a URDF; the case's task is not used).
    Ur5e,
}

/// What a case breaks of the contract on purpose (`reference_robot.py --fault`), and what
/// the guard must then report in `Status` (the summary's field, at least how many).
struct Breach {
    kind: &'static str,
    /// From this far into the plan (ms), for this many ticks.
    at_ms: u64,
    ticks: u64,
    field: &'static str,
    at_least: u64,
}

/// One conformance case.
struct Case {
    name: &'static str,
    task: Task,
    arm: Arm,
    horizon: usize,
    /// Kill the sidecar this long after the robot starts and start a new one at once.
    restart_after_ms: Option<u64>,
    /// A fault the robot injects: its kind (`reference_robot.py --fault`) and for how many
    /// ticks, from 400 ms into the plan (the guard's correction of Task 1 is under way).
    fault: Option<(&'static str, u64)>,
    /// A breach of the contract: the case then checks only that the guard reports it.
    breach: Option<Breach>,
}

/// The grasp file and the plan of `case`, written to files: (grasp, plan, the plan's last
/// pose in 7 slots).
fn files(case: &Case, n: usize) -> (PathBuf, PathBuf, [f64; 7]) {
    let (grasp, plan) = (
        tmp(&format!("ref{n}_grasp.toml")),
        tmp(&format!("ref{n}_plan.csv")),
    );
    let traj = if case.arm == Arm::Ur5e {
        let (toml, urdf, traj) = slipguard::scenario::ur5e_swing().unwrap();
        let arm = format!("ref{n}_ur5e.urdf");
        write_text(&grasp, &toml.replace("ur5e.urdf", &arm)).unwrap();
        write_text(&tmp(&arm), urdf).unwrap();
        traj
    } else {
        let s = scenario(case.task).unwrap();
        let text = if case.arm == Arm::Fr3 {
            s.grasp_toml
                .replacen("robot = \"panda\"", "robot = \"fr3\"", 1)
        } else {
            s.grasp_toml.to_string()
        };
        write_text(&grasp, &text).unwrap();
        s.trajectory
    };
    write_text(&plan, &joint_csv(&traj, true)).unwrap();
    let (p, dof) = (traj.positions(), traj.dof());
    let end = std::array::from_fn(|k| if k < dof { p[p.len() - dof + k] } else { 0.0 });
    (grasp, plan, end)
}

/// Runs `case` with the reference robot against a real sidecar and checks it; returns what
/// went wrong, if anything.
fn run(py: &str, case: &Case, n: usize) -> Vec<String> {
    let (grasp, plan, end) = files(case, n);
    let plan_margin = analyze(&grasp, &plan);
    let prefix = format!("sg-ref-{}-{n}", std::process::id());
    let mut car = Some(sidecar(&prefix, &grasp));
    let (log, sum): (PathBuf, PathBuf) = (
        tmp(&format!("ref{n}_executed.csv")),
        tmp(&format!("ref{n}_summary.json")),
    );
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../python/reference_robot.py");
    let child = Command::new(py)
        .arg(script)
        .args(["--prefix", &prefix, "--horizon", &case.horizon.to_string()])
        .args(
            case.fault
                .map(|(kind, ticks)| (kind, 400, ticks))
                .or(case.breach.as_ref().map(|b| (b.kind, b.at_ms, b.ticks)))
                .map_or(vec![], |(kind, at_ms, ticks)| {
                    vec![
                        "--fault".to_string(),
                        kind.to_string(),
                        "--fault-at-ms".to_string(),
                        at_ms.to_string(),
                        "--fault-ticks".to_string(),
                        ticks.to_string(),
                    ]
                }),
        )
        // A fault the guard must refuse lasts until it has (at most 200 ticks): the guard
        // reads the newest message a cycle, and the robot catches up on late ticks in a
        // burst, so on a loaded machine all of a 4-tick fault can fall between two reads.
        .args(
            case.fault
                .filter(|(kind, _)| *kind != "stale-lookahead")
                .map_or(vec![], |_| vec!["--fault-until-refused", "200"]),
        )
        .arg("--trajectory")
        .arg(&plan)
        .arg("--log")
        .arg(&log)
        .arg("--summary")
        .arg(&sum)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    if let Some(ms) = case.restart_after_ms {
        std::thread::sleep(std::time::Duration::from_millis(ms));
        drop(car.take());
        car = Some(sidecar(&prefix, &grasp));
    }
    let out = child.wait_with_output().unwrap();
    drop(car);
    let name = case.name;
    if !out.status.success() {
        return vec![format!(
            "{name}: reference_robot.py {}: {}",
            out.status,
            String::from_utf8_lossy(&out.stderr)
        )];
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&sum).unwrap()).unwrap();
    let q = read_q(&log);
    let chain = read_grasp(&grasp).unwrap().chain(&grasp).unwrap();
    let l = chain.limits();
    let w = worst_backward_differences(&q, 1e-3, &l.dq_max, &l.ddq_max, &l.dddq_max);
    let margin = analyze(&grasp, &log);
    let end_error = q
        .last()
        .unwrap()
        .iter()
        .zip(&end)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    println!(
        "{name}: {summary}; worst v/a/j {w:.3?} of the limits, worst margin {margin:+.4} (plan {plan_margin:+.4}), end {end_error:.1e} rad"
    );
    let mut fail = vec![];
    let reported = |field: &str| summary[field].as_u64().unwrap_or(u64::MAX);
    if let Some(b) = &case.breach {
        // The run breaks the contract: the guard must say so (what it does to the motion
        // is not judged; the robot broke the rules the guarantees rest on).
        if reported(b.field) < b.at_least {
            fail.push(format!(
                "{name}: the guard did not report the breach ({} < {}): {summary}",
                b.field, b.at_least
            ));
        }
        return fail;
    }
    // A robot that keeps the contract is never reported as breaking it.
    for field in [
        "guard_skipped_ticks",
        "guard_off_clock_lookaheads",
        "guard_off_stream_ticks",
    ] {
        if reported(field) != 0 && case.restart_after_ms.is_none() {
            fail.push(format!("{name}: reported as {field}: {summary}"));
        }
    }
    if plan_margin <= 0.0 {
        fail.push(format!(
            "{name}: the plan does not slip ({plan_margin:+.4})"
        ));
    }
    if summary["guard_seen"] != true {
        fail.push(format!("{name}: no guard seen"));
    }
    // Before the first `Corrected` the robot plays its plan (at rest there): a few ticks.
    if summary["from_plan"].as_u64().is_none_or(|n| n > 5) {
        fail.push(format!(
            "{name}: ticks the guard's stream did not cover: {summary}"
        ));
    }
    // The robot's own messages are accepted (a fault's are refused).
    let rejected = summary["guard_rejected_inputs"]
        .as_u64()
        .unwrap_or(u64::MAX);
    let refuses = case
        .fault
        .is_some_and(|(kind, _)| kind != "stale-lookahead");
    if refuses && rejected == 0 {
        fail.push(format!(
            "{name}: the guard took the faulty message: {summary}"
        ));
    }
    if !refuses && rejected != 0 {
        fail.push(format!(
            "{name}: the guard refused the robot's messages: {summary}"
        ));
    }
    if w.iter().any(|x| *x > 1.0) {
        fail.push(format!("{name}: a step past the limits: {w:?}"));
    }
    if margin > 0.0 {
        fail.push(format!(
            "{name}: the executed trajectory slips: {margin:+.4}"
        ));
    }
    if end_error > 1e-6 {
        fail.push(format!("{name}: ends {end_error:e} rad off the plan's end"));
    }
    fail
}

#[test]
fn a_robot_written_from_the_protocol_page_holds_the_tasks_with_its_lookahead_from_now() {
    let Some(py) = python() else {
        return;
    };
    let case = |name, task, arm, horizon| Case {
        name,
        task,
        arm,
        horizon,
        restart_after_ms: None,
        fault: None,
        breach: None,
    };
    let fault = |name, kind, ticks| Case {
        fault: Some((kind, ticks)),
        ..case(name, Task::Task1, Arm::Panda, 1024)
    };
    let breach = |name, kind, at_ms, ticks, field, at_least| Case {
        breach: Some(Breach {
            kind,
            at_ms,
            ticks,
            field,
            at_least,
        }),
        ..case(name, Task::Task1, Arm::Panda, 1024)
    };
    let cases = [
        case("Task 2, Panda, 1024 x 1 ms", Task::Task2, Arm::Panda, 1024),
        case("Task 2, Panda, 512 x 1 ms", Task::Task2, Arm::Panda, 512),
        case("Task 1, Panda, 1024 x 1 ms", Task::Task1, Arm::Panda, 1024),
        case("Task 1, Panda, 512 x 1 ms", Task::Task1, Arm::Panda, 512),
        case(
            "Task 1, FR3, 1024 x 1 ms (slowed)",
            Task::Task1,
            Arm::Fr3,
            1024,
        ),
        case(
            "UR5e swing, six joints, 1024 x 1 ms",
            Task::Task1,
            Arm::Ur5e,
            1024,
        ),
        Case {
            restart_after_ms: Some(600),
            ..case(
                "Task 1, Panda, the sidecar killed and restarted mid-run",
                Task::Task1,
                Arm::Panda,
                1024,
            )
        },
        fault("Task 1, a NaN in the lookahead", "nan-lookahead", 4),
        fault(
            "Task 1, a lookahead past a joint limit",
            "limit-lookahead",
            4,
        ),
        fault(
            "Task 1, a lookahead len past the capacity",
            "len-lookahead",
            4,
        ),
        fault("Task 1, the lookahead's seq 5 back", "seq-back", 4),
        fault("Task 1, the lookahead's seq 1000 ahead", "seq-forward", 4),
        fault("Task 1, the joint state 5 s ahead", "time-jump", 4),
        fault("Task 1, no lookahead for 50 ticks", "stale-lookahead", 50),
        fault("Task 1, a NaN in the joint state", "nan-joint-state", 4),
        // Breaches of the contract, reported in Status (the guard reads the newest message
        // a cycle, so it sees some of the lookaheads and joint states only; a skipped tick
        // shows in the next joint state's seq): no joint state on every other tick
        // for 40 ticks (20 skipped), the lookahead 50 ms ahead of the robot's clock for 30 ticks, the
        // plan executed instead of the guard's samples for 30 ticks of its correction (the
        // executed run leaves the plan from 485 ms on).
        breach(
            "breach: a joint state skipped every other tick",
            "skip-ticks",
            400,
            40,
            "guard_skipped_ticks",
            15,
        ),
        breach(
            "breach: the lookahead on another clock",
            "off-clock-lookahead",
            400,
            30,
            "guard_off_clock_lookaheads",
            5,
        ),
        breach(
            "breach: the plan executed instead of the guard's samples",
            "ignore-guard",
            600,
            30,
            "guard_off_stream_ticks",
            5,
        ),
    ];
    let failures: Vec<String> = cases
        .iter()
        .enumerate()
        .flat_map(|(n, c)| run(&py, c, n))
        .collect();
    assert!(failures.is_empty(), "{failures:#?}");
}
