//! The online guard: the offline guard's steps (predict, find the first violation, reorient,
//! IK, jerk-limited re-timing) run incrementally on a sliding lookahead, one cycle at a time,
//! in buffers allocated once by [`OnlineGuard::new`].

use crate::dynamics::GraspedObject;
use crate::grasp::{Gsfs, MarginScan};
use crate::guard::plan::{GuardError, GuardOptions};
use crate::guard::reorient::{ReorientSearch, Reorientation};
use crate::guard::retime::{Infeasibility, RetimeError, Retimer};
use crate::guard::step::{first_unsafe, joint_target, window_halves};
use crate::online::budget::{Budget, Cost, Unbounded};
use crate::online::follow::CorrectedRef;
use crate::online::input::{DOF, InputFault, Joints, LookaheadRef, check_joints, check_shape};
use crate::online::model::GuardModel;
use crate::online::ring::{CAPACITY, Ring, SLOTS, copy_ring, idx, same_bits};
use crate::online::speed::{SlowDown, SpeedProfile};
use crate::predict::LANES;
use crate::robot::ik::IkSolver;
use crate::robot::{Chain, ChainData};
use crate::spatial::Pose;
use crate::trajectory::hermite5_joints;
use std::sync::Arc;

mod output;
mod reach;
mod release;
mod slow;
mod swap;

pub use swap::{GraspSwap, SwapError, SwapReport};

/// The slots of `v` a `dof`-joint chain uses (the first `dof`, at most all 7).
fn used(dof: usize, v: &Joints) -> &[f64] {
    v.split_at(dof.min(DOF)).0
}

/// Per-sample output flags (the bits of the `Corrected` payload's `flags`).
pub mod flags {
    /// The sample was modified by the guard.
    pub const MODIFIED: u8 = 1;
    /// The sample is still predicted unsafe (margin above `−safety`).
    pub const UNSAFE: u8 = 2;
    /// The sample was passed through unchecked (set by the transport, never by the core;
    /// the sidecar no longer sets it: it always publishes checked samples, see `HELD`).
    pub const UNCHECKED: u8 = 4;
    /// The sample comes from the horizon the guard held over a bad or stale input: the last
    /// accepted plan, with its corrections, still checked (set by the transport).
    pub const HELD: u8 = 8;
}

/// Settings, with the defaults of [`OnlineOptions::default`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OnlineOptions {
    /// The offline guard's settings (reorientation, re-timing, IK). The reach of a
    /// correction is tried from `retime.half_window` on, widened by 1.5× up to
    /// `retime.max_half_window`.
    pub guard: GuardOptions,
    /// Commit window: samples less than this far ahead of now are never modified
    /// (ns, default 20 ms).
    pub commit_ns: u64,
    /// Reuse the predictions of unchanged samples (default true). `false` predicts the whole
    /// horizon every cycle (for comparison).
    pub incremental: bool,
    /// Samples re-predicted per cycle after a correction changed them (default 128): the
    /// work of a correction is spread over cycles so that no cycle grows long.
    pub repredict_per_cycle: usize,
    /// The cycle's period (ns, default 1 ms): how far the commit window moves between two
    /// calls of [`OnlineGuard::step`], used to keep a release revertible until its check is
    /// done.
    pub cycle_ns: u64,
    /// Duration of a release move (s, default 0.5), shortened to what the horizon holds.
    pub release_s: f64,
    /// Shortest release move (s, default 0.1): a release waits until the horizon holds it.
    pub min_release_s: f64,
    /// Slow down (time-scale the uncommitted plan) when no reorientation can be in place
    /// before a predicted slip (default true).
    pub slow_down: bool,
    /// Ramp of the speed factor down to its hold value and back up (s, default 0.25; the
    /// ramp down is shortened to what the time before the slip allows, down to 0.05 s).
    pub slow_ramp_s: f64,
    /// The speed factors tried, largest first (default 0.9 to 0.4 in steps of 0.1).
    pub slow_factors: [f64; 6],
    /// How long before the commit window reaches it a run that is still growing at the
    /// horizon's end is corrected anyway (s, default 0.45); before, it waits for its end.
    pub wait_s: f64,
}

/// LM starts of an online reorientation (a cycle's budget; the offline guard tries all 13).
pub const ONLINE_LM_STARTS: usize = 5;

impl Default for OnlineOptions {
    fn default() -> Self {
        let mut guard = GuardOptions::default();
        // The work budget of a cycle that reorients: 5 LM starts of 60 iterations (no
        // rotation, then ±0.3 rad about x and y), where the offline guard tries 13.
        guard.reorient.starts = ONLINE_LM_STARTS;
        Self {
            guard,
            commit_ns: 20_000_000,
            incremental: true,
            repredict_per_cycle: 128,
            cycle_ns: 1_000_000,
            release_s: 0.5,
            min_release_s: 0.1,
            wait_s: 0.45,
            slow_down: true,
            slow_ramp_s: 0.25,
            slow_factors: [0.9, 0.8, 0.7, 0.6, 0.5, 0.4],
        }
    }
}

/// The state of the horizon after a cycle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HorizonState {
    /// No modified sample and nothing unresolved.
    Ok,
    /// Some upcoming samples were modified by the guard; nothing unresolved.
    Corrected,
    /// A sample stays unsafe: inside the commit window, or no correction was found.
    Unresolved,
}

/// What one ingest did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct IngestReport {
    /// Samples predicted (new or changed).
    pub predicted: usize,
    /// Samples whose cached prediction was reused.
    pub reused: usize,
    /// Samples that were cached with a different input (a replan).
    pub replanned: usize,
    /// Cached samples compared bit for bit with the new ones (the others were new, or
    /// vouched for by the planner's [`Revision`](super::Revision)).
    pub compared: usize,
    /// The planner's [`Revision`](super::Revision) was refused: a sample it vouched for differed
    /// (every sample was compared instead).
    pub revision_refused: bool,
    /// The changed plan with the offsets its samples carried would have left the robot's
    /// limits, so the changed samples kept the output they had (see [`OnlineGuard::ingest`]).
    pub kept: bool,
    /// New or changed samples not taken in this cycle for want of budget
    /// ([`OnlineGuard::ingest_within`]): the horizon ends before the first of them, and the
    /// next lookahead brings them again.
    pub postponed: usize,
}

/// What a correction did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum CorrectionKind {
    /// Moved the offset to a reorientation and holds it.
    Reach,
    /// Moved a held offset back to zero.
    Release,
    /// Restored a hold whose release left an unsafe sample.
    Revert,
    /// Planned a slow-down of the plan: `angle_deg` holds the speed factor (0–1), the
    /// window the event's start and end (wall time).
    SlowDown,
}

/// One correction made.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OnlineCorrection {
    /// What it did.
    pub kind: CorrectionKind,
    /// Time of the corrected sample (ns): the reoriented sample of a reach, the start of a
    /// release, the unsafe sample that reverted a release.
    pub t_ns: u64,
    /// Reorientation from the previous sample (degrees; 0 for a release).
    pub angle_deg: f64,
    /// Margin there before.
    pub margin_before: f64,
    /// Margin of the rotated wrench (a reach), or the margin before (otherwise).
    pub margin_after: f64,
    /// The move: its first (unchanged) sample and the sample where it arrives (ns).
    pub window_ns: (u64, u64),
}

/// The correction work a cycle did, besides the incremental prediction.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Work {
    /// None: the nominal cycle.
    None,
    /// Reoriented the object at a violation and solved IK for it (the reach's target).
    Reorient,
    /// Tried a reach (a correction made when it fits), or planned the slow-down for a run
    /// no reach fits.
    Apply,
    /// Applied a release of a held offset, or reverted one.
    Release,
    /// Re-predicted samples a correction changed, or checked a slow-down as it will be
    /// executed.
    Repredict,
    /// Nothing: the cycle's budget ([`OnlineGuard::step_within`]) could not hold the next
    /// piece of correction work, which runs next cycle (never twice in a row).
    Deferred,
}

/// What a cycle found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleReport {
    /// The correction work done.
    pub work: Work,
    /// The horizon's state.
    pub state: HorizonState,
    /// Margin of the least safe sample of the horizon (max over samples; `−∞` when empty).
    pub worst_margin: f64,
    /// Time of the first sample with margin > 0 (ns).
    pub first_violation_ns: Option<u64>,
    /// Reaches made in this cycle (0 or 1).
    pub corrections: usize,
    /// The correction (reach, release or revert) of this cycle.
    pub last_correction: Option<OnlineCorrection>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Span {
    start: i64,
    end: i64,
}

/// Failed runs remembered at once. A run that fails is not tried again until its input
/// changes or the horizon passes it; when more fail, the one that ends first is forgotten
/// first (it is the nearest to leaving the horizon), never the newest.
const FAILED_RUNS: usize = 16;

/// A fixed-capacity set of absolute index ranges.
#[derive(Debug, Clone)]
struct Spans {
    items: [Option<Span>; FAILED_RUNS],
}

impl Spans {
    fn new() -> Self {
        Self {
            items: [None; FAILED_RUNS],
        }
    }
    fn push(&mut self, s: Span) {
        let slot = match self.items.iter().position(|x| x.is_none()) {
            Some(i) => i,
            None => self
                .items
                .iter()
                .enumerate()
                .min_by_key(|(_, x)| x.map_or(i64::MIN, |x| x.end))
                .map_or(0, |(i, _)| i),
        };
        if let Some(x) = self.items.get_mut(slot) {
            *x = Some(s);
        }
    }
    fn covers(&self, abs: i64) -> bool {
        self.items
            .iter()
            .flatten()
            .any(|s| s.start <= abs && abs <= s.end)
    }
    fn clear(&mut self) {
        self.items = [None; FAILED_RUNS];
    }
    fn is_empty(&self) -> bool {
        self.items.iter().all(Option::is_none)
    }
    /// Drops the spans that end before `abs`.
    fn expire(&mut self, abs: i64) {
        for s in self.items.iter_mut() {
            if s.is_some_and(|x| x.end < abs) {
                *s = None;
            }
        }
    }
    /// The span overlapping `lo..=hi` that reaches into it first, if any.
    fn first_overlapping(&self, lo: i64, hi: i64) -> Option<Span> {
        self.items
            .iter()
            .flatten()
            .filter(|s| s.end >= lo && s.start <= hi)
            .min_by_key(|s| s.start.max(lo))
            .copied()
    }

    /// Sets the end of the span that starts at `start`.
    fn set_end(&mut self, start: i64, end: i64) {
        for s in self.items.iter_mut().flatten() {
            if s.start == start {
                s.end = end;
            }
        }
    }

    /// Drops the spans that reach `abs` or later.
    fn drop_from(&mut self, abs: i64) {
        for s in self.items.iter_mut() {
            if s.is_some_and(|x| x.end >= abs) {
                *s = None;
            }
        }
    }
}

/// A reorientation in progress, spread over cycles by their budget: its search (one LM
/// start at a time), then its IK.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Reorienting {
    /// The run's first and last samples and its worst, the one reoriented (absolute).
    run_start: i64,
    k_abs: i64,
    run_end: i64,
    search: ReorientSearch,
    /// The object's pose at the worst sample (world, `W_T_B`).
    pose: Pose,
    /// The output's joints there (rad).
    qk: Joints,
    /// The outputs it depends on: positions of the sample before, positions, velocities and
    /// accelerations of the worst sample (rad, rad/s, rad/s²). A replan that leaves them as
    /// they are leaves it valid.
    from: [Joints; 4],
    /// The search's result once it is over (the IK comes next).
    found: Option<Reorientation>,
}

/// Where a reach's search for a window stands (the windows tried so far), carried over
/// cycles by their budget ([`OnlineGuard::reach_within`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct ReachSearch {
    /// The arrival tried (0: the run's start, 1: halfway to the worst sample, 2: at it).
    arrival: usize,
    /// The window width tried (of `window_halves`).
    width: usize,
    /// The shortest move Ruckig has said it needs to arrive there (s).
    need: f64,
    /// The window (samples) of the width tried.
    w: usize,
    /// Whether that is the exact duration Ruckig said it needs (the width's second try).
    exact: bool,
    /// The move that fits (absolute first sample and arrival), when what follows it did
    /// not fit in the budget of the call that found it.
    found: Option<(i64, i64)>,
}

impl ReachSearch {
    fn next_width(&mut self) {
        self.width += 1;
        self.exact = false;
    }

    fn next_arrival(&mut self) {
        *self = Self {
            arrival: self.arrival + 1,
            ..Self::default()
        };
    }
}

/// What a reach's search came to.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Reached {
    /// Made: its first and last sample times (ns).
    Done((u64, u64)),
    /// No window fits (or the reach was undone as harmful).
    None,
    /// The budget ran out: goes on next cycle from there.
    Later(ReachSearch),
}

/// The cost estimates of the pieces of correction work a cycle's budget is weighed against
/// (ns, as the budget measures them; 0 with no budget).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
struct Costs {
    /// [`LM_CHUNK`] iterations of a reorientation's LM search.
    start: Cost,
    /// A reorientation's IK and its check at rest.
    ik: Cost,
    /// Planning a slow-down.
    apply: Cost,
    /// One Ruckig move a reach tries.
    ruckig: Cost,
    /// What follows the move that fits: writing it, placing its release, its first check.
    post: Cost,
    /// A release (one move, or its placement).
    release: Cost,
    /// Starting a reorientation (two predictions and its first LM start).
    begin: Cost,
    /// Taking one new or changed sample of a lookahead (its predictions and checks).
    sample: Cost,
}

/// A reorientation found for a violation, applied the next cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Target {
    /// Absolute index of the corrected (worst) sample.
    k_abs: i64,
    /// The outputs it was found from ([`Reorienting::from`]).
    from: [Joints; 4],
    /// Joint offset (rad) that reorients the object there, relative to the output.
    delta: Joints,
    angle_deg: f64,
    margin_before: f64,
    margin_after: f64,
}

/// A release whose re-prediction is not yet done.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Release {
    /// Absolute index of its first (unchanged) sample.
    start: i64,
    /// The offset it released (rad).
    offset: Joints,
    /// The worst margin of the samples it changed while they held the offset.
    worst_before: f64,
    /// How many samples (from `start`) it changed.
    len: usize,
    /// The move's duration (samples).
    len_move: usize,
}

/// What the scheduler is doing: one heavy step per cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Phase {
    /// Nothing in progress: look for the first unsafe run, else for a hold to release.
    Idle,
    /// A reorientation is being searched for (its LM starts and IK spread over cycles by
    /// their budget; its state is `OnlineGuard::reorienting`).
    Reorienting,
    /// A reorientation was found; its reach is applied next cycle.
    Targeted(Target),
    /// Absolute samples `lo..=hi` changed and are re-predicted, `repredict_per_cycle` a
    /// cycle; then the release that changed them, if any, is checked.
    Repredict {
        lo: i64,
        hi: i64,
        release: Option<Release>,
    },
    /// No reorientation could be placed for the run `run_start..=run_end` (absolute, worst sample
    /// `k`): a slow-down is planned for it in this cycle.
    SlowPlan {
        run_start: i64,
        k: i64,
        run_end: i64,
    },
    /// The slow-down just planned is checked: absolute plan samples `next..=end` are
    /// predicted as the robot will execute them (time-scaled), `repredict_per_cycle` a cycle.
    SlowCheck { next: i64, end: i64, worst: f64 },
}

/// Durations (s) tried, shortest first, for the settle of an offset taken over in motion
/// ([`OnlineGuard::adopt_state`]): long enough to stay gentle for the offsets a reach makes
/// (≤ 0.5 rad), short enough to end well inside a 1 s horizon.
const SETTLE_SECS: [f64; 4] = [0.3, 0.2, 0.5, 0.1];

/// How far an executed horizon taken over ([`OnlineGuard::adopt_horizon`]) may disagree
/// with the robot's own offset at its time: position (rad), velocity (rad/s), acceleration
/// (rad/s²) per joint — a few ticks of motion at the Panda's limits, so that a joint state
/// a cycle or two old still agrees and another horizon does not.
pub const ADOPT_AGREE: [f64; 3] = [5e-3, 5e-2, 1.0];

/// How far below `−safety` the worst sample of a slowed run must be at the chosen speed
/// factor (the ramps and the run's other samples are checked afterwards).
const SLOW_MARGIN: f64 = 0.002;

/// Shortest ramp of the speed factor (s): a slip nearer than that is not slowed down.
const MIN_SLOW_RAMP_S: f64 = 0.05;

/// A reorientation's pose, at rest, keeps at least this share of the margin the plan's pose
/// has at rest there (margins at rest are negative: the room gravity leaves). A hold that
/// tilts the object toward its friction angle leaves none for what the plan does next: on
/// a replanned Task 1, two reaches composed to a 20° tilt of the plate (μ 0.35: 19.3°), and
/// the cube slid off in rapier.
const HELD_REST_SHARE: f64 = 0.25;

/// Cycles between two release attempts that could not be placed.
const RELEASE_RETRY_CYCLES: u32 = 10;

/// A budgeted ingest ([`OnlineGuard::ingest_within`]) always takes the new or changed
/// samples among the lookahead's first this many (samples): past the commit window and a
/// reach's shortest window at 1 ms, so that the horizon the robot follows stays long enough.
pub const INGEST_FLOOR: usize = 128;

/// LM iterations of a reorientation per piece of a budgeted cycle's work (a start runs at
/// most `reorient.max_iterations`, 60 online).
const LM_CHUNK: usize = 10;

/// A budgeted ingest takes at least this many new or changed samples a cycle, so that a
/// replan taken in parts is whole within 16 cycles whatever the budget.
pub const INGEST_MIN_TAKE: usize = 64;

/// Ingests of at least this many new or changed samples measure what one costs.
const INGEST_MEASURED: usize = 32;

/// Offsets below this (rad, rad/s, rad/s²) count as equal when finding where a hold starts.
const HOLD_TOL: f64 = 1e-9;

/// The online guard: the offline guard's steps (predict, find the first violation, reorient,
/// IK, jerk-limited re-timing) run incrementally on a sliding lookahead, one cycle at a time,
/// in buffers allocated once by [`OnlineGuard::new`] or [`OnlineGuard::with_model`].
///
/// Samples are cached by their absolute index on the lookahead's time grid (a ring of
/// [`CAPACITY`](crate::online::CAPACITY) slots): a sample whose input (q, dq, ddq) is bit-for-bit
/// the one cached for its time keeps its prediction, margin and offset; only new or changed samples
/// are predicted. A sliding window that advances one sample per cycle therefore costs one
/// prediction per cycle.
///
/// # Receding-horizon corrections
/// The output is the plan plus a joint *offset* that the guard shapes, sample by sample.
/// Corrections are open-ended, so that they fit any horizon:
/// - A **reach** moves the offset, jerk-limited, to the joint offset that reorients the
///   object at the worst sample of the first unsafe run (paper eq. 10 + IK), arriving at the
///   run's start, and *holds* it from there to the horizon's end. Samples that arrive later
///   inherit the held offset. Several reaches compose (each adds to what is there).
/// - A **release** moves a held offset back to zero once no unsafe sample is left ahead of
///   it and the horizon holds room for the move (`release_s`, shorter when the horizon is).
///   It is checked like every other sample: when its re-prediction finds an unsafe sample
///   at or after its start, the hold is restored (while still outside the commit window)
///   and the next release starts after that sample.
/// - A **replan** (changed input samples) keeps the offset each sample carried, so the output
///   stays continuous; the new plan with the offset is checked afresh, and an offset it no
///   longer needs is released like any other.
///
/// Nothing inside the *commit window* (`commit_ns` ahead of now) is ever changed by a
/// correction: every move starts at or after the first sample past it and is C2 at its
/// edges. The work is spread over cycles, one heavy step per cycle (see [`Work`]).
///
/// # Example
///
/// Task 1 driven as the 1 kHz loop drives it: each cycle the planner's lookahead (up to
/// 1024 samples 1 ms apart) slides on by one sample, the guard ingests it and does one
/// cycle's work, and the robot executes the output's sample for now. The plan slips at
/// 0.86–1.06 s; what the robot executes, predicted again from scratch, does not.
///
/// ```
/// use slipguard::grasp::Gsfs;
/// use slipguard::io::parse_grasp;
/// use slipguard::margin::evaluate;
/// use slipguard::online::{Joints, LookaheadRef, OnlineGuard, OnlineOptions};
/// use slipguard::predict::Predictor;
/// use slipguard::robot::panda;
/// use slipguard::scenario::{Task, scenario};
/// use slipguard::trajectory::JointTrajectory;
///
/// let s = scenario(Task::Task1)?;
/// let grasp = parse_grasp(s.grasp_toml, std::path::Path::new("task1_cube.toml"))?;
/// let (gsfs, _) = Gsfs::build(&grasp.contacts, &grasp.gsfs)?;
/// let mut guard =
///     OnlineGuard::new(panda::chain(), grasp.object(), gsfs.clone(), OnlineOptions::default())?;
///
/// // The plan in the payloads' rows of 7 slots.
/// let rows = |x: &[f64]| -> Vec<Joints> {
///     x.chunks_exact(7).map(|r| std::array::from_fn(|j| r[j])).collect()
/// };
/// let t = &s.trajectory;
/// let (q, dq, ddq) = (rows(t.positions()), rows(t.velocities()), rows(t.accelerations()));
/// let (n, dt_ns, start_ns) = (q.len(), 1_000_000, 1_000_000_000);
/// let (mut oq, mut odq, mut oddq, mut flags) = (q.clone(), q.clone(), q.clone(), vec![0; n]);
/// let mut executed = Vec::with_capacity(n);
/// for c in 0..n - 16 {
///     // (A lookahead is at least a few samples long: stop before the plan runs out.)
///     let (now, w) = (start_ns + c as u64 * dt_ns, c..n.min(c + 1024));
///     let la = LookaheadRef {
///         t0_ns: now,
///         dt_ns,
///         q: &q[w.clone()],
///         dq: &dq[w.clone()],
///         ddq: &ddq[w],
///         revision: None,
///     };
///     guard.ingest(&la, now)?;
///     guard.step(now);
///     guard.write_output(&mut oq, &mut odq, &mut oddq, &mut flags);
///     executed.push([oq[0], odq[0], oddq[0]]);
/// }
/// assert!(guard.total_corrections() > 0);
/// assert_eq!(guard.total_slowdowns(), 0, "reoriented, not slowed down");
///
/// let flat = |k: usize| executed.iter().flat_map(|s| s[k]).collect::<Vec<f64>>();
/// let exec = JointTrajectory::new(0.0, 1e-3, 7, flat(0), Some(flat(1)), Some(flat(2)))?;
/// let (chain, object) = (panda::chain(), grasp.object());
/// let mut p = Predictor::new(&chain, &object);
/// assert!(evaluate(&gsfs, &p.predict_joint_trajectory(t)?).worst_margin > 0.0);
/// assert!(evaluate(&gsfs, &p.predict_joint_trajectory(&exec)?).worst_margin <= 0.0);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug)]
pub struct OnlineGuard {
    /// What stays fixed: chain, object, grasp space, settings, batch layout (shared, read only).
    model: Arc<GuardModel>,
    /// The scalar prediction's recursion buffers (for the model's chain).
    data: ChainData,
    /// Slots waiting for a batched prediction (slot, with its input's margin).
    pending: [(usize, bool); LANES],
    n_pending: usize,
    /// The exact margin scans along the outputs and along the inputs (two sequences, each
    /// with its own reference wrench: interleaved, they would keep displacing each other's).
    scan_out: MarginScan,
    scan_in: MarginScan,
    /// The margin scan along the time-scaled samples a slow-down's checks predict.
    scan_slow: MarginScan,
    ik: IkSolver,
    retimer: Retimer,
    ring: Ring,
    /// Indices of the samples of the lookahead being ingested that are new or changed.
    changed: Vec<usize>,
    /// Linear copies of a window for the re-timer (CAPACITY × DOF each).
    wq: Vec<f64>,
    wdq: Vec<f64>,
    wddq: Vec<f64>,
    epoch_ns: u64,
    dt_ns: u64,
    /// Absolute index of the horizon's sample 0, and its length.
    base: i64,
    len: usize,
    /// The last taken lookahead's [`Revision`] number, if it had one.
    revision: Option<u64>,
    /// Runs where a correction failed (not retried until their input changes).
    failed: Spans,
    total_corrections: u64,
    total_releases: u64,
    total_slowdowns: u64,
    phase: Phase,
    /// A release starts no earlier than this absolute sample (after the unsafe sample that
    /// reverted the last one).
    release_after: i64,
    /// A reorientation made from the plan itself (nothing else modified): its first changed
    /// sample and the sample it targeted (absolute), checked once its re-prediction is done (do no harm: undone when
    /// it leaves the samples it changed less safe than the plan, and unsafe).
    reach_check: Option<(i64, i64)>,
    /// Runs that start at or before this absolute sample are not reoriented again (a
    /// reorientation there was undone as harmful): they are slowed down, or left as planned.
    reach_blocked_to: i64,
    /// Where the hold of the last reorientation of the plan will be released (absolute,
    /// [`OnlineGuard::release_start`]): the hold is judged up to there (the release is judged
    /// as any release is, and made slower or later when it does harm). `None`: no release
    /// can be made there, and the hold is judged to the horizon's end.
    release_from: Option<i64>,
    /// The shortest release tried next (samples): grown when a release is reverted or
    /// Ruckig finds none that short.
    release_min: usize,
    /// The speed profile (the lag behind the plan clock).
    speed: SpeedProfile,
    /// The time of the last cycle (ns, wall time; 0 before the first).
    now_ns: u64,
    /// Runs a slow-down takes care of (their unscaled margins stay above `−safety`).
    slowed: Spans,
    /// The largest speed factor the next slow-down may use (lowered when a check fails).
    slow_cap: f64,
    /// Worst margin of the last slow-down check (`−∞` when none).
    slow_worst: f64,
    /// Cycles until the next release attempt (one Ruckig call per attempt, so that a
    /// release that cannot be placed yet costs little).
    release_wait: u32,
    /// The pieces of correction work, as the cycles' budgets measured them.
    costs: Costs,
    /// The reorientation in progress ([`Phase::Reorienting`]).
    reorienting: Option<Reorienting>,
    /// The reach in progress ([`Phase::Targeted`]): its target's sample and its search.
    reaching: Option<(i64, ReachSearch)>,
    /// The last cycle deferred its work for want of budget (the next one does it anyway).
    deferred: bool,
    /// Cycles that deferred work ([`Work::Deferred`]).
    total_deferred: u64,
    /// The last ingest took a replan in part ([`IngestReport::postponed`]): the horizon ends
    /// early, and nothing is written to it (a correction written now would stop at its end)
    /// until the rest is in.
    partial: bool,
    /// The replan taken in parts keeps its changed samples' outputs
    /// ([`IngestReport::kept`]), decided on all of them with its first part.
    partial_keep: Option<bool>,
    /// The grasp revision in force ([`OnlineGuard::swap_grasp`]; 0: the model it was built with).
    grasp_revision: u64,
}

impl OnlineGuard {
    /// A guard for `object` held by the 6- or 7-joint `chain` with grasp space `gsfs`: the
    /// model ([`GuardModel::new`]) and a workspace for it ([`OnlineGuard::with_model`]);
    /// every buffer is allocated here. A 6-joint chain's states are carried in the 7 slots of
    /// [`Joints`] with the seventh at 0 (inputs with anything else there are refused).
    pub fn new(
        chain: Chain,
        object: GraspedObject,
        gsfs: Gsfs,
        opts: OnlineOptions,
    ) -> Result<Self, GuardError> {
        Self::with_model(Arc::new(GuardModel::new(chain, object, gsfs, opts)?))
    }

    /// A guard (a workspace: ring, prediction, IK and re-timing buffers, correction state)
    /// for a model that may be shared with other guards; every buffer is allocated here.
    pub fn with_model(model: Arc<GuardModel>) -> Result<Self, GuardError> {
        let m = &*model;
        let mut retimer = Retimer::new(m.chain.limits(), 1e-3, m.opts.guard.retime)
            .map_err(|_| GuardError::Dof(m.dof))?;
        retimer.reserve(CAPACITY);
        Ok(Self {
            ik: IkSolver::new(&m.chain, m.opts.guard.ik),
            data: ChainData::new(&m.chain),
            pending: [(0, false); LANES],
            n_pending: 0,
            scan_out: m.gsfs.margin_scan(),
            scan_in: m.gsfs.margin_scan(),
            scan_slow: m.gsfs.margin_scan(),
            retimer,
            ring: Ring::new(),
            changed: vec![0; CAPACITY],
            wq: vec![0.0; CAPACITY * DOF],
            wdq: vec![0.0; CAPACITY * DOF],
            wddq: vec![0.0; CAPACITY * DOF],
            epoch_ns: 0,
            dt_ns: 0,
            revision: None,
            base: 0,
            len: 0,
            failed: Spans::new(),
            total_corrections: 0,
            total_releases: 0,
            total_slowdowns: 0,
            phase: Phase::Idle,
            release_after: i64::MIN,
            reach_check: None,
            reach_blocked_to: i64::MIN,
            release_from: None,
            release_min: 0,
            release_wait: 0,
            speed: SpeedProfile::default(),
            now_ns: 0,
            slowed: Spans::new(),
            slow_cap: 1.0,
            slow_worst: f64::NEG_INFINITY,
            costs: Costs::default(),
            reorienting: None,
            reaching: None,
            deferred: false,
            total_deferred: 0,
            partial: false,
            partial_keep: None,
            grasp_revision: 0,
            model,
        })
    }

    /// The model (shared with every guard made from it).
    pub fn model(&self) -> &Arc<GuardModel> {
        &self.model
    }

    /// The chain.
    pub fn chain(&self) -> &Chain {
        &self.model.chain
    }

    /// The grasp space.
    pub fn gsfs(&self) -> &Gsfs {
        &self.model.gsfs
    }

    /// The settings.
    pub fn options(&self) -> &OnlineOptions {
        &self.model.opts
    }

    /// Corrections (reaches) made since start.
    pub fn total_corrections(&self) -> u64 {
        self.total_corrections
    }

    /// Releases of held offsets made since start (reverted ones included).
    pub fn total_releases(&self) -> u64 {
        self.total_releases
    }

    /// Slow-downs planned since start (replanned slower ones included).
    pub fn total_slowdowns(&self) -> u64 {
        self.total_slowdowns
    }

    /// Cycles whose budget deferred their correction work to the next cycle
    /// ([`Work::Deferred`]; 0 with [`OnlineGuard::step`]).
    pub fn total_deferred(&self) -> u64 {
        self.total_deferred
    }

    /// The current horizon: time of sample 0 (ns), spacing (ns), samples. `None` before the
    /// first lookahead.
    pub fn horizon(&self) -> Option<(u64, u64, usize)> {
        (self.len > 0).then(|| (self.t_ns(0), self.dt_ns, self.len))
    }

    fn t_ns(&self, i: usize) -> u64 {
        self.t_abs(self.base.saturating_add(i as i64))
    }

    fn t_abs(&self, abs: i64) -> u64 {
        self.epoch_ns
            .saturating_add((abs.max(0) as u64).saturating_mul(self.dt_ns))
    }

    /// The slot of horizon sample `i`.
    #[inline]
    fn k(&self, i: usize) -> usize {
        idx(self.base + i as i64)
    }

    /// Samples in `secs` seconds (rounded).
    fn samples(&self, secs: f64) -> usize {
        (secs / (self.dt_ns.max(1) as f64 * 1e-9)).round() as usize
    }

    /// Whether absolute sample `abs` awaits re-prediction.
    #[inline]
    fn is_dirty(&self, abs: i64) -> bool {
        matches!(self.phase, Phase::Repredict { lo, hi, .. } if lo <= abs && abs <= hi)
    }

    /// The margin of horizon sample `i`.
    #[inline]
    fn margin_at(&self, i: usize) -> f64 {
        self.ring.margin[self.k(i)]
    }

    /// Index of the first sample at or after `now_ns + commit_ns` (clamped to the horizon):
    /// the first sample a correction may change, `free` where it is used.
    fn first_free(&self, now_ns: u64) -> usize {
        if self.len == 0 || self.dt_ns == 0 {
            return 0;
        }
        // The commit window is wall time; the horizon is plan time.
        let limit = now_ns.saturating_add(self.model.opts.commit_ns);
        let tau = self.speed.plan_time(limit);
        let t0 = self.t_ns(0) as f64;
        if tau <= t0 {
            return 0;
        }
        let i = ((tau - t0) / self.dt_ns as f64 - 1e-9).ceil();
        if i >= self.len as f64 {
            self.len
        } else {
            i as usize
        }
    }

    /// The lag of the robot behind the plan clock at wall time `now_ns` (ns): what the
    /// planner subtracts from its clock to know where in its plan the robot is.
    pub fn lag_ns(&self, now_ns: u64) -> i64 {
        self.speed.lag_at(now_ns).round() as i64
    }

    /// Whether the horizon reaches past the commit window of `now_ns` (wall time, ns): its
    /// end (plan time, one step past the last sample) is later than the plan time the
    /// robot reaches `commit_ns` from now.
    pub fn reaches_past_commit(&self, now_ns: u64) -> bool {
        self.len > 0 && {
            let end = self.t_ns(self.len - 1).saturating_add(self.dt_ns);
            end as f64
                > self
                    .speed
                    .plan_time(now_ns.saturating_add(self.model.opts.commit_ns))
        }
    }

    /// Forgets the horizon, its corrections and the lag, keeping the totals: for a new
    /// robot (a restarted robot process), which executes none of what an earlier one was
    /// given. Allocation-free.
    pub fn reset(&mut self) {
        self.ring.abs.fill(-1);
        self.ring.modified.fill(false);
        self.failed.clear();
        self.slowed.clear();
        self.phase = Phase::Idle;
        self.release_after = i64::MIN;
        self.reach_check = None;
        self.reach_blocked_to = i64::MIN;
        self.release_from = None;
        self.release_min = 0;
        self.release_wait = 0;
        self.deferred = false;
        self.partial = false;
        self.partial_keep = None;
        self.speed = SpeedProfile::default();
        self.slow_cap = 1.0;
        self.slow_worst = f64::NEG_INFINITY;
        self.base = 0;
        self.len = 0;
        self.revision = None;
        self.now_ns = 0;
    }

    /// Takes over the joint offset `d` (rad) the robot is executing: every sample of the
    /// horizon holds it (at rest), as a reach that had arrived would, and is predicted again.
    /// For a guard that starts (or restarts) while the robot executes a correction an
    /// earlier guard made: its first output continues from what the robot does, and the
    /// hold is released, checked, once nothing it protects is ahead. Returns the samples
    /// changed (0 when `d` is not finite). Allocation-free.
    pub fn adopt_offset(&mut self, d: &Joints) -> usize {
        if !d.iter().all(|x| x.is_finite()) {
            return 0;
        }
        for i in 0..self.len {
            let k = self.k(i);
            self.ring.hold(k, d);
            self.queue_prediction(k, true);
        }
        self.flush_predictions();
        self.len
    }

    /// Takes over the joint offset the robot is executing *in motion*: `offset` is its
    /// position, velocity and acceleration (rad, rad/s, rad/s²; the robot's executed
    /// setpoint minus the plan) at wall time `t_ns` (ns, CLOCK_MONOTONIC). From there the
    /// horizon carries a jerk-limited settle of that offset to rest (within the headroom the
    /// plan leaves, the first of 0.3, 0.2, 0.5 and 0.1 s that Ruckig can place), held after it; the
    /// samples before `t_ns` hold the offset. So a guard that (re)starts while the robot
    /// executes an earlier guard's correction, and cannot learn what that correction was
    /// ([`OnlineGuard::adopt_horizon`]), continues at least from the robot's state itself,
    /// not only its position. The horizon is predicted again and checked like any other.
    /// An offset at rest, or one that cannot be settled, is held as
    /// [`OnlineGuard::adopt_offset`] holds it. Returns the samples changed (0 when the
    /// offset is not finite or there is no horizon). Allocation-free.
    pub fn adopt_state(&mut self, t_ns: u64, offset: &[Joints; 3]) -> usize {
        if !offset.iter().flatten().all(|x| x.is_finite()) || self.len == 0 || self.dt_ns == 0 {
            return 0;
        }
        let (i0, t0) = self.sample_at_or_after(t_ns);
        let settled = self.settle_from(i0, t0, offset);
        for i in 0..self.len {
            let k = self.k(i);
            if !settled || i < i0 {
                self.ring.hold(k, &offset[0]);
            }
            self.queue_prediction(k, true);
        }
        self.flush_predictions();
        self.len
    }

    /// Takes over the corrected horizon the robot is executing, `executing` (an earlier
    /// guard's `Corrected`, on the robot's wall-time grid), for a guard that (re)starts
    /// while the robot executes it: every sample it covers becomes this guard's output (as
    /// if this guard had made the correction), and past its end the offset it ends with is
    /// held (or settled to rest, when it ends moving). `offset` is the robot's offset from
    /// the plan at wall time `t_ns` (as [`OnlineGuard::adopt_state`] takes it): the
    /// horizon is taken only when it agrees with it (within [`ADOPT_AGREE`] rad, rad/s,
    /// rad/s² per joint) — it is what the robot executes — else `adopt_state` is used.
    /// Everything is predicted again and checked like any other horizon. Returns whether
    /// `executing` was taken. Allocation-free.
    pub fn adopt_horizon(
        &mut self,
        executing: &CorrectedRef<'_>,
        t_ns: u64,
        offset: &[Joints; 3],
    ) -> bool {
        if self.len == 0 || self.dt_ns == 0 {
            return false;
        }
        let agrees = self.input_state_at(t_ns).is_some_and(|plan| {
            executing.at(t_ns).is_some_and(|(s, _)| {
                (0..3).all(|d| {
                    (0..DOF).all(|j| {
                        let (o, p) = (s[d][j] - plan[d][j], offset[d][j]);
                        o.is_finite() && (o - p).abs() <= ADOPT_AGREE[d]
                    })
                })
            })
        });
        if !agrees {
            self.adopt_state(t_ns, offset);
            return false;
        }
        let mut last_covered = None;
        for i in 0..self.len {
            let k = self.k(i);
            if let Some((s, _)) = executing.at(self.t_ns(i)) {
                let r = &mut self.ring;
                r.out_q[k] = s[0];
                r.out_dq[k] = s[1];
                r.out_ddq[k] = s[2];
                r.modified[k] = (0..DOF).any(|j| {
                    s[0][j] != r.in_q[k][j] || s[1][j] != r.in_dq[k][j] || s[2][j] != r.in_ddq[k][j]
                });
                last_covered = Some(i);
            } else if last_covered.is_none() {
                // Before the executed horizon (the past): the offset the robot had.
                self.ring.hold(k, &offset[0]);
            }
        }
        let Some(e) = last_covered else {
            self.adopt_state(t_ns, offset);
            return false;
        };
        if e + 1 < self.len {
            let end = self.ring.offset(self.k(e));
            let at_rest = end[1].iter().chain(&end[2]).all(|x| x.abs() <= HOLD_TOL);
            let settled = !at_rest && self.settle_from(e, 0.0, &end);
            if !settled {
                for i in e + 1..self.len {
                    let k = self.k(i);
                    self.ring.hold(k, &end[0]);
                }
            }
        }
        for i in 0..self.len {
            let k = self.k(i);
            self.queue_prediction(k, true);
        }
        self.flush_predictions();
        true
    }

    /// The first horizon sample at or after wall time `t_ns` and how far after `t_ns` it
    /// lies (s, less than a step).
    fn sample_at_or_after(&self, t_ns: u64) -> (usize, f64) {
        let dt = self.dt_ns as f64 * 1e-9;
        let tau = (self.speed.plan_time(t_ns) - self.t_ns(0) as f64) * 1e-9;
        let i0 = if tau <= 0.0 {
            0
        } else {
            (tau / dt - 1e-9).ceil() as usize
        };
        let t0 = (i0 as f64 * dt - tau).clamp(0.0, dt * (1.0 - 1e-9));
        (i0, t0)
    }

    /// Writes a settle of `offset` (its state `t0` s before sample `i0`) to rest into the
    /// outputs from sample `i0` on, held to the horizon's end; whether one could be placed
    /// (nothing changes otherwise). See [`OnlineGuard::adopt_state`].
    fn settle_from(&mut self, i0: usize, t0: f64, offset: &[Joints; 3]) -> bool {
        let [d, v, a] = offset;
        let moving = v.iter().chain(a).any(|x| x.abs() > 1e-9);
        let Some(last) = self.len.checked_sub(1) else {
            return false;
        };
        if !moving || i0 >= last {
            return false;
        }
        let dt = self.dt_ns as f64 * 1e-9;
        for secs in SETTLE_SECS {
            let reach = (i0 + (secs / dt).round() as usize).min(last);
            if reach <= i0 {
                continue;
            }
            let span = t0 + (reach - i0) as f64 * dt;
            // Where the offset's own motion, brought to rest gently over the span, ends.
            let to: Joints =
                std::array::from_fn(|k| d[k] + v[k] * span / 2.0 + a[k] * span * span / 12.0);
            // The settle is added to the plan (the inputs), whatever the outputs hold.
            let n = (last + 1 - i0) * DOF;
            for j in 0..=last - i0 {
                let k = self.k(i0 + j);
                let r = j * DOF..(j + 1) * DOF;
                if let (Some(q), Some(dq), Some(ddq)) = (
                    self.wq.get_mut(r.clone()),
                    self.wdq.get_mut(r.clone()),
                    self.wddq.get_mut(r),
                ) {
                    q.copy_from_slice(&self.ring.in_q[k]);
                    dq.copy_from_slice(&self.ring.in_dq[k]);
                    ddq.copy_from_slice(&self.ring.in_ddq[k]);
                }
            }
            let (Some(wq), Some(wdq), Some(wddq)) = (
                self.wq.get_mut(..n),
                self.wdq.get_mut(..n),
                self.wddq.get_mut(..n),
            ) else {
                return false;
            };
            if self
                .retimer
                .retime_settle(wq, wdq, wddq, 0, reach - i0, t0, offset, &to)
                .is_ok()
            {
                for j in 0..=last - i0 {
                    self.write_back(i0, j);
                }
                return true;
            }
        }
        false
    }

    /// The slow-down in progress or planned, if any.
    pub fn slow_down_event(&self) -> Option<SlowDown> {
        self.speed.event
    }

    /// Queues slot `k`'s output for prediction (and its input's margin with `input`); the
    /// queue is predicted four slots per pass ([`BatchPredictor`]) when it is full and by
    /// [`OnlineGuard::flush_predictions`]. A slot's margins do not depend on which others
    /// share its pass, so incremental and full re-prediction agree bit for bit.
    fn queue_prediction(&mut self, k: usize, input: bool) {
        if let Some(p) = self.pending.get_mut(self.n_pending) {
            *p = (k, input);
            self.n_pending += 1;
        }
        if self.n_pending >= LANES {
            self.flush_predictions();
        }
    }

    /// Predicts the queued slots: each output's margin; each input's margin where asked —
    /// the output's when the slot is not modified, else the input's own (`+∞` for a sample
    /// that cannot be predicted).
    fn flush_predictions(&mut self) {
        let n = self.n_pending.min(LANES);
        self.n_pending = 0;
        let Some(&(k0, _)) = self.pending.first() else {
            return;
        };
        if n == 0 {
            return;
        }
        // Short passes repeat the first slot in the unused lanes.
        let slots: [(usize, bool); LANES] = std::array::from_fn(|l| {
            if l < n {
                self.pending.get(l).copied().unwrap_or((k0, false))
            } else {
                (k0, false)
            }
        });
        let d = self.model.dof;
        let r = &self.ring;
        let out = |(k, _): (usize, bool)| {
            (
                used(d, &r.out_q[k]),
                used(d, &r.out_dq[k]),
                used(d, &r.out_ddq[k]),
            )
        };
        let m = match self.model.batch.wrenches4(slots.map(out)) {
            Ok(w) => self.model.gsfs.margins4_scan(&w, &mut self.scan_out),
            Err(_) => [f64::INFINITY; LANES],
        };
        for (&(k, _), m) in slots.iter().zip(m).take(n) {
            self.ring.margin[k] = m;
        }
        // The inputs of modified slots, in one more pass.
        let mut inputs = [k0; LANES];
        let mut ni = 0;
        for &(k, input) in slots.iter().take(n) {
            if !input {
                continue;
            }
            if self.ring.modified[k] {
                if let Some(x) = inputs.get_mut(ni) {
                    *x = k;
                    ni += 1;
                }
            } else {
                self.ring.in_margin[k] = self.ring.margin[k];
            }
        }
        if ni > 0 {
            let first = inputs[0];
            for x in inputs.iter_mut().skip(ni) {
                *x = first;
            }
            let r = &self.ring;
            let inp = |k: usize| {
                (
                    used(d, &r.in_q[k]),
                    used(d, &r.in_dq[k]),
                    used(d, &r.in_ddq[k]),
                )
            };
            let m = match self.model.batch.wrenches4(inputs.map(inp)) {
                Ok(w) => self.model.gsfs.margins4_scan(&w, &mut self.scan_in),
                Err(_) => [f64::INFINITY; LANES],
            };
            for (&k, m) in inputs.iter().zip(m).take(ni) {
                self.ring.in_margin[k] = m;
            }
        }
    }

    /// Takes a new lookahead: validates it (nothing changes when it is rejected), then
    /// predicts the samples that are new or changed and reuses the rest. A new sample right
    /// after a held offset inherits it; a changed sample keeps the offset it carried — unless
    /// that would take some changed sample outside the robot's limits (a replan under a move
    /// in progress): then every changed sample keeps the output it had, and the difference
    /// to the new plan is an offset released later ([`IngestReport::kept`]).
    /// `now_ns` (ns, CLOCK_MONOTONIC) is the time of the cycle. Allocation-free.
    pub fn ingest(
        &mut self,
        la: &LookaheadRef<'_>,
        now_ns: u64,
    ) -> Result<IngestReport, InputFault> {
        self.ingest_within(la, now_ns, &Unbounded)
    }

    /// [`OnlineGuard::ingest`] within a time budget, as the caller measures it: it predicts at
    /// most as many new or changed samples as half of what is left of `budget` holds (by the
    /// largest a sample has recently cost), and never fewer than reach [`INGEST_FLOOR`]
    /// samples into the lookahead. The horizon then ends before the first sample not taken
    /// ([`IngestReport::postponed`]): everything published is checked, the horizon is
    /// shorter for a few cycles, and the next lookaheads, which bring those samples again,
    /// lengthen it. Taking over a horizon (the first lookahead, or one off the grid) takes it
    /// whole. Allocation-free.
    pub fn ingest_within(
        &mut self,
        la: &LookaheadRef<'_>,
        now_ns: u64,
        budget: &dyn Budget,
    ) -> Result<IngestReport, InputFault> {
        if la.len() > CAPACITY {
            return Err(InputFault::Length {
                len: la.len() as u64,
                capacity: CAPACITY,
            });
        }
        check_shape(la)?;
        let on_grid = la.dt_ns == self.dt_ns
            && la.t0_ns >= self.epoch_ns
            && (la.t0_ns - self.epoch_ns).is_multiple_of(la.dt_ns);
        let epoch = if on_grid { self.epoch_ns } else { la.t0_ns };
        let base = i64::try_from((la.t0_ns - epoch) / la.dt_ns).unwrap_or(i64::MAX / 2);
        // Pass 1, changing nothing: which samples are new or changed, and are those valid?
        // (Cached samples were checked when they arrived.)
        let limits = self.model.chain.limits();
        let mut report = IngestReport::default();
        let mut n_changed = 0;
        let trusted = self.trusted_prefix(la, on_grid, base, &mut report);
        // The horizon occupies the ring from slot idx(base) on, wrapping once: two contiguous
        // runs of slots, compared without index arithmetic per sample.
        let k0 = idx(base);
        let split = la.len().min(SLOTS - k0);
        for (offset, slots) in [(0, k0..k0 + split), (split, 0..la.len() - split)] {
            let r = &self.ring;
            let (Some(abs), Some(cq), Some(cdq), Some(cddq)) = (
                r.abs.get(slots.clone()),
                r.in_q.get(slots.clone()),
                r.in_dq.get(slots.clone()),
                r.in_ddq.get(slots.clone()),
            ) else {
                continue;
            };
            let msg = offset..offset + slots.len();
            let (Some(q), Some(dq), Some(ddq)) = (
                la.q.get(msg.clone()),
                la.dq.get(msg.clone()),
                la.ddq.get(msg),
            ) else {
                continue;
            };
            for (j, (((((a, cq), cdq), cddq), q), (dq, ddq))) in abs
                .iter()
                .zip(cq)
                .zip(cdq)
                .zip(cddq)
                .zip(q)
                .zip(dq.iter().zip(ddq))
                .enumerate()
            {
                let i = offset + j;
                let cached = on_grid && *a == base + i as i64;
                let same = cached
                    && (i < trusted || {
                        report.compared += 1;
                        same_bits(q, cq, dq, cdq, ddq, cddq)
                    });
                if !same {
                    check_joints(limits, i, q, dq, ddq)?;
                    if let Some(c) = self.changed.get_mut(n_changed) {
                        *c = i;
                        n_changed += 1;
                    }
                }
            }
        }
        // A replan under an offset that is moving (a reach or a release in progress) can add
        // up to more than the robot can do: the changed plan plus the offset it carried leaves
        // the limits. Then the checked output of every changed sample stays what it was (the
        // offset absorbs the change: `out − in`), continuous as it was, and the guard brings it
        // to the new plan afterwards by releases, checked like any other move.
        // How many of them this cycle takes: the horizon ends before the first one left.
        let l0 = budget.left_ns();
        let took_over = !on_grid || self.len == 0;
        let cap = if took_over || self.costs.sample.0 <= 0 {
            usize::MAX
        } else {
            usize::try_from(l0 / 2 / self.costs.sample.0).unwrap_or(0)
        };
        let floor = self
            .changed
            .get(..n_changed)
            .map_or(n_changed, |c| c.partition_point(|&i| i < INGEST_FLOOR));
        let taken = n_changed.min(cap.max(floor).max(INGEST_MIN_TAKE));
        let la_len = match self.changed.get(taken) {
            Some(&cut) if taken < n_changed => cut,
            _ => la.len(),
        };
        report.postponed = n_changed - taken;
        // Judged on every changed sample, and kept for the rest of a replan taken in parts:
        // its parts must take the same rule to join up.
        let keep = match self.partial_keep.filter(|_| on_grid) {
            Some(k) => k,
            None => on_grid && self.exceeds_with_offsets(la, base, n_changed),
        };
        let n_changed = taken;
        report.kept = keep;
        // Pass 2: take it.
        self.now_ns = now_ns;
        if !on_grid {
            self.ring.abs.fill(-1);
            self.ring.modified.fill(false);
            self.failed.clear();
            self.phase = Phase::Idle;
            self.release_after = i64::MIN;
            self.reach_check = None;
            self.reach_blocked_to = i64::MIN;
            self.release_from = None;
            self.release_min = 0;
            self.epoch_ns = la.t0_ns;
            self.dt_ns = la.dt_ns;
            self.retimer.set_dt(la.dt_ns as f64 * 1e-9);
        }
        let mut replan_from: Option<i64> = None;
        report.reused = la_len - n_changed;
        // Samples arriving inside a slow-down are checked as executed, four per batched pass.
        let slowing = self.speed.event.is_some();
        let mut arrivals = [0i64; LANES];
        let mut n_arrivals = 0;
        if !self.model.opts.incremental {
            for i in 0..la_len {
                let k = idx(base + i as i64);
                if self.ring.abs[k] == base + i as i64 {
                    self.queue_prediction(k, true);
                }
            }
        }
        for j in 0..n_changed {
            let i = self.changed[j];
            let (Some(q), Some(dq), Some(ddq)) = (la.q.get(i), la.dq.get(i), la.ddq.get(i)) else {
                continue;
            };
            let abs = base + i as i64;
            let k = idx(abs);
            let kp = idx(abs - 1);
            // A changed sample whose output stays (see `keep` above).
            if keep && self.ring.holds(k, abs) {
                report.replanned += 1;
                replan_from.get_or_insert(abs);
                let r = &mut self.ring;
                (r.in_q[k], r.in_dq[k], r.in_ddq[k]) = (*q, *dq, *ddq);
                r.modified[k] = !same_bits(q, &r.out_q[k], dq, &r.out_dq[k], ddq, &r.out_ddq[k]);
                self.queue_prediction(k, true);
                if slowing {
                    self.queue_arrival(&mut arrivals, &mut n_arrivals, abs, now_ns);
                }
                report.predicted += 1;
                continue;
            }
            // The offset this sample carries on: its own (a replan), or the hold of the
            // sample before it (a new sample at the horizon's end).
            let offset = if self.ring.holds(k, abs) {
                report.replanned += 1;
                replan_from.get_or_insert(abs);
                self.ring.modified[k].then(|| self.ring.offset(k))
            } else if self.ring.holds(kp, abs - 1) && self.ring.modified[kp] {
                Some([self.ring.offset(kp)[0], [0.0; DOF], [0.0; DOF]])
            } else {
                None
            };
            let r = &mut self.ring;
            r.abs[k] = abs;
            (r.in_q[k], r.in_dq[k], r.in_ddq[k]) = (*q, *dq, *ddq);
            match offset {
                Some([d, dd, ddd]) => {
                    let add =
                        |x: &Joints, o: &Joints| -> Joints { std::array::from_fn(|j| x[j] + o[j]) };
                    r.out_q[k] = add(q, &d);
                    r.out_dq[k] = add(dq, &dd);
                    r.out_ddq[k] = add(ddq, &ddd);
                    r.modified[k] = true;
                }
                None => r.revert(k),
            }
            self.queue_prediction(k, true);
            if slowing {
                self.queue_arrival(&mut arrivals, &mut n_arrivals, abs, now_ns);
            }
            report.predicted += 1;
        }
        self.check_arrivals(&arrivals, n_arrivals, now_ns);
        self.flush_predictions();
        // Measured on ingests large enough for the per-sample cost to dominate; smaller ones
        // that it held back let the estimate decay, so that one slow measure (a preemption)
        // does not keep the horizon short for long.
        if n_changed >= INGEST_MEASURED {
            let per = l0.saturating_sub(budget.left_ns()) / n_changed as i64;
            self.costs.sample.record(per);
        } else if report.postponed > 0 {
            self.costs.sample.record(0);
        }
        self.base = base;
        self.len = la_len;
        self.partial = report.postponed > 0;
        self.partial_keep = self.partial.then_some(keep);
        self.revision = la.revision.map(|r| r.number);
        self.failed.expire(base);
        if let Some(from) = replan_from {
            // A reorientation in progress or found is of two samples: searched afresh when a
            // replan changed them (and, as before the work budget, when the one found is not
            // yet being reached: its reach would be tried next cycle anyway).
            let keep = match self.phase {
                Phase::Reorienting => self
                    .reorienting
                    .is_some_and(|r| self.outputs_are(&r.from, r.k_abs)),
                Phase::Targeted(t) => self.reaching.is_some() && self.outputs_are(&t.from, t.k_abs),
                _ => true,
            };
            if !keep {
                self.phase = Phase::Idle;
                self.reaching = None;
                self.reorienting = None;
            }
            self.failed.drop_from(from);
        }
        Ok(report)
    }

    /// Whether the outputs a reorientation of absolute sample `k_abs` depends on are still
    /// `from` ([`Reorienting::from`]), bit for bit.
    fn outputs_are(&self, from: &[Joints; 4], k_abs: i64) -> bool {
        let (kp, k) = (idx(k_abs - 1), idx(k_abs));
        let r = &self.ring;
        r.holds(kp, k_abs - 1)
            && r.holds(k, k_abs)
            && same_bits(
                &from[0],
                &r.out_q[kp],
                &from[1],
                &r.out_q[k],
                &from[2],
                &r.out_dq[k],
            )
            && from[3]
                .iter()
                .zip(&r.out_ddq[k])
                .all(|(a, b)| a.to_bits() == b.to_bits())
    }

    /// Adds `abs` to the arrivals waiting for their check under the slow-down, checking the
    /// four when full.
    fn queue_arrival(&mut self, buf: &mut [i64; LANES], n: &mut usize, abs: i64, now_ns: u64) {
        if let Some(slot) = buf.get_mut(*n) {
            *slot = abs;
            *n += 1;
        }
        if *n >= LANES {
            self.check_arrivals(buf, *n, now_ns);
            *n = 0;
        }
    }

    /// Whether a changed sample of `la` (the first `n_changed` of `self.changed`) that the ring
    /// holds with an offset would leave the robot's limits with that offset added.
    fn exceeds_with_offsets(&self, la: &LookaheadRef<'_>, base: i64, n_changed: usize) -> bool {
        let limits = self.model.chain.limits();
        self.changed.iter().take(n_changed).any(|&i| {
            let abs = base + i as i64;
            let k = idx(abs);
            if !(self.ring.holds(k, abs) && self.ring.modified[k]) {
                return false;
            }
            let (Some(q), Some(dq), Some(ddq)) = (la.q.get(i), la.dq.get(i), la.ddq.get(i)) else {
                return false;
            };
            let [d, dd, ddd] = self.ring.offset(k);
            let add = |x: &Joints, o: &Joints| -> Joints { std::array::from_fn(|j| x[j] + o[j]) };
            check_joints(limits, i, &add(q, &d), &add(dq, &dd), &add(ddq, &ddd)).is_err()
        })
    }

    /// How many leading samples of `la` the planner's [`Revision`](super::Revision) vouches for, so
    /// that they need no comparison: none without one, off the grid, or unless its number is the
    /// last taken one's (all) or one more (those before `changed_from`); never past the last taken
    /// horizon's end (samples cached from earlier, longer horizons are compared). The first and the
    /// last vouched-for samples are compared anyway; if either differs the account is refused
    /// (`report.revision_refused`) and none is trusted.
    fn trusted_prefix(
        &self,
        la: &LookaheadRef<'_>,
        on_grid: bool,
        base: i64,
        report: &mut IngestReport,
    ) -> usize {
        let (true, Some(last), Some(rev)) = (on_grid, self.revision, la.revision) else {
            return 0;
        };
        let vouched = if rev.number == last {
            la.len()
        } else if Some(rev.number) == last.checked_add(1) {
            (rev.changed_from as usize).min(la.len())
        } else {
            return 0;
        };
        let held = usize::try_from(self.base.saturating_add(self.len as i64) - base).unwrap_or(0);
        let n = vouched.min(held);
        if n == 0 {
            return 0;
        }
        let r = &self.ring;
        // (One comparison when they are the same sample.)
        for i in [0, n - 1].into_iter().take(if n > 1 { 2 } else { 1 }) {
            let abs = base + i as i64;
            let k = idx(abs);
            let (Some(q), Some(dq), Some(ddq), Some(cq), Some(cdq), Some(cddq)) = (
                la.q.get(i),
                la.dq.get(i),
                la.ddq.get(i),
                r.in_q.get(k),
                r.in_dq.get(k),
                r.in_ddq.get(k),
            ) else {
                return 0;
            };
            report.compared += 1;
            if !(r.holds(k, abs) && same_bits(q, cq, dq, cdq, ddq, cddq)) {
                report.revision_refused = true;
                return 0;
            }
        }
        n
    }

    /// The first unsafe run at or after `from` that has not failed before; sets `unresolved`
    /// for each failed one passed over.
    fn first_open_run(
        &self,
        from: usize,
        safety: f64,
        unresolved: &mut bool,
    ) -> Option<(usize, usize, usize)> {
        let mut from = from;
        while let Some((run_start, k, run_end)) =
            first_unsafe(|i| self.margin_at(i), from, self.len, safety)
        {
            // A run is known by its start: its end and worst sample move while it grows
            // at the horizon's end.
            let start = self.base + run_start as i64;
            if self.slowed.covers(start) {
                from = run_end + 1; // a slow-down takes care of it
                continue;
            }
            if !self.failed.covers(start) {
                return Some((run_start, k, run_end));
            }
            *unresolved = true;
            from = run_end + 1;
        }
        None
    }

    /// Runs the correction part of a cycle at time `now_ns` (ns, CLOCK_MONOTONIC): one step
    /// of the scheduler past the commit window, then a summary of the horizon; every piece
    /// of the step's work runs in this call ([`OnlineGuard::step_within`] with no budget).
    /// Allocation-free.
    pub fn step(&mut self, now_ns: u64) -> CycleReport {
        self.step_within(now_ns, &Unbounded)
    }

    /// [`OnlineGuard::step`] within a time budget, as the caller measures it: a piece of
    /// correction work (a reorientation's LM start or its IK, a reach, a release, planning a
    /// slow-down) is started only when what is left of `budget` holds it, by the largest
    /// that piece has recently cost; otherwise the cycle defers it ([`Work::Deferred`]) and
    /// the next cycle starts it, budget or not, so that work always advances. A reorientation
    /// runs as many LM starts per cycle as fit (at least one) and goes on next cycle from the
    /// next start. Meanwhile the output is the horizon as last checked: nothing unchecked is
    /// published. Allocation-free.
    pub fn step_within(&mut self, now_ns: u64, budget: &dyn Budget) -> CycleReport {
        let mut report = CycleReport {
            work: Work::None,
            state: HorizonState::Ok,
            worst_margin: f64::NEG_INFINITY,
            first_violation_ns: None,
            corrections: 0,
            last_correction: None,
        };
        if self.len == 0 {
            return report;
        }
        let safety = self.model.opts.guard.reorient.safety;
        self.now_ns = now_ns;
        if self.speed.event.is_some_and(|e| e.end_ns() < now_ns) {
            self.speed.settle(now_ns);
            self.slow_worst = f64::NEG_INFINITY;
            self.slow_cap = 1.0;
        }
        let free = self.first_free(now_ns);
        let mut unresolved = false;
        // While a replan is taken in parts only a reorientation's search goes on (it writes
        // nothing) and a slow-down's check (it reads): the rest waits for the whole horizon.
        if self.partial && !matches!(self.phase, Phase::Reorienting | Phase::SlowCheck { .. }) {
            report.work = Work::Deferred;
            return self.summarise(report, free, unresolved);
        }
        let may_defer = !self.deferred;
        self.deferred = false;
        macro_rules! defer_unless_fits {
            ($cost:expr) => {
                if may_defer && !$cost.fits(budget) {
                    self.deferred = true;
                    self.total_deferred += 1;
                    report.work = Work::Deferred;
                    return self.summarise(report, free, unresolved);
                }
            };
        }
        match self.phase {
            Phase::Reorienting => {
                defer_unless_fits!(self.costs.start);
                self.phase = Phase::Idle;
                let Some(r) = self.reorienting.take() else {
                    return self.summarise(report, free, unresolved);
                };
                report.work = Work::Reorient;
                if r.k_abs - self.base <= free as i64 {
                    // Too late for a reach now: as when none is found.
                    self.reorientation_failed(&r);
                } else {
                    self.go_on_reorienting(r, budget);
                }
            }
            Phase::SlowPlan {
                run_start,
                k,
                run_end,
            } => {
                defer_unless_fits!(self.costs.apply);
                let l0 = budget.left_ns();
                self.phase = Phase::Idle;
                report.work = Work::Apply;
                let base = self.base;
                let rel = |abs: i64| usize::try_from(abs - base).ok();
                let planned = match (rel(run_start), rel(k), rel(run_end)) {
                    (Some(run_start), Some(k), Some(run_end))
                        if run_start >= free && run_end < self.len =>
                    {
                        self.try_slow(now_ns, run_start, k, run_end, &mut report)
                    }
                    _ => false,
                };
                if !planned && let (Some(run_start), Some(run_end)) = (rel(run_start), rel(run_end))
                {
                    self.fail(run_start, run_end);
                    unresolved = true;
                }
                self.costs.apply.record(l0.saturating_sub(budget.left_ns()));
            }
            Phase::SlowCheck { next, end, worst } => {
                report.work = Work::Repredict;
                // A quarter as many as a re-prediction: each also maps its plan time to the
                // robot's, and the cycle writes a time-scaled output.
                let per = (self.model.opts.repredict_per_cycle / 4).max(1) as i64;
                let stop = end.min(next + per - 1);
                let mut worst = worst;
                let mut batch = [0i64; LANES];
                let mut n = 0;
                for abs in next..=stop {
                    if self.ring.holds(idx(abs), abs)
                        && let Some(slot) = batch.get_mut(n)
                    {
                        *slot = abs;
                        n += 1;
                    }
                    if n == LANES || (abs == stop && n > 0) {
                        let m = self.scaled_margins4(&batch, n);
                        worst = m.iter().take(n).fold(worst, |w, &m| w.max(m));
                        n = 0;
                    }
                }
                if stop < end {
                    self.phase = Phase::SlowCheck {
                        next: stop + 1,
                        end,
                        worst,
                    };
                } else {
                    self.phase = Phase::Idle;
                    self.slow_worst = worst;
                    let limit = now_ns.saturating_add(self.model.opts.commit_ns);
                    if worst > -safety
                        && let Some(e) = self.speed.event
                        && e.start_ns > limit
                    {
                        // Not slow enough, and not yet begun: planned again, slower.
                        self.speed.event = None;
                        self.slow_cap = e.s_min;
                        self.slowed.clear();
                        self.slow_worst = f64::NEG_INFINITY;
                    }
                }
            }
            Phase::Repredict { lo, hi, release } => {
                report.work = Work::Repredict;
                let end = hi.min(lo + self.model.opts.repredict_per_cycle.max(1) as i64 - 1);
                for abs in lo..=end {
                    let k = idx(abs);
                    if self.ring.holds(k, abs) {
                        self.queue_prediction(k, false);
                    }
                }
                self.flush_predictions();
                self.phase = if end < hi {
                    Phase::Repredict {
                        lo: end + 1,
                        hi,
                        release,
                    }
                } else {
                    Phase::Idle
                };
                if self.phase == Phase::Idle
                    && let Some(rel) = release
                {
                    report.last_correction = self.check_release(&rel, free, safety);
                }
                // A reorientation from the plan is judged on each chunk as it is re-predicted
                // (its move is in the first), so that it can still be undone when it starts
                // near the commit window.
                if let Some(start) = self.reach_check {
                    if let Some(c) = self.check_reach(start, free, end) {
                        self.reach_check = None;
                        report.last_correction = Some(c);
                    } else if self.phase == Phase::Idle {
                        self.reach_check = None;
                    }
                }
            }
            Phase::Targeted(target) => {
                // (Its first piece: one Ruckig move, or what follows the one found.)
                defer_unless_fits!(if self.reaching.is_some_and(|(_, s)| s.found.is_some()) {
                    self.costs.post
                } else {
                    self.costs.ruckig
                });
                self.phase = Phase::Idle;
                report.work = Work::Apply;
                let base = self.base;
                let search = self
                    .reaching
                    .take()
                    .filter(|(k, _)| *k == target.k_abs)
                    .map_or_else(ReachSearch::default, |(_, s)| s);
                if let Some((run_start, _, run_end)) =
                    self.first_open_run(free, safety, &mut unresolved)
                    && base + run_start as i64 <= target.k_abs
                    && target.k_abs <= base + run_end as i64
                {
                    match self.reach_within(free, run_start, &target, search, budget) {
                        Reached::Later(search) => {
                            self.reaching = Some((target.k_abs, search));
                            self.phase = Phase::Targeted(target);
                        }
                        Reached::Done(window_ns) => {
                            report.corrections = 1;
                            self.total_corrections += 1;
                            report.last_correction = Some(OnlineCorrection {
                                kind: CorrectionKind::Reach,
                                t_ns: self.t_abs(target.k_abs),
                                angle_deg: target.angle_deg,
                                margin_before: target.margin_before,
                                margin_after: target.margin_after,
                                window_ns,
                            });
                        }
                        Reached::None => {
                            self.slow_next(run_start, target.k_abs - base, run_end);
                        }
                    }
                }
                // Otherwise the run moved since it was targeted: targeted afresh next cycle.
            }
            Phase::Idle => {
                if self.extend_slow(now_ns, safety) {
                    report.work = Work::Repredict;
                    return self.summarise(report, free, unresolved);
                }
                let run = self.first_open_run(free, safety, &mut unresolved);
                // A run where the plan is safe and the output is not is the held offset's
                // doing: releasing it before the run is the cure, not another reach —
                // unless the run is too near for a release to be placed first. So is a run
                // the hold makes worse (by more than `safety`) than the plan's own: after
                // the release the plan's run is corrected from zero offset, a smaller move
                // than one that first undoes the hold.
                let urgent_within = (self.model.opts.guard.retime.half_window
                    / (self.dt_ns.max(1) as f64 * 1e-9))
                    .round() as usize;
                let held_at_end = self.ring.modified[self.k(self.len - 1)];
                let induced = run.is_some_and(|(run_start, k, _)| {
                    let kk = self.k(k);
                    held_at_end
                        && self.ring.modified[kk]
                        && (self.ring.in_margin[kk] <= -safety
                            || self.ring.margin[kk] > self.ring.in_margin[kk] + safety)
                        && run_start > free + urgent_within
                });
                if induced {
                    // Released when it can be; else waits for the horizon to make room
                    // (until the run becomes urgent and is corrected like any other).
                    defer_unless_fits!(self.costs.release);
                    if let Some(c) = self.measured_release(free, budget) {
                        report.work = Work::Release;
                        report.last_correction = Some(c);
                    }
                } else if let Some((run_start, k, run_end)) = run
                    && (run_end + 1 < self.len
                        || run_start <= free + self.samples(self.model.opts.wait_s))
                {
                    // A run still growing at the horizon's end waits for its end while
                    // its start is more than `wait_s` past the commit window.
                    defer_unless_fits!(Cost(self.costs.begin.0.saturating_add(self.costs.start.0)));
                    report.work = Work::Reorient;
                    let blocked = self.base + run_start as i64 <= self.reach_blocked_to;
                    let l0 = budget.left_ns();
                    let begun = if blocked {
                        None
                    } else {
                        self.begin_target(free, k, (run_start, run_end))
                    };
                    self.costs.begin.record(l0.saturating_sub(budget.left_ns()));
                    match begun {
                        Some(r) => self.go_on_reorienting(r, budget),
                        None => self.slow_next(run_start, k as i64, run_end),
                    }
                } else if run.is_none() {
                    defer_unless_fits!(self.costs.release);
                    if let Some(c) = self.measured_release(free, budget) {
                        report.work = Work::Release;
                        report.last_correction = Some(c);
                    }
                }
            }
        }
        self.summarise(report, free, unresolved)
    }

    /// Goes on with reorientation `r` within `budget`: its target found (the reach comes
    /// next cycle), none (slowed down or failed, as a run no reorientation reaches), or more
    /// to do next cycle.
    fn go_on_reorienting(&mut self, mut r: Reorienting, budget: &dyn Budget) {
        match self.continue_target(&mut r, budget) {
            Some(Some(t)) => self.phase = Phase::Targeted(t),
            Some(None) => self.reorientation_failed(&r),
            None => {
                self.reorienting = Some(r);
                self.phase = Phase::Reorienting;
            }
        }
    }

    /// No reorientation for `r`'s run: it is slowed down, or failed.
    fn reorientation_failed(&mut self, r: &Reorienting) {
        let rel = |abs: i64| usize::try_from(abs - self.base).unwrap_or(0);
        let (run_start, run_end) = (rel(r.run_start), rel(r.run_end));
        if run_end < self.len {
            self.slow_next(run_start, r.k_abs - self.base, run_end);
        }
    }

    /// [`OnlineGuard::release`], its cost measured against `budget`.
    fn measured_release(&mut self, free: usize, budget: &dyn Budget) -> Option<OnlineCorrection> {
        let l0 = budget.left_ns();
        let c = self.release(free);
        self.costs
            .release
            .record(l0.saturating_sub(budget.left_ns()));
        c
    }

    /// The horizon's state after a cycle's work: margins, first violation, state.
    fn summarise(&self, mut report: CycleReport, free: usize, unresolved: bool) -> CycleReport {
        let safety = self.model.opts.guard.reorient.safety;
        let mut unresolved = unresolved;
        let mut modified = self.speed.event.is_some();
        let any_slowed = !self.slowed.is_empty();
        for i in 0..self.len {
            let k = self.k(i);
            modified |= self.ring.modified[k];
            let abs = self.base + i as i64;
            if self.is_dirty(abs) || (any_slowed && self.slowed.covers(abs)) {
                continue; // not known until re-predicted; or checked as slowed down
            }
            let m = self.ring.margin[k];
            if m > report.worst_margin {
                report.worst_margin = m;
            }
            if m > 0.0 && report.first_violation_ns.is_none() {
                report.first_violation_ns = Some(self.t_ns(i));
            }
            if i < free && m > -safety {
                unresolved = true;
            }
        }
        if self.speed.event.is_some() {
            report.worst_margin = report.worst_margin.max(self.slow_worst);
            unresolved |= self.slow_worst > -safety;
        }
        report.state = if unresolved {
            HorizonState::Unresolved
        } else if modified {
            HorizonState::Corrected
        } else {
            HorizonState::Ok
        };
        report
    }

    /// Remembers that the run `run_start..=run_end` could not be corrected.
    fn fail(&mut self, run_start: usize, run_end: usize) {
        self.failed.push(Span {
            start: self.base + run_start as i64,
            end: self.base + run_end as i64,
        });
    }
}
