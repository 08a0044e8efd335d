//! The project's robot side ([`RobotSide`]) and the guard's cycle ([`GuardCycle`]) in one
//! thread, without IPC or timing: the robot ticks on its own clock while the sidecar wakes
//! every millisecond of its own, each reads what the other published last. What the robot
//! commands is judged as a Franka control box judges it (backward differences per 1 ms
//! cycle, lost cycles extrapolated as the box does) and re-analysed from scratch.

use slipguard::dynamics::GraspedObject;
use slipguard::grasp::Gsfs;
use slipguard::margin::evaluate;
use slipguard::online::{Joints, OnlineGuard, OnlineOptions};
use slipguard::predict::Predictor;
use slipguard::robot::Chain;
use slipguard::trajectory::JointTrajectory;
use slipguard_rt::cycle::{CycleConfig, CycleInput, GuardCycle};
use slipguard_rt::grasp::Built;
use slipguard_rt::messages::{Corrected, JointState, Lookahead, Status, state};
use slipguard_rt::robot_side::{RobotOptions, RobotSide};
use slipguard_rt::sidecar::zeroed;
use slipguard_test_support::worst_backward_differences;
#[allow(unused_imports)] // not every test binary that includes this module uses both
pub use slipguard_test_support::{rows, rows_of};

/// A paper task's robot, object, GSFS and plan, on the FR3 (`fr3`, named so in its grasp
/// file) or the Panda.
pub fn task_parts(
    task: slipguard::scenario::Task,
    fr3: bool,
) -> (Chain, GraspedObject, Gsfs, JointTrajectory) {
    let s = slipguard::scenario::scenario(task).unwrap();
    let text = if fr3 {
        s.grasp_toml
            .replacen("robot = \"panda\"", "robot = \"fr3\"", 1)
    } else {
        s.grasp_toml.to_string()
    };
    let g = slipguard::io::parse_grasp(&text, std::path::Path::new("g.toml")).unwrap();
    let (gs, _) = Gsfs::build(&g.contacts, &g.gsfs).unwrap();
    let chain = if fr3 {
        slipguard::robot::fr3::chain()
    } else {
        slipguard::robot::panda::chain()
    };
    (chain, g.object(), gs, s.trajectory)
}

/// The robot's tick (ns).
pub const DT_NS: u64 = 1_000_000;

/// A trajectory of `dof` joints 1 ms apart from rows of 7 slots.
pub fn trajectory_of(rows: &[[Joints; 3]], dof: usize) -> JointTrajectory {
    let flat = |f: usize| {
        rows.iter()
            .flat_map(|s| s[f].iter().take(dof).copied())
            .collect::<Vec<_>>()
    };
    JointTrajectory::new(0.0, 1e-3, dof, flat(0), Some(flat(1)), Some(flat(2))).unwrap()
}

/// What one run did.
#[derive(Debug)]
pub struct Run {
    /// Worst backward differences of the commanded positions per robot cycle, as fractions
    /// of the robot's velocity, acceleration and jerk limits.
    pub worst: [f64; 3],
    /// Worst margin of the commanded trajectory, re-analysed.
    pub worst_margin: f64,
    /// The plan's own worst margin.
    pub plan_margin: f64,
    /// The commanded trajectory from the plan's start on (one row per robot cycle, lost ones
    /// as the control box extrapolated them), of the robot's joints.
    pub executed: JointTrajectory,
    /// Replans the planner made.
    pub replans: u64,
    /// Where the robot's setpoints came from: each change of source, with the robot cycle
    /// (from the plan's start) it happened at.
    pub sources: Vec<(usize, slipguard::online::SetpointSource)>,
    /// Distance of the last command from the last pose of the plan as it stood at the end (rad).
    pub end_error: f64,
    /// The last command's largest joint speed (rad/s).
    pub end_speed: f64,
    pub corrections: u64,
    pub lag_ms: f64,
    pub blends: u64,
    pub lost_ticks: u64,
    /// Plan ticks executed from the robot's own plan (the guard's stream did not cover them).
    pub from_plan: u64,
    /// `Corrected` messages (from the plan's start on) that do not cover the robot's next
    /// tick.
    pub uncovered: u64,
    /// Whether the guard said `UNRESOLVED` in any cycle.
    pub unresolved: bool,
    /// How long the robot went on past the plan's end (and its lag) until its command was
    /// the plan's last pose at rest (ms).
    pub overtime_ms: f64,
    /// The robot cycle (from the plan's start) before which the grasp change was dealt with.
    pub grasp_changed_at: Option<usize>,
    /// The grasp revision in force at the end.
    pub grasp_revision: u64,
}

/// The robot, the object on it, its grasp's GSFS and the plan a run plays.
pub struct Setup<'a> {
    pub chain: &'a Chain,
    pub object: &'a GraspedObject,
    pub gsfs: &'a Gsfs,
    pub plan: &'a JointTrajectory,
}

/// Plays `setup.plan`: the robot's tick `k` comes `wall_per_tick_ns` of the sidecar's clock
/// after the last and is `gap(k)` robot ticks long; the sidecar runs a cycle every 1 ms of
/// its own clock on what the robot published last; each `Corrected` reaches the robot
/// `delay` of its ticks after the guard's cycle wrote it (0: at its next tick). The robot
/// side runs with `opts`. Past the plan's end the robot goes on ticking at the plan's last
/// pose until its command is there at rest, for at most `overtime_ns` (the time the run
/// takes past the plan's end is [`Run::overtime_ms`]).
pub fn play(
    setup: &Setup<'_>,
    opts: RobotOptions,
    delay: u64,
    wall_per_tick_ns: u64,
    gap: &dyn Fn(u64) -> u64,
    overtime_ns: u64,
) -> Run {
    let how = Loop {
        opts,
        delay,
        wall_per_tick_ns,
        gap,
        overtime_ns,
        guarded: true,
        grasp_change: None,
    };
    play_with(setup, &how, &mut |_, _| false)
}

/// How [`play_with`] runs the robot and the guard (see [`play`] for the fields).
pub struct Loop<'a> {
    pub opts: RobotOptions,
    pub delay: u64,
    pub wall_per_tick_ns: u64,
    pub gap: &'a dyn Fn(u64) -> u64,
    pub overtime_ns: u64,
    /// Whether the guard runs; without it the robot executes its plan as the planner
    /// changes it — the run a guarded one is judged against.
    pub guarded: bool,
    /// A grasp change: swapped in ([`GuardCycle::take_grasp`]) before the first guard cycle
    /// at or after this time on the plan clock (ns from the plan's t = 0).
    pub grasp_change: Option<(u64, &'a std::cell::Cell<Option<Built>>)>,
}

impl Loop<'_> {
    /// The robot on time with the defaults, `Corrected` at its next tick, at most 3 s past
    /// the plan's end, the guard running.
    pub fn on_time() -> Self {
        Self {
            opts: RobotOptions::default(),
            delay: 0,
            wall_per_tick_ns: DT_NS,
            gap: &|_| 1,
            overtime_ns: 3_000_000_000,
            guarded: true,
            grasp_change: None,
        }
    }

    /// [`Loop::on_time`] without the guard.
    pub fn unguarded() -> Self {
        Self {
            guarded: false,
            overtime_ns: 0,
            ..Self::on_time()
        }
    }
}

/// [`play`] as `how` says, with a planner that may change the plan before each robot tick:
/// `planner(t, robot)` is called with the robot's time of the tick to come and returns
/// whether it changed the plan ([`RobotSide::replan`], [`RobotSide::retarget`]).
pub fn play_with(
    setup: &Setup<'_>,
    how: &Loop<'_>,
    planner: &mut dyn FnMut(u64, &mut RobotSide) -> bool,
) -> Run {
    let &Loop {
        opts,
        delay,
        wall_per_tick_ns,
        gap,
        overtime_ns,
        guarded,
        grasp_change,
    } = how;
    let Setup {
        chain,
        object,
        gsfs,
        plan: t,
    } = *setup;
    let guard = OnlineGuard::new(
        chain.clone(),
        object.clone(),
        gsfs.clone(),
        // (`SLIPGUARD_NO_SLOW=1` plays them without slow-downs, for a diagnosis.)
        OnlineOptions {
            slow_down: std::env::var("SLIPGUARD_NO_SLOW").is_err(),
            ..OnlineOptions::default()
        },
    )
    .unwrap();
    // No work budget: the campaigns judge the guard's decisions, which a wall-clock budget
    // would make depend on this machine's load (the budget is exercised by the sidecar's
    // processes, `no_alloc_cycle` and the benches; its resumable work by tests/online.rs).
    // (`SLIPGUARD_BUDGET_US=N` plays them with a budget of N µs on this machine's clock,
    // for a diagnosis.)
    let budget_us = std::env::var("SLIPGUARD_BUDGET_US")
        .ok()
        .and_then(|v| v.parse::<u64>().ok())
        .unwrap_or(0);
    let cfg = CycleConfig {
        budget_ns: budget_us * 1000,
        ..CycleConfig::default()
    };
    let mut cycle = GuardCycle::new(guard, cfg);
    let dof = chain.dof();
    let mut robot = RobotSide::new(
        rows_of(t.positions(), dof),
        rows_of(t.velocities(), dof),
        rows_of(t.accelerations(), dof),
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
    let mut unresolved = false;
    // Commanded positions per robot cycle from the plan's start on, the lost ones filled in
    // as the control box extrapolates them (3q₀ − 3q₁ + q₂, written out here), and the
    // commanded states for the re-analysis.
    let mut cycles: Vec<Joints> = Vec::new();
    let mut exec: Vec<[Joints; 3]> = Vec::new();
    let (mut robot_t, mut robot_wall, mut guard_wall, mut k) = (start, start, start, 0u64);
    let mut last_cmd: Option<[Joints; 3]> = None;
    let mut replans = 0u64;
    let mut sources = Vec::new();
    let mut grasp_swapped_at = None;
    // For a diagnosis: `SLIPGUARD_TRACE=a,b` prints every cycle of the guard (with its
    // summary's worst margin and first violation, and the slow-down event's start, end and
    // lag in ms) and tick of the robot from `a` to `b` ms of the plan's time (the robot's
    // clock starts 300 ms before).
    let window = std::env::var("SLIPGUARD_TRACE").ok().and_then(|v| {
        let (a, b) = v.split_once(',')?;
        Some((a.trim().parse::<i64>().ok()?, b.trim().parse::<i64>().ok()?))
    });
    let traced = |t: u64| {
        window.is_some_and(|(a, b)| {
            let ms = (t as i64 - t_plan as i64) / DT_NS as i64;
            (a..=b).contains(&ms)
        })
    };
    // Past the plan's end the robot goes on at its last pose (as the page says) until the
    // guard's stream has brought it there, for at most `overtime_ns`.
    let mut overtime = 0u64;
    let at_end = |r: &RobotSide, c: &Option<[Joints; 3]>| c.is_some_and(|c| r.at_plan_end(&c));
    while !robot.done(robot_t) || (!at_end(&robot, &last_cmd) && overtime < overtime_ns) {
        if robot.done(robot_t) && guard_wall > robot_wall {
            overtime += DT_NS;
        }
        if guard_wall <= robot_wall && !guarded {
            guard_wall += DT_NS;
            continue;
        }
        if guard_wall <= robot_wall {
            if let Some((at, built)) = grasp_change
                && guard_wall >= t_plan + at
                && let Some(b) = built.take()
            {
                // The old model comes back in the swap; dropped here, as the grasp
                // thread would.
                drop(cycle.take_grasp(b));
                grasp_swapped_at = Some(cycles.len());
            }
            let input = CycleInput {
                now_ns: guard_wall,
                joint_state: std::mem::take(&mut new_js).then_some((&js, 7)),
                lookahead: std::mem::take(&mut new_la).then_some((&*la, 8)),
                executing: None,
            };
            let out = cycle.run(input, &mut corrected, &mut status);
            assert_output_fresh(&cycle, &corrected);
            if traced(robot_t) {
                let r = out.report;
                eprintln!(
                    "guard at {} ms: state {}, horizon from {} ms, {} samples, worst {:?} from {:?} ms, event {:?}, {:?}, {:?}",
                    (robot_t as i64 - t_plan as i64) / DT_NS as i64,
                    out.state,
                    (corrected.t0_ns as i64 - t_plan as i64) / DT_NS as i64,
                    corrected.len,
                    r.map(|r| (r.worst_margin * 1e3).round() / 1e3),
                    r.and_then(|r| r.first_violation_ns)
                        .map(|t| (t as i64 - t_plan as i64) / DT_NS as i64),
                    cycle.guard().slow_down_event().map(|e| (
                        (e.start_ns as i64 - t_plan as i64) / DT_NS as i64,
                        (e.end_ns() as i64 - t_plan as i64) / DT_NS as i64,
                        e.lag_ns() / DT_NS
                    )),
                    r.map(|r| r.work),
                    r.and_then(|r| r.last_correction)
                );
            }
            unresolved |= out.state == state::UNRESOLVED;
            if out.corrected {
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
        replans += u64::from(planner(robot_t, &mut robot));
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
        if traced(robot_t) {
            eprintln!(
                "robot at {} ms: {:?} q {:?} dq {:?} ddq {:?}",
                (robot_t as i64 - t_plan as i64) / DT_NS as i64,
                sp.source,
                sp.q,
                sp.dq,
                sp.ddq
            );
        }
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
            if sources.last().is_none_or(|(_, s)| *s != sp.source) {
                sources.push((cycles.len(), sp.source));
            }
            cycles.push(sp.q);
            exec.push([sp.q, sp.dq, sp.ddq]);
        }
        last_cmd = Some([sp.q, sp.dq, sp.ddq]);
    }
    let l = chain.limits();
    let h = DT_NS as f64 * 1e-9;
    let worst = worst_backward_differences(&cycles, h, &l.dq_max, &l.ddq_max, &l.dddq_max);
    let executed = trajectory_of(&exec, dof);
    let mut p = Predictor::new(chain, object);
    let m = evaluate(gsfs, &p.predict_joint_trajectory(&executed).unwrap());
    let plan = evaluate(gsfs, &p.predict_joint_trajectory(t).unwrap());
    let end = last_cmd.unwrap()[0];
    let st = robot.stats();
    Run {
        worst,
        worst_margin: m.worst_margin,
        plan_margin: plan.worst_margin,
        executed,
        replans,
        sources,
        end_error: robot.plan_end_error(&end),
        end_speed: last_cmd.unwrap()[1]
            .iter()
            .fold(0.0, |m, v| f64::max(m, v.abs())),
        corrections: cycle.guard().total_corrections(),
        lag_ms: robot.lag_ns() as f64 * 1e-6,
        blends: st.blends,
        lost_ticks: st.lost_ticks,
        from_plan: st.from_plan,
        uncovered,
        unresolved,
        overtime_ms: overtime as f64 * 1e-6,
        grasp_changed_at: grasp_swapped_at,
        grasp_revision: cycle.guard().grasp_revision(),
    }
}

/// Asserts that what the cycle published is what its guard computes afresh, without the
/// memo of time-scaled samples it reuses from earlier cycles (bit for bit; flags but
/// `HELD`, which the cycle adds): every cycle of every play of this module.
fn assert_output_fresh(cycle: &GuardCycle, c: &Corrected) {
    let n = c.len as usize;
    if n == 0 || cycle.guard().horizon().is_none() {
        return;
    }
    let z = [0.0; 7];
    let (mut q, mut dq, mut ddq, mut f) = (
        vec![z; c.q.len()],
        vec![z; c.q.len()],
        vec![z; c.q.len()],
        vec![0u8; c.q.len()],
    );
    let m = cycle
        .guard()
        .write_output_fresh(&mut q, &mut dq, &mut ddq, &mut f);
    assert_eq!(m, n, "published {n} samples, fresh {m}");
    let same = |a: &[Joints], b: &[Joints]| {
        a[..n]
            .iter()
            .zip(&b[..n])
            .all(|(x, y)| x.iter().zip(y).all(|(u, v)| u.to_bits() == v.to_bits()))
    };
    assert!(
        same(&c.q, &q) && same(&c.dq, &dq) && same(&c.ddq, &ddq),
        "the published output differs from the fresh one"
    );
    let held = slipguard::online::flags::HELD;
    assert!(
        c.flags[..n]
            .iter()
            .zip(&f[..n])
            .all(|(a, b)| (a & !held) == *b),
        "the published flags differ from the fresh ones"
    );
}
