//! The guard's own per-cycle work — `GuardCycle::run`: validation, incremental prediction,
//! margins, corrections (reorientation, IK, Ruckig re-timing, re-prediction) and writing
//! `Corrected` and `Status` — allocates nothing, over more than 10 000 cycles that include
//! corrections and slow-downs, some deepened. Counted by a global allocator, on the test's own thread only.
//! The robot is the robot-side library (`slipguard_rt::robot_side::RobotSide`, what `slipguard
//! sim` and the C library run) in the same thread, and its ticks are counted too.

mod counting;

use counting::counted;
use slipguard::grasp::Gsfs;
use slipguard::io::{GraspSpec, parse_grasp};
use slipguard::margin::evaluate;
use slipguard::online::{CorrectionKind, Joints, OnlineGuard, OnlineOptions};
use slipguard::predict::Predictor;
use slipguard::robot::{Chain, panda};
use slipguard::scenario::{Task, scenario};
use slipguard::trajectory::JointTrajectory;
use slipguard_rt::cycle::{CycleConfig, CycleInput, GuardCycle, MEASURED_BUDGET_US};
use slipguard_rt::messages::{Corrected, H, JointState, Lookahead, Status};
use slipguard_rt::robot_side::{RobotOptions, RobotSide};
use slipguard_rt::sidecar::zeroed;
use slipguard_test_support::rows_of;

const DT_NS: u64 = 1_000_000;

/// A paper task on the Panda, or the UR5e swing (6 joints in 7 slots).
#[derive(Debug, Clone, Copy)]
enum Case {
    Paper(Task),
    Ur5e,
}

/// The grasp, its robot and the plan of `case`.
fn setup(case: Case) -> (GraspSpec, Chain, JointTrajectory) {
    match case {
        Case::Paper(task) => {
            let s = scenario(task).unwrap();
            let g = parse_grasp(s.grasp_toml, std::path::Path::new("g.toml")).unwrap();
            (g, panda::chain(), s.trajectory)
        }
        Case::Ur5e => {
            let (toml, _, traj) = slipguard::scenario::ur5e_swing().unwrap();
            let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("../src/scenario/data/ur5e_cube.toml");
            let g = parse_grasp(toml, &path).unwrap();
            let chain = g.chain(&path).unwrap();
            (g, chain, traj)
        }
    }
}

/// A planner that changes the plan while the robot moves (`rt/tests/replanning.rs`).
#[derive(Debug, Clone, Copy, PartialEq)]
enum Planner {
    /// The plan as given.
    None,
    /// A 0.02 rad bump every 50 ms, 400 ms ahead.
    Bump,
    /// A new goal 0.35 s before arrival, 400 ms ahead.
    Goal,
    /// A teleoperation stream: a new short plan every 10 ms, 50 ms ahead.
    Teleop,
}

impl Planner {
    /// Changes the plan before the robot's tick at `t` (plan start `t_plan`, `n` samples).
    fn replan(self, robot: &mut RobotSide, t: u64, t_plan: u64, n: u64, count: &mut u64) {
        use slipguard::perturb::{Bump, Shift};
        if t < t_plan {
            return;
        }
        let tick = (t - t_plan) / DT_NS;
        let shift = |joint, amplitude, duration_s| Shift {
            joint,
            amplitude,
            duration_s,
        };
        let made = match self {
            Planner::None => false,
            Planner::Bump if tick.is_multiple_of(50) => {
                let bump = Bump {
                    joint: (*count % 7) as usize,
                    amplitude: if count.is_multiple_of(2) { 0.02 } else { -0.02 },
                    duration_s: 0.4,
                };
                robot.replan(t, 400 * DT_NS, &bump).is_some()
            }
            Planner::Goal if tick + 400 + 350 == n => robot
                .retarget(
                    t,
                    400 * DT_NS,
                    &[
                        shift(0, 0.12, 0.3),
                        shift(1, -0.08, 0.3),
                        shift(3, 0.10, 0.3),
                    ],
                )
                .is_some(),
            Planner::Teleop if tick.is_multiple_of(10) => {
                // A deterministic walk of the goal: joint and size from the tick.
                let j = ((tick / 10) * 3 % 7) as usize;
                let a = 0.006 * (((tick / 10) * 7919 % 13) as f64 / 6.0 - 1.0);
                robot
                    .retarget(t, 50 * DT_NS, &[shift(j, a, 0.15)])
                    .is_some()
            }
            _ => false,
        };
        *count += u64::from(made);
    }
}

/// One guard cycle per play and case, like `slipguard sim`'s robot: (case, plan samples per
/// lookahead sample, lookahead samples, planner). The first three reorient, the next two
/// slow down, the sixth reorients on six joints, the last three replan while the guard
/// corrects.
const PLAYS: [(Case, usize, usize, Planner); 9] = [
    (Case::Paper(Task::Task1), 2, H, Planner::None),
    (Case::Paper(Task::Task1), 1, H, Planner::None),
    (Case::Paper(Task::Task1), 1, 512, Planner::None),
    (Case::Paper(Task::Task2), 1, H, Planner::None),
    (Case::Paper(Task::Task2), 1, 512, Planner::None),
    (Case::Ur5e, 1, H, Planner::None),
    (Case::Paper(Task::Task1), 1, H, Planner::Bump),
    (Case::Paper(Task::Task1), 1, H, Planner::Goal),
    (Case::Paper(Task::Task1), 1, H, Planner::Teleop),
];

#[test]
fn ten_thousand_cycles_with_corrections_and_slow_downs_allocate_nothing() {
    let (mut cycles, mut corrections_seen, mut slowdowns) = (0u64, 0u64, 0u64);
    let (mut allocs, mut bytes) = (0usize, 0usize);
    let (mut robot_allocs, mut robot_bytes) = (0usize, 0usize);
    let mut t_now = 10_000_000_000u64;
    let preroll = 100;
    let mut la: Box<Lookahead> = Box::new(zeroed());
    let mut corrected: Box<Corrected> = Box::new(zeroed());
    let mut status: Status = zeroed();
    let mut replans = 0u64;
    let (mut deferred, mut partial) = (0u64, 0u64);
    let mut deepened = 0u64;
    // Every play three times: without a work budget, judged for slip too (deterministic);
    // with the default budget on this machine's clock, and with it taking large replans in
    // parts (`CycleConfig::split_replans`), for allocations, the limits and the end — what
    // a wall-clock budget defers depends on the machine's load, so their margins are printed,
    // not judged (docs/online.md, "Bounded cycles"); the budget's effect on the corrections
    // is tested deterministically in tests/online.rs.
    let passes = [
        (0, false),
        (MEASURED_BUDGET_US, false),
        (MEASURED_BUDGET_US, true),
    ];
    let runs = passes
        .into_iter()
        .flat_map(|(b, split)| PLAYS.into_iter().map(move |p| (b, split, p)));
    for (play, (budget_us, split, (case, step, horizon, planner))) in runs.enumerate() {
        let (g, chain, t) = setup(case);
        let d = chain.dof();
        let (gs, _) = Gsfs::build(&g.contacts, &g.gsfs).unwrap();
        let guard = OnlineGuard::new(
            chain.clone(),
            g.object(),
            gs.clone(),
            OnlineOptions::default(),
        )
        .unwrap();
        let cfg = CycleConfig {
            budget_ns: budget_us * 1000,
            split_replans: split,
            ..CycleConfig::default()
        };
        let mut cycle = GuardCycle::new(guard, cfg);
        let (pq, pdq, pddq) = (
            rows_of(t.positions(), d),
            rows_of(t.velocities(), d),
            rows_of(t.accelerations(), d),
        );
        let n = pq.len();
        let object = g.object();
        let mut p = Predictor::new(&chain, &object);
        *corrected = zeroed();
        let mut exec: Vec<[Joints; 3]> = Vec::with_capacity(2 * n);
        let t_plan = t_now + preroll as u64 * DT_NS;
        // The robot: the robot-side library `slipguard sim` and the C library run.
        let opts = RobotOptions {
            lookahead_step: step,
            horizon,
            ..RobotOptions::default()
        };
        let mut robot = RobotSide::new(pq, pdq, pddq, DT_NS, chain.limits(), opts).unwrap();
        robot.set_plan_start(t_plan);
        let mut js: JointState = zeroed();
        let mut have_corrected = false;
        // Each play's planner counts its own replans (which joint it bumps), so that the
        // plays with and without a budget are of the same plans.
        let mut play_replans = 0u64;
        let mut overtime = 0u64;
        loop {
            let now = t_now;
            // Past the plan's end, on at its last pose until the command is there at rest
            // (at most 3 s).
            if robot.done(now) {
                let there = exec.last().is_none_or(|c| robot.at_plan_end(c));
                if there || overtime >= 3000 {
                    break;
                }
                overtime += 1;
            }
            t_now += DT_NS;
            // The robot's tick, counted too: the planner's change, take the last Corrected,
            // pick the setpoint, write the joint state and the lookahead.
            let ((sp, send_la), a, b) = counted(|| {
                planner.replan(&mut robot, now, t_plan, n as u64, &mut play_replans);
                if have_corrected {
                    let _ = robot.take_corrected(&corrected, now);
                }
                let sp = robot.tick(now);
                robot.write_joint_state(now, &sp, &mut js);
                let send = robot.write_lookahead(now, &mut la);
                (sp, send)
            });
            (robot_allocs, robot_bytes) = (robot_allocs + a, robot_bytes + b);
            if now >= t_plan {
                exec.push([sp.q, sp.dq, sp.ddq]);
            }
            let input = CycleInput {
                now_ns: now,
                joint_state: Some((&js, 7)),
                lookahead: send_la.then_some((&*la, 8)),
                executing: None,
            };
            // The guard's cycle, counted.
            let (o, a, b) = counted(|| cycle.run(input, &mut corrected, &mut status));
            (allocs, bytes) = (allocs + a, bytes + b);
            have_corrected = o.corrected;
            cycles += 1;
            corrections_seen += o.report.map_or(0, |r| r.corrections as u64);
            deepened += u64::from(
                o.report
                    .and_then(|r| r.last_correction)
                    .is_some_and(|c| c.kind == CorrectionKind::Deepen),
            );
        }
        replans += play_replans;
        slowdowns += cycle.guard().total_slowdowns();
        deferred += cycle.guard().total_deferred();
        partial += cycle.partial_ingests();
        assert_eq!(cycle.rejected(), 0, "play {play}");
        // What was executed does not slip.
        let flat = |f: usize| {
            exec.iter()
                .flat_map(|s| s[f].into_iter().take(d))
                .collect::<Vec<_>>()
        };
        let executed =
            JointTrajectory::new(0.0, 1e-3, d, flat(0), Some(flat(1)), Some(flat(2))).unwrap();
        let m = evaluate(&gs, &p.predict_joint_trajectory(&executed).unwrap());
        if budget_us > 0 {
            println!(
                "budget {budget_us} µs, split replans {split}, play {play} ({case:?}, {horizon} × {step} ms, {planner:?}): worst margin {:+.4}, {} deferred, {} partial ingests",
                m.worst_margin,
                cycle.guard().total_deferred(),
                cycle.partial_ingests()
            );
        }
        assert!(
            budget_us > 0 || m.first_violation.is_none(),
            "play {play} ({case:?}, {horizon} × {step} ms, {planner:?}): {:?}",
            m.violations
        );
        // And it ends on the plan's (last) last pose.
        let end = exec
            .last()
            .map_or(f64::INFINITY, |c| robot.plan_end_error(&c[0]));
        assert!(
            end <= 1e-6,
            "play {play}: ends {end} rad off the plan's end"
        );
    }
    println!(
        "{cycles} cycles, {corrections_seen} corrections, {slowdowns} slow-downs, {deepened} deepened, {replans} replans, {deferred} deferred, {partial} partial ingests, {allocs} allocations ({bytes} bytes)"
    );
    assert!(cycles >= 30_000);
    assert!(deferred > 0 && partial > 0, "the budget's paths were run");
    assert!(replans >= 150, "{replans} replans");
    assert!(corrections_seen >= 5, "{corrections_seen} corrections");
    assert!(slowdowns >= 3, "{slowdowns} slow-downs");
    assert!(deepened >= 1, "a slow-down under way was deepened");
    assert_eq!(allocs, 0, "{bytes} bytes allocated in the cycle");
    assert_eq!(
        robot_allocs, 0,
        "{robot_bytes} bytes allocated on the robot side"
    );
}

/// Grasp changes while the guard corrects (issue 28): the cycle's side of them — polling
/// the grasp thread ([`GraspService::poll`]), swapping the grasp in with the whole horizon
/// judged again ([`GuardCycle::take_grasp`]), handing the old grasp back
/// ([`GraspService::give_back`]) — and the cycles around them allocate nothing. The grasps
/// come as `Grasp` messages over iceoryx2 from this test to a real [`GraspService`], whose own
/// thread builds them (and allocates: not counted, another thread); one of them is bad and
/// is refused; two friction estimates (`PREFIX/friction`) lower the grasp in force.
#[test]
fn grasp_changes_while_correcting_allocate_nothing() {
    use slipguard_rt::grasp::{GraspService, grasp_message};
    let s = scenario(Task::Task1).unwrap();
    let grasp = |mu: &str| {
        let text = s.grasp_toml.replace("\nmu = 0.35", &format!("\nmu = {mu}"));
        parse_grasp(&text, std::path::Path::new("g.toml")).unwrap()
    };
    let g = grasp("0.35");
    let chain = panda::chain();
    let (gs, _) = Gsfs::build(&g.contacts, &g.gsfs).unwrap();
    let guard = OnlineGuard::new(chain.clone(), g.object(), gs, OnlineOptions::default()).unwrap();
    // With the measured work budget: a swap's time is held back from its cycle's budget.
    let cfg = CycleConfig {
        budget_ns: MEASURED_BUDGET_US * 1000,
        ..CycleConfig::default()
    };
    let mut cycle = GuardCycle::new(guard, cfg);
    let prefix = format!("sg-noalloc-grasp-{}", std::process::id());
    let svc = GraspService::spawn(
        &prefix,
        cycle.guard().model().clone(),
        g.gsfs,
        Some(grasp_message(&g, 0).unwrap()),
    )
    .unwrap();
    let node = slipguard_rt::ipc::node("sg-noalloc-grasp-sender").unwrap();
    let publisher =
        slipguard_rt::ipc::publisher::<slipguard_rt::messages::Grasp>(&node, &prefix, "grasp")
            .unwrap();
    let estimates = slipguard_rt::ipc::publisher::<slipguard_rt::messages::FrictionEstimate>(
        &node, &prefix, "friction",
    )
    .unwrap();
    // (plan ms, what): grasps of revisions 1 to 4 (the third bad), friction estimates for
    // the grasp file's (revision 0) and for revision 4.
    #[derive(Clone, Copy)]
    enum Change {
        Grasp(u64, &'static str, bool),
        Estimate(u64, f64),
    }
    let changes = [
        (100u64, Change::Estimate(0, 0.32)),
        (150, Change::Grasp(1, "0.30", false)),
        (400, Change::Grasp(2, "0.25", false)),
        (500, Change::Grasp(3, "0.30", true)),
        (700, Change::Grasp(4, "[0.30, 0.35]", false)),
        (850, Change::Estimate(4, 0.28)),
    ];
    let d = chain.dof();
    let t = &s.trajectory;
    let mut robot = RobotSide::new(
        rows_of(t.positions(), d),
        rows_of(t.velocities(), d),
        rows_of(t.accelerations(), d),
        DT_NS,
        chain.limits(),
        RobotOptions::default(),
    )
    .unwrap();
    let mut t_now = 10_000_000_000u64;
    let t_plan = t_now + 100 * DT_NS;
    robot.set_plan_start(t_plan);
    let mut la: Box<Lookahead> = Box::new(zeroed());
    let mut corrected: Box<Corrected> = Box::new(zeroed());
    let mut status: Status = zeroed();
    let mut js: JointState = zeroed();
    let (mut dealt_with, mut sent, mut cycles) = (0usize, false, 0u64);
    let (mut allocs, mut bytes) = (0usize, 0usize);
    let mut corrections = 0u64;
    let mut last = None;
    while !robot.done(t_now) {
        let now = t_now;
        t_now += DT_NS;
        if let Some(&(at, change)) = changes.get(dealt_with)
            && now >= t_plan + at * DT_NS
            && !sent
        {
            match change {
                Change::Grasp(rev, mu, bad) => {
                    let mut msg = grasp_message(&grasp(mu), rev).unwrap();
                    msg.seq = dealt_with as u64 + 1;
                    if bad {
                        msg.contacts[2].mu[0] = f64::NAN;
                    }
                    slipguard_rt::ipc::publish_copy(&publisher, &msg).unwrap();
                }
                Change::Estimate(rev, mu) => {
                    let msg = slipguard_rt::messages::FrictionEstimate {
                        version: slipguard_rt::messages::VERSION,
                        n_contacts: g.contacts.len() as u32,
                        seq: dealt_with as u64 + 1,
                        grasp_revision: rev,
                        mu: [mu; slipguard_rt::messages::MAX_CONTACTS],
                        sigma: [0.0; slipguard_rt::messages::MAX_CONTACTS],
                    };
                    slipguard_rt::ipc::publish_copy(&estimates, &msg).unwrap();
                }
            }
            // Time for the grasp thread to build it (a few ms): this loop runs faster than
            // the robot's clock.
            std::thread::sleep(std::time::Duration::from_millis(60));
            sent = true;
        }
        // (an error before the guard's first `Corrected`: the robot plays its plan)
        let _ = robot.take_corrected(&corrected, now);
        let sp = robot.tick(now);
        robot.write_joint_state(now, &sp, &mut js);
        let send_la = robot.write_lookahead(now, &mut la);
        let input = CycleInput {
            now_ns: now,
            joint_state: Some((&js, 7)),
            lookahead: send_la.then_some((&*la, 8)),
            executing: None,
        };
        let (o, a, b) = counted(|| {
            let mut dealt = false;
            if let Some(built) = svc.poll() {
                dealt = true;
                if let Some(old) = cycle.take_grasp(built) {
                    svc.give_back(old);
                }
            }
            (cycle.run(input, &mut corrected, &mut status), dealt)
        });
        (allocs, bytes) = (allocs + a, bytes + b);
        if o.1 {
            dealt_with += 1;
            sent = false;
        }
        corrections += o.0.report.map_or(0, |r| r.corrections as u64);
        cycles += 1;
        last = Some(status);
    }
    let events: Vec<_> = cycle.grasp_log().events().copied().collect();
    println!(
        "{cycles} cycles, {corrections} corrections, grasp events {events:?}, {allocs} allocations ({bytes} bytes)"
    );
    assert_eq!(events.len(), changes.len(), "every message was dealt with");
    let st = last.unwrap();
    assert_eq!(
        (st.grasp_revision, st.grasp_refused, st.friction_estimates),
        (4, 1, 1)
    );
    assert_eq!(events.iter().filter(|e| e.friction).count(), 2);
    assert!(st.grasp_build_ns > 0);
    assert!(corrections >= 2, "{corrections} corrections");
    assert_eq!(allocs, 0, "{bytes} bytes allocated in the cycle");
}
