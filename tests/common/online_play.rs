//! The online guard's core driven in-process the way the 1 kHz loop drives it, with a
//! simulated robot that executes each sample from the guard's last output (shared by
//! `tests/online.rs` and the rapier check in `tests/physics.rs`).

use slipguard::online::{
    CAPACITY, CorrectedRef, Counted, FollowOptions, Follower, HorizonState, Joints, LookaheadRef,
    OnlineGuard,
};
use slipguard::trajectory::JointTrajectory;

pub const DT_NS: u64 = 1_000_000;

/// Samples the lookahead starts before the robot's plan position (see `play`).
pub const LAG_SLACK: u64 = 10;

/// A joint trajectory as rows.
pub struct Plan {
    pub q: Vec<Joints>,
    pub dq: Vec<Joints>,
    pub ddq: Vec<Joints>,
}

/// The rows of `t` in the payloads' 7 slots (a 6-joint trajectory's seventh slot 0).
pub fn plan_of(t: &JointTrajectory) -> Plan {
    let d = t.dof();
    let arr = |v: &[f64]| -> Vec<Joints> {
        v.chunks_exact(d)
            .map(|c| std::array::from_fn(|k| c.get(k).copied().unwrap_or(0.0)))
            .collect()
    };
    Plan {
        q: arr(t.positions()),
        dq: arr(t.velocities()),
        ddq: arr(t.accelerations()),
    }
}

/// Every `step`-th sample of `p`.
pub fn grid(p: &Plan, step: usize) -> Plan {
    let pick = |v: &[Joints]| v.iter().step_by(step).copied().collect::<Vec<_>>();
    Plan {
        q: pick(&p.q),
        dq: pick(&p.dq),
        ddq: pick(&p.ddq),
    }
}

/// Plays `plan` (1 kHz) from `t_start` (ns): each tick publishes the lookahead — every
/// `step`-th plan sample from the one the robot reaches next on (the plan clock runs the
/// guard's lag behind the wall clock), `horizon` samples at most — runs a guard cycle, and
/// executes the setpoint the robot-side [`Follower`] picks from the last corrected output
/// (interpolated) and the plan; until the plan's last sample has been executed.
/// Returns the executed samples and the states seen. With `SLIPGUARD_TRACE` set, prints
/// each cycle that corrected, released or targeted (times from the plan's start).
pub fn play(
    g: &mut OnlineGuard,
    plan: &Plan,
    t_start: u64,
    preroll: usize,
    step: usize,
    horizon: usize,
) -> (Plan, Vec<HorizonState>) {
    let (exec, reports) = play_within(g, plan, t_start, preroll, step, horizon, None);
    (exec, reports.iter().map(|r| r.state).collect())
}

/// [`play`], each cycle's step within a [`Counted`] budget of `budget.0` checks of
/// `budget.1` ns each (`None`: no budget); every cycle's report.
pub fn play_within(
    g: &mut OnlineGuard,
    plan: &Plan,
    t_start: u64,
    preroll: usize,
    step: usize,
    horizon: usize,
    budget: Option<(i64, i64)>,
) -> (Plan, Vec<slipguard::online::CycleReport>) {
    let n = plan.q.len();
    let mut exec = Plan {
        q: vec![],
        dq: vec![],
        ddq: vec![],
    };
    let mut states = vec![];
    let (mut oq, mut odq, mut oddq, mut of) = (
        vec![[0.0; 7]; CAPACITY],
        vec![[0.0; 7]; CAPACITY],
        vec![[0.0; 7]; CAPACITY],
        vec![0u8; CAPACITY],
    );
    let (mut out_t0, mut out_len) = (0u64, 0usize);
    let out_dt = step as u64 * DT_NS;
    let (mut gq, mut gdq, mut gddq) = (vec![], vec![], vec![]);
    let t_plan = t_start + preroll as u64 * DT_NS;
    let mut lag = 0u64;
    let mut last_first = 0usize;
    // The robot side's setpoint selector (the one `slipguard sim` and the C library use).
    let mut follower = Follower::new(g.chain().limits(), DT_NS, FollowOptions::default()).unwrap();
    let mut fresh = false;
    for tick in 0.. {
        let now = t_start + tick as u64 * DT_NS;
        if now >= t_plan + lag + n as u64 * DT_NS {
            break; // the plan's last sample was executed
        }
        let plan_at = |t: u64| {
            if t < t_plan + lag {
                return [plan.q[0], [0.0; 7], [0.0; 7]];
            }
            let k = ((t - t_plan - lag) / DT_NS).min(n as u64 - 1) as usize;
            [plan.q[k], plan.dq[k], plan.ddq[k]]
        };
        let held = CorrectedRef {
            t0_ns: out_t0,
            dt_ns: out_dt,
            q: &oq[..out_len],
            dq: &odq[..out_len],
            ddq: &oddq[..out_len],
            flags: &of[..out_len],
        };
        let sp = follower.tick(now, (out_len > 0).then_some(&held), fresh, &plan_at);
        fresh = false;
        if tick >= preroll {
            exec.q.push(sp.q);
            exec.dq.push(sp.dq);
            exec.ddq.push(sp.ddq);
        }
        // From a few samples before the robot's plan position: during a slow-down the lag
        // grows between two ticks, and the output must still cover the next one.
        let next =
            ((now + DT_NS).saturating_sub(t_plan + lag) / DT_NS).saturating_sub(LAG_SLACK) as usize;
        let first = (next / step * step).max(last_first);
        last_first = first;
        gq.clear();
        gdq.clear();
        gddq.clear();
        for k in (first..n).step_by(step).take(horizon.min(CAPACITY)) {
            gq.push(plan.q[k]);
            gdq.push(plan.dq[k]);
            gddq.push(plan.ddq[k]);
        }
        if gq.len() >= 2 {
            let la = LookaheadRef {
                t0_ns: t_plan + first as u64 * DT_NS,
                dt_ns: out_dt,
                q: &gq,
                dq: &gdq,
                ddq: &gddq,
                revision: None,
            };
            g.ingest(&la, now).unwrap();
            let r = match budget {
                Some((b, per)) => g.step_within(now, &Counted::new(b, per)),
                None => g.step(now),
            };
            if std::env::var_os("SLIPGUARD_TRACE").is_some()
                && (r.last_correction.is_some()
                    || matches!(
                        r.work,
                        slipguard::online::Work::Reorient | slipguard::online::Work::Apply
                    ))
            {
                println!(
                    "t {:.3} work {:?} state {:?} max margin {:.4} fv {:?} {:?}",
                    (now as f64 - t_plan as f64) * 1e-9,
                    r.work,
                    r.state,
                    r.worst_margin,
                    r.first_violation_ns
                        .map(|t| (t as f64 - t_plan as f64) * 1e-9),
                    r.last_correction.map(|c| (
                        c.kind,
                        (c.t_ns as f64 - t_plan as f64) * 1e-9,
                        c.angle_deg,
                        c.margin_before,
                        c.margin_after,
                        (c.window_ns.0 as f64 - t_plan as f64) * 1e-9,
                        (c.window_ns.1 as f64 - t_plan as f64) * 1e-9
                    ))
                );
            }
            states.push(r);
            out_len = g.write_output(&mut oq, &mut odq, &mut oddq, &mut of);
            // What the guard reuses from earlier cycles' time-scaled output is what it would
            // compute again, bit for bit.
            assert_fresh(g, out_len, (&oq, &odq, &oddq, &of));
            out_t0 = g.output_t0_ns();
            fresh = out_len > 0;
            lag = u64::try_from(g.lag_ns(now)).unwrap_or(0);
        }
    }
    (exec, states)
}

/// Asserts that `g`'s output `(q, dq, ddq, flags)` of `n` samples, as `write_output` wrote it,
/// is the same bit for bit as `write_output_fresh` computes it without the memo of
/// time-scaled samples. Every play of this module checks every cycle's output so.
pub fn assert_fresh(
    g: &OnlineGuard,
    n: usize,
    (q, dq, ddq, flags): (&[Joints], &[Joints], &[Joints], &[u8]),
) {
    let z = [0.0; 7];
    let (mut fq, mut fdq, mut fddq, mut ff) = (
        vec![z; q.len()],
        vec![z; dq.len()],
        vec![z; ddq.len()],
        vec![0u8; flags.len()],
    );
    let m = g.write_output_fresh(&mut fq, &mut fdq, &mut fddq, &mut ff);
    assert_eq!(m, n, "the fresh output has {m} samples, the memo's {n}");
    let bits = |v: &[Joints]| -> Vec<u64> {
        v[..n]
            .iter()
            .flat_map(|r| r.iter().map(|x| x.to_bits()))
            .collect()
    };
    for (what, a, b) in [("q", q, &fq), ("dq", dq, &fdq), ("ddq", ddq, &fddq)] {
        if let Some(i) = bits(a).iter().zip(bits(b)).position(|(x, y)| *x != y) {
            panic!("output {what} sample {} differs from the fresh one", i / 7);
        }
    }
    assert_eq!(
        &flags[..n],
        &ff[..n],
        "output flags differ from the fresh ones"
    );
}

/// The rows as a 1 kHz joint trajectory of 7 joints.
pub fn to_traj(p: &Plan) -> JointTrajectory {
    to_traj_of(p, 7)
}

/// The rows' first `dof` slots as a 1 kHz joint trajectory.
pub fn to_traj_of(p: &Plan, dof: usize) -> JointTrajectory {
    let flat = |v: &[Joints]| {
        v.iter()
            .flat_map(|r| r.iter().take(dof))
            .copied()
            .collect::<Vec<_>>()
    };
    JointTrajectory::new(
        0.0,
        1e-3,
        dof,
        flat(&p.q),
        Some(flat(&p.dq)),
        Some(flat(&p.ddq)),
    )
    .unwrap()
}
