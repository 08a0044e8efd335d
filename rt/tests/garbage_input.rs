//! No input makes the guard cycle panic: random bit patterns in every field of joint states
//! and lookaheads (lengths past the capacity, NaN and infinities, zero steps, times and
//! sequences anywhere), interleaved with good messages. Every cycle writes a valid state, and
//! good input afterwards is handled as if the garbage had never come.

use slipguard::grasp::Gsfs;
use slipguard::io::parse_grasp;
use slipguard::online::{OnlineGuard, OnlineOptions};
use slipguard::robot::panda;
use slipguard::scenario::{Task, scenario};
use slipguard_rt::cycle::{CycleConfig, CycleInput, GuardCycle};
use slipguard_rt::messages::{Corrected, H, JointState, Lookahead, Status, VERSION, state};
use slipguard_rt::sidecar::zeroed;
use slipguard_test_support::Rng;

/// Fuzzing values from the shared generator (a fixed sequence, so a failure reproduces).
trait Garbage {
    /// Mostly plausible values, sometimes any bit pattern.
    fn f64(&mut self) -> f64;
    fn u64(&mut self) -> u64;
}

impl Garbage for Rng {
    fn f64(&mut self) -> f64 {
        match self.below(8) {
            0 => f64::from_bits(self.next_u64()),
            1 => [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -0.0][self.below(4) as usize],
            _ => self.below(2000) as f64 / 1000.0 - 1.0,
        }
    }
    fn u64(&mut self) -> u64 {
        match self.below(4) {
            0 => self.next_u64(),
            1 => 0,
            _ => self.below(10_000_000_000),
        }
    }
}

fn good_lookahead(la: &mut Lookahead, seq: u64, t0: u64) {
    la.version = VERSION;
    la.len = 200;
    la.seq = seq;
    la.t0_ns = t0;
    la.dt_ns = 1_000_000;
    for i in 0..200 {
        la.q[i] = panda::Q_READY;
        la.dq[i] = [0.0; 7];
        la.ddq[i] = [0.0; 7];
    }
}

#[test]
fn random_garbage_never_panics_and_leaves_no_trace() {
    let s = scenario(Task::Task1).unwrap();
    let g = parse_grasp(s.grasp_toml, std::path::Path::new("g.toml")).unwrap();
    let (gs, _) = Gsfs::build(&g.contacts, &g.gsfs).unwrap();
    let guard = OnlineGuard::new(panda::chain(), g.object(), gs, OnlineOptions::default()).unwrap();
    let mut cycle = GuardCycle::new(guard, CycleConfig::default());
    let mut la: Box<Lookahead> = Box::new(zeroed());
    let mut corrected: Box<Corrected> = Box::new(zeroed());
    let mut status: Status = zeroed();
    let mut rng = Rng::new(0x9E37_79B9_7F4A_7C15);
    let mut t = 1_000_000_000u64;
    let mut seq = 0u64;
    let mut bad = 0;
    for k in 0..3000 {
        t += 1_000_000;
        seq += 1;
        let garbage = k % 3 != 0;
        let mut js = JointState {
            version: VERSION,
            _pad: 0,
            seq,
            t_ns: t,
            q: panda::Q_READY,
            dq: [0.0; 7],
            ddq: [0.0; 7],
        };
        good_lookahead(&mut la, seq, t - t % 1_000_000);
        if garbage {
            bad += 1;
            match rng.next_u64() % 10 {
                0 => la.len = rng.next_u64() as u32,
                1 => la.dt_ns = rng.u64(),
                2 => la.t0_ns = rng.u64(),
                3 => la.seq = rng.u64(),
                4 => la.version = rng.next_u64() as u32,
                5 => js.seq = rng.u64(),
                6 => js.t_ns = rng.u64(),
                7 => js.q[(rng.next_u64() % 7) as usize] = rng.f64(),
                _ => {
                    let i = (rng.next_u64() % H as u64) as usize;
                    la.len = (rng.next_u64() % (H as u64 + 2)) as u32;
                    la.q[i][(rng.next_u64() % 7) as usize] = rng.f64();
                    la.ddq[i][(rng.next_u64() % 7) as usize] = rng.f64();
                }
            }
        }
        let input = CycleInput {
            now_ns: t,
            joint_state: Some((&js, u128::from(1 + rng.next_u64() % 2))),
            lookahead: Some((&la, u128::from(3 + rng.next_u64() % 2))),
            executing: None,
        };
        let o = cycle.run(input, &mut corrected, &mut status);
        assert!(o.state <= state::BAD_INPUT);
        assert!(corrected.len as usize <= H);
    }
    assert!(bad > 1000);
    // Good input again, from a fresh pair of publishers: the guard works as before.
    for k in 0..30 {
        t += 1_000_000;
        let js = JointState {
            version: VERSION,
            _pad: 0,
            seq: k + 1,
            t_ns: t,
            q: panda::Q_READY,
            dq: [0.0; 7],
            ddq: [0.0; 7],
        };
        good_lookahead(&mut la, k + 1, t - t % 1_000_000);
        let input = CycleInput {
            now_ns: t,
            joint_state: Some((&js, 10)),
            lookahead: Some((&la, 11)),
            executing: None,
        };
        cycle.run(input, &mut corrected, &mut status);
    }
    assert_eq!(status.state, state::OK, "{status:?}");
    assert_eq!(corrected.len, 200);
    assert!(corrected.q[..200].iter().all(|q| *q == panda::Q_READY));
    println!(
        "{} cycles, {} rejected inputs",
        cycle.cycles(),
        cycle.rejected()
    );
}
