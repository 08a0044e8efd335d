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

use slipguard::grasp::Gsfs;
use slipguard::io::parse_grasp;
use slipguard::margin::evaluate;
use slipguard::online::{Joints, OnlineGuard, OnlineOptions};
use slipguard::predict::Predictor;
use slipguard::robot::fr3;
use slipguard::scenario::{Task, scenario};
use slipguard::trajectory::JointTrajectory;
use slipguard_rt::cycle::{CycleConfig, CycleInput, GuardCycle};
use slipguard_rt::messages::{Corrected, JointState, Lookahead, Status};
use slipguard_rt::robot::{LAG_SLACK, RobotOptions, RobotSide};
use slipguard_rt::sidecar::zeroed;
use slipguard_test_support::worst_backward_differences;

const DT_NS: u64 = 1_000_000;

fn rows(v: &[f64]) -> Vec<Joints> {
    v.chunks_exact(7)
        .map(|c| std::array::from_fn(|k| c[k]))
        .collect()
}

/// What one run did.
#[derive(Debug)]
struct Run {
    /// Worst backward differences of the commanded positions per robot cycle, as fractions
    /// of the FR3's velocity, acceleration and jerk limits.
    worst: [f64; 3],
    /// Worst margin of the commanded trajectory, re-analysed.
    worst_margin: f64,
    /// The plan's own worst margin.
    plan_margin: f64,
    /// Distance of the last command from the plan's last pose (rad).
    end_error: f64,
    corrections: u64,
    lag_ms: f64,
    blends: u64,
    lost_ticks: u64,
    /// Plan ticks executed from the robot's own plan (the guard's stream did not cover them).
    from_plan: u64,
    /// `Corrected` messages (from the plan's start on) that do not cover the robot's next
    /// tick.
    uncovered: u64,
}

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
    let s = scenario(task).unwrap();
    let text = if fr3 {
        s.grasp_toml
            .replacen("robot = \"panda\"", "robot = \"fr3\"", 1)
    } else {
        s.grasp_toml.to_string()
    };
    let g = parse_grasp(&text, std::path::Path::new("g.toml")).unwrap();
    let chain = if fr3 {
        fr3::chain()
    } else {
        slipguard::robot::panda::chain()
    };
    let (gs, _) = Gsfs::build(&g.contacts, &g.gsfs).unwrap();
    let guard = OnlineGuard::new(
        chain.clone(),
        g.object(),
        gs.clone(),
        OnlineOptions::default(),
    )
    .unwrap();
    let mut cycle = GuardCycle::new(guard, CycleConfig::default());
    let t = &s.trajectory;
    let mut robot = RobotSide::new(
        rows(t.positions()),
        rows(t.velocities()),
        rows(t.accelerations()),
        DT_NS,
        chain.limits(),
        opts,
    )
    .unwrap();
    let start = 10_000_000_000u64;
    let t_plan = start + 300 * DT_NS;
    robot.set_plan_start(t_plan);
    let mut la: Box<Lookahead> = Box::new(zeroed());
    let mut corrected: Box<Corrected> = Box::new(zeroed());
    let mut status: Status = zeroed();
    let mut js: JointState = zeroed();
    let (mut new_js, mut new_la, mut new_corrected) = (false, false, false);
    // `Corrected` messages on their way to the robot, with the robot tick they arrive at.
    let mut in_flight: std::collections::VecDeque<(u64, Box<Corrected>)> = Default::default();
    let mut uncovered = 0u64;
    // Commanded positions per robot cycle from the plan's start on, the lost ones filled in
    // as the control box extrapolates them (3q₀ − 3q₁ + q₂, written out here), and the
    // commanded states for the re-analysis.
    let mut cycles: Vec<Joints> = Vec::new();
    let mut exec: Vec<[Joints; 3]> = Vec::new();
    let (mut robot_t, mut robot_wall, mut guard_wall, mut k) = (start, start, start, 0u64);
    let mut last_cmd: Option<[Joints; 3]> = None;
    while !robot.done(robot_t) {
        if guard_wall <= robot_wall {
            let input = CycleInput {
                now_ns: guard_wall,
                joint_state: std::mem::take(&mut new_js).then_some((&js, 7)),
                lookahead: std::mem::take(&mut new_la).then_some((&*la, 8)),
                executing: None,
            };
            if cycle.run(input, &mut corrected, &mut status).corrected {
                new_corrected = true;
                // The robot's next tick: the guard's stream must start at it or before.
                if robot_t >= t_plan && corrected.len > 0 && corrected.t0_ns > robot_t + DT_NS {
                    uncovered += 1;
                }
                if delay > 0 {
                    in_flight.push_back((k + delay, corrected.clone()));
                }
            }
            guard_wall += DT_NS;
            continue;
        }
        let g = gap(k).max(1);
        k += 1;
        robot_t += g * DT_NS;
        robot_wall += g * wall_per_tick_ns;
        if delay == 0 {
            if std::mem::take(&mut new_corrected) {
                let _ = robot.take_corrected(&corrected, robot_t);
            }
        } else {
            while in_flight.front().is_some_and(|(due, _)| *due <= k) {
                if let Some((_, c)) = in_flight.pop_front() {
                    let _ = robot.take_corrected(&c, robot_t);
                }
            }
        }
        let sp = robot.tick(robot_t);
        robot.write_joint_state(robot_t, &sp, &mut js);
        new_js = true;
        new_la |= robot.write_lookahead(robot_t, &mut la);
        if robot_t >= t_plan {
            for _ in 1..g {
                let n = cycles.len();
                if n >= 3 {
                    let x = std::array::from_fn(|j| {
                        3.0 * cycles[n - 1][j] - 3.0 * cycles[n - 2][j] + cycles[n - 3][j]
                    });
                    cycles.push(x);
                    // The extrapolated command, with the quadratic's derivatives, for the
                    // re-analysis at every cycle.
                    let h = DT_NS as f64 * 1e-9;
                    let v = std::array::from_fn(|j| (x[j] - cycles[n - 1][j]) / h);
                    let a = std::array::from_fn(|j| {
                        (x[j] - 2.0 * cycles[n - 1][j] + cycles[n - 2][j]) / (h * h)
                    });
                    exec.push([x, v, a]);
                }
            }
            cycles.push(sp.q);
            exec.push([sp.q, sp.dq, sp.ddq]);
        }
        last_cmd = Some([sp.q, sp.dq, sp.ddq]);
    }
    let l = chain.limits();
    let h = DT_NS as f64 * 1e-9;
    let worst = worst_backward_differences(&cycles, h, &l.dq_max, &l.ddq_max, &l.dddq_max);
    let flat = |f: usize| exec.iter().flat_map(|s| s[f]).collect::<Vec<_>>();
    let executed = JointTrajectory::new(0.0, h, 7, flat(0), Some(flat(1)), Some(flat(2))).unwrap();
    let object = g.object();
    let mut p = Predictor::new(&chain, &object);
    let m = evaluate(&gs, &p.predict_joint_trajectory(&executed).unwrap());
    let plan = evaluate(&gs, &p.predict_joint_trajectory(t).unwrap());
    let q_end = rows(t.positions()).last().copied().unwrap();
    let end = last_cmd.unwrap()[0];
    let st = robot.stats();
    Run {
        worst,
        worst_margin: m.worst_margin,
        plan_margin: plan.worst_margin,
        end_error: end
            .iter()
            .zip(&q_end)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max),
        corrections: cycle.guard().total_corrections(),
        lag_ms: robot.lag_ns() as f64 * 1e-6,
        blends: st.blends,
        lost_ticks: st.lost_ticks,
        from_plan: st.from_plan,
        uncovered,
    }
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
