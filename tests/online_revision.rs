//! The planner's plan revision (`LookaheadRef::revision`, layout version 3): two guards
//! take the same lookaheads — Task 1's plan, which slips, sliding one sample per cycle and
//! replanned every 50 ms with a bump from 0.4 s ahead — one with the planner's account of
//! what changed, one without. Their outputs must be the same bit for bit at every cycle
//! while the guards correct, and the one with revisions must compare only the samples the
//! account does not cover. A wrong account (a vouched-for sample that differs) is refused,
//! and a gap in the numbers falls back to comparing everything.

mod common;

use slipguard::grasp::Gsfs;
use slipguard::io::parse_grasp;
use slipguard::online::{
    CAPACITY, IngestReport, Joints, LookaheadRef, OnlineGuard, OnlineOptions, Revision,
};
use slipguard::perturb::{Bump, add_bump};
use slipguard::robot::panda;
use slipguard::scenario::{Task, scenario};

use common::online_play::{DT_NS, Plan, plan_of};

const T0: u64 = 1_000_000_000;
const LEN: usize = 1024;

fn task1_guard() -> (OnlineGuard, Plan) {
    let s = scenario(Task::Task1).unwrap();
    let g = parse_grasp(s.grasp_toml, std::path::Path::new("grasp.toml")).unwrap();
    let (gs, _) = Gsfs::build(&g.contacts, &g.gsfs).unwrap();
    let guard = OnlineGuard::new(panda::chain(), g.object(), gs, OnlineOptions::default()).unwrap();
    (guard, plan_of(&s.trajectory))
}

/// The plan extended at rest by a horizon, so that every window is full.
fn padded(p: Plan) -> Plan {
    let mut p = p;
    let (q, z) = (*p.q.last().unwrap(), [0.0; 7]);
    for _ in 0..LEN {
        p.q.push(q);
        p.dq.push(z);
        p.ddq.push(z);
    }
    p
}

type Output = (Vec<Joints>, Vec<Joints>, Vec<Joints>, Vec<u8>);

fn output(g: &OnlineGuard) -> Output {
    let mut o = (
        vec![[0.0; 7]; CAPACITY],
        vec![[0.0; 7]; CAPACITY],
        vec![[0.0; 7]; CAPACITY],
        vec![0; CAPACITY],
    );
    let n = g.write_output(&mut o.0, &mut o.1, &mut o.2, &mut o.3);
    o.0.truncate(n);
    o.1.truncate(n);
    o.2.truncate(n);
    o.3.truncate(n);
    o
}

/// Bits of an output, so that equality is bit for bit (and NaN-proof).
fn bits(o: &Output) -> Vec<u64> {
    o.0.iter()
        .chain(&o.1)
        .chain(&o.2)
        .flatten()
        .map(|x| x.to_bits())
        .chain(o.3.iter().map(|&f| u64::from(f)))
        .collect()
}

fn window(p: &Plan, first: usize, revision: Option<Revision>) -> LookaheadRef<'_> {
    LookaheadRef {
        t0_ns: T0 + first as u64 * DT_NS,
        dt_ns: DT_NS,
        q: &p.q[first..first + LEN],
        dq: &p.dq[first..first + LEN],
        ddq: &p.ddq[first..first + LEN],
        revision,
    }
}

#[test]
fn revisions_skip_the_comparison_and_change_nothing_while_the_guard_corrects() {
    let (mut plain, plan) = task1_guard();
    let (mut told, _) = task1_guard();
    let mut plan = padded(plan);
    let limits = panda::limits();
    let (mut number, mut changed_at) = (1u64, usize::MAX);
    let (mut compared_plain, mut compared_told, mut replans, mut corrections) = (0, 0, 0, 0);
    let ticks = plan.q.len() - LEN;
    for tick in 0..ticks {
        if tick > 0 && tick % 50 == 0 {
            let bump = Bump {
                joint: replans % 7,
                amplitude: if replans % 2 == 0 { 0.02 } else { -0.02 },
                duration_s: 0.4,
            };
            let from = tick + 400;
            let p = &mut plan;
            if add_bump(
                [&mut p.q, &mut p.dq, &mut p.ddq],
                from,
                1e-3,
                &bump,
                &limits,
                0.9,
            )
            .is_some()
            {
                number += 1;
                changed_at = from;
                replans += 1;
            }
        }
        let now = T0 + tick as u64 * DT_NS;
        let rev = Revision {
            number,
            changed_from: u32::try_from(changed_at.saturating_sub(tick)).unwrap_or(u32::MAX),
        };
        let a: IngestReport = plain.ingest(&window(&plan, tick, None), now).unwrap();
        let b: IngestReport = told.ingest(&window(&plan, tick, Some(rev)), now).unwrap();
        assert!(
            !b.revision_refused,
            "tick {tick}: a true account was refused"
        );
        assert_eq!(
            (a.predicted, a.replanned),
            (b.predicted, b.replanned),
            "tick {tick}"
        );
        compared_plain += a.compared;
        compared_told += b.compared;
        let (ra, rb) = (plain.step(now), told.step(now));
        assert_eq!(ra.state, rb.state, "tick {tick}");
        corrections += usize::from(ra.last_correction.is_some());
        assert_eq!(
            bits(&output(&plain)),
            bits(&output(&told)),
            "tick {tick}: outputs differ"
        );
    }
    println!(
        "{ticks} cycles, {replans} replans, {corrections} corrections; samples compared: \
         {compared_plain} without revisions, {compared_told} with"
    );
    assert!(replans >= 20, "{replans} replans");
    assert!(
        corrections > 0,
        "the guards never corrected: the test proves nothing"
    );
    // Without revisions every cached sample is compared (all but the new one per cycle);
    // with them, two per cycle plus those from each replan's first change on.
    assert!(compared_plain >= ticks * (LEN - 2), "{compared_plain}");
    assert!(
        compared_told <= ticks * 2 + replans * (LEN - 400),
        "{compared_told}"
    );
}

#[test]
fn a_wrong_account_is_refused_and_a_gap_in_the_numbers_compares_everything() {
    let (mut g, plan) = task1_guard();
    let mut plan = padded(plan);
    let rev = |number, changed_from| {
        Some(Revision {
            number,
            changed_from,
        })
    };
    let now = |tick: usize| T0 + tick as u64 * DT_NS;
    g.ingest(&window(&plan, 0, rev(7, 0)), now(0)).unwrap();
    g.step(now(0));
    // The same revision, but the sample the account vouches for last has changed: refused,
    // and every cached sample compared, so the change is taken.
    plan.q[LEN - 1][3] += 1e-3;
    let r = g.ingest(&window(&plan, 1, rev(7, 0)), now(1)).unwrap();
    assert!(r.revision_refused);
    assert_eq!(r.compared, 2 + (LEN - 1), "{r:?}");
    assert_eq!((r.replanned, r.predicted), (1, 2), "{r:?}");
    // A revision one more that says the change starts at sample 500, with the first change
    // at 600: the guard compares from 500 on and finds it.
    plan.q[2 + 600][1] += 1e-3;
    let r = g.ingest(&window(&plan, 2, rev(8, 500)), now(2)).unwrap();
    assert!(!r.revision_refused);
    assert_eq!(r.compared, 2 + (LEN - 1 - 500), "{r:?}");
    assert_eq!(r.replanned, 1, "{r:?}");
    // A gap (8 → 10): everything compared.
    let r = g.ingest(&window(&plan, 3, rev(10, 900)), now(3)).unwrap();
    assert_eq!(r.compared, LEN - 1, "{r:?}");
    // The same number again: only the two checks.
    let r = g.ingest(&window(&plan, 4, rev(10, 0)), now(4)).unwrap();
    assert_eq!(r.compared, 2, "{r:?}");
    // No revision: everything.
    let r = g.ingest(&window(&plan, 5, None), now(5)).unwrap();
    assert_eq!(r.compared, LEN - 1, "{r:?}");
    // After a message without one, a revision is not trusted yet.
    let r = g.ingest(&window(&plan, 6, rev(10, 0)), now(6)).unwrap();
    assert_eq!(r.compared, LEN - 1, "{r:?}");
}
