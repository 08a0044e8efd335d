//! A guard restarted while the robot executes an earlier guard's correction, with the robot
//! side and both guards' cycles in one thread (no timing involved): the restarted guard's
//! first cycle brings a lookahead but no joint state, as happens when the sidecar reads its
//! ports between the robot's two publications of one tick. The guard cannot tell yet whether
//! the robot is on its plan, so it publishes nothing; once it sees the robot it takes the
//! correction over from the executed horizon. The robot never blends, every executed step is
//! within v·dt, a·dt and j·dt of the Panda's limits, and the executed motion keeps the
//! object in the grasp.
//!
//! Before this was so, that first cycle published the plan as the guard held it (no
//! correction yet); the robot blended from the correction toward it, no longer executed a
//! correction, and the guard adopted from the robot's state instead: one blend, the guard
//! lost twice, and a slip (+0.852 in the one process run that showed it).

use slipguard::grasp::Gsfs;
use slipguard::io::parse_grasp;
use slipguard::margin::evaluate;
use slipguard::online::{Joints, OnlineGuard, OnlineOptions};
use slipguard::predict::Predictor;
use slipguard::robot::panda;
use slipguard::scenario::{Task, scenario};
use slipguard::trajectory::JointTrajectory;
use slipguard_rt::cycle::{Adoption, CycleConfig, CycleInput, GuardCycle};
use slipguard_rt::messages::{Corrected, Lookahead, Status};
use slipguard_rt::robot_side::{EXECUTING_EVERY_TICKS, RobotOptions, RobotSide};
use slipguard_rt::sidecar::zeroed;
use slipguard_test_support::rows;

const DT_NS: u64 = 1_000_000;

#[test]
fn a_restarted_guard_that_sees_a_lookahead_before_a_joint_state_waits_and_takes_the_correction_over()
 {
    let s = scenario(Task::Task1).unwrap();
    let g = parse_grasp(s.grasp_toml, std::path::Path::new("g.toml")).unwrap();
    let chain = panda::chain();
    let (gs, _) = Gsfs::build(&g.contacts, &g.gsfs).unwrap();
    let new_cycle = || {
        let guard = OnlineGuard::new(
            chain.clone(),
            g.object(),
            gs.clone(),
            OnlineOptions::default(),
        )
        .unwrap();
        GuardCycle::new(guard, CycleConfig::default())
    };
    let t = &s.trajectory;
    let mut robot = RobotSide::new(
        rows(t.positions()),
        rows(t.velocities()),
        rows(t.accelerations()),
        DT_NS,
        chain.limits(),
        RobotOptions::default(),
    )
    .unwrap();
    let t_plan = 10_000_000_000u64 + 100 * DT_NS;
    robot.set_plan_start(t_plan);
    let mut cycle = new_cycle();
    let mut la: Box<Lookahead> = Box::new(zeroed());
    let mut corrected: Box<Corrected> = Box::new(zeroed());
    let mut executing: Box<Corrected> = Box::new(zeroed());
    let mut have_executing = false;
    let mut status: Status = zeroed();
    let mut js = zeroed();
    let (mut have_corrected, mut restarted, mut first_after_restart) = (false, false, false);
    let mut exec: Vec<[Joints; 3]> = Vec::new();
    let (mut now, mut ticks) = (10_000_000_000u64, 0u64);
    while !robot.done(now) {
        now += DT_NS;
        if have_corrected {
            let _ = robot.take_corrected(&corrected, now);
        }
        let sp = robot.tick(now);
        robot.write_joint_state(now, &sp, &mut js);
        let send_la = robot.write_lookahead(now, &mut la);
        ticks += 1;
        if ticks.is_multiple_of(EXECUTING_EVERY_TICKS)
            && let Some(e) = robot.executing()
        {
            *executing = *e;
            have_executing = true;
        }
        if now >= t_plan {
            exec.push([sp.q, sp.dq, sp.ddq]);
        }
        // The guard dies 0.7 s into the plan while the robot executes its correction; a new
        // one starts in the same tick.
        if !restarted && now >= t_plan + 700 * DT_NS {
            assert!(
                cycle.guard().total_corrections() > 0 && sp.modified,
                "the robot executes a correction at the kill"
            );
            cycle = new_cycle();
            restarted = true;
            first_after_restart = true;
            have_executing = false;
        }
        let input = CycleInput {
            now_ns: now,
            // The restarted guard's first cycle: the lookahead has arrived, the joint state
            // of this tick not yet.
            joint_state: (!first_after_restart).then_some((&js, 7)),
            lookahead: send_la.then_some((&*la, 8)),
            executing: (restarted && have_executing).then_some(&*executing),
        };
        let o = cycle.run(input, &mut corrected, &mut status);
        if first_after_restart {
            assert!(
                !o.corrected,
                "a guard that has not seen the robot yet publishes a horizon"
            );
            first_after_restart = false;
        }
        have_corrected = o.corrected;
    }
    assert!(restarted);
    assert_eq!(cycle.adopted_from(), Some(Adoption::ExecutedHorizon));
    let st = robot.stats();
    assert_eq!(st.blends, 0, "{st:?}");
    // Every executed step within what the limits allow in one tick.
    let l = panda::limits();
    let dt = DT_NS as f64 * 1e-9;
    let mut worst = [0.0f64; 3];
    let lim = [&l.dq_max, &l.ddq_max, &l.dddq_max];
    for w in exec.windows(2) {
        for (f, (worst, lim)) in worst.iter_mut().zip(lim).enumerate() {
            for ((a, b), m) in w[0][f].iter().zip(&w[1][f]).zip(lim.iter()) {
                *worst = worst.max((b - a).abs() / (m * dt));
            }
        }
    }
    println!("steps / limit·dt: {worst:?}; {st:?}");
    assert!(worst.iter().all(|w| *w <= 1.0 + 1e-9), "{worst:?}");
    // What was executed keeps the object in the grasp.
    let flat = |f: usize| exec.iter().flat_map(|s| s[f]).collect::<Vec<_>>();
    let executed = JointTrajectory::new(0.0, dt, 7, flat(0), Some(flat(1)), Some(flat(2))).unwrap();
    let object = g.object();
    let m = evaluate(
        &gs,
        &Predictor::new(&chain, &object)
            .predict_joint_trajectory(&executed)
            .unwrap(),
    );
    println!("worst margin {:.4}", m.worst_margin);
    assert!(m.first_violation.is_none(), "{:?}", m.violations);
}
