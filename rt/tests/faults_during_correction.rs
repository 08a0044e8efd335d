//! Faults injected *while the guard is correcting* Task 1 (1024 samples 1 ms apart; its
//! correction is live from about 0.48 s to the end), as processes: `slipguard sidecar` and
//! `slipguard sim --fault …`, and the sidecar killed (SIGKILL) and restarted
//! mid-correction, at once and 250 ms later.
//! For each: every executed step within v·dt, a·dt and j·dt of the Panda's limits (the
//! robot never sees a step), the documented state seen, the guard alive afterwards. For the
//! message faults the guard keeps its word, and a restarted sidecar takes over the
//! correction the robot executes, so the executed trajectory is also clean in a re-analysis
//! from scratch.
//!
//! Then 50 sidecar and 50 sim kill/restart rounds on a long moving plan: every restarted
//! process opens its ports (no exhausted publisher slots: dead nodes are cleaned up), the
//! shared memory does not grow, at most a few dead nodes are left (iceoryx2's own limit),
//! and the robot's executed trajectory has no step.

mod common;

use slipguard_test_support::Proc;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use std::time::{Duration, Instant};

use common::{bin, tmp};
use slipguard::grasp::Gsfs;
use slipguard::io::parse_grasp;
use slipguard::io::{ReadOptions, joint_csv, read_trajectory, write_text};
use slipguard::margin::evaluate;
use slipguard::predict::Predictor;
use slipguard::robot::panda;
use slipguard::scenario::{Task, scenario};
use slipguard::trajectory::{JointTrajectory, Trajectory};
use slipguard_rt::messages::state;

// The tests of this file run one at a time (`common::one_at_a_time`): each measures its own
// processes' timing, and the restart rounds count the shared-memory files, which the
// others' would change.
use common::one_at_a_time;

/// When the faults start (ms on the plan clock): inside Task 1's live correction.
const FAULT_AT_MS: u64 = 700;

struct Files {
    grasp: PathBuf,
    plan: PathBuf,
    log: PathBuf,
    stats: PathBuf,
    summary: PathBuf,
}

fn files(tag: &str, task: Task) -> Files {
    let s = scenario(task).unwrap();
    let f = Files {
        grasp: tmp(tag, "grasp.toml"),
        plan: tmp(tag, "plan.csv"),
        log: tmp(tag, "executed.csv"),
        stats: tmp(tag, "sidecar.json"),
        summary: tmp(tag, "sim.json"),
    };
    write_text(&f.grasp, s.grasp_toml).unwrap();
    write_text(&f.plan, &joint_csv(&s.trajectory, true)).unwrap();
    f
}

fn sidecar(prefix: &str, grasp: &Path, stats: &Path) -> Proc {
    Proc(
        bin()
            .args(["sidecar", "--quiet", "--prefix", prefix, "--grasp"])
            .arg(grasp)
            .arg("--stats")
            .arg(stats)
            .stdin(Stdio::null())
            .spawn()
            .unwrap(),
    )
}

fn sim(prefix: &str, f: &Files, extra: &[&str]) -> Command {
    let mut c = bin();
    c.args(["sim", "--quiet", "--prefix", prefix, "--trajectory"])
        .arg(&f.plan)
        .arg("--log")
        .arg(&f.log)
        .arg("--summary")
        .arg(&f.summary)
        .args(extra)
        .stdin(Stdio::null());
    c
}

/// Stops the sidecar with SIGTERM (it writes its statistics) and checks that it was alive
/// and exits cleanly.
fn stop(mut c: Proc) {
    assert!(c.try_wait().unwrap().is_none(), "the sidecar died");
    // SAFETY: plain syscall on our own child.
    unsafe { libc::kill(c.id() as libc::pid_t, libc::SIGTERM) };
    let t = Instant::now();
    let st = loop {
        if let Some(st) = c.try_wait().unwrap() {
            break st;
        }
        assert!(t.elapsed() < Duration::from_secs(10), "no stop");
        std::thread::sleep(Duration::from_millis(10));
    };
    assert!(st.success(), "sidecar exit: {st}");
}

fn json(p: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

/// The executed trajectory, read without enforcing the limits (they are measured instead).
fn executed(p: &Path) -> JointTrajectory {
    let opts = ReadOptions {
        enforce_limits: false,
        ..ReadOptions::default()
    };
    match read_trajectory(p, &panda::chain(), opts)
        .unwrap()
        .trajectory
    {
        Trajectory::Joint(j) => j,
        Trajectory::Cartesian(_) => panic!("the log is not a joint trajectory"),
    }
}

/// The largest executed step relative to what the Panda's limits allow in one tick:
/// max |Δq|/(v·dt), |Δq̇|/(a·dt), |Δq̈|/(j·dt) over all joints and steps.
fn steps(t: &JointTrajectory) -> [f64; 3] {
    let l = panda::limits();
    let dt = t.dt();
    let (q, dq, ddq) = (t.positions(), t.velocities(), t.accelerations());
    let mut w = [0.0f64; 3];
    for i in 1..t.len() {
        for j in 0..7 {
            let k = i * 7 + j;
            w[0] = w[0].max((q[k] - q[k - 7]).abs() / (l.dq_max[j] * dt));
            w[1] = w[1].max((dq[k] - dq[k - 7]).abs() / (l.ddq_max[j] * dt));
            w[2] = w[2].max((ddq[k] - ddq[k - 7]).abs() / (l.dddq_max[j] * dt));
        }
    }
    w
}

/// The largest executed velocity and acceleration relative to the Panda's limits.
fn limits_used(t: &JointTrajectory) -> [f64; 2] {
    let l = panda::limits();
    let mut w = [0.0f64; 2];
    for (i, (v, a)) in t.velocities().iter().zip(t.accelerations()).enumerate() {
        let j = i % 7;
        w[0] = w[0].max(v.abs() / l.dq_max[j]);
        w[1] = w[1].max(a.abs() / l.ddq_max[j]);
    }
    w
}

/// The worst margin of `t` for Task 1's grasp, from scratch.
fn worst_margin(t: &JointTrajectory) -> (f64, bool) {
    let s = scenario(Task::Task1).unwrap();
    let g = parse_grasp(s.grasp_toml, Path::new("g.toml")).unwrap();
    let (gs, _) = Gsfs::build(&g.contacts, &g.gsfs).unwrap();
    let (chain, object) = (panda::chain(), g.object());
    let mut p = Predictor::new(&chain, &object);
    let m = evaluate(&gs, &p.predict_joint_trajectory(t).unwrap());
    (m.worst_margin, m.first_violation.is_none())
}

/// One run of Task 1 with `fault` injected at [`FAULT_AT_MS`] for `ticks` ticks (`"none"`:
/// the same run without a fault).
fn run_fault(fault: &str, ticks: u64) -> (JointTrajectory, serde_json::Value, serde_json::Value) {
    let tag = format!("fault-{fault}");
    let f = files(&tag, Task::Task1);
    let prefix = format!(
        "slipguard_fdc_{}_{}",
        fault.replace('-', "_"),
        std::process::id()
    );
    let car = sidecar(&prefix, &f.grasp, &f.stats);
    let at = FAULT_AT_MS.to_string();
    let n = ticks.to_string();
    let args: Vec<&str> = if fault == "none" {
        vec![]
    } else {
        vec!["--fault", fault, "--fault-at-ms", &at, "--fault-ticks", &n]
    };
    let st = sim(&prefix, &f, &args).status().unwrap();
    assert!(st.success(), "{fault}: sim exit {st}");
    stop(car);
    (executed(&f.log), json(&f.stats), json(&f.summary))
}

#[test]
fn message_faults_during_a_correction_never_make_a_step_and_keep_the_correction() {
    let _one = one_at_a_time();
    // (fault, ticks, the state the guard reports, rejections recorded: exact or at least)
    type Case = (&'static str, u64, Option<u32>, (u64, bool));
    let cases: [Case; 9] = [
        // The guard reads the newest message each cycle, so it may miss some of them: a
        // sidecar descheduled for a few ms on a loaded machine missed all of 4 (CI, once), so
        // each lasts 10 ticks.
        ("nan-lookahead", 10, Some(state::BAD_INPUT), (1, false)),
        ("limit-lookahead", 10, Some(state::BAD_INPUT), (1, false)),
        ("len-lookahead", 10, Some(state::BAD_INPUT), (1, false)),
        ("seq-back", 10, Some(state::BAD_INPUT), (1, false)),
        // Reported once, then followed.
        ("seq-forward", 4, Some(state::BAD_INPUT), (1, true)),
        // A glitch of 4 ticks: reported once, never followed.
        ("time-jump", 4, Some(state::BAD_INPUT), (1, true)),
        ("stale-lookahead", 60, Some(state::STALE_INPUT), (0, true)),
        ("nan-joint-state", 10, Some(state::BAD_INPUT), (1, false)),
        // Corrupted on the robot's side: the guard sees nothing wrong.
        ("corrupt-corrected", 30, None, (0, true)),
    ];
    // The fault-free run the table compares every fault with.
    let (exec0, _, _) = run_fault("none", 0);
    let (w0, (m0, clean0)) = (steps(&exec0), worst_margin(&exec0));
    println!(
        "{:>18}     : steps/limit·dt q {:.3} dq {:.3} ddq {:.3}; worst margin {m0:+.4}",
        "none", w0[0], w0[1], w0[2]
    );
    assert!(clean0, "the fault-free run slips ({m0:+.4})");
    for (fault, ticks, st, (rejected, exact)) in cases {
        let (exec, stats, sum) = run_fault(fault, ticks);
        let w = steps(&exec);
        let (m, clean) = worst_margin(&exec);
        let states = stats["states"].as_array().unwrap();
        let seen = |s: u32| states[s as usize].as_u64().unwrap();
        println!(
            "{fault:>18} × {ticks:>2}: steps/limit·dt q {:.3} dq {:.3} ddq {:.3}; worst margin {m:+.4}; rejected {}; BAD {} STALE {}; robot refused {}, blends {}",
            w[0],
            w[1],
            w[2],
            stats["rejected_inputs"],
            seen(state::BAD_INPUT),
            seen(state::STALE_INPUT),
            sum["corrected_refused"],
            sum["blends"],
        );
        assert!(
            sum["faults_injected"].as_u64().unwrap() >= 1,
            "{fault}: injected"
        );
        // "As fault-free" (docs/online.md's fault table): the fault costs nothing the robot
        // executes beyond what two fault-free runs differ by. As processes the scheduling
        // moves a correction by a cycle or so from run to run: fault-free runs measured
        // -0.0284 to -0.0293 for the worst margin and 0.813-0.837 for the velocity step's
        // share of its limit. On a noisier host (2026-12-22) 6 of 10 runs, of the code before
        // and after that day's changes, failed two-sided bounds: the faulted runs printed
        // had their correction moved by a few cycles and ended safer and steeper (-0.0313
        // to -0.0329, a share of 0.900). So the bounds are one-sided, as harm is: at most
        // 0.002 less safe, and each share at most 0.1 above fault-free. A fault that cost the correction (+0.08) or made the robot
        // blend (a share near 1, and `blends` counted) is far outside.
        assert!(
            m <= m0 + 2e-3,
            "{fault}: worst margin {m:+.4}, fault-free {m0:+.4}"
        );
        for (k, (x, x0)) in w.iter().zip(w0).enumerate() {
            assert!(
                *x <= x0 + 0.1,
                "{fault}: step ratio {k} {x:.3}, fault-free {x0:.3}"
            );
        }
        assert_eq!(sum["blends"], 0, "{fault}: the robot blended");
        assert!(w.iter().all(|&x| x <= 1.0), "{fault}: a step {w:?}");
        let u = limits_used(&exec);
        assert!(u.iter().all(|&x| x <= 1.0), "{fault}: past a limit {u:?}");
        assert!(clean, "{fault}: the executed trajectory slips ({m:+.4})");
        assert!(
            !stats["correction_log"].as_array().unwrap().is_empty(),
            "{fault}: the guard corrected"
        );
        if let Some(s) = st {
            assert!(seen(s) >= 1, "{fault}: state {s} never reported");
        }
        let got = stats["rejected_inputs"].as_u64().unwrap();
        if exact {
            assert_eq!(got, rejected, "{fault}: rejections");
        } else {
            assert!(got >= rejected, "{fault}: rejections {got}");
        }
        if fault == "corrupt-corrected" {
            assert!(sum["corrected_refused"].as_u64().unwrap() >= 1);
        }
        assert_eq!(
            sum["from_plan"], 0,
            "{fault}: the robot never fell back to its plan"
        );
    }
}

#[test]
fn a_sidecar_killed_during_a_correction_and_restarted_never_makes_a_step() {
    kill_and_restart_the_sidecar(0);
}

/// A supervisor that restarts the sidecar after a delay (250 ms, far past the robot's
/// silent-guard threshold of 20 ms): the robot goes on executing the killed sidecar's last
/// horizon (1024 samples: the rest of Task 1's correction, then its end pose held), and the
/// restarted sidecar takes that horizon over.
#[test]
fn a_sidecar_restarted_late_leaves_the_robot_on_the_correction_it_executes() {
    kill_and_restart_the_sidecar(250);
}

/// Kills the sidecar 0.7 s into Task 1 (inside its correction) and starts another one
/// `delay_ms` later; checks the executed trajectory and the takeover.
fn kill_and_restart_the_sidecar(delay_ms: u64) {
    let _one = one_at_a_time();
    let tag = format!("fault-kill-{delay_ms}");
    let f = files(&tag, Task::Task1);
    let prefix = format!("slipguard_fdc_kill{delay_ms}_{}", std::process::id());
    let first = sidecar(&prefix, &f.grasp, &tmp(&tag, "first.json"));
    std::thread::sleep(Duration::from_millis(300));
    let mut robot = Proc(sim(&prefix, &f, &["--preroll-ms", "300"]).spawn().unwrap());
    // Kill it 0.7 s into the plan (inside the correction), restart it at once.
    std::thread::sleep(Duration::from_millis(300 + FAULT_AT_MS));
    let mut first = first;
    first.kill().unwrap();
    first.wait().unwrap();
    std::thread::sleep(Duration::from_millis(delay_ms));
    let second = sidecar(&prefix, &f.grasp, &f.stats);
    let st = robot.wait().unwrap();
    assert!(st.success(), "sim exit {st}");
    stop(second);
    let exec = executed(&f.log);
    let sum = json(&f.summary);
    let w = steps(&exec);
    let u = limits_used(&exec);
    let (m, clean) = worst_margin(&exec);
    let stats = json(&f.stats);
    println!(
        "sidecar SIGKILL at {FAULT_AT_MS} ms, restart {delay_ms} ms later: steps/limit·dt q {:.3} dq {:.3} ddq {:.3}; |dq|/limit {:.3}, |ddq|/limit {:.3}; worst margin {m:+.4} (clean: {clean}); blends {}, guard lost {}; offset taken over {} from {}",
        w[0],
        w[1],
        w[2],
        u[0],
        u[1],
        sum["blends"],
        sum["guard_lost"],
        stats["adopted_offset"],
        stats["adopted_from"]
    );
    assert!(w.iter().all(|&x| x <= 1.0), "a step {w:?}");
    assert!(
        !stats["adopted_offset"].is_null(),
        "the restarted sidecar took the robot's offset over"
    );
    assert_eq!(
        stats["adopted_from"], "ExecutedHorizon",
        "from the horizon the robot executed"
    );
    // It went on with the correction the robot was executing: the object stays put.
    assert!(clean, "the executed trajectory slips ({m:+.4})");
    assert!(
        stats["cycles"].as_u64().unwrap() > 100,
        "the second sidecar ran"
    );
}

#[test]
fn a_sim_killed_during_a_correction_and_restarted_is_followed_and_corrected_again() {
    let _one = one_at_a_time();
    let f = files("fault-simkill", Task::Task1);
    let prefix = format!("slipguard_fdc_simkill_{}", std::process::id());
    let car = sidecar(&prefix, &f.grasp, &f.stats);
    std::thread::sleep(Duration::from_millis(300));
    // The first robot dies 0.7 s into the plan, inside the correction (SIGKILL: no clean-up).
    let mut first = Proc(sim(&prefix, &f, &["--preroll-ms", "300"]).spawn().unwrap());
    std::thread::sleep(Duration::from_millis(300 + FAULT_AT_MS));
    first.kill().unwrap();
    first.wait().unwrap();
    // The robot restarts and plays the task again from its start.
    let st = sim(&prefix, &f, &["--preroll-ms", "300"]).status().unwrap();
    assert!(st.success(), "the restarted sim: {st}");
    stop(car);
    let exec = executed(&f.log);
    let w = steps(&exec);
    let u = limits_used(&exec);
    let (m, clean) = worst_margin(&exec);
    let stats = json(&f.stats);
    let states = stats["states"].as_array().unwrap();
    println!(
        "sim SIGKILL at {FAULT_AT_MS} ms + restart: the new run's steps/limit·dt q {:.3} dq {:.3} ddq {:.3}, limits used {:.3} {:.3}; worst margin {m:+.4}; sidecar states {states:?}, rejected {}",
        w[0], w[1], w[2], u[0], u[1], stats["rejected_inputs"]
    );
    assert!(w.iter().all(|&x| x <= 1.0), "a step {w:?}");
    assert!(u.iter().all(|&x| x <= 1.0), "past a limit {u:?}");
    assert!(clean, "the restarted run is corrected again ({m:+.4})");
    assert!(
        states[state::STALE_INPUT as usize].as_u64().unwrap() >= 20,
        "the dead robot's input went stale"
    );
    assert!(
        stats["corrections"].as_u64().unwrap() >= 2,
        "both runs corrected"
    );
}

/// A 40 s plan: joints 1 and 4 swing ±0.3 rad at 0.25 Hz around the ready pose.
fn swing(path: &Path, secs: f64) {
    let n = (secs * 1000.0) as usize;
    let w = 2.0 * std::f64::consts::PI * 0.25;
    let (mut q, mut dq, mut ddq) = (vec![], vec![], vec![]);
    for i in 0..n {
        let t = i as f64 * 1e-3;
        let (s, c) = ((w * t).sin(), (w * t).cos());
        for (j, q0) in panda::Q_READY.iter().enumerate() {
            let a = if j == 0 || j == 3 { 0.3 } else { 0.0 };
            q.push(q0 + a * s);
            dq.push(a * w * c);
            ddq.push(-a * w * w * s);
        }
    }
    let t = JointTrajectory::new(0.0, 1e-3, 7, q, Some(dq), Some(ddq)).unwrap();
    write_text(path, &joint_csv(&t, true)).unwrap();
}

/// Files in the shared-memory file system: the memory the iceoryx2 processes hold.
fn shm_files() -> usize {
    walk(Path::new("/dev/shm"))
}

/// iceoryx2's node directories (`/tmp/iceoryx2/nodes/<id>/`): one per node, alive or dead
/// and not yet cleaned up.
fn node_dirs() -> usize {
    std::fs::read_dir("/tmp/iceoryx2/nodes").map_or(0, |r| {
        r.flatten()
            .filter(|e| e.file_type().is_ok_and(|t| t.is_dir()))
            .count()
    })
}

/// Dead nodes that iceoryx2 0.10 leaves behind, allowed over 100 kills. The kills here land
/// at start-up, while a process creates its node or cleans up another's; some nodes then
/// keep a tag file or their `node.details` and nothing else, and every later cleanup fails
/// on them (`InternalError`; upstream's eclipse-iceoryx/iceoryx2#1967 describes the port-tag
/// case). Such a node is a directory of small files and three monitor files; it holds no
/// shared memory (asserted separately). Seen here: 1 to 8 per 100 kills, in four runs. A
/// node leaked by every kill would be 100.
const UNCLEANABLE_NODES_PER_100_KILLS: usize = 25;

fn walk(d: &Path) -> usize {
    std::fs::read_dir(d).map_or(0, |r| {
        r.flatten()
            .map(|e| {
                let p = e.path();
                if p.is_dir() { walk(&p) } else { 1 }
            })
            .sum()
    })
}

#[test]
fn fifty_sidecar_and_fifty_sim_kill_restart_rounds() {
    let _one = one_at_a_time();
    let tag = "fault-rounds";
    let f = Files {
        grasp: tmp(tag, "grasp.toml"),
        plan: tmp(tag, "swing.csv"),
        log: tmp(tag, "executed.csv"),
        stats: tmp(tag, "sidecar.json"),
        summary: tmp(tag, "sim.json"),
    };
    write_text(&f.grasp, scenario(Task::Task1).unwrap().grasp_toml).unwrap();
    swing(&f.plan, 40.0);
    let prefix = format!("slipguard_fdc_rounds_{}", std::process::id());
    let shm_before = shm_files();
    let nodes_before = node_dirs();
    // 50 sidecar rounds under one robot.
    let mut car = sidecar(&prefix, &f.grasp, &tmp(tag, "car0.json"));
    std::thread::sleep(Duration::from_millis(300));
    let mut robot = Proc(sim(&prefix, &f, &["--preroll-ms", "100"]).spawn().unwrap());
    std::thread::sleep(Duration::from_millis(500));
    let t = Instant::now();
    for round in 0..50 {
        car.kill().unwrap();
        car.wait().unwrap();
        car = sidecar(
            &prefix,
            &f.grasp,
            &tmp(tag, &format!("car{}.json", round + 1)),
        );
        std::thread::sleep(Duration::from_millis(150 + 97 * (round % 3)));
        assert!(
            car.try_wait().unwrap().is_none(),
            "round {round}: the sidecar exited"
        );
        assert!(
            robot.try_wait().unwrap().is_none(),
            "round {round}: the sim exited"
        );
    }
    let sidecar_rounds = t.elapsed();
    // SIGTERM ends the sim cleanly (it writes its log).
    unsafe { libc::kill(robot.id() as libc::pid_t, libc::SIGTERM) };
    assert!(robot.wait().unwrap().success());
    let exec = executed(&f.log);
    let w = steps(&exec);
    let sum = json(&f.summary);
    println!(
        "50 sidecar restarts in {sidecar_rounds:?} under one sim: {} samples, steps/limit·dt q {:.3} dq {:.3} ddq {:.3}; blends {}, guard lost {}",
        exec.len(),
        w[0],
        w[1],
        w[2],
        sum["blends"],
        sum["guard_lost"]
    );
    assert!(w.iter().all(|&x| x <= 1.0), "a step {w:?}");
    // 50 sim rounds under one sidecar.
    for round in 0..50 {
        let mut r = Proc(sim(&prefix, &f, &["--preroll-ms", "0"]).spawn().unwrap());
        std::thread::sleep(Duration::from_millis(120 + 53 * (round % 3)));
        assert!(
            r.try_wait().unwrap().is_none(),
            "round {round}: the sim exited (ports?)"
        );
        r.kill().unwrap();
        r.wait().unwrap();
        assert!(
            car.try_wait().unwrap().is_none(),
            "round {round}: the sidecar exited"
        );
    }
    // The last robot plays on to a clean stop.
    let mut r = Proc(sim(&prefix, &f, &["--preroll-ms", "0"]).spawn().unwrap());
    std::thread::sleep(Duration::from_millis(1500));
    unsafe { libc::kill(r.id() as libc::pid_t, libc::SIGTERM) };
    assert!(r.wait().unwrap().success());
    let sum = json(&f.summary);
    assert!(sum["from_corrected"].as_u64().unwrap() > 1000, "{sum}");
    assert!(
        matches!(sum["last_status_state"].as_u64(), Some(0 | 1)),
        "the guard follows the last robot: {sum}"
    );
    stop(car);
    let (shm_after, nodes_after) = (shm_files(), node_dirs());
    println!(
        "/dev/shm files: {shm_before} before, {shm_after} after; iceoryx2 node directories: {nodes_before} before, {nodes_after} after"
    );
    // Every dead process's shared memory is removed by the next one that starts (one file
    // more at most: the machine-wide management segment the first node creates).
    assert!(
        shm_after <= shm_before + 1,
        "shared memory leaks: {shm_before} files in /dev/shm before, {shm_after} after"
    );
    assert!(
        nodes_after <= nodes_before + UNCLEANABLE_NODES_PER_100_KILLS,
        "dead nodes are not cleaned up: {nodes_before} node directories before, {nodes_after} after 100 kills"
    );
}
