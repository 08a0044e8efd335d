//! The online guard as two processes: `slipguard sidecar` and `slipguard sim` on a private
//! service prefix. The executed trajectories of both paper tasks are clean while the plans
//! are not, and the executed streams are continuous — on the Panda, and Task 1 on the FR3
//! (the same kinematics, tighter acceleration and jerk limits).

mod common;

use std::process::Stdio;
use std::time::{Duration, Instant};

use common::{bin, one_at_a_time, tmp};
use slipguard::grasp::Gsfs;
use slipguard::io::parse_grasp;
use slipguard::io::{ReadOptions, joint_csv, read_trajectory, write_text};
use slipguard::margin::evaluate;
use slipguard::predict::Predictor;
use slipguard::scenario::{Task, scenario};
use slipguard::trajectory::Trajectory;

/// The joint trajectory run `tag`'s `sim` executed, read from its log for `chain`.
fn executed_log(
    tag: &str,
    chain: &slipguard::robot::Chain,
) -> slipguard::trajectory::JointTrajectory {
    let Trajectory::Joint(exec) =
        read_trajectory(&tmp(tag, "executed.csv"), chain, ReadOptions::default())
            .unwrap()
            .trajectory
    else {
        panic!("the log is not a joint trajectory")
    };
    exec
}

/// One run of `sidecar` and `sim` as processes on `task` with `horizon` lookahead samples 1 ms
/// apart (sim's default spacing): the executed trajectory re-analysed from scratch has every
/// margin ≤ 0, every step within v·dt, a·dt and j·dt of the robot's limits, the plan's end
/// state, and the plan's duration plus exactly the lag the guard reported. `robot` is the
/// built-in robot (`panda`, `fr3`) named in the grasp file and given to `sim`.
fn run_case(task: Task, horizon: usize, robot: &str) {
    let s = scenario(task).unwrap();
    let grasp_text = s
        .grasp_toml
        .replacen("robot = \"panda\"", &format!("robot = \"{robot}\""), 1);
    let tag = format!("online-{task:?}-{horizon}-{robot}");
    run_processes(
        &tag,
        &grasp_text,
        None,
        &s.trajectory,
        Some(robot),
        horizon,
        &[],
    );
}

/// [`run_case`]'s run and checks for a grasp file's text (with a URDF written beside it as
/// `ur5e.urdf` when given) and a plan; `sim --robot` is `robot`, or the grasp file; `extra`
/// are more `sim` arguments. Returns `sim`'s summary.
fn run_processes(
    tag: &str,
    grasp_text: &str,
    urdf: Option<&str>,
    trajectory: &slipguard::trajectory::JointTrajectory,
    robot: Option<&str>,
    horizon: usize,
    extra: &[&str],
) -> serde_json::Value {
    // Each pair of processes has the machine's two cores to itself: the guard's answers to a
    // replanning plan depend on when its lookaheads arrive.
    let _one = one_at_a_time();
    let (grasp, plan, log) = (
        tmp(tag, "grasp.toml"),
        tmp(tag, "plan.csv"),
        tmp(tag, "executed.csv"),
    );
    let (stats, summary) = (tmp(tag, "sidecar.json"), tmp(tag, "sim.json"));
    write_text(&grasp, grasp_text).unwrap();
    if let Some(u) = urdf {
        write_text(&tmp(tag, "ur5e.urdf"), u).unwrap();
    }
    write_text(&plan, &joint_csv(trajectory, true)).unwrap();
    let g = parse_grasp(grasp_text, &grasp).unwrap();
    let chain = g.chain(&grasp).unwrap();
    let d = chain.dof();
    let robot = robot.map_or_else(|| grasp.display().to_string(), str::to_string);
    let robot = robot.as_str();
    let prefix = format!(
        "slipguard_test_{}_{}",
        tag.replace('-', "_"),
        std::process::id()
    );
    let mut sidecar = bin()
        .args(["sidecar", "--quiet", "--prefix", &prefix, "--grasp"])
        .arg(&grasp)
        .arg("--stats")
        .arg(&stats)
        .stdin(Stdio::null())
        .spawn()
        .unwrap();
    let sim = bin()
        .args([
            "sim",
            "--quiet",
            "--robot",
            robot,
            "--prefix",
            &prefix,
            "--horizon",
        ])
        .arg(horizon.to_string())
        .arg("--trajectory")
        .arg(&plan)
        .arg("--log")
        .arg(&log)
        .arg("--summary")
        .arg(&summary)
        .args(extra)
        .status()
        .unwrap();
    assert!(sim.success());
    assert!(sidecar.try_wait().unwrap().is_none(), "the sidecar died");
    // SAFETY: plain syscall on our own child.
    unsafe { libc::kill(sidecar.id() as libc::pid_t, libc::SIGTERM) };
    let t = Instant::now();
    let st = loop {
        if let Some(st) = sidecar.try_wait().unwrap() {
            break st;
        }
        assert!(
            t.elapsed() < Duration::from_secs(10),
            "the sidecar did not stop"
        );
        std::thread::sleep(Duration::from_millis(10));
    };
    assert!(st.success(), "sidecar exit: {st}");

    let (gs, _) = Gsfs::build(&g.contacts, &g.gsfs).unwrap();
    let object = g.object();
    let mut p = Predictor::new(&chain, &object);
    let before = evaluate(&gs, &p.predict_joint_trajectory(trajectory).unwrap());
    let Trajectory::Joint(exec) = read_trajectory(&log, &chain, ReadOptions::default())
        .unwrap()
        .trajectory
    else {
        panic!("the log is not a joint trajectory")
    };
    let after = evaluate(&gs, &p.predict_joint_trajectory(&exec).unwrap());
    let sum: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&summary).unwrap()).unwrap();
    let lag_ns = sum["lag_ns"].as_u64().unwrap();
    println!(
        "{tag}, {horizon} samples at 1 ms: plan worst margin {:+.4}, executed {:+.4} (target −0.01), {} ms added",
        before.worst_margin,
        after.worst_margin,
        lag_ns / 1_000_000
    );
    assert!(before.first_violation.is_some(), "the plan should slip");
    assert!(after.first_violation.is_none(), "{:?}", after.violations);
    assert!(after.worst_margin <= 0.0);
    // The plan's duration, the lag its slow-downs added, and the time past its end until the
    // guard had the robot on its last pose at rest.
    let overtime_ns = sum["overtime_ns"].as_u64().unwrap();
    assert_eq!(
        exec.len(),
        trajectory.len() + lag_ns.div_ceil(1_000_000) as usize + (overtime_ns / 1_000_000) as usize,
        "the plan's duration plus the reported lag and overtime"
    );
    assert!(
        overtime_ns <= 3_000_000_000,
        "{overtime_ns} ns past the end"
    );
    let n = exec.len();
    let end_gap = exec.positions()[(n - 1) * d..]
        .iter()
        .zip(&trajectory.positions()[(trajectory.len() - 1) * d..])
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f64, f64::max);
    println!(
        "{tag}: ends {end_gap:.1e} rad from the plan's last pose, {} ms past its end",
        overtime_ns / 1_000_000
    );
    // On the plan's last pose (a replanned plan ends there too: its bumps end before).
    assert!(end_gap <= 1e-6, "ends {end_gap} rad from the plan's end");
    // Continuity: every executed step within what the robot's limits allow in one step.
    let l = chain.limits();
    let (q, dq, ddq, dt) = (
        exec.positions(),
        exec.velocities(),
        exec.accelerations(),
        exec.dt(),
    );
    for i in 1..exec.len() {
        for j in 0..d {
            let k = i * d + j;
            assert!(
                (q[k] - q[k - d]).abs() <= l.dq_max[j] * dt,
                "q jump at {i} joint {j}"
            );
            assert!(
                (dq[k] - dq[k - d]).abs() <= l.ddq_max[j] * dt,
                "dq jump at {i} joint {j}"
            );
            assert!(
                (ddq[k] - ddq[k - d]).abs() <= l.dddq_max[j] * dt,
                "ddq jump at {i} joint {j}"
            );
        }
    }
    let stats: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    assert!(
        !stats["correction_log"].as_array().unwrap().is_empty(),
        "the guard did something"
    );
    assert_eq!(stats["rejected_inputs"].as_u64(), Some(0));
    // The project's robot side keeps the protocol page: the guard reports no breach.
    assert_eq!(
        stats["breaches"],
        serde_json::json!({"skipped_ticks": 0, "off_clock_lookaheads": 0, "off_stream_ticks": 0}),
        "the guard's contract checks of sim ({tag})"
    );
    sum
}

/// Both paper tasks, with 1024 and with 512 samples 1 ms apart, one after the other (each
/// pair of processes has the machine's two cores to itself).
#[test]
fn sidecar_and_sim_processes_hold_both_tasks_with_a_1_ms_lookahead() {
    for task in [Task::Task1, Task::Task2] {
        for horizon in [1024, 512] {
            run_case(task, horizon, "panda");
        }
    }
    // Task 1 on the FR3: its acceleration (10 rad/s²) and jerk (5000 rad/s³) limits leave
    // less headroom than the Panda's, and the guard corrects within them (slowing down a
    // little where reorientation alone cannot).
    run_case(Task::Task1, 1024, "fr3");
}

/// Issue 28: Task 1 with its friction known only as μ ∈ [0.25, 0.35] (`docs/friction.md`)
/// as two processes — the sidecar keeps the bottom, and [`run_processes`] judges the
/// executed run there, then the executed object poses go to rapier at μ 0.25 and 0.35. The
/// guard slows the first run down (×0.7); its reorientation for the second run, whose move
/// lay inside the slowed samples, was not judged (a reorientation under a slow-down was not
/// checked against the plan) and made the run slip at 0.25 (+0.021); it is now judged, undone
/// as harmful, and the slow-down covers the second run too (about 570 ms added).
#[test]
fn task1_with_a_friction_range_is_held_online_at_the_bottom_of_it() {
    let s = scenario(Task::Task1).unwrap();
    let text = s.grasp_toml.replace("\nmu = 0.35", "\nmu = [0.25, 0.35]");
    let tag = "online-friction-range";
    run_processes(tag, &text, None, &s.trajectory, Some("panda"), 1024, &[]);
    let g = parse_grasp(&text, std::path::Path::new("g.toml")).unwrap();
    assert!(g.has_friction_range());
    let chain = g.chain(std::path::Path::new("g.toml")).unwrap();
    let exec = executed_log(tag, &chain);
    let object = g.object();
    let poses: Vec<_> = Predictor::new(&chain, &object)
        .predict_joint_trajectory(&exec)
        .unwrap()
        .samples
        .iter()
        .map(|p| p.state.pose)
        .collect();
    let slides = [0.25f32, 0.35].map(|mu| slipguard_test_support::plate_slide(&poses, mu, 1e-3));
    println!(
        "{tag}: the executed cube slides {:.2} mm at μ 0.25, {:.2} mm at 0.35 in rapier",
        slides[0] * 1e3,
        slides[1] * 1e3
    );
    // rapier creeps ~0.6 mm under a sudden load (`tests/physics.rs`).
    assert!(slides.iter().all(|&d| d < 1e-3), "{slides:?}");
}

/// Issue 28's live run through the new service, as two processes: Task 1 planned and
/// guarded at μ 0.35, `sim --grasp-at` sends the grasp file with μ 0.25 at 0.4 s on the plan
/// clock (a slip detector's lower friction), then a degenerate one (every contact at one
/// point) at 0.6 s. The sidecar swaps the first in (Status reports its revision; built off
/// the cycle) and refuses the second, naming why, keeping the first. Besides
/// [`run_processes`]' checks at 0.35 (clean, continuous, on the plan's end), what the robot
/// executed from 50 ms after the change (the build, a few ms, and the 20 ms commit window) is
/// clean at 0.25, re-analysed from scratch, while the plan there is not, and the cube stays
/// on its plate in rapier at 0.25.
#[test]
fn a_grasp_changed_over_the_service_is_swapped_in_and_a_degenerate_one_refused() {
    let s = scenario(Task::Task1).unwrap();
    let tag = "online-grasp-change";
    let low_text = s.grasp_toml.replace("\nmu = 0.35", "\nmu = 0.25");
    let mut flat = String::new();
    for line in low_text.lines() {
        if line.starts_with("position = ") {
            flat.push_str("position = [0.0, 0.0, -0.025]\n");
        } else {
            flat.push_str(line);
            flat.push('\n');
        }
    }
    let (low, degenerate) = (tmp(tag, "mu025.toml"), tmp(tag, "flat.toml"));
    write_text(&low, &low_text).unwrap();
    write_text(&degenerate, &flat).unwrap();
    let (a, b) = (
        format!("400:{}", low.display()),
        format!("600:{}", degenerate.display()),
    );
    let sum = run_processes(
        tag,
        s.grasp_toml,
        None,
        &s.trajectory,
        Some("panda"),
        1024,
        &["--grasp-at", &a, "--grasp-at", &b],
    );
    assert_eq!(sum["grasps_sent"], serde_json::json!([[400, 1], [600, 2]]));
    assert_eq!(
        (
            sum["grasp_revision"].as_u64(),
            sum["grasp_refused"].as_u64()
        ),
        (Some(1), Some(1)),
        "the guard's last status: the first grasp in force, the second refused"
    );
    let stats: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(tmp(tag, "sidecar.json")).unwrap()).unwrap();
    let changes = stats["grasp_changes"].as_array().unwrap();
    assert_eq!(changes.len(), 2, "{changes:?}");
    assert_eq!(changes[0]["swapped"], true);
    assert_eq!(changes[1]["swapped"], false);
    assert!(
        changes[1]["refused"].as_str().unwrap().contains("flat"),
        "{}",
        changes[1]["refused"]
    );
    println!(
        "{tag}: built in {:.1} ms off the cycle; refused: {}",
        changes[0]["build_ns"].as_f64().unwrap() * 1e-6,
        changes[1]["refused"]
    );
    // From 50 ms after the change on, clean at 0.25.
    let g = parse_grasp(&low_text, &low).unwrap();
    let chain = g.chain(&low).unwrap();
    let exec = executed_log(tag, &chain);
    let (gs, _) = Gsfs::build(&g.contacts, &g.gsfs).unwrap();
    let object = g.object();
    let mut p = Predictor::new(&chain, &object);
    let from = 450;
    let mut worst_after = |t: &slipguard::trajectory::JointTrajectory| {
        evaluate(&gs, &p.predict_joint_trajectory(t).unwrap())
            .margins
            .iter()
            .skip(from)
            .copied()
            .fold(f64::NEG_INFINITY, f64::max)
    };
    let (executed, plan) = (worst_after(&exec), worst_after(&s.trajectory));
    println!("{tag}: at μ 0.25 from 0.45 s on: plan {plan:+.4}, executed {executed:+.4}");
    assert!(plan > 0.0, "the plan slips at 0.25 after the change");
    assert!(
        executed <= 0.0,
        "executed after the change: {executed:+.4} at 0.25"
    );
    let poses: Vec<_> = Predictor::new(&chain, &object)
        .predict_joint_trajectory(&exec)
        .unwrap()
        .samples
        .iter()
        .skip(from)
        .map(|x| x.state.pose)
        .collect();
    let slide = slipguard_test_support::plate_slide(&poses, 0.25, 1e-3);
    println!(
        "{tag}: rapier at 0.25 from 0.45 s on: {:.2} mm",
        slide * 1e3
    );
    // rapier creeps ~0.6 mm under a sudden load (`tests/physics.rs`).
    assert!(slide < 1e-3, "the cube slides {slide} m at 0.25");
}

/// A 6-joint arm as two processes: the UR5e swing (`scenario ur5e-swing`), its slip
/// (+0.128) corrected by the sidecar on six joints carried in the payloads' 7 slots, `sim`
/// playing it as the robot named by the grasp file (the URDF's limits with the file's
/// `[limits]`), the executed log written with six joint columns.
#[test]
fn sidecar_and_sim_processes_hold_the_ur5e_swing_on_six_joints() {
    let (toml, urdf, traj) = slipguard::scenario::ur5e_swing().unwrap();
    run_processes("online-ur5e", toml, Some(urdf), &traj, None, 1024, &[]);
    let log = std::fs::read_to_string(tmp("online-ur5e", "executed.csv")).unwrap();
    assert!(
        log.starts_with("t,q1,q2,q3,q4,q5,q6,dq1,"),
        "{}",
        &log[..40]
    );
}

/// A planner that replans every 50 ms while the guard corrects: `sim --replan-every 50`
/// adds a smooth 0.02 rad, 0.4 s bump to one joint of Task 1's plan (the joints in turn)
/// from 0.4 s ahead of the robot on, 20 times a second, so that every lookahead after a
/// replan differs from the one before over the rest of the horizon. The slip is still
/// corrected; the executed trajectory is still clean from scratch and continuous within
/// the limits. (With changes that start 0.1–0.3 s ahead it is not: `docs/online.md`, "Replanning".)
#[test]
fn a_plan_that_changes_every_50_ms_is_still_held_clean() {
    let s = scenario(Task::Task1).unwrap();
    let sum = run_processes(
        "online-replan",
        s.grasp_toml,
        None,
        &s.trajectory,
        Some("panda"),
        1024,
        &["--replan-every", "50"],
    );
    let replans = sum["replans"].as_u64().unwrap();
    println!("{replans} replans");
    assert!(replans >= 20, "{sum}");
}
