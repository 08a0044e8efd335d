//! Bad and missing input while the guard is slowing the plan down (Task 2, 1024 samples 1 ms
//! apart, where no reorientation is in place in time): the lag of layout version 2
//! (`Status.lag_ns`, `Corrected.lag_ns`) keeps its documented behaviour. On a rejected
//! lookahead the guard publishes the horizon it holds — slowed, checked, flagged `HELD` — the
//! same samples it published the cycle before, and the lag is neither reset nor lost; a stale
//! lookahead likewise; good input afterwards carries on with the same slow-down and the lag
//! the robot needs to follow.

use slipguard::grasp::Gsfs;
use slipguard::io::parse_grasp;
use slipguard::online::{Joints, OnlineGuard, OnlineOptions};
use slipguard::robot::panda;
use slipguard::scenario::{Task, scenario};
use slipguard_rt::cycle::{CycleConfig, CycleInput, CycleOutcome, GuardCycle};
use slipguard_rt::messages::{Corrected, H, JointState, Lookahead, Status, VERSION, flags, state};
use slipguard_rt::sidecar::zeroed;
use slipguard_test_support::rows;

const DT_NS: u64 = 1_000_000;

/// The robot side, as `slipguard sim` (plan clock `lag` behind, lookahead from a few samples
/// before the robot's plan position, never going back).
struct Robot {
    q: Vec<Joints>,
    dq: Vec<Joints>,
    ddq: Vec<Joints>,
    t_plan: u64,
    now: u64,
    seq: u64,
    last_first: usize,
    la: Box<Lookahead>,
    corrected: Box<Corrected>,
    status: Status,
}

enum Send {
    Good,
    NanLookahead,
    NoLookahead,
}

impl Robot {
    fn lag(&self) -> u64 {
        u64::try_from(self.corrected.lag_ns).unwrap_or(0)
    }

    fn cycle(&mut self, g: &mut GuardCycle, send: Send) -> CycleOutcome {
        let now = self.now;
        self.now += DT_NS;
        self.seq += 1;
        let n = self.q.len();
        let k = ((now.saturating_sub(self.t_plan)).saturating_sub(self.lag()) / DT_NS)
            .min(n as u64 - 1) as usize;
        let js = JointState {
            version: VERSION,
            _pad: 0,
            seq: self.seq,
            t_ns: now,
            q: self.q[k],
            dq: self.dq[k],
            ddq: self.ddq[k],
        };
        let next = ((now + DT_NS).saturating_sub(self.t_plan + self.lag()) / DT_NS) as usize;
        let first = next.saturating_sub(10).max(self.last_first);
        self.last_first = first;
        let len = n.saturating_sub(first).min(H);
        let la = &mut self.la;
        la.version = VERSION;
        la.len = len as u32;
        la.seq = self.seq;
        la.t0_ns = self.t_plan + first as u64 * DT_NS;
        la.dt_ns = DT_NS;
        for i in 0..len {
            la.q[i] = self.q[first + i];
            la.dq[i] = self.dq[first + i];
            la.ddq[i] = self.ddq[first + i];
        }
        if let Send::NanLookahead = send {
            la.q[len / 2][3] = f64::NAN;
        }
        let input = CycleInput {
            now_ns: now,
            joint_state: Some((&js, 1)),
            lookahead: (!matches!(send, Send::NoLookahead) && len >= 2).then_some((&*self.la, 2)),
            executing: None,
        };
        g.run(input, &mut self.corrected, &mut self.status)
    }
}

#[test]
fn the_lag_survives_bad_and_stale_lookaheads_during_a_slow_down() {
    let s = scenario(Task::Task2).unwrap();
    let g = parse_grasp(s.grasp_toml, std::path::Path::new("g.toml")).unwrap();
    let (gs, _) = Gsfs::build(&g.contacts, &g.gsfs).unwrap();
    let guard = OnlineGuard::new(panda::chain(), g.object(), gs, OnlineOptions::default()).unwrap();
    let mut cycle = GuardCycle::new(guard, CycleConfig::default());
    let t = &s.trajectory;
    let mut r = Robot {
        q: rows(t.positions()),
        dq: rows(t.velocities()),
        ddq: rows(t.accelerations()),
        t_plan: 10_100_000_000,
        now: 10_000_000_000,
        seq: 0,
        last_first: 0,
        la: Box::new(zeroed()),
        corrected: Box::new(zeroed()),
        status: zeroed(),
    };
    // Until the slow-down is under way (the lag growing).
    let mut cycles = 0;
    while r.status.lag_ns < 5_000_000 {
        r.cycle(&mut cycle, Send::Good);
        cycles += 1;
        assert!(cycles < 3000, "no slow-down began");
    }
    assert_eq!(r.status.version, VERSION);
    assert!(
        cycle.guard().slow_down_event().is_some(),
        "a slow-down is in progress"
    );
    // A rejected lookahead: BAD_INPUT, the held horizon published with its slow-down, the
    // lag kept.
    let lag_before = r.status.lag_ns;
    let before = r.corrected.clone();
    let o = r.cycle(&mut cycle, Send::NanLookahead);
    assert_eq!(o.state, state::BAD_INPUT);
    assert_eq!(r.status.state, state::BAD_INPUT);
    assert!(r.status.lag_ns >= lag_before, "the lag is not reset");
    let c = &r.corrected;
    let n = c.len as usize;
    assert!(n > 100, "{n} samples held");
    assert!(c.flags[..n].iter().all(|f| f & flags::HELD != 0));
    assert!(c.flags[..n].iter().all(|f| f & flags::UNCHECKED == 0));
    assert!(
        c.flags[..n].iter().any(|f| f & flags::MODIFIED != 0),
        "the slow-down is in the held horizon"
    );
    // The samples the robot executes next are the ones it had (on the same wall-time grid).
    assert_eq!(c.dt_ns, before.dt_ns);
    let shift = ((c.t0_ns - before.t0_ns) / c.dt_ns) as usize;
    for i in 0..50 {
        assert_eq!(c.q[i], before.q[i + shift], "sample {i}");
    }
    // Good input again: the same slow-down goes on.
    let o = r.cycle(&mut cycle, Send::Good);
    assert_ne!(o.state, state::BAD_INPUT);
    assert!(cycle.guard().slow_down_event().is_some());
    assert!(r.status.lag_ns >= lag_before);
    // No lookahead for 25 cycles: STALE_INPUT from the 20th on, the held horizon published
    // with its lag; the lag still grows with the slow-down the robot executes.
    let lag_before = r.status.lag_ns;
    let mut stale_seen = false;
    for _ in 0..25 {
        let o = r.cycle(&mut cycle, Send::NoLookahead);
        if o.state == state::STALE_INPUT {
            stale_seen = true;
            assert!(r.corrected.lag_ns > 0);
            assert!(r.corrected.flags[0] & flags::HELD != 0);
            assert!(r.corrected.flags[0] & flags::UNCHECKED == 0);
        }
    }
    assert!(stale_seen, "staleness reported");
    assert!(r.status.lag_ns >= lag_before, "the lag is not reset");
    // And back.
    let o = r.cycle(&mut cycle, Send::Good);
    assert!(
        matches!(o.state, state::CORRECTED | state::UNRESOLVED),
        "state {}",
        o.state
    );
    assert_eq!(cycle.rejected(), 1);
}
