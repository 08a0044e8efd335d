//! The guard's own per-cycle work — `GuardCycle::run`: validation, incremental prediction,
//! margins, corrections (reorientation, IK, Ruckig re-timing, re-prediction) and writing
//! `Corrected` and `Status` — allocates nothing, over more than 10 000 cycles that include
//! corrections and slow-downs. Counted by a global allocator, on the test's own thread only. The robot side
//! is simulated in the same thread (outside the counted calls) as `slipguard sim` does it.

mod counting;

use counting::counted;
use slipguard::grasp::Gsfs;
use slipguard::io::grasp_file::parse_grasp;
use slipguard::margin::evaluate;
use slipguard::online::{Joints, OnlineGuard, OnlineOptions};
use slipguard::predict::Predictor;
use slipguard::robot::panda;
use slipguard::scenario::{Task, scenario};
use slipguard::trajectory::{JointTrajectory, hermite5_joints};
use slipguard_rt::cycle::{CycleConfig, CycleInput, GuardCycle};
use slipguard_rt::messages::{Corrected, H, JointState, Lookahead, Status, VERSION, flags};
use slipguard_rt::sidecar::zeroed;

const DT_NS: u64 = 1_000_000;

fn rows(v: &[f64]) -> Vec<Joints> {
    v.chunks_exact(7)
        .map(|c| std::array::from_fn(|k| c[k]))
        .collect()
}

/// One guard cycle per play and task, like `slipguard sim`'s robot: (task, plan samples per
/// lookahead sample, lookahead samples). The first three reorient, the others slow down.
const PLAYS: [(Task, usize, usize); 5] = [
    (Task::Task1, 2, H),
    (Task::Task1, 1, H),
    (Task::Task1, 1, 512),
    (Task::Task2, 1, H),
    (Task::Task2, 1, 512),
];

/// Samples the lookahead starts before the robot's plan position.
const LAG_SLACK: usize = 10;

#[test]
fn ten_thousand_cycles_with_corrections_and_slow_downs_allocate_nothing() {
    let (mut cycles, mut corrections_seen, mut slowdowns) = (0u64, 0u64, 0u64);
    let (mut allocs, mut bytes) = (0usize, 0usize);
    let mut t_now = 10_000_000_000u64;
    let preroll = 100;
    let mut la: Box<Lookahead> = Box::new(zeroed());
    let mut corrected: Box<Corrected> = Box::new(zeroed());
    let mut status: Status = zeroed();
    for (play, (task, step, horizon)) in PLAYS.into_iter().enumerate() {
        let s = scenario(task).unwrap();
        let g = parse_grasp(s.grasp_toml, std::path::Path::new("g.toml")).unwrap();
        let (gs, _) = Gsfs::build(&g.contacts, &g.gsfs).unwrap();
        let guard = OnlineGuard::new(
            panda::chain(),
            g.object(),
            gs.clone(),
            OnlineOptions::default(),
        )
        .unwrap();
        let mut cycle = GuardCycle::new(guard, CycleConfig::default());
        let t = &s.trajectory;
        let (pq, pdq, pddq) = (
            rows(t.positions()),
            rows(t.velocities()),
            rows(t.accelerations()),
        );
        let n = pq.len();
        let mut p = Predictor::new(panda::chain(), g.object());
        *corrected = zeroed();
        let mut exec: Vec<[Joints; 3]> = Vec::with_capacity(2 * n);
        let t_plan = t_now + preroll as u64 * DT_NS;
        let (mut lag, mut last_first) = (0u64, 0usize);
        for tick in 0.. {
            // The robot: execute the sample due now from the last Corrected (interpolated),
            // then send its state and the plan ahead, on the plan clock (`lag` behind).
            let now = t_now;
            if now >= t_plan + lag + n as u64 * DT_NS {
                break;
            }
            t_now += DT_NS;
            let state = if tick >= preroll {
                let k = ((now - t_plan).saturating_sub(lag) / DT_NS).min(n as u64 - 1) as usize;
                let c = &*corrected;
                let off = now.checked_sub(c.t0_ns);
                let got = off.and_then(|off| {
                    let i = (off / c.dt_ns.max(1)) as usize;
                    let u = (off % c.dt_ns.max(1)) as f64 / c.dt_ns.max(1) as f64;
                    let ok = i + 1 < c.len as usize
                        && (c.flags[i] | c.flags[i + 1]) & flags::UNCHECKED == 0;
                    ok.then(|| {
                        hermite5_joints(
                            &[c.q[i], c.dq[i], c.ddq[i]],
                            &[c.q[i + 1], c.dq[i + 1], c.ddq[i + 1]],
                            c.dt_ns as f64 * 1e-9,
                            u,
                        )
                    })
                });
                let st = got.unwrap_or([pq[k], pdq[k], pddq[k]]);
                exec.push(st);
                st
            } else {
                [pq[0], [0.0; 7], [0.0; 7]]
            };
            let js = JointState {
                version: VERSION,
                _pad: 0,
                seq: cycles + 1,
                t_ns: now,
                q: state[0],
                dq: state[1],
                ddq: state[2],
            };
            let next = ((now + DT_NS).saturating_sub(t_plan + lag) / DT_NS) as usize;
            let first = (next.saturating_sub(LAG_SLACK) / step * step).max(last_first);
            last_first = first;
            let len = n.saturating_sub(first).div_ceil(step).min(horizon);
            let send_la = len >= 2;
            if send_la {
                la.version = VERSION;
                la.len = len as u32;
                la.seq = cycles + 1;
                la.t0_ns = t_plan + first as u64 * DT_NS;
                la.dt_ns = step as u64 * DT_NS;
                for (i, k) in (first..n).step_by(step).take(len).enumerate() {
                    la.q[i] = pq[k];
                    la.dq[i] = pdq[k];
                    la.ddq[i] = pddq[k];
                }
            }
            let input = CycleInput {
                now_ns: now,
                joint_state: Some((&js, 7)),
                lookahead: send_la.then_some((&*la, 8)),
            };
            // The guard's cycle, counted.
            let (o, a, b) = counted(|| cycle.run(input, &mut corrected, &mut status));
            (allocs, bytes) = (allocs + a, bytes + b);
            cycles += 1;
            corrections_seen += o.report.map_or(0, |r| r.corrections as u64);
            lag = u64::try_from(corrected.lag_ns).unwrap_or(0);
        }
        slowdowns += cycle.guard().total_slowdowns();
        assert_eq!(cycle.rejected(), 0, "play {play}");
        // What was executed does not slip.
        let flat = |f: usize| exec.iter().flat_map(|s| s[f]).collect::<Vec<_>>();
        let executed =
            JointTrajectory::new(0.0, 1e-3, 7, flat(0), Some(flat(1)), Some(flat(2))).unwrap();
        let m = evaluate(&gs, &p.predict_joint_trajectory(&executed).unwrap());
        assert!(
            m.first_violation.is_none(),
            "play {play} ({task:?}, {horizon} × {step} ms): {:?}",
            m.violations
        );
    }
    println!(
        "{cycles} cycles, {corrections_seen} corrections, {slowdowns} slow-downs, {allocs} allocations ({bytes} bytes)"
    );
    assert!(cycles >= 10_000);
    assert!(corrections_seen >= 5, "{corrections_seen} corrections");
    assert!(slowdowns >= 3, "{slowdowns} slow-downs");
    assert_eq!(allocs, 0, "{bytes} bytes allocated in the cycle");
}
