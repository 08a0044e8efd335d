//! One guard cycle, independent of the transport: the newest joint state and lookahead in,
//! `Corrected` and `Status` out. Checks every received field (version, `len`, sequence and
//! time per publisher, then the values through the core), tracks staleness, and decides what
//! the corrected stream carries. The 1 kHz loop ([`crate::sidecar`]) feeds it from shared
//! memory; tests feed it from plain memory. Allocation-free, lock-free, panic-free.
//!
//! Failure behaviour: whatever the input, the horizon the guard holds — the last accepted
//! plan with its corrections — goes on being checked, corrected and published on the robot's
//! clock as long as any of it is ahead, and nothing inside the commit window changes, so a
//! robot that executes the newest `Corrected` never sees a step from a fault. What each fault
//! writes to `Status` and `Corrected` (`BAD_INPUT`, `STALE_INPUT`, `UNRESOLVED`, `CORRECTED`,
//! `OK`) is the failure table of `docs/online.md` ("Failure behaviour"), the one source of
//! it; a starting guard that finds the robot off its plan waits at most
//! [`ADOPT_WAIT_CYCLES`] for the horizon the robot executes.
//!
//! Sequence and time: per service, one publisher is followed (by its iceoryx2 id). A second
//! one is rejected until the followed one has been silent for `stale_cycles` cycles; then it
//! is followed (a restarted robot or planner is picked up that way). `seq` must increase and
//! the time must not go back. A forward jump larger than the allowances
//! ([`CycleConfig::max_seq_jump`], [`CycleConfig::max_time_jump_ns`]) is reported once (one
//! rejection) and followed once [`CycleConfig::jump_confirm`] messages in a row have
//! continued from it (those are not taken, so the cycles say `BAD_INPUT`, but not recorded
//! again); a message that continues from before the jump ends it as a glitch. A joint
//! state's time moves the guard's clock by at most two cycles.
//!
//! A one-sample lookahead is a hold (velocity and acceleration zero): the guard holds that
//! pose past its commit window.

use slipguard::online::{
    Budget, CorrectedRef, Cost, CycleReport, GraspSwap, HorizonState, InputFault, Joints,
    LookaheadRef, OnlineCorrection, OnlineGuard, Revision, SwapError, SwapReport, Unbounded,
    check_corrected, check_joints,
};

use crate::grasp::{Built, GraspEvent, GraspFault, GraspLog, GraspOutcome};
use crate::kept::Kept;
use crate::messages::{Corrected, DOF, H, JointState, Lookahead, Status, VERSION, flags, state};

mod adopt;
mod config;
mod grasp;
mod run;
mod take;
mod track;

use config::Deadline;
pub use config::{CycleConfig, MEASURED_BUDGET_US};
use track::*;

/// Which input a fault came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Source {
    /// `PREFIX/joint_state`.
    JointState,
    /// `PREFIX/lookahead`.
    Lookahead,
}

/// A rejected message: when, from where, and why.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rejection {
    /// Cycle number.
    pub cycle: u64,
    /// Which service.
    pub source: Source,
    /// Its sequence number.
    pub seq: u64,
    /// Why.
    pub fault: InputFault,
}

/// The inputs of one cycle: the newest message of each service, if one arrived, with its
/// publisher's id.
#[derive(Debug, Clone, Copy)]
pub struct CycleInput<'a> {
    /// The sidecar's clock at this cycle (ns, CLOCK_MONOTONIC). It paces the cycle; the
    /// guard's "now" is the robot's, from its joint state (see [`GuardCycle::run`]).
    pub now_ns: u64,
    /// The newest joint state and its publisher.
    pub joint_state: Option<(&'a JointState, u128)>,
    /// The newest lookahead and its publisher.
    pub lookahead: Option<(&'a Lookahead, u128)>,
    /// The newest horizon the robot reports executing (`PREFIX/executing`), read only by a
    /// starting guard.
    pub executing: Option<&'a Corrected>,
}

/// What a cycle decided.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleOutcome {
    /// The state written.
    pub state: u32,
    /// Whether `Corrected` was written (there is a horizon to pass on).
    pub corrected: bool,
    /// The core's report, when the guard ran.
    pub report: Option<CycleReport>,
}

/// The robot's deviation from the plan (rad, any joint) above which a starting guard takes
/// it over as an offset ([`GuardCycle::adopted_offset`]); below, it is tracking error.
pub const ADOPT_TOL: f64 = 1e-3;

/// The robot's velocity deviation from the plan (rad/s, any joint) above which a starting
/// guard takes its offset over even when the position is still within [`ADOPT_TOL`] (a
/// correction that has just begun to move).
pub const ADOPT_TOL_DQ: f64 = 1e-2;

/// Cycles a starting guard waits for the robot's executed horizon (`PREFIX/executing`,
/// which the robot side publishes every [`crate::robot_side::EXECUTING_EVERY_TICKS`] ticks)
/// before it settles the robot's offset from its joint state alone.
pub const ADOPT_WAIT_CYCLES: u64 = 30;

/// How a starting guard took the robot's offset over.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Adoption {
    /// The horizon the robot executes (an earlier guard's correction), from
    /// `PREFIX/executing`.
    ExecutedHorizon,
    /// The robot's offset state (position, velocity, acceleration) from its joint state,
    /// settled to rest.
    RobotState,
}

/// The samples of a `Corrected` (its `len` bounded by the capacity).
pub fn corrected_view(c: &Corrected) -> Option<CorrectedRef<'_>> {
    let n = (c.len as usize).min(H);
    Some(CorrectedRef {
        t0_ns: c.t0_ns,
        dt_ns: c.dt_ns,
        q: c.q.get(..n)?,
        dq: c.dq.get(..n)?,
        ddq: c.ddq.get(..n)?,
        flags: c.flags.get(..n)?,
    })
}

/// Rejections kept for the exit report (the newest overwrite the oldest).
pub const REJECTIONS_KEPT: usize = 64;

/// The largest difference (rad, any joint) between a joint state's setpoint and the sample
/// the guard had published for its tick that is not counted in
/// [`Status::off_stream_ticks`]: a robot that executes the guard's samples reports them
/// exactly (they are copied, not recomputed).
pub const OFF_STREAM_TOL: f64 = 1e-6;

/// How many ticks after the robot's next tick a lookahead's sample 0 may move on the robot's
/// clock before it counts in [`Status::off_clock_lookaheads`] (20, a stale input's cycles):
/// the robot reckons the plan time from the lag of the newest `Corrected` it holds, older
/// than the guard's by as many cycles as the guard was late, while a slow-down makes the lag
/// grow by up to a tick a tick; and a robot catching up after a stall may publish several
/// ticks between the guard's reads of its joint state and its lookahead. With 4 ticks,
/// conforming robots were counted 1–3 times a run on a loaded machine. (A plan that starts
/// later, sent before it starts, keeps its sample 0 where it is and is not counted.)
pub const OFF_CLOCK_TICKS: u64 = 20;

/// Ticks of published samples kept to compare with the robot's joint states (the first
/// [`STREAM_SAMPLES`] samples of every `Corrected`, by robot time).
const STREAM_KEPT: usize = 128;
/// Samples of each `Corrected` kept (from its first).
const STREAM_SAMPLES: usize = 64;

/// A published sample: its robot time (ns) and positions (rad).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Published {
    t_ns: u64,
    q: Joints,
}

/// The guard's contract checks of the robot (see [`Status::skipped_ticks`],
/// [`Status::off_clock_lookaheads`], [`Status::off_stream_ticks`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Breaches {
    /// Robot ticks without a joint state.
    pub skipped_ticks: u64,
    /// Lookaheads that do not cover the robot's next tick on its clock.
    pub off_clock_lookaheads: u64,
    /// Joint states whose setpoint is not the guard's published sample for their tick.
    pub off_stream_ticks: u64,
}

/// The guard cycle. See the module documentation.
#[derive(Debug)]
pub struct GuardCycle {
    guard: OnlineGuard,
    cfg: CycleConfig,
    /// What writing the output has recently cost (ns; held back from the work budget).
    output_cost: Cost,
    /// Cycles whose budget took a lookahead's changes in parts.
    partial_ingests: u64,
    js: Track,
    la: Track,
    cycle: u64,
    status_seq: u64,
    corrected_seq: u64,
    rejected: u64,
    last_cycle_ns: u64,
    max_cycle_ns: u64,
    overruns: u64,
    robot_now_ns: u64,
    /// The guard's clock at the last cycle (ns, the robot's clock once a joint state has
    /// been accepted; it never goes back while one robot is followed).
    clock_ns: u64,
    /// The last accepted joint state: positions (rad), velocities (rad/s), accelerations
    /// (rad/s²).
    robot_q: Joints,
    robot_dq: Joints,
    robot_ddq: Joints,
    /// Whether the robot's offset from the plan is still to be taken over (a fresh guard).
    adopt_pending: bool,
    /// Cycles waited for the robot's executed horizon while taking its offset over.
    adopt_waited: u64,
    /// The offset taken over at start (rad), if any.
    adopted: Option<Joints>,
    /// How it was taken over.
    adopted_from: Option<Adoption>,
    /// New robots (joint-state publishers) followed after the first.
    robot_resets: u64,
    /// A one-sample lookahead expanded to a hold (allocated once, `H` samples each).
    hold: (Vec<Joints>, Vec<Joints>, Vec<Joints>),
    rejections: Kept<Rejection, REJECTIONS_KEPT>,
    corrections: Kept<OnlineCorrection, REJECTIONS_KEPT>,
    breaches: Breaches,
    /// The grasp changes dealt with (`PREFIX/grasp`).
    grasp: GraspLog,
    /// What the grasp swapped in ahead of the next `run` took (ns), held back from its
    /// budget.
    swap_ns: i64,
    /// The samples published for the robot's next ticks, by `(t_ns / dt_ns) % STREAM_KEPT`.
    published: [Option<Published>; STREAM_KEPT],
    /// The spacing of the samples in `published` (ns; 0 before the first `Corrected`).
    published_dt_ns: u64,
}

impl GuardCycle {
    /// A cycle around `guard`.
    pub fn new(guard: OnlineGuard, cfg: CycleConfig) -> Self {
        Self {
            output_cost: Cost::default(),
            partial_ingests: 0,
            guard,
            cfg,
            js: Track::default(),
            la: Track::default(),
            cycle: 0,
            status_seq: 0,
            corrected_seq: 0,
            rejected: 0,
            last_cycle_ns: 0,
            max_cycle_ns: 0,
            overruns: 0,
            robot_now_ns: 0,
            clock_ns: 0,
            robot_q: [0.0; DOF],
            robot_dq: [0.0; DOF],
            robot_ddq: [0.0; DOF],
            adopt_pending: true,
            adopt_waited: 0,
            adopted: None,
            adopted_from: None,
            robot_resets: 0,
            hold: (
                vec![[0.0; DOF]; H],
                vec![[0.0; DOF]; H],
                vec![[0.0; DOF]; H],
            ),
            rejections: Kept::default(),
            corrections: Kept::default(),
            breaches: Breaches::default(),
            grasp: GraspLog::default(),
            swap_ns: 0,
            published: [None; STREAM_KEPT],
            published_dt_ns: 0,
        }
    }

    /// The robot's contract breaches so far (also in every `Status`).
    pub fn breaches(&self) -> Breaches {
        self.breaches
    }

    /// Cycles whose work budget took a lookahead's changes in parts
    /// ([`slipguard::online::IngestReport::postponed`]).
    pub fn partial_ingests(&self) -> u64 {
        self.partial_ingests
    }

    /// The online guard.
    pub fn guard(&self) -> &OnlineGuard {
        &self.guard
    }

    /// Cycles run.
    pub fn cycles(&self) -> u64 {
        self.cycle
    }

    /// Messages rejected so far.
    pub fn rejected(&self) -> u64 {
        self.rejected
    }

    /// Cycles that overran so far.
    pub fn overruns(&self) -> u64 {
        self.overruns
    }

    /// The kept rejections, oldest first.
    pub fn rejections(&self) -> impl Iterator<Item = &Rejection> {
        self.rejections.iter()
    }

    /// The corrections made (the last [`REJECTIONS_KEPT`]), oldest first.
    pub fn corrections(&self) -> impl Iterator<Item = &OnlineCorrection> {
        self.corrections.iter()
    }

    /// The guard's clock for this cycle (ns): the robot's. The robot's controller owns
    /// time — a libfranka loop's ticks are the robot's, 2 ms or more after a lost command,
    /// and a simulated FCI server may run slower or faster than the sidecar — so once a
    /// joint state has been accepted, "now" is the time of the newest one (the robot's
    /// last tick), never the sidecar's monotonic clock, which only paces the cycle. A robot
    /// that has sent no joint state for [`CycleConfig::stale_cycles`] cycles is gone: its
    /// clock is then carried on by one cycle per cycle, so that what the guard holds runs
    /// out as it would for a robot that stopped. Before the first joint state, the wall
    /// clock `wall_ns` (the project's own robots start their plans on it). It never goes
    /// back while one robot is followed.
    fn clock(&mut self, wall_ns: u64) -> u64 {
        let now = if self.js.cycle == 0 {
            wall_ns
        } else {
            let silent = self.cycle.saturating_sub(self.js.cycle);
            let gone = silent.saturating_sub(self.cfg.stale_cycles);
            self.robot_now_ns
                .saturating_add(gone.saturating_mul(self.cfg.cycle_ns))
        };
        self.clock_ns = self.clock_ns.max(now);
        self.clock_ns
    }

    /// Records the duration (ns) of the cycle just finished and whether it overran its
    /// period; the next `Status` reports them.
    pub fn record_timing(&mut self, cycle_ns: u64, overrun: bool) {
        self.last_cycle_ns = cycle_ns;
        self.max_cycle_ns = self.max_cycle_ns.max(cycle_ns);
        self.overruns += u64::from(overrun);
    }

    /// New robots (joint-state publishers) followed after the first: each drops the horizon.
    pub fn robot_resets(&self) -> u64 {
        self.robot_resets
    }
}
