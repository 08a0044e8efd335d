//! A guard that starts while the robot executes an earlier guard's correction (a restarted
//! sidecar) takes it over: from the executed horizon itself (`adopt_horizon`), or, when it
//! has only the robot's state, by settling that state's offset to rest (`adopt_state`).
//! The expectations are independent of the code under test: the earlier guard's own output
//! (bit for bit), the robot's state at its time, and the Panda's limits per step.

#![allow(clippy::needless_range_loop)] // per-joint arrays read clearer by index

use slipguard::grasp::Gsfs;
use slipguard::io::parse_grasp;
use slipguard::online::{
    CorrectedRef, HorizonState, Joints, LookaheadRef, OnlineGuard, OnlineOptions, Work,
};
use slipguard::robot::panda;
use slipguard::scenario::{Task, scenario};

const DT_NS: u64 = 1_000_000;
const N: usize = 1024;

struct Plan {
    q: Vec<Joints>,
    dq: Vec<Joints>,
    ddq: Vec<Joints>,
}

fn task1() -> (OnlineGuard, OnlineGuard, Plan) {
    let s = scenario(Task::Task1).unwrap();
    let g = parse_grasp(s.grasp_toml, std::path::Path::new("grasp.toml")).unwrap();
    let (gs, _) = Gsfs::build(&g.contacts, &g.gsfs).unwrap();
    let make = || {
        OnlineGuard::new(
            panda::chain(),
            g.object(),
            gs.clone(),
            OnlineOptions::default(),
        )
        .unwrap()
    };
    let t = &s.trajectory;
    let arr = |v: &[f64]| -> Vec<Joints> {
        v.chunks_exact(7)
            .map(|c| std::array::from_fn(|k| c[k]))
            .collect()
    };
    let plan = Plan {
        q: arr(t.positions()),
        dq: arr(t.velocities()),
        ddq: arr(t.accelerations()),
    };
    (make(), make(), plan)
}

/// The lookahead of plan samples `from..from + N` (the plan's sample i at i ms).
fn lookahead(p: &Plan, from: usize) -> LookaheadRef<'_> {
    LookaheadRef {
        t0_ns: from as u64 * DT_NS,
        dt_ns: DT_NS,
        q: &p.q[from..from + N],
        dq: &p.dq[from..from + N],
        ddq: &p.ddq[from..from + N],
        revision: None,
    }
}

fn settle(g: &mut OnlineGuard, now: u64) -> slipguard::online::CycleReport {
    for _ in 0..2000 {
        let r = g.step(now);
        if r.work == Work::None {
            return r;
        }
    }
    panic!("the guard never settled");
}

/// A guard's output horizon: t0 (ns), q, dq, ddq, flags.
struct Out {
    t0: u64,
    q: Vec<Joints>,
    dq: Vec<Joints>,
    ddq: Vec<Joints>,
    flags: Vec<u8>,
}

fn output(g: &OnlineGuard) -> Out {
    let mut o = Out {
        t0: g.output_t0_ns(),
        q: vec![[0.0; 7]; N],
        dq: vec![[0.0; 7]; N],
        ddq: vec![[0.0; 7]; N],
        flags: vec![0; N],
    };
    let n = g.write_output(&mut o.q, &mut o.dq, &mut o.ddq, &mut o.flags);
    o.q.truncate(n);
    o.dq.truncate(n);
    o.ddq.truncate(n);
    o.flags.truncate(n);
    o
}

fn view(o: &Out) -> CorrectedRef<'_> {
    CorrectedRef {
        t0_ns: o.t0,
        dt_ns: DT_NS,
        q: &o.q,
        dq: &o.dq,
        ddq: &o.ddq,
        flags: &o.flags,
    }
}

/// The largest step between consecutive samples relative to the Panda's limits · dt.
fn steps(o: &Out) -> [f64; 3] {
    let l = panda::limits();
    let dt = 1e-3;
    let mut w = [0.0f64; 3];
    for k in 1..o.q.len() {
        for j in 0..7 {
            w[0] = w[0].max((o.q[k][j] - o.q[k - 1][j]).abs() / (l.dq_max[j] * dt));
            w[1] = w[1].max((o.dq[k][j] - o.dq[k - 1][j]).abs() / (l.ddq_max[j] * dt));
            w[2] = w[2].max((o.ddq[k][j] - o.ddq[k - 1][j]).abs() / (l.dddq_max[j] * dt));
        }
    }
    w
}

/// Guard A corrects Task 1's horizon seen at 0.4 s; the robot is at `t_ms`, inside A's
/// reach (moving). Returns A's output, the robot's state there and its offset from the plan.
fn a_mid_reach(a: &mut OnlineGuard, plan: &Plan, t_ms: usize) -> (Out, [Joints; 3], [Joints; 3]) {
    let now = 400 * DT_NS;
    a.ingest(&lookahead(plan, 400), now).unwrap();
    let r = settle(a, now);
    assert!(a.total_corrections() >= 1, "A corrects Task 1: {r:?}");
    let out = output(a);
    let i = usize::try_from((t_ms as u64 * DT_NS - out.t0) / DT_NS).unwrap();
    let robot = [out.q[i], out.dq[i], out.ddq[i]];
    let off = |r: &Joints, p: &Joints| -> Joints { std::array::from_fn(|j| r[j] - p[j]) };
    let offset = [
        off(&robot[0], &plan.q[t_ms]),
        off(&robot[1], &plan.dq[t_ms]),
        off(&robot[2], &plan.ddq[t_ms]),
    ];
    (out, robot, offset)
}

#[test]
fn a_restarted_guard_takes_the_executed_horizon_over_bit_for_bit() {
    let (mut a, mut b, plan) = task1();
    // Find a time inside A's reach where the offset moves.
    let (out_a, _, offset) = a_mid_reach(&mut a, &plan, 600);
    let moving = offset[1].iter().any(|v| v.abs() > 1e-3);
    println!("offset at 0.6 s: q {:?}, dq {:?}", offset[0], offset[1]);
    assert!(moving, "the robot is mid-reach at 0.6 s");
    // B starts at 0.6 s, sees the lookahead from 0.59 s (the robot's slack) and the robot.
    let now = 600 * DT_NS;
    b.ingest(&lookahead(&plan, 590), now).unwrap();
    assert!(b.adopt_horizon(&view(&out_a), now, &offset));
    let out_b = output(&b);
    // Every sample both cover is A's, bit for bit.
    let mut same = 0;
    for (i, q) in out_b.q.iter().enumerate() {
        let t = out_b.t0 + i as u64 * DT_NS;
        if t >= out_a.t0 {
            let ia = ((t - out_a.t0) / DT_NS) as usize;
            if ia < out_a.q.len() {
                assert_eq!(q, &out_a.q[ia], "q at {t} ns");
                assert_eq!(out_b.dq[i], out_a.dq[ia]);
                assert_eq!(out_b.ddq[i], out_a.ddq[ia]);
                same += 1;
            }
        }
    }
    // A covers 0.4 s to 1.424 s, B from 0.59 s: 834 samples in common.
    assert_eq!(same, 834, "samples compared");
    // B goes on from there: no step anywhere in its horizon, nothing left unresolved (a run
    // still growing at the horizon's end waits for its end, so the horizon's worst margin
    // is not the test; the executed run, re-analysed, is: rt/tests/faults_during_correction).
    let r = settle(&mut b, now);
    let out_b = output(&b);
    let w = steps(&out_b);
    println!(
        "B after taking over: state {:?}, worst margin {:+.4}, steps/limit·dt {w:?}",
        r.state, r.worst_margin
    );
    assert!(w.iter().all(|&x| x <= 1.0), "{w:?}");
    assert_ne!(r.state, HorizonState::Unresolved);
}

#[test]
fn with_only_the_robot_state_the_offset_is_settled_from_it_without_a_step() {
    let (mut a, mut b, plan) = task1();
    let (_, robot, offset) = a_mid_reach(&mut a, &plan, 600);
    let now = 600 * DT_NS;
    b.ingest(&lookahead(&plan, 590), now).unwrap();
    assert!(b.adopt_state(now, &offset) > 0);
    let out = output(&b);
    let i = usize::try_from((now - out.t0) / DT_NS).unwrap();
    // At the robot's time the output is the robot's state…
    for j in 0..7 {
        assert!((out.q[i][j] - robot[0][j]).abs() < 1e-9, "q{j}");
        assert!((out.dq[i][j] - robot[1][j]).abs() < 1e-9, "dq{j}");
        assert!((out.ddq[i][j] - robot[2][j]).abs() < 1e-6, "ddq{j}");
    }
    // …from there on no step beyond the limits, and the offset ends at rest.
    let tail = Out {
        t0: 0,
        q: out.q[i..].to_vec(),
        dq: out.dq[i..].to_vec(),
        ddq: out.ddq[i..].to_vec(),
        flags: vec![],
    };
    let w = steps(&tail);
    println!("settled from the robot's state: steps/limit·dt {w:?}");
    assert!(w.iter().all(|&x| x <= 1.0), "{w:?}");
    let last = out.q.len() - 1;
    let k = (out.t0 / DT_NS) as usize + last;
    for j in 0..7 {
        assert!(
            (out.dq[last][j] - plan.dq[k][j]).abs() < 1e-9,
            "at rest: dq{j}"
        );
        assert!(
            (out.ddq[last][j] - plan.ddq[k][j]).abs() < 1e-9,
            "at rest: ddq{j}"
        );
    }
}

#[test]
fn an_executed_horizon_that_disagrees_with_the_robot_is_not_taken() {
    let (mut a, mut b, plan) = task1();
    let (mut out_a, robot, offset) = a_mid_reach(&mut a, &plan, 600);
    // Another horizon: 0.02 rad off on joint 5 (not what the robot executes).
    for q in out_a.q.iter_mut() {
        q[4] += 0.02;
    }
    let now = 600 * DT_NS;
    b.ingest(&lookahead(&plan, 590), now).unwrap();
    assert!(!b.adopt_horizon(&view(&out_a), now, &offset));
    // It continued from the robot's state instead.
    let out = output(&b);
    let i = usize::try_from((now - out.t0) / DT_NS).unwrap();
    for j in 0..7 {
        assert!((out.q[i][j] - robot[0][j]).abs() < 1e-9, "q{j}");
    }
}
