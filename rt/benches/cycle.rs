//! The online guard's cycle, measured: a whole `GuardCycle::run` (validation, incremental
//! prediction, margins, correction search, output) on a sliding lookahead with no violation
//! (256 and 1024 samples, incremental and full re-prediction), the cycles of a correction
//! (Task 1's first) and of a slow-down (Task 2's with a 1 ms lookahead), and an iceoryx2
//! publish + receive of a `Lookahead`.
//!
//! Each sample of criterion is the mean of its iterations; `benches/table.py` turns the
//! samples into median / p99 / max. The cycle benches also time every single cycle into a
//! histogram and print its median, p99, p99.9 and max (the `per-cycle` lines), and write
//! them to `target/criterion/cycle_distribution.json`.

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{Criterion, criterion_group, criterion_main};
use slipguard::grasp::Gsfs;
use slipguard::guard::{GuardOptions, optimize};
use slipguard::io::parse_grasp;
use slipguard::online::{Joints, OnlineGuard, OnlineOptions, Work};
use slipguard::robot::panda;
use slipguard::scenario::{Task, scenario};
use slipguard::trajectory::JointTrajectory;
use slipguard_rt::cycle::{CycleConfig, CycleInput, GuardCycle, MEASURED_BUDGET_US};
use slipguard_rt::ipc;
use slipguard_rt::messages::{Corrected, H, JointState, Lookahead, Status, VERSION};
use slipguard_rt::sidecar::zeroed;
use slipguard_rt::stats::{Histogram, Summary};

const DT_NS: u64 = 1_000_000;

struct Plan {
    q: Vec<Joints>,
    dq: Vec<Joints>,
    ddq: Vec<Joints>,
}

fn plan_of(t: &JointTrajectory, step: usize) -> Plan {
    let rows = |v: &[f64]| -> Vec<Joints> {
        v.chunks_exact(7)
            .step_by(step)
            .map(|c| std::array::from_fn(|k| c[k]))
            .collect()
    };
    Plan {
        q: rows(t.positions()),
        dq: rows(t.velocities()),
        ddq: rows(t.accelerations()),
    }
}

/// Drives a guard cycle with a lookahead sliding one sample per cycle.
struct Driver {
    cycle: GuardCycle,
    plan: Plan,
    len: usize,
    tick: u64,
    la: Box<Lookahead>,
    js: JointState,
    corrected: Box<Corrected>,
    status: Status,
    /// The plan revision sent (`Lookahead::revision`; 0: none, the guard compares every
    /// sample), and the first changed sample's plan index of the last replan.
    revision: u64,
    changed_at: usize,
    /// Every timed cycle again, by the work it did (`WORKS`' order).
    by_work: [Histogram; 7],
}

/// The kinds of a cycle's work a driver's cycles are counted by (`None` first: no report).
const WORKS: [Option<Work>; 7] = [
    None,
    Some(Work::None),
    Some(Work::Reorient),
    Some(Work::Apply),
    Some(Work::Release),
    Some(Work::Repredict),
    Some(Work::Deferred),
];

impl Driver {
    fn new(cycle: GuardCycle, plan: Plan, len: usize) -> Self {
        Self {
            cycle,
            plan,
            len,
            tick: 0,
            la: Box::new(zeroed()),
            js: zeroed(),
            corrected: Box::new(zeroed()),
            status: zeroed(),
            revision: 0,
            changed_at: usize::MAX,
            by_work: std::array::from_fn(|_| Histogram::new()),
        }
    }

    /// Fills the messages of the next tick; true when the window wrapped around (every
    /// sample is new: a cycle to run untimed).
    fn prepare(&mut self) -> bool {
        self.tick += 1;
        let span = (self.plan.q.len() - self.len) as u64;
        let pos = (self.tick % span) as usize;
        let t0 = 1_000_000_000 + self.tick * DT_NS;
        self.la.version = VERSION;
        self.la.len = self.len as u32;
        self.la.seq = self.tick;
        self.la.t0_ns = t0;
        self.la.dt_ns = DT_NS;
        if pos == 0 && self.revision != 0 {
            // The window wrapped to the plan's start: every sample changed.
            self.revision += 1;
            self.changed_at = 0;
        }
        self.la.revision = self.revision;
        self.la.changed_from =
            u32::try_from(self.changed_at.saturating_sub(pos)).unwrap_or(u32::MAX);
        self.la.q[..self.len].copy_from_slice(&self.plan.q[pos..pos + self.len]);
        self.la.dq[..self.len].copy_from_slice(&self.plan.dq[pos..pos + self.len]);
        self.la.ddq[..self.len].copy_from_slice(&self.plan.ddq[pos..pos + self.len]);
        self.js = JointState {
            version: VERSION,
            _pad: 0,
            seq: self.tick,
            t_ns: t0 - DT_NS,
            q: self.plan.q[pos],
            dq: self.plan.dq[pos],
            ddq: self.plan.ddq[pos],
        };
        pos == 0 || self.tick == 1
    }

    /// One timed cycle of the sliding window (a wrapped window's all-new cycle runs first,
    /// untimed), recorded in `hist`; its time.
    fn timed_cycle(&mut self, hist: &mut Histogram) -> Duration {
        if self.prepare() {
            self.run();
            self.prepare();
        }
        let t = Instant::now();
        let work = self.run();
        let e = t.elapsed();
        hist.record(e.as_nanos() as u64);
        let w = WORKS.iter().position(|x| *x == work).unwrap_or(0);
        self.by_work[w].record(e.as_nanos() as u64);
        e
    }

    fn run(&mut self) -> Option<Work> {
        let input = CycleInput {
            now_ns: self.js.t_ns,
            joint_state: Some((&self.js, 1)),
            lookahead: Some((&self.la, 2)),
            executing: None,
        };
        let out = black_box(self.cycle.run(input, &mut self.corrected, &mut self.status));
        out.report.map(|r| r.work)
    }
}

fn task1() -> (slipguard::io::GraspSpec, Gsfs, JointTrajectory) {
    let s = scenario(Task::Task1).unwrap();
    let g = parse_grasp(s.grasp_toml, std::path::Path::new("g.toml")).unwrap();
    let (gs, _) = Gsfs::build(&g.contacts, &g.gsfs).unwrap();
    (g, gs, s.trajectory)
}

/// Task 1's grasp and GSFS with a moving trajectory that has no violation: Task 1 as the
/// offline guard corrected it.
fn task1_safe() -> (slipguard::io::GraspSpec, Gsfs, JointTrajectory) {
    let (g, gs, traj) = task1();
    let safe = optimize(
        &panda::chain(),
        &g.object(),
        &gs,
        &traj,
        &GuardOptions::default(),
    )
    .unwrap()
    .trajectory;
    (g, gs, safe)
}

fn guard_cycle(g: &slipguard::io::GraspSpec, gs: &Gsfs, incremental: bool) -> GuardCycle {
    guard_cycle_with(
        g,
        gs,
        OnlineOptions {
            incremental,
            ..OnlineOptions::default()
        },
    )
}

/// A cycle with the measured work budget ([`MEASURED_BUDGET_US`], `--budget-us 250`).
fn guard_cycle_with(g: &slipguard::io::GraspSpec, gs: &Gsfs, opts: OnlineOptions) -> GuardCycle {
    GuardCycle::new(
        OnlineGuard::new(panda::chain(), g.object(), gs.clone(), opts).unwrap(),
        CycleConfig {
            budget_ns: MEASURED_BUDGET_US * 1000,
            ..CycleConfig::default()
        },
    )
}

/// A cycle with no work budget: each phase of a correction is one cycle, timed as a whole.
fn unbudgeted_cycle(g: &slipguard::io::GraspSpec, gs: &Gsfs, opts: OnlineOptions) -> GuardCycle {
    GuardCycle::new(
        OnlineGuard::new(panda::chain(), g.object(), gs.clone(), opts).unwrap(),
        CycleConfig {
            budget_ns: 0,
            ..CycleConfig::default()
        },
    )
}

/// Per-cycle distributions, printed and saved at the end.
static DIST: std::sync::Mutex<Vec<(String, Summary)>> = std::sync::Mutex::new(Vec::new());

fn report(name: &str, h: &Histogram) {
    let s = h.summary();
    if s.count == 0 {
        return; // filtered out
    }
    // Cycles longer than the measured budget and 50 µs (issue 26's bound for p99.9).
    let bound = (MEASURED_BUDGET_US + 50) * 1000;
    println!(
        "per-cycle {name}: p50 {:.1} µs, p99 {:.1} µs, p99.9 {:.1} µs, max {:.1} µs ({} cycles, {} over {} µs)",
        s.p50 as f64 / 1e3,
        s.p99 as f64 / 1e3,
        s.p999 as f64 / 1e3,
        s.max as f64 / 1e3,
        s.count,
        h.count_above(bound),
        bound / 1000
    );
    if let Ok(mut d) = DIST.lock() {
        d.push((name.to_string(), s));
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../target/criterion/cycle_distribution.json");
        let _ = std::fs::create_dir_all(path.parent().unwrap());
        let _ = std::fs::write(&path, serde_json::to_string_pretty(&*d).unwrap());
    }
}

fn nominal(c: &mut Criterion) {
    let (g, gs, safe) = task1_safe();
    let mut grp = c.benchmark_group("guard_cycle_nominal");
    for (len, incremental, revision) in [
        (256, true, false),
        (1024, true, false),
        (1024, true, true),
        (256, false, false),
        (1024, false, false),
    ] {
        let name = format!(
            "{}_{}{}",
            len,
            if incremental { "incremental" } else { "full" },
            if revision { "_revision" } else { "" }
        );
        let mut d = Driver::new(guard_cycle(&g, &gs, incremental), plan_of(&safe, 1), len);
        d.revision = u64::from(revision);
        let mut hist = Histogram::new();
        grp.bench_function(&name, |b| {
            b.iter_custom(|iters| {
                let mut total = Duration::ZERO;
                for _ in 0..iters {
                    total += d.timed_cycle(&mut hist);
                }
                total
            })
        });
        report(&format!("guard_cycle_nominal/{name}"), &hist);
    }
    grp.finish();
}

/// The correcting workload within the measured work budget: the paper tasks' own plans (they
/// slip), 1024 samples 1 ms apart sliding one sample per cycle, the window starting over at
/// the plan's start once it reaches the end (that all-new cycle untimed): every pass is a
/// first correction — Task 1's reorientation and reach, Task 2's slow-down — with the
/// cycles of each kind of work counted apart.
fn correcting_budgeted(c: &mut Criterion) {
    let mut grp = c.benchmark_group("guard_cycle_correcting_budgeted");
    for (task, name) in [(Task::Task1, "task1_1024"), (Task::Task2, "task2_1024")] {
        let s = scenario(task).unwrap();
        let g = parse_grasp(s.grasp_toml, std::path::Path::new("g.toml")).unwrap();
        let (gs, _) = Gsfs::build(&g.contacts, &g.gsfs).unwrap();
        let mut d = Driver::new(guard_cycle(&g, &gs, true), plan_of(&s.trajectory, 1), 1024);
        let mut hist = Histogram::new();
        grp.bench_function(name, |b| {
            b.iter_custom(|iters| {
                let mut total = Duration::ZERO;
                for _ in 0..iters {
                    total += d.timed_cycle(&mut hist);
                }
                total
            })
        });
        report(&format!("guard_cycle_correcting_budgeted/{name}"), &hist);
        for (w, h) in WORKS.iter().zip(&d.by_work) {
            report(&format!("guard_cycle_correcting_budgeted/{name}/{w:?}"), h);
        }
    }
    grp.finish();
}

/// The replanning workload: as the nominal 1024-sample cycle, but every `every` cycles the
/// plan changes from 0.4 s ahead on (`slipguard::perturb::add_bump`, the bump `slipguard
/// sim --replan-every` adds: 0.02 rad over 0.4 s on one joint, the joints in turn), so that
/// the cycle after a replan re-predicts the ~400 changed samples.
fn replanning(c: &mut Criterion) {
    let (g, gs, safe) = task1_safe();
    let limits = panda::limits();
    let mut grp = c.benchmark_group("guard_cycle_replan");
    for (every, revision, split) in [
        (1u64, false, false),
        (10, false, false),
        (1, true, false),
        (10, true, false),
        (1, false, true),
        (10, false, true),
    ] {
        let name = format!(
            "1024_every_{every}{}{}",
            if revision { "_revision" } else { "" },
            if split { "_split" } else { "" }
        );
        // `_split`: the budget also takes a replan in parts (`CycleConfig::split_replans`).
        let cycle = GuardCycle::new(
            OnlineGuard::new(
                panda::chain(),
                g.object(),
                gs.clone(),
                OnlineOptions::default(),
            )
            .unwrap(),
            CycleConfig {
                budget_ns: MEASURED_BUDGET_US * 1000,
                split_replans: split,
                ..CycleConfig::default()
            },
        );
        let mut d = Driver::new(cycle, plan_of(&safe, 1), 1024);
        d.revision = u64::from(revision);
        let mut hist = Histogram::new();
        let mut replans = 0u64;
        grp.bench_function(&name, |b| {
            b.iter_custom(|iters| {
                let mut total = Duration::ZERO;
                for _ in 0..iters {
                    if d.tick.is_multiple_of(every) {
                        let span = (d.plan.q.len() - d.len) as u64;
                        let pos = ((d.tick + 1) % span) as usize;
                        let bump = slipguard::perturb::Bump {
                            joint: (replans % 7) as usize,
                            amplitude: if replans.is_multiple_of(2) {
                                0.02
                            } else {
                                -0.02
                            },
                            duration_s: 0.4,
                        };
                        let p = &mut d.plan;
                        if slipguard::perturb::add_bump(
                            [&mut p.q, &mut p.dq, &mut p.ddq],
                            pos + 400,
                            1e-3,
                            &bump,
                            &limits,
                            0.9,
                        )
                        .is_some()
                            && revision
                        {
                            d.revision += 1;
                            d.changed_at = pos + 400;
                        }
                        replans += 1;
                    }
                    total += d.timed_cycle(&mut hist);
                }
                total
            })
        });
        report(&format!("guard_cycle_replan/{name}"), &hist);
        for (w, h) in WORKS.iter().zip(&d.by_work) {
            report(&format!("guard_cycle_replan/{name}/{w:?}"), h);
        }
    }
    grp.finish();
}

/// The phases of a first correction, one cycle each, each phase's cycle timed: the guard
/// has already predicted the horizon (`first` is the plan sample at `t0`, every `step`-th
/// sample, `now` the guard's clock), then the cycles of `expect` run in turn.
#[allow(clippy::too_many_arguments)]
fn phases(
    c: &mut Criterion,
    group: &str,
    task: Task,
    opts: OnlineOptions,
    step: usize,
    first: usize,
    now_ns: u64,
    expect: &[(Work, &str)],
) {
    let s = scenario(task).unwrap();
    let g = parse_grasp(s.grasp_toml, std::path::Path::new("g.toml")).unwrap();
    let (gs, _) = Gsfs::build(&g.contacts, &g.gsfs).unwrap();
    let plan = plan_of(&s.trajectory, step);
    let n = (plan.q.len() - first / step).min(H);
    let mut la: Box<Lookahead> = Box::new(zeroed());
    la.version = VERSION;
    la.len = n as u32;
    la.t0_ns = 1_000_000_000;
    la.dt_ns = step as u64 * DT_NS;
    let o = first / step;
    la.q[..n].copy_from_slice(&plan.q[o..o + n]);
    la.dq[..n].copy_from_slice(&plan.dq[o..o + n]);
    la.ddq[..n].copy_from_slice(&plan.ddq[o..o + n]);
    let mut corrected: Box<Corrected> = Box::new(zeroed());
    let mut status: Status = zeroed();
    let mut js = JointState {
        version: VERSION,
        _pad: 0,
        seq: 0,
        t_ns: 0,
        q: plan.q[o],
        dq: plan.dq[o],
        ddq: plan.ddq[o],
    };
    for (phase, (work, name)) in expect.iter().enumerate() {
        let name = format!("{group}/{name}");
        let mut hist = Histogram::new();
        c.bench_function(&name, |b| {
            b.iter_custom(|iters| {
                let mut total = Duration::ZERO;
                for _ in 0..iters {
                    // Untimed: a fresh guard that has already predicted this horizon (a
                    // cycle without a joint state is stale: it ingests, corrects nothing).
                    let mut cy = unbudgeted_cycle(&g, &gs, opts);
                    la.seq = 1;
                    let input = CycleInput {
                        now_ns,
                        joint_state: None,
                        lookahead: Some((&la, 2)),
                        executing: None,
                    };
                    cy.run(input, &mut corrected, &mut status);
                    for (p, (w, _)) in expect.iter().enumerate().take(phase + 1) {
                        la.seq = 2 + p as u64;
                        js.seq = 1 + p as u64;
                        js.t_ns = now_ns;
                        let input = CycleInput {
                            now_ns,
                            joint_state: Some((&js, 1)),
                            lookahead: Some((&la, 2)),
                            executing: None,
                        };
                        let t = Instant::now();
                        let out = cy.run(input, &mut corrected, &mut status);
                        if p == phase {
                            let e = t.elapsed();
                            hist.record(e.as_nanos() as u64);
                            total += e;
                        }
                        assert_eq!(out.report.map(|r| r.work), Some(*w), "{name}");
                    }
                }
                total
            })
        });
        report(&name, &hist);
        let _ = work;
    }
}

fn correcting(c: &mut Criterion) {
    // Task 1's plan on the 2 ms grid, the guard 0.1 s before it starts: reorientation (+ IK),
    // the reach, then the re-prediction of what it changed, 128 samples per cycle.
    phases(
        c,
        "guard_cycle_correcting_task1",
        Task::Task1,
        OnlineOptions::default(),
        2,
        0,
        900_000_000,
        &[
            (Work::Reorient, "reorient_ik"),
            (Work::Apply, "retime"),
            (Work::Repredict, "repredict"),
        ],
    );
    // Task 2 at 1 ms, 1024 samples from plan t = 0.42 s: the slip's end has just come into
    // view, 0.58 s before the slip starts — too late for the 55.6° reorientation. The
    // reorientation (+ IK); the reach that fails at every window and arrival; the slow-down
    // planned instead; a cycle of its check (32 time-scaled predictions).
    phases(
        c,
        "guard_cycle_slowing_task2",
        Task::Task2,
        OnlineOptions::default(),
        1,
        420,
        1_000_000_000,
        &[
            (Work::Reorient, "reorient_ik"),
            (Work::Apply, "failed_reach"),
            (Work::Apply, "slow_down_plan"),
            (Work::Repredict, "slow_down_check"),
        ],
    );
}

/// The worst correction cycles, with corrections that fail: Task 2's slip where no rotation
/// within 1° is safe, so the reorientation runs every LM start of its budget (the online
/// default, 5 × 60 iterations) and finds nothing, and the slow-down is planned instead.
fn failing(c: &mut Criterion) {
    let mut opts = OnlineOptions::default();
    opts.guard.reorient.max_angle = 1f64.to_radians();
    phases(
        c,
        "guard_cycle_failing_task2",
        Task::Task2,
        opts,
        1,
        420,
        1_000_000_000,
        &[
            (Work::Reorient, "reorientation_fails_all_starts"),
            (Work::Apply, "slow_down_plan"),
        ],
    );
}

fn ipc_lookahead(c: &mut Criterion) {
    let prefix = format!("slipguard_bench_{}", std::process::id());
    let node = ipc::node("slipguard-bench").unwrap();
    let publisher = ipc::publisher::<Lookahead>(&node, &prefix, "lookahead").unwrap();
    let subscriber = ipc::subscriber::<Lookahead>(&node, &prefix, "lookahead").unwrap();
    let plan = plan_of(&task1().2, 1);
    let mut seq = 0u64;
    c.bench_function("ipc_lookahead_publish_receive_1024", |b| {
        b.iter(|| {
            seq += 1;
            ipc::publish(&publisher, |m: &mut Lookahead| {
                m.version = VERSION;
                m.len = H as u32;
                m.seq = seq;
                m.dt_ns = 2 * DT_NS;
                m.q[..H].copy_from_slice(&plan.q[..H]);
                m.dq[..H].copy_from_slice(&plan.dq[..H]);
                m.ddq[..H].copy_from_slice(&plan.ddq[..H]);
            })
            .unwrap();
            let s = ipc::newest(&subscriber).unwrap();
            black_box(s.payload().q[H - 1][6]);
        })
    });
}

/// The full re-check alone, as the guard runs it when every sample of a 1024-sample
/// lookahead changed: prediction and margin of each sample, four per pass
/// (`BatchPredictor::wrenches4`, `Gsfs::margins4_scan`: exact margins with the rows that
/// cannot bind skipped), over Task 1's corrected trajectory
/// sliding one sample per iteration; with Task 1's GSFS (108 facets) and with the
/// three-finger grasp's (534 facets, its own object on the same motion).
fn recheck(c: &mut Criterion) {
    let (g, gs, safe) = task1_safe();
    let plan = plan_of(&safe, 1);
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/three_finger.toml");
    let three = slipguard::io::read_grasp(&path).unwrap();
    let (three_gs, _) = Gsfs::build(&three.contacts, &three.gsfs).unwrap();
    let chain = panda::chain();
    let mut grp = c.benchmark_group("full_recheck_1024");
    for (object, gsfs) in [(g.object(), gs), (three.object(), three_gs)] {
        let name = format!("predict_and_margins_{}_facets", gsfs.facets());
        let batch = slipguard::predict::BatchPredictor::new(&chain, &object).unwrap();
        let mut hist = Histogram::new();
        let mut pos = 0;
        let span = plan.q.len() - 1024;
        let mut scan = gsfs.margin_scan();
        grp.bench_function(&name, |b| {
            b.iter_custom(|iters| {
                let mut total = Duration::ZERO;
                for _ in 0..iters {
                    pos = (pos + 1) % span;
                    let t = Instant::now();
                    let mut worst = f64::NEG_INFINITY;
                    for k in (pos..pos + 1024).step_by(4) {
                        let s = |i: usize| (&plan.q[i][..], &plan.dq[i][..], &plan.ddq[i][..]);
                        let w = batch
                            .wrenches4([s(k), s(k + 1), s(k + 2), s(k + 3)])
                            .unwrap();
                        for m in gsfs.margins4_scan(&w, &mut scan) {
                            worst = worst.max(m);
                        }
                    }
                    black_box(worst);
                    let e = t.elapsed();
                    hist.record(e.as_nanos() as u64);
                    total += e;
                }
                total
            })
        });
        report(&format!("full_recheck_1024/{name}"), &hist);
        println!(
            "full_recheck_1024/{name}: {} of {} wrenches evaluated over every row ({:.1} %)",
            scan.full_evaluations(),
            scan.scanned(),
            100.0 * scan.full_evaluations() as f64 / scan.scanned().max(1) as f64
        );
    }
    grp.finish();
}

/// A grasp change (issue 28): building it off the cycle — the message checked, the GSFS's
/// hull, the model and its scans (`grasp::build_swap`, on the grasp thread) — and swapping
/// it in (`GuardCycle::swap_grasp`: the whole 1024-sample horizon judged against it), on a
/// guard following Task 1 as the offline guard corrected it, alternating between μ 0.35
/// and μ 0.25 (each swap hands back the other).
fn grasp_change(c: &mut Criterion) {
    use slipguard_rt::grasp::{build_swap, grasp_message};
    let (g, gs, safe) = task1_safe();
    let s = scenario(Task::Task1).unwrap();
    let low = parse_grasp(
        &s.grasp_toml.replace("\nmu = 0.35", "\nmu = 0.25"),
        std::path::Path::new("g.toml"),
    )
    .unwrap();
    let msgs = [
        grasp_message(&low, 1).unwrap(),
        grasp_message(&g, 2).unwrap(),
    ];
    let mut driver = Driver::new(
        unbudgeted_cycle(&g, &gs, OnlineOptions::default()),
        plan_of(&safe, 1),
        H,
    );
    for _ in 0..20 {
        driver.prepare();
        driver.run();
    }
    let model = driver.cycle.guard().model().clone();
    let mut grp = c.benchmark_group("grasp_change");
    let mut build = Histogram::new();
    grp.bench_function("build_task1_grasp", |b| {
        b.iter_custom(|iters| {
            let mut total = Duration::ZERO;
            for i in 0..iters {
                let t = Instant::now();
                let swap = black_box(build_swap(&msgs[(i % 2) as usize], &model, &g.gsfs).unwrap());
                let e = t.elapsed();
                drop(swap);
                build.record(e.as_nanos() as u64);
                total += e;
            }
            total
        })
    });
    report("grasp_change/build_task1_grasp", &build);
    let mut next = build_swap(&msgs[0], &model, &g.gsfs).unwrap();
    let mut swap_hist = Histogram::new();
    grp.bench_function("swap_1024_horizon", |b| {
        b.iter_custom(|iters| {
            let mut total = Duration::ZERO;
            for _ in 0..iters {
                let t = Instant::now();
                let r = black_box(driver.cycle.swap_grasp(&mut next, 1, 0, false));
                let e = t.elapsed();
                assert!(r.is_ok_and(|r| r.repredicted == H));
                swap_hist.record(e.as_nanos() as u64);
                total += e;
            }
            total
        })
    });
    report("grasp_change/swap_1024_horizon", &swap_hist);
    grp.finish();
}

criterion_group!(
    benches,
    grasp_change,
    recheck,
    nominal,
    replanning,
    correcting_budgeted,
    correcting,
    failing,
    ipc_lookahead
);
criterion_main!(benches);
