//! Fuzz with a moving plan and corrections active: Task 1 played over and over by the
//! robot-side library against the guard cycle (in-process, 1 ms ticks), while random
//! faults hit the messages — one or several fields at once of the lookahead (version, `len`,
//! `seq`, `t0_ns`, `dt_ns`, values: NaN, infinities, any bit pattern, plausible but wrong),
//! of the joint state, and of the `Corrected` the robot receives. Nothing panics, every
//! cycle writes a valid state, the guard keeps correcting, and every executed step stays
//! within the Panda's limits: the commanded positions' first, second and third backward
//! differences over 1 ms (what a Franka control box checks) within v, a and j, and each
//! setpoint's `q`, `dq`, `ddq` within v·dt, a·dt and j·dt of the last — except, for `dq`
//! and `ddq`, where a blend was rebased on the box's history (the last setpoint claimed
//! derivatives its commands do not continue: a `Corrected` whose `ddq` was fuzzed to a
//! plausible wrong value and taken; counted and printed).
//!
//! 100 000 messages by default (CI); `SLIPGUARD_FUZZ_MESSAGES=10000000` for the long run.

use slipguard::grasp::Gsfs;
use slipguard::io::parse_grasp;
use slipguard::online::{Joints, OnlineGuard, OnlineOptions};
use slipguard::robot::panda;
use slipguard::scenario::{Task, scenario};
use slipguard_rt::cycle::{CycleConfig, CycleInput, GuardCycle};
use slipguard_rt::messages::{Corrected, H, JointState, Lookahead, Status};
use slipguard_rt::robot_side::{RobotOptions, RobotSide};
use slipguard_rt::sidecar::zeroed;
use slipguard_test_support::{Rng, rows, worst_backward_differences};

const DT: u64 = 1_000_000;

/// Fuzzing values from the shared generator (a fixed sequence, so a failure reproduces).
trait Fuzz {
    fn f64(&mut self, plausible: f64) -> f64;
}

impl Fuzz for Rng {
    fn f64(&mut self, plausible: f64) -> f64 {
        match self.below(6) {
            0 => f64::from_bits(self.next_u64()),
            1 => [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e300][self.below(4) as usize],
            _ => plausible + (self.below(2001) as f64 / 1000.0 - 1.0) * 0.5,
        }
    }
}

fn corrupt_lookahead(r: &mut Rng, m: &mut Lookahead) {
    for _ in 0..=r.below(3) {
        match r.below(9) {
            0 => m.version = r.next_u64() as u32,
            1 => m.len = [0, 1, H as u32 + 1, u32::MAX, r.next_u64() as u32][r.below(5) as usize],
            2 => {
                m.seq = [0, m.seq.wrapping_sub(3), m.seq + 5000, r.next_u64()][r.below(4) as usize]
            }
            3 => {
                m.t0_ns =
                    [0, m.t0_ns / 2, m.t0_ns + 3_000_000_000, r.next_u64()][r.below(4) as usize]
            }
            4 => m.dt_ns = [0, 1, 2 * DT, r.next_u64()][r.below(4) as usize],
            5 | 6 => {
                let (i, j) = (r.below(H as u64) as usize, r.below(7) as usize);
                let x = r.f64(m.q[i][j]);
                m.q[i][j] = x;
            }
            7 => {
                let (i, j) = (r.below(H as u64) as usize, r.below(7) as usize);
                m.dq[i][j] = r.f64(m.dq[i][j]);
            }
            _ => {
                let (i, j) = (r.below(H as u64) as usize, r.below(7) as usize);
                m.ddq[i][j] = r.f64(m.ddq[i][j]);
            }
        }
    }
}

fn corrupt_joint_state(r: &mut Rng, m: &mut JointState) {
    for _ in 0..=r.below(2) {
        let j = r.below(7) as usize;
        match r.below(6) {
            0 => m.version = r.next_u64() as u32,
            1 => m.seq = [0, m.seq + 5000, r.next_u64()][r.below(3) as usize],
            2 => m.t_ns = [0, m.t_ns + 5_000_000_000, r.next_u64()][r.below(3) as usize],
            3 => m.q[j] = r.f64(m.q[j]),
            4 => m.dq[j] = r.f64(m.dq[j]),
            _ => m.ddq[j] = r.f64(m.ddq[j]),
        }
    }
}

fn corrupt_corrected(r: &mut Rng, m: &mut Corrected) {
    let (i, j) = (r.below(H as u64) as usize, r.below(7) as usize);
    match r.below(6) {
        0 => m.version = r.next_u64() as u32,
        1 => m.len = [0, H as u32 + 1, r.next_u64() as u32][r.below(3) as usize],
        2 => m.dt_ns = [0, r.next_u64()][r.below(2) as usize],
        3 => m.lag_ns = [-1, i64::MAX, r.next_u64() as i64][r.below(3) as usize],
        4 => m.q[i][j] = r.f64(m.q[i][j]),
        _ => m.ddq[i][j] = r.f64(m.ddq[i][j]),
    }
}

#[test]
fn fuzzed_messages_while_correcting_never_panic_or_make_a_step() {
    let messages: u64 = std::env::var("SLIPGUARD_FUZZ_MESSAGES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(100_000);
    let s = scenario(Task::Task1).unwrap();
    let g = parse_grasp(s.grasp_toml, std::path::Path::new("g.toml")).unwrap();
    let (gs, _) = Gsfs::build(&g.contacts, &g.gsfs).unwrap();
    let guard = OnlineGuard::new(panda::chain(), g.object(), gs, OnlineOptions::default()).unwrap();
    let mut cycle = GuardCycle::new(guard, CycleConfig::default());
    let t = &s.trajectory;
    let l = panda::limits();
    let mut rng = Rng::new(0x5EED);
    let mut la: Box<Lookahead> = Box::new(zeroed());
    let mut corrected: Box<Corrected> = Box::new(zeroed());
    let mut bad_corrected: Box<Corrected> = Box::new(zeroed());
    let mut status: Status = zeroed();
    let mut js: JointState = zeroed();
    let mut now = 10_000_000_000u64;
    let (mut sent, mut plays, mut faults) = (0u64, 0u64, 0u64);
    let mut worst = [0.0f64; 3];
    let mut worst_box = [0.0f64; 3];
    let mut rebased = 0u64;
    let mut states = [0u64; 5];
    while sent < messages {
        plays += 1;
        let mut robot = RobotSide::new(
            rows(t.positions()),
            rows(t.velocities()),
            rows(t.accelerations()),
            DT,
            &l,
            RobotOptions::default(),
        )
        .unwrap();
        let t_plan = now + 100 * DT;
        robot.set_plan_start(t_plan);
        let mut have = false;
        let mut prev: Option<[Joints; 3]> = None;
        let mut commanded: Vec<Joints> = vec![];
        while !robot.done(now) && sent < messages {
            now += DT;
            if have {
                if rng.below(50) == 0 {
                    *bad_corrected = *corrected;
                    corrupt_corrected(&mut rng, &mut bad_corrected);
                    let _ = robot.take_corrected(&bad_corrected, now);
                    faults += 1;
                } else {
                    let _ = robot.take_corrected(&corrected, now);
                }
            }
            let before = robot.follow_stats().rebased_blends;
            let sp = robot.tick(now);
            let is_rebased = robot.follow_stats().rebased_blends > before;
            rebased += u64::from(is_rebased);
            let cur = [sp.q, sp.dq, sp.ddq];
            commanded.push(sp.q);
            if let Some(p) = prev.filter(|_| !is_rebased) {
                for j in 0..7 {
                    worst[0] = worst[0].max((cur[0][j] - p[0][j]).abs() / (l.dq_max[j] * 1e-3));
                    worst[1] = worst[1].max((cur[1][j] - p[1][j]).abs() / (l.ddq_max[j] * 1e-3));
                    worst[2] = worst[2].max((cur[2][j] - p[2][j]).abs() / (l.dddq_max[j] * 1e-3));
                }
            }
            prev = Some(cur);
            robot.write_joint_state(now, &sp, &mut js);
            let send = robot.write_lookahead(now, &mut la);
            // Corrupt copies: the robot's own state and plan stay intact.
            let mut js_in = js;
            if rng.below(33) == 0 {
                corrupt_joint_state(&mut rng, &mut js_in);
                faults += 1;
            }
            let corrupt = rng.below(20) == 0;
            let la_in: Box<Lookahead>;
            let la_ref: &Lookahead = if corrupt {
                la_in = {
                    let mut b = Box::new(*la);
                    corrupt_lookahead(&mut rng, &mut b);
                    b
                };
                faults += 1;
                &la_in
            } else {
                &la
            };
            let input = CycleInput {
                now_ns: now,
                // Each play is a new robot: new publishers, sequences from 1.
                joint_state: Some((&js_in, u128::from(2 * plays))),
                lookahead: send.then_some((la_ref, u128::from(2 * plays + 1))),
                executing: None,
            };
            let o = cycle.run(input, &mut corrected, &mut status);
            sent += 2;
            assert!(o.state <= 4, "state {}", o.state);
            states[o.state as usize] += 1;
            have = o.corrected;
        }
        let w = worst_backward_differences(&commanded, 1e-3, &l.dq_max, &l.ddq_max, &l.dddq_max);
        for (a, b) in worst_box.iter_mut().zip(w) {
            *a = a.max(b);
        }
    }
    println!(
        "{sent} messages over {plays} plays of Task 1, {faults} faults injected; states {states:?}; {} rejected; {} corrections; worst steps/limit·dt {worst:?} ({rebased} blends rebased), box differences/limits {worst_box:?}",
        cycle.rejected(),
        cycle.guard().total_corrections()
    );
    for r in cycle.rejections().take(8) {
        println!("  e.g. {r:?}");
    }
    assert!(faults > messages / 40, "{faults} faults");
    assert!(
        cycle.guard().total_corrections() >= plays,
        "the guard kept correcting"
    );
    assert!(worst.iter().all(|&x| x <= 1.0), "a step: {worst:?}");
    // Before blends were rebased (they started from the claimed state), the box's third
    // differences reached 1.68 × the jerk limit in 5 of these 23 plays.
    assert!(
        worst_box.iter().all(|&x| x <= 1.0),
        "a step in the box's differences: {worst_box:?}"
    );
}
