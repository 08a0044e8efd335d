//! slipguard on a real Franka control loop: libfranka (pylibfranka, from PyPI) against
//! franka-sim (PyPI), the FCI server that aborts a motion with the robot's own reflexes
//! (`--enforce-motion-limits --enforce-comm-constraints`), the robot side of the guard in
//! the loop through libslipguard_robot (`rt/python/franka_loop.py`) and a real `slipguard
//! sidecar`. The FR3's Task 1 (the plan slips: worst margin +0.083):
//! - through the guard, three runs;
//! - the sidecar SIGKILLed mid-correction and restarted;
//! - a guard that never starts (the robot plays its plan);
//! - through the guard with a CPU hog on the other core;
//! - through the guard with the loop 2.2 ms late on every 37th tick (its answer would land
//!   after the next state: not sent, the box extrapolates; sent, franka-sim applies it over
//!   the two ticks and the next command trips a reflex, 2 of 2 runs of the plan).
//!
//! The loop runs at SCHED_FIFO priority where the machine allows it (as libfranka's
//! kEnforce does on a real-time kernel); the summary says whether it did.
//!
//! Each run finishes with no reflex and reports `control_command_success_rate`; every
//! commanded cycle (the lost ones as the control box extrapolated them) is within the FR3's
//! v·Δt, a·Δt, j·Δt by backward differences over 1 ms; the commanded trajectory, re-analysed
//! from scratch by `slipguard analyze`, keeps every margin ≤ 0 (the plan's own where no
//! guard ran); the run ends on the plan's last pose.
//!
//! Needs `$SLIPGUARD_FRANKA_PYTHON`, an interpreter with franka-sim and pylibfranka
//! (`.ci/run` makes one, and sets `SLIPGUARD_REQUIRE_FRANKA_SIM=1` so that the test cannot
//! be skipped there); `$FR3_MJCF` may name the FR3 model, else it is made with
//! `rt/python/franka_sim/fr3_model.py`. libfranka always uses port 1337, so the runs are one
//! test, in sequence.

mod common;

use std::io::{BufRead, BufReader};
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use slipguard::io::{joint_csv, write_text};
use slipguard::robot::fr3;
use slipguard::scenario::{Task, scenario};
use slipguard_test_support::worst_backward_differences;

use common::{Proc, analyze, library, read_joint_log as read_log, sidecar, sidecar_bin, tmp};

fn python_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../python")
}

/// franka-sim on 127.0.0.1:1337, once the port accepts connections; its log goes to `log`.
fn server(python: &Path, mjcf: &Path, log: &Path) -> Proc {
    assert!(
        TcpStream::connect(("127.0.0.1", 1337)).is_err(),
        "something already listens on 127.0.0.1:1337 (another franka-sim?): stop it first"
    );
    let p = Proc(
        Command::new(python)
            .arg(python_dir().join("franka_sim/server.py"))
            .env("FR3_MJCF", mjcf)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(std::fs::File::create(log).unwrap())
            .spawn()
            .unwrap(),
    );
    let t0 = Instant::now();
    while TcpStream::connect(("127.0.0.1", 1337)).is_err() {
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "franka-sim did not start"
        );
        std::thread::sleep(Duration::from_millis(200));
    }
    // Let it take its connection back (it serves one client at a time).
    std::thread::sleep(Duration::from_millis(1500));
    p
}

/// One run's files and what the loop said.
struct Run {
    name: String,
    summary: serde_json::Value,
    log: PathBuf,
}

#[derive(Clone, Copy, PartialEq)]
enum Case {
    Guarded,
    KillAndRestart,
    NoGuard,
    CpuHog,
    LateAnswers,
}

/// The two loops a Franka user runs: libfranka through pylibfranka (`franka_loop.py` on
/// libslipguard_robot) and franka-rs (`slipguard franka`, the robot side in-process).
#[derive(Clone, Copy, PartialEq, Debug)]
enum Loop {
    Pylibfranka,
    FrankaRs,
}

fn run_case(
    python: &Path,
    lp: Loop,
    name: &str,
    case: Case,
    grasp: &Path,
    plan: &Path,
    n: usize,
) -> Run {
    let prefix = format!("sg-franka-{}-{n}", std::process::id());
    let (log, sum) = (tmp(&format!("{n}.csv")), tmp(&format!("{n}.json")));
    let mut car = (case != Case::NoGuard).then(|| sidecar(&prefix, grasp));
    let _hog = (case == Case::CpuHog).then(|| {
        Proc(
            Command::new("sh")
                .args(["-c", "while :; do :; done"])
                .spawn()
                .unwrap(),
        )
    });
    let mut cmd = match lp {
        Loop::Pylibfranka => {
            let mut c = Command::new(python);
            c.arg(python_dir().join("franka_loop.py"))
                .arg("--lib")
                .arg(library());
            c
        }
        Loop::FrankaRs => {
            let mut c = Command::new(sidecar_bin());
            c.arg("franka");
            c
        }
    };
    let mut child = cmd
        .arg("--trajectory")
        .arg(plan)
        .args(["--robot", "fr3", "--prefix", &prefix, "--move-s", "1.0"])
        .args(["--rt-priority", "80"])
        .args(if case == Case::LateAnswers {
            &["--late-every", "37", "--late-ms", "2.2"][..]
        } else {
            &[][..]
        })
        .args([
            "--wait-guard-ms",
            if case == Case::NoGuard { "300" } else { "5000" },
        ])
        .arg("--log")
        .arg(&log)
        .arg("--summary")
        .arg(&sum)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let stderr = child.stderr.take().unwrap();
    let mut lines = BufReader::new(stderr).lines();
    let mut text = String::new();
    for line in lines.by_ref() {
        let line = line.unwrap();
        text.push_str(&line);
        text.push('\n');
        if line.contains("the plan starts") {
            break;
        }
    }
    if case == Case::KillAndRestart {
        // 0.3 s of preroll, then the guard's reach is under way about 0.1 s into the plan
        // and its correction lasts past 0.6 s: kill it at about 0.45 s (wall time, the
        // server runs a little slower than real time), restart it at once.
        std::thread::sleep(Duration::from_millis(750));
        drop(car.take());
        car = Some(sidecar(&prefix, grasp));
    }
    for line in lines {
        text.push_str(&line.unwrap());
        text.push('\n');
    }
    let st = child.wait().unwrap();
    drop(car);
    // Exit 1 is a reflex, which the summary names; anything else is the loop's own failure.
    assert!(
        st.success() || st.code() == Some(1),
        "{name}: franka_loop exited {st}:\n{text}"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&sum).unwrap()).unwrap();
    Run {
        name: name.to_string(),
        summary,
        log,
    }
}

/// How many times franka-sim has said so far that it differenced a command over more than
/// one cycle (`server.py`'s note; the robot never does).
fn long_difference_notes(server_log: &Path) -> usize {
    std::fs::read_to_string(server_log)
        .unwrap_or_default()
        .matches("franka-sim differenced a command over")
        .count()
}

#[test]
fn the_fr3_task1_through_the_guard_on_franka_sim_finishes_without_a_reflex_and_holds_the_object() {
    let Some(python) = std::env::var_os("SLIPGUARD_FRANKA_PYTHON").map(PathBuf::from) else {
        assert!(
            std::env::var_os("SLIPGUARD_REQUIRE_FRANKA_SIM").is_none(),
            "SLIPGUARD_REQUIRE_FRANKA_SIM is set but SLIPGUARD_FRANKA_PYTHON is not"
        );
        eprintln!("skipped: SLIPGUARD_FRANKA_PYTHON is not set (no franka-sim)");
        return;
    };
    let mjcf = match std::env::var_os("FR3_MJCF") {
        Some(p) => PathBuf::from(p),
        None => {
            let p = tmp("fr3.xml");
            let st = Command::new(&python)
                .arg(python_dir().join("franka_sim/fr3_model.py"))
                .arg(&p)
                .status()
                .unwrap();
            assert!(st.success(), "fr3_model.py: {st}");
            p
        }
    };
    let s = scenario(Task::Task1).unwrap();
    let (grasp, plan) = (tmp("grasp.toml"), tmp("plan.csv"));
    write_text(
        &grasp,
        &s.grasp_toml
            .replacen("robot = \"panda\"", "robot = \"fr3\"", 1),
    )
    .unwrap();
    write_text(&plan, &joint_csv(&s.trajectory, true)).unwrap();
    let plan_margin = analyze(&grasp, &plan);
    let q_end: [f64; 7] = {
        let p = s.trajectory.positions();
        std::array::from_fn(|k| p[p.len() - 7 + k])
    };
    let server_log = tmp("franka-sim.log");
    let _server = server(&python, &mjcf, &server_log);
    let cases = [
        ("guarded, run 1", Case::Guarded),
        ("guarded, run 2", Case::Guarded),
        ("guarded, run 3", Case::Guarded),
        (
            "sidecar killed and restarted mid-correction",
            Case::KillAndRestart,
        ),
        ("guard never starts", Case::NoGuard),
        ("guarded, CPU hog on the other core", Case::CpuHog),
        ("guarded, 2.2 ms late on every 37th tick", Case::LateAnswers),
    ];
    let runs: Vec<(Loop, String, Case)> = [Loop::Pylibfranka, Loop::FrankaRs]
        .into_iter()
        .flat_map(|lp| {
            cases
                .iter()
                .map(move |(name, case)| (lp, format!("{lp:?}, {name}"), *case))
        })
        .collect();
    let mut failures = vec![];
    let worst = |q: &[[f64; 7]]| {
        worst_backward_differences(q, 1e-3, &fr3::DQ_MAX, &fr3::DDQ_MAX, &fr3::DDDQ_MAX)
    };
    let mut not_judged = vec![];
    let n_cases = runs.len();
    for (n, (lp, name, case)) in runs.into_iter().enumerate() {
        let name = name.as_str();
        // franka-sim is a robot only while it keeps its 1 kHz. On a starved machine (a VM whose
        // host deschedules it: this one's steal time reaches 30 %, its sleeps overshoot and
        // the server publishes at 400 Hz) it differences commands over several cycles, late
        // answers above all — what the robot never does (rt/python/franka_sim/server.py,
        // note_long_differences) — and stops conforming streams. A reflex in a run where the
        // server fell below 90 % of real time or noted such a difference, while every cycle
        // the robot's control box would have commanded is within the limits, is the simulator's: the run is repeated, at most
        // three times, and says so; a case whose every run was stopped so is not judged.
        // Any other reflex fails, and so does a test in which no case was judged.
        let mut retried = vec![];
        let r = loop {
            let before = long_difference_notes(&server_log);
            let r = run_case(
                &python,
                lp,
                name,
                case,
                &grasp,
                &plan,
                10 * n + retried.len(),
            );
            let notes = long_difference_notes(&server_log) - before;
            let s = &r.summary;
            let rate = s["robot_time_s"].as_f64().unwrap_or(0.0)
                / s["wall_time_s"].as_f64().unwrap_or(f64::INFINITY);
            let starved = notes > 0 || rate < 0.9;
            if s["reflex"].is_null() || !starved {
                break r;
            }
            let w = r.log.exists().then(|| worst(&read_log(&r.log)));
            if !w.is_some_and(|w| w.iter().all(|x| *x <= 1.0)) {
                break r;
            }
            retried.push(format!(
                "{} with the server at {:.0} % of real time, {notes} command(s) differenced over several cycles, the box's commands within {:.3?} of the limits",
                s["reflex"],
                100.0 * rate,
                w.unwrap_or_default()
            ));
            if retried.len() == 4 {
                break r;
            }
        };
        if !retried.is_empty() {
            println!("{name}: repeated after franka-sim's own reflex: {retried:#?}");
        }
        if retried.len() == 4 {
            println!("{name}: not judged (franka-sim stopped every run on its own)");
            not_judged.push(name.to_string());
            continue;
        }
        if !r.summary["reflex"].is_null() || !r.log.exists() {
            // What the box would have commanded, judged as it judges it: a ratio past 1 is
            // the robot side's step, within 1 a reflex of the simulator's that its starvation
            // notes did not catch.
            let w = r.log.exists().then(|| worst(&read_log(&r.log)));
            println!(
                "{name}: {} (the box's commands within {w:.3?} of the limits)",
                r.summary
            );
            failures.push(format!("{name}: reflex {}", r.summary["reflex"]));
            continue;
        }
        let q = read_log(&r.log);
        let w = worst(&q);
        let margin = analyze(&grasp, &r.log);
        let end = q.last().unwrap();
        let end_error = end
            .iter()
            .zip(&q_end)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        let s = &r.summary;
        println!(
            "{}: reflex {}, SCHED_FIFO {}, ticks {}, late {}, not sent (late) {}, longest {} ms, robot/wall time {}/{} s, success rate ≥ {}, setpoints {}, follower {}, guard's last state {} ({} corrections); commanded: worst v/a/j {:.3?} of the limits, worst margin {:+.4} (plan {:+.4}), end {:.1e} rad",
            r.name,
            s["reflex"],
            s["sched_fifo_priority"],
            s["ticks"],
            s["late_ticks"],
            s["unsent_commands"],
            s["longest_tick_ms"],
            s["robot_time_s"],
            s["wall_time_s"],
            s["control_command_success_rate_min"],
            s["setpoints"],
            s["follower"],
            s["guard_last_state"],
            s["guard_corrections"],
            w,
            margin,
            plan_margin,
            end_error
        );
        let mut fail = |why: String| failures.push(format!("{}: {why}", r.name));
        if !s["control_command_success_rate_min"].is_number() {
            fail("no control_command_success_rate".into());
        }
        if case == Case::LateAnswers
            && (s["control_command_success_rate_min"]
                .as_f64()
                .is_some_and(|r| r >= 1.0)
                || s["unsent_commands"].as_u64().is_none_or(|n| n < 20)
                || s["setpoints"]["unsent_ticks"] != s["unsent_commands"])
        {
            fail("the late ticks were not lost as late commands".into());
        }
        // Both loops report the follower's own counts (`slipguard_robot_get_follow_stats`
        // for the Python one): they must agree with the setpoint counts and with what the
        // loop counted itself (one robot-side tick per `readOnce`, a late one when its
        // `Duration` was 2 ms or more, an unsent one when it skipped the write).
        let (f, sp) = (&s["follower"], &s["setpoints"]);
        if f["ticks"] != s["ticks"]
            || f["late_ticks"] != s["late_ticks"]
            || f["blends"] != sp["blends"]
            || f["late_ticks"] != sp["late_ticks"]
            || f["unsent_ticks"] != s["unsent_commands"]
            || f["rebased_blends"].as_u64() > f["blends"].as_u64()
            || f["ticks"].as_u64().is_none_or(|t| t == 0)
        {
            fail(format!("follower {f} against setpoints {sp}"));
        }
        if w.iter().any(|x| *x > 1.0) {
            fail(format!("a commanded cycle past the limits: {w:?}"));
        }
        if end_error > 1e-6 {
            fail(format!("ends {end_error:e} rad from the plan's last pose"));
        }
        if case == Case::NoGuard {
            // No guard: the robot side plays the plan, every setpoint from it, no blend.
            let sp = &s["setpoints"];
            if sp["from_guard"] != 0 || sp["blends"] != 0 {
                fail(format!("not the plan: {sp}"));
            }
        } else if margin > 0.0 {
            fail(format!("the commanded trajectory slips: {margin:+.4}"));
        }
    }
    assert!(plan_margin > 0.0, "the plan does not slip: {plan_margin}");
    assert!(failures.is_empty(), "{failures:#?}");
    assert!(
        not_judged.len() < n_cases,
        "franka-sim could not keep real time on this machine: no case was judged"
    );
}
