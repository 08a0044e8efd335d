//! The online guard: the offline guard's steps (predict, find the first violation, reorient,
//! IK, jerk-limited re-timing) run incrementally on a sliding lookahead, one cycle at a time,
//! in buffers allocated once by [`OnlineGuard::new`].

use crate::dynamics::GraspedObject;
use crate::grasp::{Gsfs, MarginScan};
use crate::guard::correction::{first_unsafe, joint_target, window_halves};
use crate::guard::plan::{GuardError, GuardOptions};
use crate::guard::reorient::{ReorientSearch, Reorientation};
use crate::guard::retime::{Infeasibility, RetimeError, Retimer};
use crate::online::budget::{Budget, Cost, Unbounded};
use crate::online::follow::CorrectedRef;
use crate::online::input::{DOF, InputFault, Joints, LookaheadRef, check_joints, check_shape};
use crate::online::model::GuardModel;
use crate::online::ring::{CAPACITY, Ring, SLOTS, copy_ring, idx, same_bits};
use crate::online::speed::{Deeper, SlowDown, SpeedProfile};
use crate::predict::LANES;
use crate::robot::ik::IkSolver;
use crate::robot::{Chain, ChainData};
use crate::spatial::Pose;
use crate::trajectory::hermite5_joints;
use std::sync::Arc;

mod adopt;
mod deepen;
mod harm;
mod ingest;
mod options;
mod output;
mod reach;
mod release;
mod report;
mod schedule;
mod slow;
mod state;
mod swap;

use harm::Stacked;
pub use options::{ONLINE_LM_STARTS, OnlineOptions};
pub use report::{CorrectionKind, CycleReport, HorizonState, IngestReport, OnlineCorrection, Work};
use state::*;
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

/// How far either side of its worst sample a run a deeper slow-down level takes on is
/// followed (samples).
const DEEPEN_SCAN: i64 = 300;

/// How long before its ramp must begin a deeper slow-down level is decided (ns): before,
/// the slipping samples noted wait for later replans. (In the replanning campaign 10 and
/// 50 ms left 2 runs less safe than unguarded, 100 ms 1, 150–500 ms none; 200 ms left the
/// fewest unclean.)
const DEEPEN_LEAD_NS: f64 = 200e6;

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
    /// The last taken lookahead's [`Revision`](crate::online::Revision) number, if it had one.
    revision: Option<u64>,
    /// Runs where a correction failed (not retried until their input changes).
    failed: Spans,
    phase: Phase,
    /// Reorientations of the plan being judged against it (do no harm).
    plan_reach: PlanReach,
    /// A reach made on top of earlier corrections being judged against the outputs it
    /// changed (do no harm).
    stacked: Stacked,
    /// Corrections undone this cycle because a run no correction reaches was made worse by
    /// them than the plan ([`OnlineGuard::undo_harm_to`]), for the cycle's report.
    undone: Option<OnlineCorrection>,
    /// Where the next release of a held offset may go.
    releasing: Releasing,
    /// Slow-downs: the runs they take care of and the limits on the next.
    slow: Slowing,
    /// What was done since start (kept by [`OnlineGuard::reset`]).
    totals: Totals,
    /// The speed profile (the lag behind the plan clock).
    speed: SpeedProfile,
    /// The time of the last cycle (ns, wall time; 0 before the first).
    now_ns: u64,
    /// The pieces of correction work, as the cycles' budgets measured them.
    costs: Costs,
    /// The reorientation in progress ([`Phase::Reorienting`]).
    reorienting: Option<Reorienting>,
    /// The reach in progress ([`Phase::Targeted`]): its target's sample and its search.
    reaching: Option<(i64, ReachSearch)>,
    /// The last cycle deferred its work for want of budget (the next one does it anyway).
    deferred: bool,
    /// The last ingest took a replan in part ([`IngestReport::postponed`]): the horizon ends
    /// early, and nothing is written to it (a correction written now would stop at its end)
    /// until the rest is in.
    partial: bool,
    /// The replan taken in parts keeps its changed samples' outputs
    /// ([`IngestReport::kept`]), decided on all of them with its first part.
    partial_keep: Option<bool>,
    /// The grasp revision in force ([`OnlineGuard::swap_grasp`]; 0: the model it was built with).
    grasp_revision: u64,
    /// The time-scaled output samples of the last cycles ([`output::MappedMemo`]).
    mapped: std::cell::RefCell<output::MappedMemo>,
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
            phase: Phase::Idle,
            plan_reach: PlanReach::new(),
            stacked: Stacked::new(),
            undone: None,
            releasing: Releasing::new(),
            slow: Slowing::new(),
            totals: Totals::default(),
            speed: SpeedProfile::default(),
            now_ns: 0,
            costs: Costs::default(),
            reorienting: None,
            reaching: None,
            deferred: false,
            partial: false,
            partial_keep: None,
            grasp_revision: 0,
            mapped: std::cell::RefCell::new(output::MappedMemo::new()),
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
        self.totals.corrections
    }

    /// Releases of held offsets made since start (reverted ones included).
    pub fn total_releases(&self) -> u64 {
        self.totals.releases
    }

    /// Slow-downs planned since start (replanned slower ones included).
    pub fn total_slowdowns(&self) -> u64 {
        self.totals.slowdowns
    }

    /// Cycles whose budget deferred their correction work to the next cycle
    /// ([`Work::Deferred`]; 0 with [`OnlineGuard::step`]).
    pub fn total_deferred(&self) -> u64 {
        self.totals.deferred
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
        self.forget_horizon();
        self.slow = Slowing::new();
        self.releasing.wait = 0;
        self.deferred = false;
        self.partial = false;
        self.partial_keep = None;
        self.speed = SpeedProfile::default();
        self.base = 0;
        self.len = 0;
        self.revision = None;
        self.now_ns = 0;
    }

    /// Cancels the scheduler's work in progress: the phase back to `Idle`, for a replan that
    /// changed what that work depends on, a grasp swap, a new time grid. Every transition of
    /// the scheduler's own is made in one place, [`OnlineGuard::step_within`], from what its
    /// phase's handler returns.
    pub(super) fn cancel_work(&mut self) {
        self.phase = Phase::Idle;
        self.stacked.active = false;
    }

    /// Forgets what is tied to the horizon's samples: the ring's samples, failed runs, the
    /// scheduler's phase, the judged reaches and where releases go. For a new time grid (an
    /// off-grid lookahead keeps the slow-down, its lag and the release timer) and by
    /// [`OnlineGuard::reset`] (which forgets those too).
    pub(super) fn forget_horizon(&mut self) {
        self.ring.abs.fill(-1);
        self.ring.modified.fill(false);
        self.failed.clear();
        self.cancel_work();
        self.plan_reach = PlanReach::new();
        self.releasing.forget_placement();
    }

    /// The slow-down in progress or planned, if any.
    pub fn slow_down_event(&self) -> Option<SlowDown> {
        self.speed.event
    }
}
