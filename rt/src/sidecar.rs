//! `slipguard sidecar`: the 1 kHz guard process. Every period (absolute deadlines on
//! `CLOCK_MONOTONIC`, or woken by each joint state) it takes the newest joint state and
//! lookahead from shared memory, runs a [`GuardCycle`], and publishes `Corrected` and
//! `Status` — never waiting for a peer: subscribers are polled and an empty one is simply
//! "nothing new". Everything is allocated before the first cycle; the only allocation in a
//! cycle is iceoryx2's own inside `loan_uninit` (see [`crate::ipc`]).

use std::path::PathBuf;

use slipguard::grasp::Gsfs;
use slipguard::io::read_grasp;
use slipguard::io::write_text;
use slipguard::io::{InputError, OutputError};
use slipguard::online::{OnlineGuard, OnlineOptions};

use crate::cycle::{CycleConfig, CycleInput, GuardCycle};
use crate::grasp::{GraspOutcome, GraspService};
use crate::ipc::{self, GuardPorts, IpcError};
use crate::messages::{Corrected, Status};
use crate::realtime::{self, RtRequest};
use crate::stats::{Histogram, Summary};

/// How a cycle is triggered.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum Wake {
    /// Fixed period on absolute deadlines.
    Timer,
    /// Each new joint state (polled every 20 µs; a cycle runs anyway after two periods
    /// without one, to report staleness).
    JointState,
}

/// Arguments of `slipguard sidecar`.
#[derive(Debug, Clone)]
#[cfg_attr(feature = "cli", derive(clap::Args))]
pub struct SidecarArgs {
    /// Grasp file (TOML, docs/formats.md).
    #[cfg_attr(feature = "cli", arg(long))]
    pub grasp: PathBuf,
    /// Service prefix: services are PREFIX/joint_state, /lookahead, /corrected, /status.
    #[cfg_attr(feature = "cli", arg(long, default_value = ipc::DEFAULT_PREFIX))]
    pub prefix: String,
    /// Cycle period (µs).
    #[cfg_attr(feature = "cli", arg(long, default_value_t = 1000))]
    pub period_us: u64,
    /// What starts a cycle.
    #[cfg_attr(feature = "cli", arg(long, value_enum, default_value = "timer"))]
    pub wake: Wake,
    /// Work budget of a cycle (µs; 0, the default: none; 250 is the one measured): a piece of
    /// correction work that the rest of the cycle cannot hold waits for the next cycle (see
    /// docs/online.md, "Bounded cycles": it bounds the cycle, and can make corrections late).
    #[cfg_attr(feature = "cli", arg(long, default_value_t = 0))]
    pub budget_us: u64,
    /// With `--budget-us`: also take a replan too large for the budget in parts (the horizon
    /// shorter, and nothing corrected, until the rest is in).
    #[cfg_attr(feature = "cli", arg(long))]
    pub split_replans: bool,
    /// Commit window: setpoints less than this far ahead are never changed (ms).
    #[cfg_attr(feature = "cli", arg(long, default_value_t = 20.0))]
    pub commit_ms: f64,
    /// Cycles without a new joint state or lookahead after which the input is stale.
    #[cfg_attr(feature = "cli", arg(long, default_value_t = 20))]
    pub stale_cycles: u64,
    /// The planner publishes only when the plan changes: a lookahead does not go stale by
    /// age, only when it no longer reaches past the commit window.
    #[cfg_attr(feature = "cli", arg(long))]
    pub lookahead_on_change: bool,
    /// Lock all memory (mlockall) so that no cycle page-faults.
    #[cfg_attr(feature = "cli", arg(long))]
    pub lock_memory: bool,
    /// Run SCHED_FIFO at this priority (1–99); falls back to SCHED_OTHER when refused.
    #[cfg_attr(feature = "cli", arg(long))]
    pub priority: Option<i32>,
    /// Pin the process to this CPU.
    #[cfg_attr(feature = "cli", arg(long))]
    pub cpu: Option<usize>,
    /// Stop after this many cycles (default: run until SIGINT or SIGTERM).
    #[cfg_attr(feature = "cli", arg(long))]
    pub cycles: Option<u64>,
    /// Write the run's statistics (JSON) here when stopping.
    #[cfg_attr(feature = "cli", arg(long))]
    pub stats: Option<PathBuf>,
    /// Print nothing but errors.
    #[cfg_attr(feature = "cli", arg(long))]
    pub quiet: bool,
}

/// Why the sidecar could not run.
#[derive(Debug, thiserror::Error)]
pub enum SidecarError {
    /// Bad grasp file or argument (exit code 2).
    #[error(transparent)]
    Input(#[from] InputError),
    /// The statistics file could not be written (exit code 2).
    #[error(transparent)]
    Output(#[from] OutputError),
    /// Shared memory could not be set up (exit code 3).
    #[error("shared memory: {0}")]
    Ipc(#[from] IpcError),
}

/// What a run measured.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct SidecarStats {
    /// Cycles run.
    pub cycles: u64,
    /// Cycles that overran their period (finished after the next deadline, or woke more
    /// than a period late).
    pub overruns: u64,
    /// Messages rejected.
    pub rejected_inputs: u64,
    /// Corrections made.
    pub corrections: u64,
    /// Cycles per state: OK, CORRECTED, UNRESOLVED, STALE_INPUT, BAD_INPUT.
    pub states: [u64; 5],
    /// Duration of every cycle after the first (ns): from waking to having published.
    pub cycle_ns: Summary,
    /// Cycles without correction work.
    pub nominal_cycle_ns: Summary,
    /// Cycles with correction work (a reorientation, a re-timing or a re-prediction).
    pub correcting_cycle_ns: Summary,
    /// The first cycle (ns), which also faults in the shared-memory pages; not in the
    /// distributions.
    pub first_cycle_ns: u64,
    /// The cycle (1-based) that took longest, after the first.
    pub slowest_cycle: u64,
    /// How late the cycles woke after their deadline (ns; timer mode).
    pub wake_latency_ns: Summary,
    /// `Corrected` samples that could not be loaned or sent.
    pub publish_failures: u64,
    /// What the real-time set-up got.
    pub realtime: String,
    /// The last rejected messages.
    pub rejections: Vec<String>,
    /// The corrections made (the last 64).
    pub correction_log: Vec<CorrectionRecord>,
    /// The joint offset (rad) taken over from the robot at start (a restarted sidecar
    /// while the robot executed an earlier one's correction), if any.
    #[serde(default)]
    pub adopted_offset: Option<[f64; 7]>,
    /// How it was taken over: the horizon the robot executed (`ExecutedHorizon`) or the
    /// robot's offset state settled to rest (`RobotState`).
    #[serde(default)]
    pub adopted_from: Option<crate::cycle::Adoption>,
    /// The robot's contract breaches (docs/protocol.md, "Contract checks"): ticks without a
    /// joint state, lookaheads off the robot's clock, ticks off the guard's stream.
    #[serde(default)]
    pub breaches: crate::cycle::Breaches,
    /// Cycles whose work budget (`--budget-us`) deferred their correction work a cycle.
    #[serde(default)]
    pub deferred_cycles: u64,
    /// Cycles whose budget took a replan in parts (the horizon shorter until the rest came).
    #[serde(default)]
    pub partial_ingests: u64,
    /// The grasp messages dealt with (the last 16): swapped in or refused, and why.
    #[serde(default)]
    pub grasp_changes: Vec<GraspRecord>,
}

/// One grasp message, for the report.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct GraspRecord {
    /// The cycle it was swapped in before (or refused at).
    pub cycle: u64,
    /// The message's revision (a friction estimate: the grasp's it lowered).
    pub revision: u64,
    /// Whether it was a friction estimate (`PREFIX/friction`) rather than a grasp.
    #[serde(default)]
    pub friction: bool,
    /// Whether it was swapped in.
    pub swapped: bool,
    /// Why it was refused (empty when swapped).
    pub refused: String,
    /// How long building it took off the cycle (ns; 0 when refused).
    pub build_ns: u64,
    /// Horizon samples judged again at the swap.
    pub repredicted: usize,
    /// The horizon's worst margin against the new grasp at the swap, before correcting
    /// (`null` when refused or the horizon was empty).
    pub worst_margin: Option<f64>,
}

/// One correction, for the report.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct CorrectionRecord {
    /// `reach` (an offset moved to a reorientation and held), `release` (a held offset
    /// moved back to zero), `revert` (a release undone because it left a sample unsafe) or
    /// `slow_down` (the plan time-scaled: `angle_deg` holds the speed factor, `window_ns`
    /// the event's wall-time start and end).
    pub kind: String,
    /// Time of the corrected sample (ns, CLOCK_MONOTONIC).
    pub t_ns: u64,
    /// Reorientation (degrees).
    pub angle_deg: f64,
    /// Margin before.
    pub margin_before: f64,
    /// Margin of the rotated wrench.
    pub margin_after: f64,
    /// The move: its first (unchanged) sample and the sample where it arrives (ns).
    pub window_ns: (u64, u64),
}

fn bad_arg(field: &str, msg: impl Into<String>) -> InputError {
    InputError::argument(field, msg)
}

/// Builds the guard cycle for `args` (grasp, options); the expensive set-up (the GSFS).
pub fn build_cycle(args: &SidecarArgs) -> Result<GuardCycle, InputError> {
    if !(args.commit_ms.is_finite() && args.commit_ms >= 0.0) {
        return Err(bad_arg(
            "--commit-ms",
            format!("expected a time ≥ 0, found {}", args.commit_ms),
        ));
    }
    if args.period_us == 0 {
        return Err(bad_arg("--period-us", "expected a period > 0, found 0"));
    }
    if args.stale_cycles == 0 {
        return Err(bad_arg(
            "--stale-cycles",
            "expected at least 1 cycle, found 0",
        ));
    }
    let grasp = read_grasp(&args.grasp)?;
    let chain = grasp.chain(&args.grasp)?;
    let (gsfs, _) = Gsfs::build(&grasp.contacts, &grasp.gsfs)
        .map_err(|e| InputError::file(&args.grasp, e.to_string()))?;
    let opts = OnlineOptions {
        commit_ns: (args.commit_ms * 1e6).round() as u64,
        ..OnlineOptions::default()
    };
    let guard = OnlineGuard::new(chain, grasp.object(), gsfs, opts)
        .map_err(|e| InputError::file(&args.grasp, e.to_string()))?;
    Ok(GuardCycle::new(
        guard,
        CycleConfig {
            stale_cycles: args.stale_cycles,
            lookahead_ages: !args.lookahead_on_change,
            cycle_ns: args.period_us.saturating_mul(1000).max(1),
            budget_ns: args.budget_us.saturating_mul(1000),
            split_replans: args.split_replans,
            ..CycleConfig::default()
        },
    ))
}

/// Runs the sidecar until SIGINT/SIGTERM or `--cycles`; returns its statistics.
pub fn run(args: &SidecarArgs) -> Result<SidecarStats, SidecarError> {
    let mut cycle = build_cycle(args)?;
    let ports = GuardPorts::open(&args.prefix)?;
    // Grasp changes are built on a thread of their own (`crate::grasp`), with the grasp
    // file's pyramid edges and torque scale unless a message gives its own.
    let file = read_grasp(&args.grasp)?;
    let grasps = GraspService::spawn(
        &args.prefix,
        cycle.guard().model().clone(),
        file.gsfs,
        crate::grasp::grasp_message(&file, 0).ok(),
    )?;
    realtime::install_stop_handler();
    let rt = realtime::setup(&RtRequest {
        lock_memory: args.lock_memory,
        fifo_priority: args.priority,
        cpu: args.cpu,
    });
    if !args.quiet {
        eprintln!(
            "slipguard sidecar: services {}/{{joint_state,lookahead,grasp,friction,corrected,status}}, period {} µs, {rt}",
            args.prefix, args.period_us
        );
    }
    // Everything the loop touches, allocated now.
    let mut scratch: Box<Corrected> = Box::new(zeroed());
    let mut all = Histogram::new();
    let mut nominal = Histogram::new();
    let mut correcting = Histogram::new();
    let mut wake = Histogram::new();
    let mut states = [0u64; 5];
    let mut publish_failures = 0u64;
    let mut slowest = 0u64;
    let mut first_cycle_ns = 0u64;
    let period = args.period_us * 1000;
    let mut deadline = realtime::now_ns() + period;
    let mut pending_js = None;
    loop {
        if realtime::stop_requested() || args.cycles.is_some_and(|n| cycle.cycles() >= n) {
            break;
        }
        match args.wake {
            Wake::Timer => realtime::sleep_until(deadline),
            Wake::JointState => loop {
                if let Some(s) = ipc::newest(&ports.joint_state) {
                    pending_js = Some(s);
                    break;
                }
                let now = realtime::now_ns();
                if now >= deadline + period || realtime::stop_requested() {
                    break;
                }
                realtime::sleep_until(now + 20_000);
            },
        }
        let woke = realtime::now_ns();
        if args.wake == Wake::Timer {
            wake.record(woke.saturating_sub(deadline));
        }
        let js = match (ipc::newest(&ports.joint_state), pending_js.take()) {
            (Some(s), _) | (None, Some(s)) => Some(s),
            (None, None) => None,
        };
        // A grasp built off the cycle is swapped in ahead of this cycle's work; the old
        // model goes back to the grasp thread to be dropped there.
        if let Some(built) = grasps.poll()
            && let Some(old) = cycle.take_grasp(built)
        {
            grasps.give_back(old);
        }
        let la = ipc::newest(&ports.lookahead);
        let ex = ipc::newest(&ports.executing);
        let input = CycleInput {
            now_ns: woke,
            joint_state: js.as_ref().map(|s| (s.payload(), ipc::origin(s))),
            lookahead: la.as_ref().map(|s| (s.payload(), ipc::origin(s))),
            executing: ex.as_ref().map(|s| s.payload()),
        };
        let mut status: Status = zeroed();
        let outcome = match ipc::loan_zeroed(&ports.corrected) {
            Ok(mut sample) => {
                let o = cycle.run(input, sample.payload_mut(), &mut status);
                if o.corrected && sample.send().is_err() {
                    publish_failures += 1;
                }
                o
            }
            Err(_) => {
                publish_failures += 1;
                cycle.run(input, &mut scratch, &mut status)
            }
        };
        drop(js);
        drop(la);
        drop(ex);
        if ipc::publish(&ports.status, |s| *s = status).is_err() {
            publish_failures += 1;
        }
        let end = realtime::now_ns();
        let dur = end.saturating_sub(woke);
        let overrun = match args.wake {
            Wake::Timer => end > deadline + period,
            Wake::JointState => dur > period,
        };
        if cycle.cycles() == 1 {
            // The first cycle touches the shared-memory pages for the first time; it is
            // reported on its own.
            first_cycle_ns = dur;
        } else {
            if dur > all.max() {
                slowest = cycle.cycles();
            }
            all.record(dur);
            let working = outcome
                .report
                .is_some_and(|r| r.work != slipguard::online::Work::None);
            if working {
                correcting.record(dur);
            } else {
                nominal.record(dur);
            }
        }
        if let Some(c) = states.get_mut(outcome.state as usize) {
            *c += 1;
        }
        cycle.record_timing(dur, overrun);
        deadline += period;
        if args.wake == Wake::JointState {
            deadline = end + period;
        } else if end > deadline {
            // Missed deadlines are skipped, not caught up.
            deadline += (end - deadline) / period * period + period;
        }
    }
    let stats = SidecarStats {
        cycles: cycle.cycles(),
        overruns: cycle.overruns(),
        rejected_inputs: cycle.rejected(),
        corrections: cycle.guard().total_corrections(),
        states,
        cycle_ns: all.summary(),
        nominal_cycle_ns: nominal.summary(),
        correcting_cycle_ns: correcting.summary(),
        slowest_cycle: slowest,
        first_cycle_ns,
        wake_latency_ns: wake.summary(),
        publish_failures,
        realtime: rt.to_string(),
        adopted_offset: cycle.adopted_offset(),
        adopted_from: cycle.adopted_from(),
        breaches: cycle.breaches(),
        deferred_cycles: cycle.guard().total_deferred(),
        partial_ingests: cycle.partial_ingests(),
        grasp_changes: cycle
            .grasp_log()
            .events()
            .map(|e| match e.outcome {
                GraspOutcome::Swapped {
                    build_ns,
                    repredicted,
                    worst_margin,
                } => GraspRecord {
                    cycle: e.cycle,
                    revision: e.revision,
                    friction: e.friction,
                    swapped: true,
                    refused: String::new(),
                    build_ns,
                    repredicted,
                    worst_margin: worst_margin.is_finite().then_some(worst_margin),
                },
                GraspOutcome::Refused(f) => GraspRecord {
                    cycle: e.cycle,
                    revision: e.revision,
                    friction: e.friction,
                    swapped: false,
                    refused: f.to_string(),
                    build_ns: 0,
                    repredicted: 0,
                    worst_margin: None,
                },
            })
            .collect(),
        rejections: cycle
            .rejections()
            .map(|r| {
                format!(
                    "cycle {} {:?} seq {}: {}",
                    r.cycle, r.source, r.seq, r.fault
                )
            })
            .collect(),
        correction_log: cycle
            .corrections()
            .map(|c| CorrectionRecord {
                kind: match c.kind {
                    slipguard::online::CorrectionKind::Reach => "reach",
                    slipguard::online::CorrectionKind::Release => "release",
                    slipguard::online::CorrectionKind::Revert => "revert",
                    slipguard::online::CorrectionKind::SlowDown => "slow_down",
                    slipguard::online::CorrectionKind::Deepen => "deepen",
                }
                .to_string(),
                t_ns: c.t_ns,
                angle_deg: c.angle_deg,
                margin_before: c.margin_before,
                margin_after: c.margin_after,
                window_ns: c.window_ns,
            })
            .collect(),
    };
    if !args.quiet {
        let s = &stats.cycle_ns;
        eprintln!(
            "slipguard sidecar: {} cycles, {} overruns, {} corrections, {} rejected inputs; cycle p50 {:.1} µs, p99 {:.1} µs, p99.9 {:.1} µs, max {:.1} µs",
            stats.cycles,
            stats.overruns,
            stats.corrections,
            stats.rejected_inputs,
            s.p50 as f64 / 1e3,
            s.p99 as f64 / 1e3,
            s.p999 as f64 / 1e3,
            s.max as f64 / 1e3
        );
        for r in &stats.rejections {
            eprintln!("  rejected: {r}");
        }
        for g in &stats.grasp_changes {
            let what = if g.friction {
                format!("a friction estimate for grasp revision {}", g.revision)
            } else {
                format!("grasp revision {}", g.revision)
            };
            if g.swapped {
                eprintln!(
                    "  {what} swapped in before cycle {} (built in {:.1} ms off the cycle)",
                    g.cycle,
                    g.build_ns as f64 * 1e-6
                );
            } else {
                eprintln!(
                    "  {what} refused at cycle {}: {}; the grasp in force was kept",
                    g.cycle, g.refused
                );
            }
        }
        let b = &stats.breaches;
        if b.skipped_ticks + b.off_clock_lookaheads + b.off_stream_ticks > 0 {
            eprintln!(
                "  the robot broke the protocol (docs/protocol.md, \"Contract checks\"): {} ticks without a joint state, {} lookaheads off its clock, {} ticks off the guard's stream",
                b.skipped_ticks, b.off_clock_lookaheads, b.off_stream_ticks
            );
        }
    }
    if let Some(p) = &args.stats {
        let text =
            serde_json::to_string_pretty(&stats).map_err(|e| InputError::file(p, e.to_string()))?;
        write_text(p, &text)?;
    }
    Ok(stats)
}

/// An all-zero payload.
pub fn zeroed<T: ipc::Zeroable>() -> T {
    // SAFETY: `T: Zeroable`.
    unsafe { std::mem::zeroed() }
}
