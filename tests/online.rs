//! The online guard's core on a sliding lookahead, driven in-process like the 1 kHz loop
//! drives it: a simulated robot executes each sample once it is inside the commit window.

mod common;

use slipguard::grasp::Gsfs;
use slipguard::io::parse_grasp;
use slipguard::margin::evaluate;
use slipguard::online::{
    CAPACITY, HorizonState, InputFault, Joints, LookaheadRef, OnlineGuard, OnlineOptions, Work,
    flags,
};
use slipguard::predict::Predictor;
use slipguard::robot::panda;
use slipguard::scenario::{Task, scenario};
use slipguard::trajectory::JointTrajectory;

use common::online_play::{DT_NS, Plan, grid, plan_of, play, play_within, to_traj};

fn guard(task: Task, opts: OnlineOptions) -> (OnlineGuard, JointTrajectory) {
    let s = scenario(task).unwrap();
    let g = parse_grasp(s.grasp_toml, std::path::Path::new("grasp.toml")).unwrap();
    let (gs, _) = Gsfs::build(&g.contacts, &g.gsfs).unwrap();
    (
        OnlineGuard::new(panda::chain(), g.object(), gs, opts).unwrap(),
        s.trajectory,
    )
}

/// The guard's output for `n` samples: positions, velocities, accelerations, flags.
type Output = (Vec<Joints>, Vec<Joints>, Vec<Joints>, Vec<u8>);

fn output(g: &OnlineGuard, n: usize) -> Output {
    let mut o = (
        vec![[0.0; 7]; n],
        vec![[0.0; 7]; n],
        vec![[0.0; 7]; n],
        vec![0; n],
    );
    g.write_output(&mut o.0, &mut o.1, &mut o.2, &mut o.3);
    o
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
    let c = continuity(p);
    assert!(c.iter().all(|&x| x <= 1.0), "steps / limit·dt: {c:?}");
}

/// The largest step between consecutive samples of `p` (1 ms apart) relative to what the
/// Panda's limits allow in one step: Δq / (q̇_max·dt), Δq̇ / (q̈_max·dt), Δq̈ / (jerk_max·dt).
fn continuity(p: &Plan) -> [f64; 3] {
    let l = panda::limits();
    let dt = 1e-3;
    let mut worst = [0.0f64; 3];
    for k in 1..p.q.len() {
        for j in 0..7 {
            let r = [
                (p.q[k][j] - p.q[k - 1][j]).abs() / (l.dq_max[j] * dt),
                (p.dq[k][j] - p.dq[k - 1][j]).abs() / (l.ddq_max[j] * dt),
                (p.ddq[k][j] - p.ddq[k - 1][j]).abs() / (l.dddq_max[j] * dt),
            ];
            for (w, r) in worst.iter_mut().zip(r) {
                *w = w.max(r);
            }
        }
    }
    worst
}

/// One in-process play of `task` with a lookahead of `horizon` samples `step` ms apart
/// (300 ms at rest first), and the plan and the executed trajectory analysed from scratch.
struct Played {
    g: OnlineGuard,
    plan: Plan,
    exec: Plan,
    states: Vec<HorizonState>,
    before: slipguard::margin::MarginSeries,
    after: slipguard::margin::MarginSeries,
}

fn play_task(task: Task, step: usize, horizon: usize) -> Played {
    let (mut g, traj) = guard(task, OnlineOptions::default());
    let plan = plan_of(&traj);
    // The guard's own model, shared (an `Arc`), so that the check predicts what it guards.
    let model = g.model().clone();
    let mut p = Predictor::new(model.chain(), model.object());
    let before = evaluate(g.gsfs(), &p.predict_joint_trajectory(&traj).unwrap());
    let (exec, states) = play(&mut g, &plan, 5_000_000_000, 300, step, horizon);
    let after = evaluate(
        g.gsfs(),
        &p.predict_joint_trajectory(&to_traj(&exec)).unwrap(),
    );
    Played {
        g,
        plan,
        exec,
        states,
        before,
        after,
    }
}

/// `strict`: the guard's own target (margin ≤ −safety everywhere) is met, not only
/// "no slip" (margin ≤ 0).
fn executed_online_is_clean(task: Task, strict: bool, step: usize, horizon: usize) {
    let Played {
        g,
        plan,
        exec,
        states,
        before,
        after,
    } = play_task(task, step, horizon);
    assert!(before.first_violation.is_some());
    println!(
        "{task:?}, lookahead {horizon} samples {step} ms apart: plan min margin {} (first violation {:?}); executed {} after {} corrections, {} releases, {} slow-downs",
        before.worst_margin,
        before.first_violation,
        after.worst_margin,
        g.total_corrections(),
        g.total_releases(),
        g.total_slowdowns()
    );
    assert!(after.first_violation.is_none(), "{:?}", after.violations);
    assert!(g.total_corrections() + g.total_slowdowns() >= 1);
    assert!(states.contains(&HorizonState::Corrected));
    assert!(!strict || !states.contains(&HorizonState::Unresolved));
    assert_continuous(&exec);
    // The same end state, as much later as the slow-downs' lag (none without one).
    let lag_samples = (g.lag_ns(u64::MAX / 2) as u64 / DT_NS) as usize;
    assert_eq!(exec.q.len(), plan.q.len() + lag_samples);
    assert_eq!(g.total_slowdowns() == 0, lag_samples == 0);
    assert_eq!(exec.q.last(), plan.q.last());
}

#[test]
fn task1_with_a_1_ms_lookahead_of_1024_samples_is_clean_while_the_plan_is_not() {
    // What a 1 kHz robot loop sends: 1.024 s ahead. The first correction's hold is
    // released right after the slip's worst sample; the corrections of the deceleration
    // phase that this disturbs follow as the horizon slides.
    executed_online_is_clean(Task::Task1, true, 1, CAPACITY);
}

#[test]
fn task1_with_a_1_ms_lookahead_of_512_samples_is_clean_by_slowing_down() {
    // The slip is in view 0.5 s ahead only: too late for a reorientation; the plan is
    // slowed down around it instead.
    executed_online_is_clean(Task::Task1, true, 1, 512);
}

#[test]
fn task2_with_a_1_ms_lookahead_is_clean_by_slowing_down() {
    // The 55.6° reorientation would need ≥ 0.64 s of reach; slowing down holds the cube.
    // With 512 samples the guard's own −0.01 target is missed by a little (−0.0094, reported
    // as UNRESOLVED); no slip.
    executed_online_is_clean(Task::Task2, true, 1, CAPACITY);
    executed_online_is_clean(Task::Task2, false, 1, 512);
}

#[test]
fn task1_with_a_2_ms_lookahead_is_clean_while_the_plan_is_not() {
    executed_online_is_clean(Task::Task1, true, 2, CAPACITY);
}

#[test]
fn task2_with_a_2_ms_lookahead_is_clean_while_the_plan_is_not() {
    executed_online_is_clean(Task::Task2, true, 2, CAPACITY);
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
    let (ea, _) = play(&mut a, &plan, 1_000_000_000, 10, 2, CAPACITY);
    let (eb, _) = play(&mut b, &plan, 1_000_000_000, 10, 2, CAPACITY);
    assert_eq!(ea.q, eb.q);
    assert_eq!(ea.ddq, eb.ddq);
}

#[test]
fn guards_sharing_one_model_are_independent_workspaces() {
    // One model (chain, object, GSFS, settings) behind an `Arc`, three workspaces: the first
    // is driven through the whole task, corrections included, before the others start, so any
    // state it left in the model would show in theirs.
    let (mut alone, traj) = guard(Task::Task1, OnlineOptions::default());
    let model = alone.model().clone();
    let mut first = OnlineGuard::with_model(model.clone()).unwrap();
    let mut second = OnlineGuard::with_model(model).unwrap();
    let plan = plan_of(&traj);
    let (e1, _) = play(&mut first, &plan, 1_000_000_000, 10, 2, CAPACITY);
    assert!(first.total_corrections() > 0, "the task needs corrections");
    let (e2, _) = play(&mut second, &plan, 1_000_000_000, 10, 2, CAPACITY);
    let (e0, _) = play(&mut alone, &plan, 1_000_000_000, 10, 2, CAPACITY);
    for e in [&e1, &e2] {
        assert_eq!(e.q, e0.q);
        assert_eq!(e.dq, e0.dq);
        assert_eq!(e.ddq, e0.ddq);
    }
    assert_eq!(second.total_corrections(), first.total_corrections());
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
            revision: None,
        }
    }
    let first = g.ingest(&la(&plan.q, &plan), 0).unwrap();
    assert_eq!(first.predicted, 1001);
    settle(&mut g, 0);
    let out1 = output(&g, 1001);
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
                ddq: &long,
                revision: None,
            },
            0
        ),
        Err(InputFault::Length { len: 1025, .. })
    ));
    // The same good lookahead again: everything reused, output unchanged.
    let again = g.ingest(&la(&plan.q, &plan), 0).unwrap();
    assert_eq!((again.predicted, again.reused), (0, 1001));
    assert_eq!(out1, output(&g, 1001));
}

#[test]
fn a_replan_keeps_the_offset_continuous_and_releases_it_when_it_is_not_needed() {
    let (mut g, traj) = guard(Task::Task1, OnlineOptions::default());
    let plan = grid(&plan_of(&traj), 2);
    fn la(p: &Plan) -> LookaheadRef<'_> {
        LookaheadRef {
            t0_ns: 0,
            dt_ns: 2 * DT_NS,
            q: &p.q,
            dq: &p.dq,
            ddq: &p.ddq,
            revision: None,
        }
    }
    g.ingest(&la(&plan), 0).unwrap();
    let r = settle(&mut g, 0);
    assert_eq!(r.state, HorizonState::Corrected);
    let out = |g: &OnlineGuard| output(g, 1001);
    let before = out(&g);
    // Replan: from 0.6 s on, the plan holds still (safe: at rest the cube stays), reached
    // smoothly from the original (a quintic from sample 250 to 300).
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
    // The offset each replanned sample carried is kept: output − input is unchanged.
    let kept = out(&g);
    for i in 0..1001 {
        for j in 0..7 {
            let d0 = before.0[i][j] - plan.q[i][j];
            let d1 = kept.0[i][j] - still.q[i][j];
            assert!(
                (d0 - d1).abs() < 1e-12,
                "sample {i} joint {j}: {d0} vs {d1}"
            );
        }
    }
    // Cycles as time goes on (a release that waits for room is placed at the latest when
    // the commit window would otherwise push it later; `settle` would stop too early).
    let mut r = settle(&mut g, 0);
    for c in 0..1500u64 {
        r = g.step(c * DT_NS);
    }
    assert_ne!(r.state, HorizonState::Unresolved, "{r:?}");
    let after = out(&g);
    // Released: the plan again, exactly, from the release's end on, and nothing unsafe.
    assert!(g.total_releases() >= 1);
    assert!(after.3.iter().all(|f| f & flags::UNSAFE == 0));
    let last_modified = after
        .3
        .iter()
        .rposition(|f| f & flags::MODIFIED != 0)
        .unwrap_or(0);
    assert!(last_modified < 1000, "the offset is held to the end");
    assert_eq!(after.0[last_modified + 1..], still.q[last_modified + 1..]);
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
        revision: None,
    };
    g.ingest(&la, now).unwrap();
    let r = settle(&mut g, now);
    assert_eq!(r.state, HorizonState::Unresolved);
    let out = output(&g, 1024);
    for i in 0..920 {
        assert_eq!(out.3[i] & flags::MODIFIED, 0, "sample {i}");
        assert_eq!(out.0[i], plan.q[i]);
    }
    assert!(out.3[..920].iter().any(|f| f & flags::UNSAFE != 0));
}

/// (reaches, releases, executed worst margin, continuity ratios, end state kept, slow-downs,
/// samples added to the duration, the plan's own worst margin) of one play.
type Receding = (u64, u64, f64, [f64; 3], bool, u64, usize, f64);

fn receding(task: Task, step: usize, horizon: usize) -> Receding {
    let r = play_task(task, step, horizon);
    (
        r.g.total_corrections(),
        r.g.total_releases(),
        r.after.worst_margin,
        continuity(&r.exec),
        r.exec.q.last() == r.plan.q.last(),
        r.g.total_slowdowns(),
        r.exec.q.len() - r.plan.q.len(),
        r.before.worst_margin,
    )
}

/// One row of the reach table as `docs/online.md` prints it.
#[derive(Debug)]
struct ReachRow {
    task: Task,
    plan_margin: Option<f64>,
    horizon: usize,
    step: usize,
    reaches: u64,
    releases: u64,
    slowdowns: u64,
    added_ms: usize,
    margin: f64,
    steps: [f64; 3],
}

/// The reach table of `docs/online.md` ("The lookahead's reach"), parsed: the page is the one
/// source of these numbers, and this test holds it to them.
fn documented_reach_table() -> Vec<ReachRow> {
    let page = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/online.md"))
        .expect("docs/online.md");
    let num = |s: &str| -> f64 {
        let t = s.replace('\u{2212}', "-").replace("**", "");
        let t: String = t
            .trim()
            .chars()
            .take_while(|c| c.is_ascii_digit() || "+-.".contains(*c))
            .collect();
        t.parse()
            .unwrap_or_else(|_| panic!("not a number in the reach table: {s:?}"))
    };
    let start = page
        .find("| task | lookahead | reaches | releases | slow-downs |")
        .expect("the reach table's header in docs/online.md");
    page[start..]
        .lines()
        .skip(2)
        .take_while(|l| l.starts_with('|'))
        .map(|l| {
            let c: Vec<&str> = l.trim_matches('|').split('|').map(str::trim).collect();
            assert_eq!(c.len(), 8, "a reach table row of 8 cells: {l}");
            let task = if c[0].starts_with("Task 1") {
                Task::Task1
            } else {
                Task::Task2
            };
            let plan_margin = c[0].find("(plan ").map(|i| num(&c[0][i + 6..]));
            let la = c[1].replace("**", "");
            let la: Vec<&str> = la.split_whitespace().collect();
            let steps: Vec<f64> = c[7].split(',').map(num).collect();
            ReachRow {
                task,
                plan_margin,
                horizon: la[0].parse().expect("samples"),
                step: la[2].parse().expect("ms"),
                reaches: c[2].parse().expect("reaches"),
                releases: c[3].parse().expect("releases"),
                slowdowns: c[4].parse().expect("slow-downs"),
                added_ms: num(&c[5].replace(" ms", "")) as usize,
                margin: num(c[6]),
                steps: [steps[0], steps[1], steps[2]],
            }
        })
        .collect()
}

/// The reach table (`docs/online.md`, "The lookahead's reach"): every case is continuous
/// within the Panda's limits and ends where the plan ends, whether or not its slip could be
/// corrected in time; and every row of the page is what the play gives. The plays are
/// deterministic (in process, no clock), so the only tolerance is the table's rounding: half
/// a unit of its last digit (4 decimals for margins, 2 or 3 for the step ratios); counts and
/// the duration added (ms, one sample a millisecond at 1 ms) are exact.
#[test]
fn reach_table_every_case_is_continuous_and_ends_on_the_plan() {
    let table = documented_reach_table();
    assert_eq!(table.len(), 8, "two tasks x four lookaheads");
    // Every row is played and printed before any is judged, so that a change shows the
    // whole table to update.
    let played: Vec<_> = table
        .iter()
        .map(|row| {
            let (task, step, horizon) = (row.task, row.step, row.horizon);
            let p = receding(task, step, horizon);
            let (c, r, m, cont, end, slow, lag, _) = p;
            println!(
                "| {task:?} | {horizon} × {step} ms | {c} | {r} | {slow} | +{lag} ms | {m:+.4} | {:.2}, {:.2}, {:.3} | end kept {end}",
                cont[0], cont[1], cont[2]
            );
            p
        })
        .collect();
    for (row, &(c, r, m, cont, end, slow, lag, plan)) in table.iter().zip(&played) {
        let (task, step, horizon) = (row.task, row.step, row.horizon);
        let lag_ms = lag; // the robot executes at 1 kHz whatever the lookahead's spacing
        assert!(
            cont.iter().all(|&x| x <= 1.0),
            "{task:?} {step} {horizon}: {cont:?}"
        );
        assert!(end, "{task:?} {step} {horizon}: the end state moved");
        let what = format!("{task:?} {horizon} x {step} ms: docs/online.md says {row:?}");
        assert_eq!(
            (c, r, slow, lag_ms),
            (row.reaches, row.releases, row.slowdowns, row.added_ms),
            "{what}"
        );
        assert!(
            (m - row.margin).abs() <= 0.5e-4 + 1e-12,
            "{what}, the play {m:+.5}"
        );
        if let Some(pm) = row.plan_margin {
            assert!(
                (plan - pm).abs() <= 0.5e-4 + 1e-12,
                "{what}, the plan {plan:+.5}"
            );
        }
        for (k, (x, d)) in cont.iter().zip(row.steps).enumerate() {
            let half = if k == 2 { 0.5e-3 } else { 0.5e-2 };
            assert!(
                (x - d).abs() <= half + 1e-12,
                "{what}, step ratio {k}: {x:.4}"
            );
        }
    }
}

/// A replan that, with the offset a reorientation is moving its samples by, would leave the
/// robot's limits (the planner pushed joint acceleration near its limit where the offset
/// accelerates the same way) does not pass through: every changed sample keeps the output
/// it had — checked, continuous, within the limits — and the difference to the new plan is
/// an offset like any other. Before, the sum was published (the wrist at −14.3 rad/s²
/// against 12.5 on a replanned Task 1, and the robot side blended at its limits).
#[test]
fn a_replan_that_would_leave_the_limits_with_the_offset_keeps_the_checked_output() {
    let (mut g, traj) = guard(Task::Task1, OnlineOptions::default());
    // The whole plan in view (2 ms apart), so that the reorientation is made at once.
    let plan = grid(&plan_of(&traj), 2);
    let n = plan.q.len();
    fn la(p: &Plan, n: usize) -> LookaheadRef<'_> {
        LookaheadRef {
            t0_ns: 0,
            dt_ns: 2 * DT_NS,
            q: &p.q[..n],
            dq: &p.dq[..n],
            ddq: &p.ddq[..n],
            revision: None,
        }
    }
    g.ingest(&la(&plan, n), 0).unwrap();
    settle(&mut g, 0);
    let before = output(&g, n);
    // Where the reorientation's offset accelerates hardest, the plan's acceleration on that
    // joint is pushed to 99 % of its limit, the offset's way.
    let l = panda::limits();
    let (i, j) = (0..n)
        .flat_map(|i| (0..7).map(move |j| (i, j)))
        .max_by(|&(a, x), &(b, y)| {
            let o = |i: usize, j: usize| (before.2[i][j] - plan.ddq[i][j]).abs();
            o(a, x).total_cmp(&o(b, y))
        })
        .unwrap();
    let o = before.2[i][j] - plan.ddq[i][j];
    assert!(o.abs() > 0.05 * l.ddq_max[j], "a reorientation moves: {o}");
    let mut pushed = Plan {
        q: plan.q.clone(),
        dq: plan.dq.clone(),
        ddq: plan.ddq.clone(),
    };
    pushed.ddq[i][j] = o.signum() * 0.99 * l.ddq_max[j];
    let rep = g.ingest(&la(&pushed, n), 0).unwrap();
    assert!(rep.kept && rep.replanned == 1, "{rep:?}");
    let after = output(&g, n);
    assert_eq!(after.0, before.0);
    assert_eq!(after.1, before.1);
    assert_eq!(after.2, before.2);
    assert!(
        after
            .2
            .iter()
            .all(|a| (0..7).all(|j| a[j].abs() <= l.ddq_max[j]))
    );
    // The kept sample differs from its input: it counts as modified.
    assert!(after.3[i] & flags::MODIFIED != 0);
}

/// Task `task` played at 1 ms with 1024 samples, its guard's cycles within a
/// budget (`slipguard::online::Counted`) of `b.0` checks of `b.1` ns (with (4, 1), each piece of correction work measures
/// as one check: one LM start or one IK a cycle) or without one (`None`); the executed run
/// analysed from scratch, and every cycle's report.
fn play_budgeted(
    task: Task,
    opts: OnlineOptions,
    budget: Option<(i64, i64)>,
) -> (
    OnlineGuard,
    Plan,
    slipguard::margin::MarginSeries,
    Vec<slipguard::online::CycleReport>,
) {
    let (mut g, traj) = guard(task, opts);
    let plan = plan_of(&traj);
    let (exec, reports) = play_within(&mut g, &plan, 5_000_000_000, 300, 1, 1024, budget);
    let model = g.model().clone();
    let mut p = Predictor::new(model.chain(), model.object());
    let after = evaluate(
        g.gsfs(),
        &p.predict_joint_trajectory(&to_traj(&exec)).unwrap(),
    );
    assert_continuous(&exec);
    assert_eq!(exec.q.last(), plan.q.last(), "{task:?} ends on the plan");
    (g, exec, after, reports)
}

/// The longest run of consecutive cycles that did `work`.
fn longest_run(reports: &[slipguard::online::CycleReport], work: Work) -> usize {
    let (mut best, mut cur) = (0, 0);
    for r in reports {
        cur = if r.work == work { cur + 1 } else { 0 };
        best = best.max(cur);
    }
    best
}

#[test]
fn a_budget_spreads_a_reorientation_and_its_reach_over_cycles_and_makes_the_same_correction() {
    let (g0, _, free, r0) = play_budgeted(Task::Task1, OnlineOptions::default(), None);
    let (g1, _, tight, r1) = play_budgeted(Task::Task1, OnlineOptions::default(), Some((4, 1)));
    let first = |r: &[slipguard::online::CycleReport]| {
        r.iter().find_map(|r| {
            r.last_correction
                .filter(|c| c.kind == slipguard::online::CorrectionKind::Reach)
        })
    };
    let (c0, c1) = (first(&r0).unwrap(), first(&r1).unwrap());
    println!(
        "unbounded: {c0:?}\nbudgeted:  {c1:?}; deferred {} cycles",
        g1.total_deferred()
    );
    // The same sample reoriented by the same rotation: the search and IK are the same,
    // only spread over cycles (its IK a cycle after its start).
    assert_eq!(c0.t_ns, c1.t_ns);
    assert_eq!(c0.angle_deg.to_bits(), c1.angle_deg.to_bits());
    assert_eq!(c0.margin_after.to_bits(), c1.margin_after.to_bits());
    assert_eq!(longest_run(&r0, Work::Reorient), 1);
    assert!(longest_run(&r1, Work::Reorient) >= 2);
    // Its reach too: the move found, then applied a cycle later, made again on the window.
    assert_eq!(longest_run(&r0, Work::Apply), 1);
    assert!(longest_run(&r1, Work::Apply) >= 2);
    assert_eq!(c0.window_ns, c1.window_ns);
    assert_eq!(g0.total_deferred(), 0);
    assert!(free.first_violation.is_none() && tight.first_violation.is_none());
    // A budget spent before any work (one check): every piece waits a cycle, never two.
    let (g2, _, spent, r2) = play_budgeted(Task::Task1, OnlineOptions::default(), Some((1, 1)));
    let c2 = first(&r2).unwrap();
    println!("spent:     {c2:?}; deferred {} cycles", g2.total_deferred());
    assert!(g2.total_deferred() > 0);
    assert!(
        r2.windows(2)
            .all(|w| !(w[0].work == Work::Deferred && w[1].work == Work::Deferred))
    );
    assert_eq!(c0.angle_deg.to_bits(), c2.angle_deg.to_bits());
    assert!(spent.first_violation.is_none(), "{:?}", spent.violations);
}

#[test]
fn a_reorientation_that_fails_every_start_within_a_budget_ends_in_the_same_slow_down() {
    // Task 2 where no rotation within 1° is safe: every LM start of the budget fails, one a
    // cycle, and the run is slowed down instead, as without a budget.
    let mut opts = OnlineOptions::default();
    opts.guard.reorient.max_angle = 1f64.to_radians();
    let (g0, e0, free, _) = play_budgeted(Task::Task2, opts, None);
    let (g1, e1, tight, r1) = play_budgeted(Task::Task2, opts, Some((4, 1)));
    println!(
        "unbounded: {} slow-downs, worst {:+.4}; budgeted: {} slow-downs, worst {:+.4}, {} deferred",
        g0.total_slowdowns(),
        free.worst_margin,
        g1.total_slowdowns(),
        tight.worst_margin,
        g1.total_deferred()
    );
    assert!(longest_run(&r1, Work::Reorient) >= opts.guard.reorient.starts);
    assert_eq!(g0.total_corrections(), 0);
    assert_eq!(g1.total_corrections(), 0);
    assert!(g0.total_slowdowns() > 0 && g1.total_slowdowns() > 0);
    assert!(free.first_violation.is_none(), "{:?}", free.violations);
    assert!(tight.first_violation.is_none(), "{:?}", tight.violations);
    assert!(!e0.q.is_empty() && !e1.q.is_empty());
}

/// A replan too large for the cycle's budget is taken in parts: the horizon ends before the
/// first changed sample not taken (never earlier than `INGEST_FLOOR`), every sample it holds
/// is checked — its output and flags are those of a guard that took the whole replan at once —
/// and the next lookaheads, which bring the rest again, lengthen it back to the whole plan.
#[test]
fn a_replan_too_large_for_the_budget_is_taken_in_parts_and_only_checked_samples_are_published() {
    use slipguard::online::{Counted, INGEST_FLOOR};
    let (mut whole, traj) = guard(Task::Task1, OnlineOptions::default());
    let (mut parts, _) = guard(Task::Task1, OnlineOptions::default());
    let mut plan = plan_of(&traj);
    let n = 1024;
    let la = |p: &Plan| -> Rows { (p.q[..n].to_vec(), p.dq[..n].to_vec(), p.ddq[..n].to_vec()) };
    type Rows = (Vec<Joints>, Vec<Joints>, Vec<Joints>);
    fn view(x: &Rows) -> LookaheadRef<'_> {
        LookaheadRef {
            t0_ns: 1_000_000_000,
            dt_ns: DT_NS,
            q: &x.0,
            dq: &x.1,
            ddq: &x.2,
            revision: None,
        }
    }
    // A check costs 1 ms of budget: the first lookahead (taken whole, as any first one)
    // measures a sample at 1e6 / 1024 ns, and a budget of 1e6 + 2 · 50 · 976 ns then holds
    // 50 of them.
    let budget = || Counted::new(1_000_000 + 2 * 50 * 976, 1_000_000);
    let first = la(&plan);
    whole.ingest(&view(&first), 0).unwrap();
    let r = parts.ingest_within(&view(&first), 0, &budget()).unwrap();
    assert_eq!((r.predicted, r.postponed), (n, 0));
    let bump = slipguard::perturb::Bump {
        joint: 3,
        amplitude: 0.02,
        duration_s: 0.4,
    };
    slipguard::perturb::add_bump(
        [&mut plan.q, &mut plan.dq, &mut plan.ddq],
        200,
        1e-3,
        &bump,
        &panda::limits(),
        0.9,
    )
    .unwrap();
    let second = la(&plan);
    let r_whole = whole.ingest(&view(&second), 0).unwrap();
    assert!(
        r_whole.predicted >= 300 && r_whole.postponed == 0,
        "{r_whole:?}"
    );
    let reference = output(&whole, n);
    let changed_from = (0..n)
        .find(|&i| (first.0[i], first.1[i], first.2[i]) != (second.0[i], second.1[i], second.2[i]))
        .unwrap();
    let mut cycles = 0;
    let mut lens = vec![];
    loop {
        let r = parts.ingest_within(&view(&second), 0, &budget()).unwrap();
        let len = parts.horizon().unwrap().2;
        lens.push(len);
        assert!(len >= INGEST_FLOOR);
        let o = output(&parts, n);
        // What it publishes is the whole replan's prefix, bit for bit, flags included.
        assert_eq!(o.0[..len], reference.0[..len]);
        assert_eq!(o.1[..len], reference.1[..len]);
        assert_eq!(o.2[..len], reference.2[..len]);
        assert_eq!(o.3[..len], reference.3[..len]);
        cycles += 1;
        if r.postponed == 0 {
            assert_eq!(len, n);
            break;
        }
        assert_eq!(
            len,
            changed_from + (r_whole.predicted - r.postponed),
            "ends before the first left"
        );
        assert!(cycles < 1000, "the horizon never grew back: {lens:?}");
    }
    println!("taken in {cycles} cycles, horizon lengths {lens:?}");
    assert!(cycles > 1 && lens[0] < n);
}
