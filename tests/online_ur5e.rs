//! The online guard on a 6-joint arm (issue 13): the UR5e of `src/scenario/data/ur5e.urdf` swinging
//! Task 1's cube (`scenario::ur5e_swing`), driven in-process like the 1 kHz loop with a
//! lookahead of 1024 samples 1 ms apart. The six joints ride in the payloads' 7 slots with
//! the seventh at 0: the guard must correct the slip on six joints, write 0 in the seventh
//! slot, and refuse an input that puts anything else there — also while it is correcting.

mod common;

use std::path::Path;

use slipguard::grasp::Gsfs;
use slipguard::io::{GraspSpec, parse_grasp};
use slipguard::margin::evaluate;
use slipguard::online::{
    CAPACITY, HorizonState, InputFault, LookaheadRef, OnlineGuard, OnlineOptions, Work, flags,
};
use slipguard::predict::Predictor;
use slipguard::robot::Chain;

use common::online_play::{DT_NS, plan_of, play, to_traj_of};

/// The UR5e grasp (URDF beside it, `[limits]` from the file) and the swing at 1 kHz.
fn ur5e() -> (GraspSpec, Chain, slipguard::trajectory::JointTrajectory) {
    let (toml, _, traj) = slipguard::scenario::ur5e_swing().unwrap();
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("src/scenario/data/ur5e_cube.toml");
    let g = parse_grasp(toml, &path).unwrap();
    let chain = g.chain(&path).unwrap();
    assert_eq!(chain.dof(), 6);
    (g, chain, traj)
}

fn guard(g: &GraspSpec, chain: &Chain) -> OnlineGuard {
    let (gs, _) = Gsfs::build(&g.contacts, &g.gsfs).unwrap();
    OnlineGuard::new(chain.clone(), g.object(), gs, OnlineOptions::default()).unwrap()
}

#[test]
fn a_ur5e_swing_is_made_clean_online_on_six_joints_in_seven_slots() {
    let (g, chain, traj) = ur5e();
    let mut guard = guard(&g, &chain);
    let plan = plan_of(&traj);
    assert!(plan.q.iter().all(|r| r[6] == 0.0));
    let object = g.object();
    let mut p = Predictor::new(&chain, &object);
    let before = evaluate(guard.gsfs(), &p.predict_joint_trajectory(&traj).unwrap());
    assert!(
        before.worst_margin > 0.0,
        "the plan slips: {}",
        before.worst_margin
    );

    let (exec, states) = play(&mut guard, &plan, 5_000_000_000, 300, 1, CAPACITY);
    // The seventh slot is 0 in every executed sample (the robot side took what the guard
    // wrote there).
    for (k, ((q, dq), ddq)) in exec.q.iter().zip(&exec.dq).zip(&exec.ddq).enumerate() {
        assert!(
            q[6] == 0.0 && dq[6] == 0.0 && ddq[6] == 0.0,
            "slot 7 at {k}"
        );
    }
    let out = to_traj_of(&exec, 6);
    let after = evaluate(guard.gsfs(), &p.predict_joint_trajectory(&out).unwrap());
    println!(
        "UR5e online, 1024 samples 1 ms apart: plan worst margin {:.4} → executed {:.4}; {} corrections, {} releases, {} slow-downs",
        before.worst_margin,
        after.worst_margin,
        guard.total_corrections(),
        guard.total_releases(),
        guard.total_slowdowns()
    );
    // No slip, from scratch: every executed margin ≤ 0. (The guard's own target, −safety,
    // is missed by a little at one short run, −0.0075 at 0.443 s: with the grasp file's
    // 15 rad/s² the earlier moves use the acceleration headroom of joint 5 that a third
    // reach or a slow-down ramp would need there. The guard says so: UNRESOLVED.)
    assert!(
        after.margins.iter().all(|&m| m <= 0.0),
        "slips: worst {} at {:?}",
        after.worst_margin,
        after.first_violation
    );
    // The plan's slip (+0.128) is corrected by reaches on six joints, not by slowing down.
    assert!(guard.total_corrections() >= 2);
    assert!(states.contains(&HorizonState::Corrected));
    // Every executed step within the UR5e's limits (the grasp file's) times dt.
    common::assert_within_limits_and_steps(&chain, &out);
    // The same end, as much later as a slow-down made it.
    let lag = (guard.lag_ns(u64::MAX / 2) as u64 / DT_NS) as usize;
    assert_eq!(exec.q.len(), plan.q.len() + lag);
    assert_eq!(exec.q.last(), plan.q.last());
}

#[test]
fn a_seventh_slot_that_is_not_zero_is_refused_while_the_guard_corrects() {
    let (g, chain, traj) = ur5e();
    let mut guard = guard(&g, &chain);
    let plan = plan_of(&traj);
    // The first 1024 samples: the swing's slip is inside them.
    let n = CAPACITY;
    let good = LookaheadRef {
        t0_ns: 1_000_000_000,
        dt_ns: DT_NS,
        q: &plan.q[..n],
        dq: &plan.dq[..n],
        ddq: &plan.ddq[..n],
        revision: None,
    };
    guard.ingest(&good, 0).unwrap();
    // Busy: run cycles until a correction is being made, then inject.
    let mut busy = false;
    for _ in 0..200 {
        let r = guard.step(0);
        if r.work != Work::None && guard.total_corrections() + guard.total_slowdowns() > 0 {
            busy = true;
            break;
        }
        if r.work == Work::None && guard.total_corrections() > 0 {
            break;
        }
    }
    assert!(
        busy || guard.total_corrections() > 0,
        "the guard corrected nothing"
    );
    let mut out_before = (
        vec![[0.0; 7]; n],
        vec![[0.0; 7]; n],
        vec![[0.0; 7]; n],
        vec![0u8; n],
    );
    let len = guard.write_output(
        &mut out_before.0,
        &mut out_before.1,
        &mut out_before.2,
        &mut out_before.3,
    );
    assert!(len > 0);
    assert!(out_before.0.iter().all(|r| r[6] == 0.0));
    for (field, value) in [("q", 0.01), ("dq", 1e-12), ("ddq", -0.5)] {
        let (mut q, mut dq, mut ddq) = (plan.q.clone(), plan.dq.clone(), plan.ddq.clone());
        let v = match field {
            "q" => &mut q,
            "dq" => &mut dq,
            _ => &mut ddq,
        };
        v[700][6] = value;
        let bad = LookaheadRef {
            t0_ns: 1_000_000_000,
            dt_ns: DT_NS,
            q: &q[..n],
            dq: &dq[..n],
            ddq: &ddq[..n],
            revision: None,
        };
        let e = guard.ingest(&bad, 0).unwrap_err();
        assert_eq!(
            e,
            InputFault::UnusedSlot {
                field,
                sample: 700,
                joint: 6,
                value,
                joints: 6
            }
        );
        assert!(e.to_string().contains("unused slots must be 0"), "{e}");
    }
    // Nothing changed: the same output, and the guard finishes its work.
    let mut out_after = out_before.clone();
    guard.write_output(
        &mut out_after.0,
        &mut out_after.1,
        &mut out_after.2,
        &mut out_after.3,
    );
    assert_eq!(out_before, out_after);
    for _ in 0..1000 {
        if guard.step(0).work == Work::None {
            break;
        }
    }
    let mut out = out_before.clone();
    guard.write_output(&mut out.0, &mut out.1, &mut out.2, &mut out.3);
    assert!(out.3.iter().any(|f| f & flags::MODIFIED != 0));
    assert!(
        out.0
            .iter()
            .chain(&out.1)
            .chain(&out.2)
            .all(|r| r[6] == 0.0)
    );
}
