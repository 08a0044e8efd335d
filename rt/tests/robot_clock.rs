//! The robot's clock, not the sidecar's: the FR3's Task 1 through the guard with the robot
//! side and the guard's cycle in one thread (no timing involved), the robot ticking on its
//! own clock — 10 % and 20 % slower than the sidecar's (franka-sim runs at 0.8–0.9× real
//! time), 10 % faster, and with lost commands (libfranka's `Duration` of 2, 3 and 20 ms) —
//! while the sidecar wakes every millisecond of its own. Judged as a Franka control box
//! judges the commands: every 1 ms cycle of the robot (the lost ones as the box extrapolates
//! them) within the FR3's velocity, acceleration and jerk limits by backward differences;
//! the commanded trajectory re-analysed from scratch keeps every margin ≤ 0; the run ends on
//! the plan's last pose.
//!
//! Before the guard took its clock from the robot's joint state, a robot clock 20 % slow
//! left the guard planning on the sidecar's clock: its slow-down was never in place and the
//! executed worst margin was +0.105 (the plan's +0.083).

mod common;

use common::robot_loop::{self, DT_NS, Run, Setup};
use slipguard::scenario::Task;
use slipguard_rt::robot_side::{LAG_SLACK, RobotOptions};

/// Plays the FR3's Task 1: the robot's tick `k` comes `wall_per_tick_ns` of the sidecar's
/// clock after the last and is `gap(k)` robot ticks long; the sidecar runs a cycle every
/// 1 ms of its own clock on what the robot published last.
fn play(wall_per_tick_ns: u64, gap: &dyn Fn(u64) -> u64) -> Run {
    play_task(
        Task::Task1,
        true,
        RobotOptions::default(),
        0,
        wall_per_tick_ns,
        gap,
    )
}

/// [`play`] for `task` on the FR3 (`fr3`) or the Panda, with the robot side's `opts`, each
/// `Corrected` reaching the robot `delay` of its ticks after the guard's cycle wrote it (0:
/// at its next tick).
fn play_task(
    task: Task,
    fr3: bool,
    opts: RobotOptions,
    delay: u64,
    wall_per_tick_ns: u64,
    gap: &dyn Fn(u64) -> u64,
) -> Run {
    let (chain, object, gs, plan) = robot_loop::task_parts(task, fr3);
    let setup = Setup {
        chain: &chain,
        object: &object,
        gsfs: &gs,
        plan: &plan,
    };
    robot_loop::play(&setup, opts, delay, wall_per_tick_ns, gap, 0)
}

fn check(name: &str, r: &Run) {
    println!("{name}: {r:?}");
    assert!(r.plan_margin > 0.0, "the plan slips: {r:?}");
    assert!(r.corrections > 0, "{name}: the guard corrected nothing");
    // No reorientation is in place before the FR3's slip in time: the guard slows down.
    assert!(r.lag_ms > 0.0, "{name}: no slow-down: {r:?}");
    assert!(
        r.worst.iter().all(|w| *w <= 1.0),
        "{name}: a command the control box refuses: {r:?}"
    );
    assert!(
        r.worst_margin <= 0.0,
        "{name}: the executed motion slips: {r:?}"
    );
    assert!(r.end_error < 1e-6, "{name}: ends off the plan: {r:?}");
    assert_eq!(r.blends, 0, "{name}: {r:?}");
}

#[test]
fn a_robot_clock_on_the_sidecars_is_corrected_and_ends_on_the_plan() {
    check("robot clock = sidecar clock", &play(DT_NS, &|_| 1));
}

#[test]
fn a_robot_clock_ten_percent_slow_is_corrected_as_on_time() {
    check("robot clock 10 % slow", &play(1_111_111, &|_| 1));
}

#[test]
fn a_robot_clock_twenty_percent_slow_is_corrected_as_on_time() {
    check("robot clock 20 % slow", &play(1_250_000, &|_| 1));
}

#[test]
fn a_robot_clock_ten_percent_fast_is_corrected_as_on_time() {
    check("robot clock 10 % fast", &play(909_091, &|_| 1));
}

#[test]
fn lost_commands_of_two_and_three_ms_on_a_slow_robot_clock_pass_the_control_boxs_checks() {
    let r = play(1_111_111, &|k| match k % 97 {
        13 => 2,
        61 => 3,
        _ => 1,
    });
    assert!(r.lost_ticks > 20, "{r:?}");
    check("10 % slow, 2 and 3 ms ticks", &r);
}

#[test]
fn a_lookahead_from_the_robots_next_sample_on_is_covered_on_every_tick() {
    // Task 2 on the Panda, 1024 samples 1 ms apart: the guard slows the plan down. A robot
    // that sends its plan from its next sample on (no slack for the lag the guard adds
    // meanwhile) and executes the newest checked sample for now must find one for its tick in
    // every `Corrected`, also when the message reaches it ticks late. Before the guard's
    // cache kept samples before a full horizon, 570 of them began after the robot's next
    // tick (1519 with the message 12 ticks late); the robot side here falls back to the
    // `Corrected` it holds, a robot written from the page to its plan.
    for (slack, delay) in [(LAG_SLACK, 0), (0, 0), (0, 3), (0, 12)] {
        let opts = RobotOptions {
            lookahead_slack: slack,
            ..RobotOptions::default()
        };
        let r = play_task(Task::Task2, false, opts, delay, DT_NS, &|_| 1);
        let name =
            format!("lookahead from {slack} samples before now, Corrected {delay} ticks late");
        println!("Task 2, {name}: {r:?}");
        assert_eq!(
            r.uncovered, 0,
            "{name}: Corrected after the robot's tick: {r:?}"
        );
        assert!(r.lag_ms > 0.0, "{name}: no slow-down: {r:?}");
        assert!(
            r.from_plan <= 2,
            "{name}: ticks off the guard's stream: {r:?}"
        );
        assert_eq!(r.blends, 0, "{name}: {r:?}");
        assert!(r.worst.iter().all(|w| *w <= 1.0), "{name}: {r:?}");
        assert!(
            r.worst_margin <= 0.0,
            "{name}: the executed motion slips: {r:?}"
        );
        assert!(r.end_error < 1e-6, "{name}: ends off the plan: {r:?}");
    }
}

/// A plan solved by IK ends "at rest" to rounding (Task 1's last sample: speeds ~1e-14 rad/s,
/// accelerations ~1e-10 rad/s²): past its end its lookahead still reaches a full horizon
/// ahead, so that the guard can release what it holds there. With an exact-zero test the
/// lookahead shrank to the plan's end, the guard could not release a 0.19 rad hold on the
/// replanned Task 1 (`tests/replanning.rs`, bumps 400 ms ahead), and the robot blended back
/// to the plan at its limits (the re-analysed margin +0.825 against the plan's +0.109).
#[test]
fn a_plan_that_ends_at_rest_to_rounding_gets_a_full_lookahead_past_its_end() {
    use slipguard_rt::messages::Lookahead;
    use slipguard_rt::robot_side::{AT_REST, RobotSide};
    let (chain, _, _, t) = robot_loop::task_parts(Task::Task1, false);
    let n = t.len();
    let last_ddq = &t.accelerations()[(n - 1) * 7..];
    assert!(
        last_ddq.iter().any(|a| *a != 0.0) && last_ddq.iter().all(|a| a.abs() <= AT_REST[1]),
        "Task 1 ends at rest to rounding: {last_ddq:?}"
    );
    let mut robot = RobotSide::new(
        robot_loop::rows(t.positions()),
        robot_loop::rows(t.velocities()),
        robot_loop::rows(t.accelerations()),
        DT_NS,
        chain.limits(),
        RobotOptions::default(),
    )
    .unwrap();
    robot.set_plan_start(1_000_000_000);
    let mut la: Box<Lookahead> = Box::new(slipguard_rt::sidecar::zeroed());
    // 0.5 s past the plan's end: a full window at the last pose, at rest.
    let t_end = 1_000_000_000 + (n as u64 + 500) * DT_NS;
    assert!(robot.write_lookahead(t_end, &mut la));
    assert_eq!(la.len as usize, RobotOptions::default().horizon);
    assert!(
        la.t0_ns > 1_000_000_000 + n as u64 * DT_NS,
        "moves on with the robot's time past the plan's end"
    );
    let q_last = &t.positions()[(n - 1) * 7..];
    assert!((0..la.len as usize).all(|i| la.q[i][..] == *q_last && la.dq[i] == [0.0; 7]));
}
