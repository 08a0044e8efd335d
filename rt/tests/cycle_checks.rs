//! The cycle's sequence, time and publisher checks (in-process, a robot holding still):
//! a forward `seq` jump is reported once and followed after `jump_confirm` messages, a
//! shorter glitch is dropped, a second publisher waits until the first is silent, a
//! one-sample lookahead is a valid hold (a moving one is not). And the Ruckig calls of the
//! cycle path and of the robot side allocate nothing when they *fail*, counted by a global
//! allocator.

mod counting;

use counting::counted;
use rsruckig::prelude::{InputParameter, Ruckig, Trajectory};
use slipguard::grasp::Gsfs;
use slipguard::guard::QuietErrors;
use slipguard::guard::{HoldWindow, RetimeOptions, Retimer};
use slipguard::io::parse_grasp;
use slipguard::online::{
    CorrectedRef, FollowOptions, Follower, InputFault, OnlineGuard, OnlineOptions,
};
use slipguard::robot::panda;
use slipguard::scenario::{Task, scenario};
use slipguard_rt::cycle::{CycleConfig, CycleInput, GuardCycle};
use slipguard_rt::messages::{Corrected, JointState, Lookahead, Status, VERSION, flags, state};
use slipguard_rt::sidecar::zeroed;

const DT: u64 = 1_000_000;

fn cycle() -> GuardCycle {
    let s = scenario(Task::Task1).unwrap();
    let g = parse_grasp(s.grasp_toml, std::path::Path::new("g.toml")).unwrap();
    let (gs, _) = Gsfs::build(&g.contacts, &g.gsfs).unwrap();
    let guard = OnlineGuard::new(panda::chain(), g.object(), gs, OnlineOptions::default()).unwrap();
    GuardCycle::new(guard, CycleConfig::default())
}

/// A robot holding still at the ready pose, one message of each kind per cycle.
struct Still {
    now: u64,
    js: JointState,
    la: Box<Lookahead>,
    corrected: Box<Corrected>,
    status: Status,
    seq: u64,
}

impl Still {
    fn new() -> Self {
        let mut la: Box<Lookahead> = Box::new(zeroed());
        la.version = VERSION;
        la.len = 256;
        la.dt_ns = DT;
        for q in la.q.iter_mut() {
            *q = panda::Q_READY;
        }
        let mut js: JointState = zeroed();
        js.version = VERSION;
        js.q = panda::Q_READY;
        Self {
            now: 5_000_000_000,
            js,
            la,
            corrected: Box::new(zeroed()),
            status: zeroed(),
            seq: 0,
        }
    }

    /// One cycle; `edit` changes this cycle's lookahead; `publisher` is the lookahead's.
    fn cycle(
        &mut self,
        c: &mut GuardCycle,
        publisher: u128,
        edit: impl FnOnce(&mut Lookahead),
    ) -> u32 {
        self.now += DT;
        self.seq += 1;
        self.js.seq = self.seq;
        self.js.t_ns = self.now;
        self.la.seq = self.seq;
        self.la.t0_ns = self.now;
        edit(&mut self.la);
        let input = CycleInput {
            now_ns: self.now,
            joint_state: Some((&self.js, 1)),
            lookahead: Some((&*self.la, publisher)),
            executing: None,
        };
        c.run(input, &mut self.corrected, &mut self.status).state
    }
}

#[test]
fn a_forward_seq_jump_is_reported_once_then_followed() {
    let mut c = cycle();
    let mut r = Still::new();
    for _ in 0..30 {
        assert_eq!(r.cycle(&mut c, 2, |_| {}), state::OK);
    }
    // From now on the publisher's counter is 1000 ahead.
    let mut states = vec![];
    for _ in 0..30 {
        states.push(r.cycle(&mut c, 2, |m| m.seq += 1000));
    }
    let bad = states.iter().filter(|&&s| s == state::BAD_INPUT).count();
    assert_eq!(
        bad,
        CycleConfig::default().jump_confirm as usize - 1,
        "{states:?}"
    );
    assert!(
        states[bad..].iter().all(|&s| s == state::OK),
        "followed: {states:?}"
    );
    assert_eq!(c.rejected(), 1, "reported once");
    let r0 = c.rejections().next().unwrap();
    assert!(
        matches!(r0.fault, InputFault::Jump { field: "seq", .. }),
        "{r0:?}"
    );
    // The held horizon was published throughout, checked and flagged HELD while bad.
    assert!(r.corrected.len > 0);
}

#[test]
fn a_short_seq_glitch_is_dropped_and_the_old_sequence_goes_on() {
    let mut c = cycle();
    let mut r = Still::new();
    for _ in 0..30 {
        r.cycle(&mut c, 2, |_| {});
    }
    for _ in 0..4 {
        assert_eq!(r.cycle(&mut c, 2, |m| m.seq += 1000), state::BAD_INPUT);
        assert!(
            r.corrected.flags[..r.corrected.len as usize]
                .iter()
                .all(|&f| f == flags::HELD)
        );
    }
    assert_eq!(r.cycle(&mut c, 2, |_| {}), state::OK);
    assert_eq!(c.rejected(), 1);
}

#[test]
fn a_second_publisher_is_followed_only_once_the_first_is_silent() {
    let mut c = cycle();
    let mut r = Still::new();
    for _ in 0..10 {
        r.cycle(&mut c, 2, |_| {});
    }
    // Publisher 3 sends while 2 is alive: rejected.
    assert_eq!(r.cycle(&mut c, 3, |_| {}), state::BAD_INPUT);
    assert!(matches!(
        c.rejections().last().unwrap().fault,
        InputFault::Publisher
    ));
    // 2 goes silent; 3 keeps sending and is followed after `stale_cycles`.
    let mut states = vec![];
    for _ in 0..30 {
        states.push(r.cycle(&mut c, 3, |_| {}));
    }
    assert_eq!(*states.last().unwrap(), state::OK, "{states:?}");
    let rejected = c.rejected();
    assert!((19..=21).contains(&rejected), "{rejected} rejections");
}

#[test]
fn a_one_sample_lookahead_is_a_hold_and_a_moving_one_is_rejected() {
    let mut c = cycle();
    let mut r = Still::new();
    for _ in 0..50 {
        assert_eq!(r.cycle(&mut c, 2, |m| m.len = 1), state::OK);
    }
    assert!(
        r.corrected.len >= 2,
        "the hold is published past the commit window"
    );
    assert_eq!(r.corrected.q[0], panda::Q_READY);
    assert_eq!(c.rejected(), 0);
    assert_eq!(
        r.cycle(&mut c, 2, |m| {
            m.len = 1;
            m.dq[0][2] = 0.1;
        }),
        state::BAD_INPUT
    );
    assert!(matches!(
        c.rejections().last().unwrap().fault,
        InputFault::NotAHold {
            field: "dq",
            joint: 2
        }
    ));
}

#[test]
fn failing_ruckig_calls_allocate_nothing() {
    let l = panda::limits();
    // Ruckig itself, with the handler the cycle uses: inputs it rejects in its validation
    // (a target past the velocity limit) and in its calculation.
    let mut otg = Ruckig::<7, QuietErrors>::new(None, 1e-3);
    let mut input = InputParameter::<7>::new(None);
    let mut traj = Trajectory::<7>::new(None);
    for k in 0..7 {
        input.max_velocity[k] = l.dq_max[k];
        input.max_acceleration[k] = l.ddq_max[k];
        input.max_jerk[k] = l.dddq_max[k];
        input.target_position[k] = 1.0;
        input.target_velocity[k] = 10.0 * l.dq_max[k];
    }
    let (res, allocs, bytes) = counted(|| otg.calculate(&input, &mut traj));
    assert!(res.is_err(), "{res:?}");
    assert_eq!(allocs, 0, "{bytes} bytes on Ruckig's failure path");
    // The guard's re-timer on inputs it refuses (no room for the offset).
    let mut rt = Retimer::new(&l, 1e-3, RetimeOptions::default()).unwrap();
    rt.reserve(64);
    let n = 64;
    let (mut q, mut dq, mut ddq) = (vec![0.0; 7 * n], vec![0.0; 7 * n], vec![0.0; 7 * n]);
    for i in 0..n {
        q[i * 7..i * 7 + 7].copy_from_slice(&panda::Q_READY);
        dq[i * 7..i * 7 + 7].copy_from_slice(&l.dq_max);
    }
    let w = HoldWindow {
        start: 1,
        hold_start: 3,
        hold_end: 4,
        end: 6,
    };
    let (res, allocs, bytes) = counted(|| rt.retime_hold(&mut q, &mut dq, &mut ddq, w, &[1.0; 7]));
    assert!(res.is_err());
    assert_eq!(allocs, 0, "{bytes} bytes allocated on the failure path");
    // The robot side's blend: a target it cannot join (past every limit) — Ruckig rejects
    // it, the follower coasts, nothing is allocated.
    let mut f = Follower::new(&l, DT, FollowOptions::default()).unwrap();
    let still = [panda::Q_READY, [0.0; 7], [0.0; 7]];
    f.start_from(still);
    let far = [[3.0; 7], [50.0; 7], [500.0; 7]];
    let qs = [far[0]; 4];
    let dqs = [far[1]; 4];
    let ddqs = [far[2]; 4];
    let fl = [0u8; 4];
    let g = CorrectedRef {
        t0_ns: 0,
        dt_ns: DT,
        q: &qs,
        dq: &dqs,
        ddq: &ddqs,
        flags: &fl,
    };
    let plan = |_t: u64| still;
    let (sp, allocs, bytes) = counted(|| f.tick(DT, Some(&g), true, &plan));
    assert_eq!(allocs, 0, "{bytes} bytes on the blend's failure path");
    assert!(f.stats().blend_failures >= 1, "{:?}", f.stats());
    assert!(
        f.continuous(&still, &[sp.q, sp.dq, sp.ddq]),
        "coasting is continuous"
    );
}

/// The output sample at the time of lookahead sample `i` (the cycle just run).
fn output_at(r: &Still, i: u64) -> [f64; 7] {
    let t = r.la.t0_ns + i * DT;
    let k = ((t - r.corrected.t0_ns) / r.corrected.dt_ns) as usize;
    r.corrected.q[k]
}

#[test]
fn a_plan_revision_is_trusted_only_from_the_publisher_whose_lookahead_came_last() {
    let bump = |m: &mut Lookahead| m.q[100][0] = panda::Q_READY[0] + 1e-6;
    // The same publisher, the same revision, a sample in the middle changed: the account
    // vouches for it, so the guard keeps the copy it holds (the documented contract).
    let mut c = cycle();
    let mut r = Still::new();
    for _ in 0..10 {
        assert_eq!(r.cycle(&mut c, 2, |m| m.revision = 5), state::OK);
    }
    r.cycle(&mut c, 2, |m| {
        m.revision = 5;
        bump(m);
    });
    assert_eq!(
        output_at(&r, 100)[0],
        panda::Q_READY[0],
        "vouched for: not read"
    );
    // Another publisher taking over with the same number: its first message is compared
    // in full, so the change is seen.
    let mut c = cycle();
    let mut r = Still::new();
    for _ in 0..10 {
        r.cycle(&mut c, 2, |m| m.revision = 5);
    }
    // (3 is refused while 2 may still be alive; its first message taken is checked.)
    let mut taken = false;
    for _ in 0..30 {
        let s = r.cycle(&mut c, 3, |m| {
            m.revision = 5;
            bump(m);
        });
        if s == state::OK {
            taken = true;
            break;
        }
    }
    assert!(taken, "publisher 3 never followed");
    assert_eq!(output_at(&r, 100)[0], panda::Q_READY[0] + 1e-6, "taken");
}

/// The contract checks (docs/protocol.md, "Contract checks"), counted exactly: a robot that
/// keeps the page has none; a tick without a joint state, a lookahead whose sample 0 runs
/// 30 ticks ahead of the robot's clock, and setpoints 1 mrad off the guard's samples are each
/// counted once per occurrence; a guard that misses messages (their `seq` moves with their
/// time) and a plan sent 300 ms before it starts are not breaches.
#[test]
fn contract_breaches_are_counted_exactly_and_a_conforming_robot_has_none() {
    let mut c = cycle();
    let mut r = Still::new();
    for _ in 0..30 {
        assert_eq!(r.cycle(&mut c, 2, |_| {}), state::OK);
    }
    let none = slipguard_rt::cycle::Breaches::default();
    assert_eq!(c.breaches(), none);
    // The guard missed two of the robot's messages: not the robot's doing.
    r.now += 2 * DT;
    r.seq += 2;
    r.cycle(&mut c, 2, |_| {});
    assert_eq!(c.breaches(), none);
    // Three ticks the robot did not publish (its clock moved 4 ticks, its seq 1).
    r.now += 3 * DT;
    r.cycle(&mut c, 2, |_| {});
    assert_eq!(c.breaches().skipped_ticks, 3);
    assert_eq!(r.status.skipped_ticks, 3, "in Status");
    // Setpoints 1 mrad off the guard's samples on five ticks.
    let q0 = r.js.q[0];
    for _ in 0..5 {
        r.js.q[0] = q0 + 1e-3;
        r.cycle(&mut c, 2, |_| {});
    }
    r.js.q[0] = q0;
    for _ in 0..5 {
        r.cycle(&mut c, 2, |_| {});
    }
    assert_eq!(c.breaches().off_stream_ticks, 5);
    assert_eq!(r.status.off_stream_ticks, 5, "in Status");
    // A lookahead 30 ticks ahead of the robot's clock on four ticks.
    for _ in 0..4 {
        r.cycle(&mut c, 2, |m| m.t0_ns += 30 * DT);
    }
    assert_eq!(c.breaches().off_clock_lookaheads, 4);
    assert_eq!(r.status.off_clock_lookaheads, 4, "in Status");
    assert_eq!(
        (c.breaches().skipped_ticks, c.breaches().off_stream_ticks),
        (3, 5)
    );

    // A plan that starts 300 ms from now, sent from now on: its sample 0 stays put.
    let mut c = cycle();
    let mut r = Still::new();
    let start = r.now + 300 * DT;
    for _ in 0..50 {
        r.cycle(&mut c, 2, |m| m.t0_ns = start);
    }
    assert_eq!(c.breaches(), none);
}
