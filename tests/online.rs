//! The online guard's core on a sliding lookahead, driven in-process like the 1 kHz loop
//! drives it: a simulated robot executes each sample once it is inside the commit window.

mod common;

use slipguard::grasp::Gsfs;
use slipguard::io::grasp_file::parse_grasp;
use slipguard::margin::evaluate;
use slipguard::online::{
    CAPACITY, HorizonState, InputFault, Joints, LookaheadRef, OnlineGuard, OnlineOptions, Work,
    flags,
};
use slipguard::predict::Predictor;
use slipguard::robot::panda;
use slipguard::scenario::{Task, scenario};
use slipguard::trajectory::JointTrajectory;

use common::online_play::{DT_NS, Plan, grid, plan_of, play, to_traj};

fn guard(task: Task, opts: OnlineOptions) -> (OnlineGuard, JointTrajectory) {
    let s = scenario(task).unwrap();
    let g = parse_grasp(s.grasp_toml, std::path::Path::new("grasp.toml")).unwrap();
    let (gs, _) = Gsfs::build(&g.contacts, &g.gsfs).unwrap();
    (
        OnlineGuard::new(panda::chain(), g.object(), gs, opts).unwrap(),
        s.trajectory,
    )
}

/// Runs cycles at `now` until the guard has no correction work left; the last report.
fn settle(g: &mut OnlineGuard, now: u64) -> slipguard::online::CycleReport {
    for _ in 0..1000 {
        let r = g.step(now);
        if r.work == Work::None {
            return r;
        }
    }
    panic!("the guard never settled");
}

/// No jumps between consecutive executed samples beyond what the limits allow in one step.
fn assert_continuous(p: &Plan) {
    let l = panda::limits();
    let dt = 1e-3;
    for k in 1..p.q.len() {
        for j in 0..7 {
            let dq = (p.q[k][j] - p.q[k - 1][j]).abs();
            let ddq = (p.dq[k][j] - p.dq[k - 1][j]).abs();
            let dddq = (p.ddq[k][j] - p.ddq[k - 1][j]).abs();
            assert!(dq <= l.dq_max[j] * dt, "sample {k} joint {j}: Δq {dq}");
            assert!(ddq <= l.ddq_max[j] * dt, "sample {k} joint {j}: Δdq {ddq}");
            assert!(
                dddq <= l.dddq_max[j] * dt,
                "sample {k} joint {j}: Δddq {dddq}"
            );
        }
    }
}

/// `strict`: the guard's own target (margin ≤ −safety everywhere) is met, not only
/// "no slip" (margin ≤ 0).
fn executed_online_is_clean(task: Task, strict: bool) {
    let (mut g, traj) = guard(task, OnlineOptions::default());
    let plan = plan_of(&traj);
    let mut p = Predictor::new(panda::chain(), {
        let s = scenario(task).unwrap();
        parse_grasp(s.grasp_toml, std::path::Path::new("g.toml"))
            .unwrap()
            .object()
    });
    let before = evaluate(g.gsfs(), &p.predict_joint_trajectory(&traj).unwrap());
    assert!(before.first_violation.is_some());
    let (exec, states) = play(&mut g, &plan, 5_000_000_000, 50, 2);
    let executed = to_traj(&exec);
    let after = evaluate(g.gsfs(), &p.predict_joint_trajectory(&executed).unwrap());
    println!(
        "{task:?}: plan min margin {} (first violation {:?}); executed {} after {} corrections",
        before.min_margin,
        before.first_violation,
        after.min_margin,
        g.total_corrections()
    );
    assert!(after.first_violation.is_none(), "{:?}", after.violations);
    assert!(g.total_corrections() >= 1);
    assert!(states.contains(&HorizonState::Corrected));
    assert!(!strict || !states.contains(&HorizonState::Unresolved));
    assert_continuous(&exec);
    // Same duration, same end state.
    assert_eq!(exec.q.len(), plan.q.len());
    assert_eq!(exec.q.last(), plan.q.last());
}

#[test]
fn task1_executed_online_is_clean_while_the_plan_is_not() {
    executed_online_is_clean(Task::Task1, true);
}

#[test]
fn task2_executed_online_is_clean_while_the_plan_is_not() {
    // Task 2's correction leaves a few samples at margin −0.009, short of the −0.01 target
    // (reported as UNRESOLVED) but inside the grasp.
    executed_online_is_clean(Task::Task2, false);
}

#[test]
fn full_and_incremental_prediction_agree_bit_for_bit() {
    let (mut a, traj) = guard(Task::Task1, OnlineOptions::default());
    let (mut b, _) = guard(
        Task::Task1,
        OnlineOptions {
            incremental: false,
            ..OnlineOptions::default()
        },
    );
    let plan = plan_of(&traj);
    let (ea, _) = play(&mut a, &plan, 1_000_000_000, 10, 2);
    let (eb, _) = play(&mut b, &plan, 1_000_000_000, 10, 2);
    assert_eq!(ea.q, eb.q);
    assert_eq!(ea.ddq, eb.ddq);
}

#[test]
fn a_rejected_lookahead_changes_nothing() {
    let (mut g, traj) = guard(Task::Task1, OnlineOptions::default());
    let plan = grid(&plan_of(&traj), 2);
    fn la<'a>(q: &'a [Joints], p: &'a Plan) -> LookaheadRef<'a> {
        LookaheadRef {
            t0_ns: 1_000_000_000,
            dt_ns: 2 * DT_NS,
            q,
            dq: &p.dq,
            ddq: &p.ddq,
        }
    }
    let first = g.ingest(&la(&plan.q, &plan), 0).unwrap();
    assert_eq!(first.predicted, 1001);
    settle(&mut g, 0);
    let mut out1 = (
        vec![[0.0; 7]; 1001],
        vec![[0.0; 7]; 1001],
        vec![[0.0; 7]; 1001],
        vec![0; 1001],
    );
    g.write_output(&mut out1.0, &mut out1.1, &mut out1.2, &mut out1.3);
    assert!(
        out1.3.iter().any(|f| f & flags::MODIFIED != 0),
        "a correction was made"
    );

    let mut bad = plan.q.clone();
    bad[500][3] = f64::NAN;
    assert!(matches!(
        g.ingest(&la(&bad, &plan), 0),
        Err(InputFault::NotFinite {
            field: "q",
            sample: 500,
            joint: 3
        })
    ));
    bad[500][3] = 10.0;
    assert!(matches!(
        g.ingest(&la(&bad, &plan), 0),
        Err(InputFault::Limit { sample: 500, .. })
    ));
    let long = vec![plan.q[0]; CAPACITY + 1];
    assert!(matches!(
        g.ingest(
            &LookaheadRef {
                t0_ns: 0,
                dt_ns: DT_NS,
                q: &long,
                dq: &long,
                ddq: &long
            },
            0
        ),
        Err(InputFault::Length { len: 1025, .. })
    ));
    // The same good lookahead again: everything reused, output unchanged.
    let again = g.ingest(&la(&plan.q, &plan), 0).unwrap();
    assert_eq!((again.predicted, again.reused), (0, 1001));
    let mut out2 = out1.clone();
    g.write_output(&mut out2.0, &mut out2.1, &mut out2.2, &mut out2.3);
    assert_eq!(out1, out2);
}

#[test]
fn a_replan_drops_the_correction_and_is_checked_afresh() {
    let (mut g, traj) = guard(Task::Task1, OnlineOptions::default());
    let plan = grid(&plan_of(&traj), 2);
    fn la(p: &Plan) -> LookaheadRef<'_> {
        LookaheadRef {
            t0_ns: 0,
            dt_ns: 2 * DT_NS,
            q: &p.q,
            dq: &p.dq,
            ddq: &p.ddq,
        }
    }
    g.ingest(&la(&plan), 0).unwrap();
    let r = settle(&mut g, 0);
    assert_eq!(r.state, HorizonState::Corrected);
    // Replan: hold still from 0.6 s on (safe: at rest the cube stays).
    let mut still = Plan {
        q: plan.q.clone(),
        dq: plan.dq.clone(),
        ddq: plan.ddq.clone(),
    };
    for i in 300..plan.q.len() {
        still.q[i] = plan.q[300];
        still.dq[i] = [0.0; 7];
        still.ddq[i] = [0.0; 7];
    }
    let rep = g.ingest(&la(&still), 0).unwrap();
    assert!(rep.replanned > 0);
    let r = settle(&mut g, 0);
    assert_eq!(r.state, HorizonState::Ok, "{r:?}");
    let mut out = (
        vec![[0.0; 7]; 1001],
        vec![[0.0; 7]; 1001],
        vec![[0.0; 7]; 1001],
        vec![0; 1001],
    );
    g.write_output(&mut out.0, &mut out.1, &mut out.2, &mut out.3);
    assert!(out.3.iter().all(|&f| f == 0));
    assert_eq!(out.0, still.q);
}

#[test]
fn nothing_inside_the_commit_window_is_modified() {
    let (mut g, traj) = guard(Task::Task1, OnlineOptions::default());
    let plan = plan_of(&traj);
    // The slip run starts about 0.86 s in; put "now" so that the commit window covers it.
    let t0 = 0u64;
    let now = 900_000_000u64; // commit window ends at 0.92 s
    let la = LookaheadRef {
        t0_ns: t0,
        dt_ns: DT_NS,
        q: &plan.q[..1024],
        dq: &plan.dq[..1024],
        ddq: &plan.ddq[..1024],
    };
    g.ingest(&la, now).unwrap();
    let r = settle(&mut g, now);
    assert_eq!(r.state, HorizonState::Unresolved);
    let mut out = (
        vec![[0.0; 7]; 1024],
        vec![[0.0; 7]; 1024],
        vec![[0.0; 7]; 1024],
        vec![0; 1024],
    );
    g.write_output(&mut out.0, &mut out.1, &mut out.2, &mut out.3);
    for i in 0..920 {
        assert_eq!(out.3[i] & flags::MODIFIED, 0, "sample {i}");
        assert_eq!(out.0[i], plan.q[i]);
    }
    assert!(out.3[..920].iter().any(|f| f & flags::UNSAFE != 0));
}
