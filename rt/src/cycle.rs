//! One guard cycle, independent of the transport: the newest joint state and lookahead in,
//! `Corrected` and `Status` out. Checks every received field (version, `len`, sequence and
//! time per publisher, then the values through the core), tracks staleness, and decides what
//! the corrected stream carries. The 1 kHz loop ([`crate::sidecar`]) feeds it from shared
//! memory; tests feed it from plain memory. Allocation-free, lock-free, panic-free.
//!
//! Failure behaviour (the state written to `Status` and `Corrected`, worst first). Whatever
//! the input, the guard keeps its word: the horizon it holds — the last accepted plan with
//! its corrections — goes on being checked, corrected and published on the robot's clock,
//! as long as any of it is ahead; nothing inside the commit window ever changes, so a robot
//! that executes the newest `Corrected` never sees a step from a fault.
//! - `BAD_INPUT`: a message of this cycle was rejected (wrong version, `len` past capacity,
//!   a moving one-sample lookahead, `seq` or time going backwards or jumping forward on the
//!   followed publisher, a second publisher while the first is alive, a non-finite value or
//!   one past a joint limit). The guard's state is untouched; `Corrected` carries the held
//!   horizon, every sample flagged `HELD`.
//! - `STALE_INPUT`: no accepted joint state or no accepted lookahead for `stale_cycles`
//!   cycles, or the held lookahead no longer reaches past the commit window. `Corrected`
//!   carries what is left of the held horizon, flagged `HELD`, until none of it is ahead;
//!   then none is written (the robot side returns to its plan with a jerk-limited blend).
//!   Also a starting guard that finds the robot off its plan (executing an earlier guard's
//!   correction) and waits, at most [`ADOPT_WAIT_CYCLES`], for the horizon the robot
//!   executes (`PREFIX/executing`) to take it over: none is written meanwhile. None is
//!   written either by a starting guard before a cycle brings it both a lookahead and a
//!   joint state (until then it cannot tell whether the robot is on its plan).
//! - `UNRESOLVED`: a sample stays unsafe (inside the commit window, or no correction found);
//!   such samples are flagged `UNSAFE` and otherwise passed as the guard has them.
//! - `CORRECTED` / `OK`: the horizon holds corrections / is clean.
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

/// Settings of the cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleConfig {
    /// Cycles without an accepted joint state or lookahead after which the input is stale
    /// (default 20). Also how long a second publisher waits before it is followed instead
    /// of the first.
    pub stale_cycles: u64,
    /// Whether an old lookahead goes stale by age (default true); `false` for planners that
    /// publish only when the plan changes (the lookahead then goes stale only when it no
    /// longer reaches past the commit window).
    pub lookahead_ages: bool,
    /// The largest forward step of `seq` taken as normal (default 100), plus 2 per cycle
    /// since the last accepted message (a guard that missed cycles sees larger gaps).
    pub max_seq_jump: u64,
    /// The largest forward step of a message's time taken as normal (ns, default 1 s),
    /// plus 2 cycles' worth per cycle since the last accepted message.
    pub max_time_jump_ns: u64,
    /// Messages in a row that must continue from a forward jump before it is followed
    /// (default 10): a shorter glitch is rejected, and reported once.
    pub jump_confirm: u64,
    /// The guard's cycle period (ns, default 1 ms): scales the allowances above.
    pub cycle_ns: u64,
    /// The cycle's work budget (ns; default 0: none; [`MEASURED_BUDGET_US`] is the one
    /// measured), from the start of [`GuardCycle::run`] on `CLOCK_MONOTONIC`: the guard
    /// starts a piece of correction work only when the rest of it holds that piece
    /// ([`OnlineGuard::step_within`]). Off by default: on a wall clock it moves corrections
    /// later, which cost some in replanned plays (docs/online.md, "Bounded cycles").
    pub budget_ns: u64,
    /// Take a replan too large for the budget in parts (default false;
    /// [`OnlineGuard::ingest_within`]): bounds the cycle of a large replan, but the horizon
    /// is shorter and nothing is corrected until the rest is in, which cost corrections in
    /// replanned plays (docs/online.md, "Bounded cycles").
    pub split_replans: bool,
}

/// The work budget of a cycle the benches measure (µs, `--budget-us 250`): what a 1 kHz
/// cycle can spend on correction work and still answer in time on the 2-core VMs this is
/// measured on, with room for the input, the output and the virtual machine's own tail
/// (README, Performance). Not the default (see [`CycleConfig::budget_ns`]).
pub const MEASURED_BUDGET_US: u64 = 250;

/// A cycle's budget on `CLOCK_MONOTONIC` from the cycle's start.
struct Deadline {
    start: std::time::Instant,
    budget_ns: i64,
}

impl Budget for Deadline {
    fn left_ns(&self) -> i64 {
        let spent = i64::try_from(self.start.elapsed().as_nanos()).unwrap_or(i64::MAX);
        self.budget_ns.saturating_sub(spent)
    }
}

impl Default for CycleConfig {
    fn default() -> Self {
        Self {
            stale_cycles: 20,
            lookahead_ages: true,
            max_seq_jump: 100,
            max_time_jump_ns: 1_000_000_000,
            jump_confirm: 10,
            cycle_ns: 1_000_000,
            budget_ns: 0,
            split_replans: false,
        }
    }
}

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

/// The sequence and time of the messages followed on one service.
#[derive(Debug, Clone, Copy, Default)]
struct Track {
    publisher: Option<u128>,
    seq: u64,
    t_ns: u64,
    /// Cycle of the last accepted message (0 = never).
    cycle: u64,
    /// A forward jump being confirmed: the newest message continuing from it, and how many.
    jump: Option<Jump>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Jump {
    seq: u64,
    t_ns: u64,
    count: u64,
}

/// What the track makes of a message.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Verdict {
    /// Take it (a new publisher, the next one of the followed, or a confirmed jump).
    Take,
    /// Reject it, and record the rejection (`true`) or not (a jump still being confirmed:
    /// it was reported when it began).
    Reject(InputFault, bool),
}

impl Track {
    /// Checks a message from `publisher` at `cycle`: a new publisher is followed when none
    /// is, or when the followed one has been silent for `stale_cycles`; the followed one's
    /// `seq` and time must increase, by no more than the allowances. A forward jump is
    /// reported once and followed once `jump_confirm` messages in a row have continued from
    /// it; a message that continues from before the jump drops it (a glitch). `time_field`
    /// names the time in the report.
    fn check(
        &mut self,
        cfg: &CycleConfig,
        cycle: u64,
        publisher: u128,
        seq: u64,
        t_ns: u64,
        time_field: &'static str,
    ) -> Verdict {
        match self.publisher {
            None => return Verdict::Take,
            Some(p) if p != publisher => {
                return if cycle.saturating_sub(self.cycle) >= cfg.stale_cycles {
                    Verdict::Take
                } else {
                    Verdict::Reject(InputFault::Publisher, true)
                };
            }
            Some(_) => {}
        }
        if seq <= self.seq {
            let f = InputFault::Sequence {
                last: self.seq,
                found: seq,
            };
            return Verdict::Reject(f, true);
        }
        if t_ns < self.t_ns {
            let f = InputFault::Time {
                last: self.t_ns,
                found: t_ns,
            };
            return Verdict::Reject(f, true);
        }
        let since = cycle.saturating_sub(self.cycle);
        let seq_ok =
            |from: u64| seq.saturating_sub(from) <= cfg.max_seq_jump.saturating_add(2 * since);
        let t_ok = |from: u64| {
            t_ns.saturating_sub(from)
                <= cfg
                    .max_time_jump_ns
                    .saturating_add(since.saturating_mul(2 * cfg.cycle_ns))
        };
        if seq_ok(self.seq) && t_ok(self.t_ns) {
            self.jump = None;
            return Verdict::Take;
        }
        // Continues from a jump seen before: the publisher's counter or clock really moved
        // once it has done so `jump_confirm` times.
        if let Some(j) = self.jump
            && seq > j.seq
            && t_ns >= j.t_ns
            && seq_ok(j.seq)
            && t_ok(j.t_ns)
        {
            let count = j.count + 1;
            if count >= cfg.jump_confirm {
                self.jump = None;
                return Verdict::Take;
            }
            self.jump = Some(Jump { seq, t_ns, count });
            let f = InputFault::Jump {
                field: if seq_ok(self.seq) { time_field } else { "seq" },
                last: if seq_ok(self.seq) {
                    self.t_ns
                } else {
                    self.seq
                },
                found: if seq_ok(self.seq) { t_ns } else { seq },
            };
            return Verdict::Reject(f, false);
        }
        let f = if seq_ok(self.seq) {
            InputFault::Jump {
                field: time_field,
                last: self.t_ns,
                found: t_ns,
            }
        } else {
            InputFault::Jump {
                field: "seq",
                last: self.seq,
                found: seq,
            }
        };
        self.jump = Some(Jump {
            seq,
            t_ns,
            count: 1,
        });
        Verdict::Reject(f, true)
    }

    fn accept(&mut self, publisher: u128, seq: u64, t_ns: u64, cycle: u64) {
        *self = Track {
            publisher: Some(publisher),
            seq,
            t_ns,
            cycle,
            jump: None,
        };
    }
}

/// A rejected message, and whether it is recorded (see [`Verdict::Reject`]).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Refusal {
    fault: InputFault,
    record: bool,
}

impl From<InputFault> for Refusal {
    fn from(fault: InputFault) -> Self {
        Self {
            fault,
            record: true,
        }
    }
}

fn verdict(v: Verdict) -> Result<(), Refusal> {
    match v {
        Verdict::Take => Ok(()),
        Verdict::Reject(fault, record) => Err(Refusal { fault, record }),
    }
}

/// The robot's deviation from the plan (rad, any joint) above which a starting guard takes
/// it over as an offset ([`GuardCycle::adopted_offset`]); below, it is tracking error.
pub const ADOPT_TOL: f64 = 1e-3;

/// The robot's velocity deviation from the plan (rad/s, any joint) above which a starting
/// guard takes its offset over even when the position is still within [`ADOPT_TOL`] (a
/// correction that has just begun to move).
pub const ADOPT_TOL_DQ: f64 = 1e-2;

/// Cycles a starting guard waits for the robot's executed horizon (`PREFIX/executing`,
/// which the robot side publishes every [`crate::robot::EXECUTING_EVERY_TICKS`] ticks)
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

fn version(v: u32) -> Result<(), InputFault> {
    if v == VERSION {
        Ok(())
    } else {
        Err(InputFault::Version {
            found: v,
            expected: VERSION,
        })
    }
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

    /// Counts the contract breaches an accepted joint state shows, against the one before
    /// it from the same robot (`last`: its `seq` and time) and what the guard published.
    fn check_joint_state(&mut self, js: &JointState, last: Option<(u64, u64)>) {
        if let (Some((seq, t_ns)), Some((_, dt, _))) = (last, self.guard.horizon())
            && dt > 0
        {
            let ticks = (js.t_ns.saturating_sub(t_ns) + dt / 2) / dt;
            self.breaches.skipped_ticks += ticks.saturating_sub(js.seq.saturating_sub(seq));
        }
        let dt = self.published_dt_ns;
        if dt == 0 {
            return;
        }
        let slot = usize::try_from((js.t_ns / dt) % STREAM_KEPT as u64).unwrap_or(0);
        if let Some(Some(p)) = self.published.get(slot)
            && p.t_ns == js.t_ns
            && p.q
                .iter()
                .zip(&js.q)
                .any(|(a, b)| (a - b).abs() > OFF_STREAM_TOL)
        {
            self.breaches.off_stream_ticks += 1;
        }
    }

    /// Counts a lookahead (`len` ≥ 2 samples from `t0_ns`, `dt_ns` apart, on the plan clock)
    /// that is off the robot's clock (the robot's, from a joint state of this cycle): it ends
    /// more than a tick before the robot's tick (a plan's last lookahead ends at it, or
    /// within a tick of it under a lag of a fraction of a tick), or its sample 0
    /// moved on from the last lookahead's (`last_t0_ns`) to more than [`OFF_CLOCK_TICKS`]
    /// ticks past the robot's next tick.
    fn check_lookahead_clock(
        &mut self,
        la: (u64, u64, usize),
        last_t0_ns: Option<u64>,
        now_ns: u64,
    ) {
        let (t0_ns, dt_ns, len) = la;
        // Judged against a joint state of this cycle only: the robot's clock is then known
        // (after a refused one it is a tick or more behind the lookahead).
        if self.js.cycle != self.cycle || dt_ns == 0 || len < 2 {
            return;
        }
        let moved = last_t0_ns.is_some_and(|t| t0_ns > t);
        let lag = u64::try_from(self.guard.lag_ns(now_ns)).unwrap_or(0);
        let first = t0_ns.saturating_add(lag);
        let last = first.saturating_add(dt_ns.saturating_mul(len as u64 - 1));
        let next = self.robot_now_ns.saturating_add(dt_ns);
        let ahead = first > next.saturating_add(OFF_CLOCK_TICKS.saturating_mul(dt_ns));
        // A plan's last lookahead ends at the robot's tick, or within a tick before it
        // when the lag is not a whole number of ticks.
        let ended = last.saturating_add(dt_ns) < self.robot_now_ns;
        if (moved && ahead) || ended {
            self.breaches.off_clock_lookaheads += 1;
        }
    }

    /// Keeps the first samples of the `Corrected` just written, for the robot's next ticks.
    fn keep_published(&mut self, c: &Corrected) {
        if c.dt_ns == 0 {
            return;
        }
        if c.dt_ns != self.published_dt_ns {
            self.published = [None; STREAM_KEPT];
            self.published_dt_ns = c.dt_ns;
        }
        let n = (c.len as usize).min(STREAM_SAMPLES);
        for (i, q) in c.q.iter().take(n).enumerate() {
            let t_ns = c.t0_ns.saturating_add(c.dt_ns.saturating_mul(i as u64));
            let slot = usize::try_from((t_ns / c.dt_ns) % STREAM_KEPT as u64).unwrap_or(0);
            if let Some(p) = self.published.get_mut(slot) {
                *p = Some(Published { t_ns, q: *q });
            }
        }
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

    /// Swaps the grasp of `swap` in between two cycles (call it before [`GuardCycle::run`]):
    /// the whole horizon is judged against it at once, and that cycle corrects what is now
    /// unsafe ([`OnlineGuard::swap_grasp`]), within its work budget less what the swap took; `swap` then holds the old model, to be dropped
    /// off the cycle. `seq` and `build_ns` are the message's and its build's, `friction`
    /// whether it is a friction estimate applied, for the log and `Status`. Allocation-free.
    pub fn swap_grasp(
        &mut self,
        swap: &mut GraspSwap,
        seq: u64,
        build_ns: u64,
        friction: bool,
    ) -> Result<SwapReport, SwapError> {
        let revision = swap.revision();
        let t = std::time::Instant::now();
        let r = self.guard.swap_grasp(swap);
        // Held back from this cycle's work budget (the swap comes before `run`).
        self.swap_ns = i64::try_from(t.elapsed().as_nanos()).unwrap_or(i64::MAX);
        let outcome = match r {
            Ok(rep) => GraspOutcome::Swapped {
                build_ns,
                repredicted: rep.repredicted,
                worst_margin: rep.worst_margin,
            },
            Err(_) => GraspOutcome::Refused(GraspFault::Model),
        };
        self.grasp.record(GraspEvent {
            cycle: self.cycle + 1,
            seq,
            revision,
            friction,
            outcome,
        });
        r
    }

    /// Deals with what the grasp thread built ([`crate::grasp::GraspService::poll`]): a
    /// grasp is swapped in ([`GuardCycle::swap_grasp`]) and the swap returned, holding the
    /// old model, to be handed back; a refusal is recorded (and counted in `Status`).
    /// Allocation-free.
    pub fn take_grasp(&mut self, built: Built) -> Option<Box<GraspSwap>> {
        match built {
            Built::Swap {
                mut swap,
                seq,
                build_ns,
                friction,
            } => {
                let _ = self.swap_grasp(&mut swap, seq, build_ns, friction);
                Some(swap)
            }
            Built::Refused {
                revision,
                seq,
                fault,
                friction,
            } => {
                self.grasp.record(GraspEvent {
                    cycle: self.cycle + 1,
                    seq,
                    revision,
                    friction,
                    outcome: GraspOutcome::Refused(fault),
                });
                None
            }
        }
    }

    /// The grasp changes dealt with (the last [`crate::grasp::GRASP_EVENTS_KEPT`]).
    pub fn grasp_log(&self) -> &GraspLog {
        &self.grasp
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

    fn reject(&mut self, source: Source, seq: u64, fault: InputFault) {
        self.rejections.push(Rejection {
            cycle: self.cycle,
            source,
            seq,
            fault,
        });
        self.rejected += 1;
    }

    fn take_joint_state(&mut self, js: &JointState, publisher: u128) -> Result<(), Refusal> {
        version(js.version)?;
        let v = self
            .js
            .check(&self.cfg, self.cycle, publisher, js.seq, js.t_ns, "t_ns");
        verdict(v)?;
        check_joints(self.guard.chain().limits(), 0, &js.q, &js.dq, &js.ddq)?;
        if self.js.publisher.is_some_and(|p| p != publisher) {
            // A new robot: it executes nothing of what the old one was given (its horizon,
            // corrections and lag are dropped; its own first lookahead starts afresh).
            self.guard.reset();
            // Its clock is its own: the guard's follows it from its first joint state.
            self.clock_ns = 0;
            self.adopt_pending = true;
            self.adopt_waited = 0;
            self.robot_resets += 1;
            // What the guard published was for the old robot.
            self.published = [None; STREAM_KEPT];
        }
        if self.js.cycle == 0 {
            // The first robot: the guard's clock is its from now on.
            self.clock_ns = 0;
        }
        let last = (self.js.cycle > 0 && self.js.publisher == Some(publisher))
            .then_some((self.js.seq, self.js.t_ns));
        self.check_joint_state(js, last);
        self.js.accept(publisher, js.seq, js.t_ns, self.cycle);
        self.robot_now_ns = js.t_ns;
        self.robot_q = js.q;
        self.robot_dq = js.dq;
        self.robot_ddq = js.ddq;
        Ok(())
    }

    fn take_lookahead(
        &mut self,
        la: &Lookahead,
        publisher: u128,
        now_ns: u64,
        budget: &dyn Budget,
    ) -> Result<(), Refusal> {
        version(la.version)?;
        let len = la.len as usize;
        if len > H {
            return Err(InputFault::Length {
                len: u64::from(la.len),
                capacity: H,
            }
            .into());
        }
        // The planner's account of what changed is about its own previous message: only
        // for the publisher whose lookahead was taken last.
        let same_publisher = self.la.publisher == Some(publisher);
        let v = self
            .la
            .check(&self.cfg, self.cycle, publisher, la.seq, la.t0_ns, "t0_ns");
        verdict(v)?;
        let (Some(q), Some(dq), Some(ddq)) = (la.q.get(..len), la.dq.get(..len), la.ddq.get(..len))
        else {
            return Err(InputFault::TooShort(len).into());
        };
        if len == 1 {
            let (t0_ns, dt_ns, n) = self.fill_hold(la)?;
            let (Some(q), Some(dq), Some(ddq)) = (
                self.hold.0.get(..n),
                self.hold.1.get(..n),
                self.hold.2.get(..n),
            ) else {
                return Err(InputFault::TooShort(len).into());
            };
            let view = LookaheadRef {
                t0_ns,
                dt_ns,
                q,
                dq,
                ddq,
                revision: None,
            };
            self.guard.ingest(&view, now_ns)?;
        } else {
            let view = LookaheadRef {
                t0_ns: la.t0_ns,
                dt_ns: la.dt_ns,
                q,
                dq,
                ddq,
                revision: (same_publisher && la.revision != 0).then_some(Revision {
                    number: la.revision,
                    changed_from: la.changed_from,
                }),
            };
            let budget = if self.cfg.split_replans {
                budget
            } else {
                &Unbounded
            };
            if self.guard.ingest_within(&view, now_ns, budget)?.postponed > 0 {
                self.partial_ingests += 1;
            }
            let last_t0 = (same_publisher && self.la.cycle > 0).then_some(self.la.t_ns);
            self.check_lookahead_clock((la.t0_ns, la.dt_ns, len), last_t0, now_ns);
        }
        self.la.accept(publisher, la.seq, la.t0_ns, self.cycle);
        Ok(())
    }

    /// A one-sample lookahead is a hold: fills `self.hold` with the sample repeated on its
    /// step (the guard's cycle when `dt_ns` is 0) until past the commit window and
    /// `stale_cycles` more cycles; returns the hold's first time, step and samples.
    fn fill_hold(&mut self, la: &Lookahead) -> Result<(u64, u64, usize), InputFault> {
        let (Some(q), Some(dq), Some(ddq)) = (la.q.first(), la.dq.first(), la.ddq.first()) else {
            return Err(InputFault::TooShort(0));
        };
        check_joints(self.guard.chain().limits(), 0, q, dq, ddq)?;
        for (field, v) in [("dq", dq), ("ddq", ddq)] {
            if let Some(joint) = v.iter().position(|x| *x != 0.0) {
                return Err(InputFault::NotAHold { field, joint });
            }
        }
        let dt = if la.dt_ns > 0 {
            la.dt_ns
        } else {
            self.cfg.cycle_ns.max(1)
        };
        let reach = self
            .guard
            .options()
            .commit_ns
            .saturating_add(self.cfg.stale_cycles.saturating_mul(self.cfg.cycle_ns));
        let n = usize::try_from(reach / dt + 2).unwrap_or(H).clamp(2, H);
        self.hold.0.iter_mut().take(n).for_each(|v| *v = *q);
        self.hold.1.iter_mut().take(n).for_each(|v| *v = [0.0; DOF]);
        self.hold.2.iter_mut().take(n).for_each(|v| *v = [0.0; DOF]);
        Ok((la.t0_ns, dt, n))
    }

    /// New robots (joint-state publishers) followed after the first: each drops the horizon.
    pub fn robot_resets(&self) -> u64 {
        self.robot_resets
    }

    /// The offset taken over from the robot when this guard started, if any (rad).
    pub fn adopted_offset(&self) -> Option<Joints> {
        self.adopted
    }

    /// How the offset was taken over at start, if it was.
    pub fn adopted_from(&self) -> Option<Adoption> {
        self.adopted_from
    }

    /// A guard that starts while the robot executes a correction made by an earlier one
    /// (a restarted sidecar) takes it over, so that its first output continues from what
    /// the robot does: on the first cycle with a horizon and a joint state of this cycle,
    /// before any correction of its own, when the robot is more than [`ADOPT_TOL`] (or
    /// [`ADOPT_TOL_DQ`]) off the plan at its time (less is tracking error; the joint state
    /// is the setpoint the robot executes, as the robot side writes it). What it takes is
    /// the horizon the robot executes, from `PREFIX/executing`
    /// ([`OnlineGuard::adopt_horizon`]): the earlier guard's correction itself. While none
    /// has arrived the cycle publishes no `Corrected` (the robot goes on executing that
    /// horizon) for up to [`ADOPT_WAIT_CYCLES`]; then, or when it disagrees with the joint
    /// state, the robot's offset state is settled to rest ([`OnlineGuard::adopt_state`]).
    /// Until a cycle brings both a horizon and a joint state the cycle waits too: a guard
    /// restarted mid-correction whose first lookahead arrived a cycle before the robot's
    /// joint state would otherwise publish the uncorrected plan, which the robot would
    /// blend to. Returns whether the cycle waits.
    fn adopt(&mut self, executing: Option<&Corrected>) -> bool {
        if !self.adopt_pending || self.guard.horizon().is_none() {
            return false;
        }
        // A horizon, but no joint state of this cycle (none yet, or one that was refused):
        // whether the robot executes an earlier guard's correction cannot be told, so
        // nothing is published. What would be published is the plan as the guard holds it,
        // and a robot executing a correction would blend away from it toward the plan.
        if self.js.cycle != self.cycle {
            return true;
        }
        if self.guard.total_corrections() > 0 {
            self.adopt_pending = false;
            return false;
        }
        let Some([q, dq, ddq]) = self.guard.input_state_at(self.robot_now_ns) else {
            self.adopt_pending = false;
            return false;
        };
        let off = |r: &Joints, p: &Joints| -> Joints { std::array::from_fn(|j| r[j] - p[j]) };
        let d = [
            off(&self.robot_q, &q),
            off(&self.robot_dq, &dq),
            off(&self.robot_ddq, &ddq),
        ];
        let off_plan =
            d[0].iter().any(|x| x.abs() > ADOPT_TOL) || d[1].iter().any(|x| x.abs() > ADOPT_TOL_DQ);
        if !off_plan {
            self.adopt_pending = false;
            return false;
        }
        let limits = self.guard.chain().limits();
        let usable = executing
            .filter(|e| e.version == VERSION)
            .and_then(corrected_view)
            .filter(|v| check_corrected(limits, v).is_ok());
        let from = if let Some(v) = usable {
            if self.guard.adopt_horizon(&v, self.robot_now_ns, &d) {
                Adoption::ExecutedHorizon
            } else {
                Adoption::RobotState
            }
        } else if self.adopt_waited < ADOPT_WAIT_CYCLES {
            self.adopt_waited += 1;
            return true;
        } else {
            self.guard.adopt_state(self.robot_now_ns, &d);
            Adoption::RobotState
        };
        self.adopt_pending = false;
        self.adopted = Some(d[0]);
        self.adopted_from = Some(from);
        false
    }

    fn stale(&self, track: &Track, ages: bool) -> bool {
        track.cycle == 0 || (ages && self.cycle - track.cycle >= self.cfg.stale_cycles)
    }

    /// Runs one cycle on `input`, writing `corrected` (when the outcome says so) and
    /// `status` completely. The guard's "now" — the commit window, the robot's plan
    /// position, the lag — is the robot's clock: the time of its newest accepted joint
    /// state (its last tick), carried on by a cycle per cycle only once the robot has been
    /// silent for `stale_cycles`; the sidecar's `now_ns` counts only before the first joint
    /// state.
    pub fn run(
        &mut self,
        input: CycleInput<'_>,
        corrected: &mut Corrected,
        status: &mut Status,
    ) -> CycleOutcome {
        // The cycle's budget, less what writing the output has recently cost (it comes last).
        // ... and less what a grasp swapped in ahead of it took (the same cycle's time).
        let budget = Deadline {
            start: std::time::Instant::now(),
            budget_ns: i64::try_from(self.cfg.budget_ns)
                .unwrap_or(i64::MAX)
                .saturating_sub(self.output_cost.0)
                .saturating_sub(std::mem::take(&mut self.swap_ns)),
        };
        let unbounded = self.cfg.budget_ns == 0;
        let budget: &dyn Budget = if unbounded { &Unbounded } else { &budget };
        self.cycle += 1;
        let mut bad = false;
        if let Some((js, publisher)) = input.joint_state
            && let Err(r) = self.take_joint_state(js, publisher)
        {
            if r.record {
                self.reject(Source::JointState, js.seq, r.fault);
            }
            bad = true;
        }
        let now = self.clock(input.now_ns);
        if let Some((la, publisher)) = input.lookahead
            && let Err(r) = self.take_lookahead(la, publisher, now, budget)
        {
            if r.record {
                self.reject(Source::Lookahead, la.seq, r.fault);
            }
            bad = true;
        }
        let waiting = self.adopt(input.executing);
        let reaches = self.guard.reaches_past_commit(now);
        let stale =
            self.stale(&self.js, true) || self.stale(&self.la, self.cfg.lookahead_ages) || !reaches;
        let mut report = None;
        let mut written = false;
        corrected.version = VERSION;
        corrected._pad = 0;
        corrected.source_seq = self.la.seq;
        // The guard keeps its word: whatever this cycle's input, the horizon it holds (the
        // last accepted plan with its corrections) goes on being checked, corrected and
        // published; nothing inside the commit window changes. After a bad or stale input
        // its samples are flagged HELD.
        // A starting guard waiting for what the robot executes publishes nothing yet.
        if let Some((_, dt, _)) = self.guard.horizon().filter(|_| !waiting) {
            // Before the first joint state no robot executes anything: the guard only
            // predicts (it corrects from the first cycle a robot is there).
            if self.js.cycle > 0 {
                let r = self.guard.step_within(now, budget);
                if let Some(c) = r.last_correction {
                    self.corrections.push(c);
                }
                report = Some(r);
            }
            let out_start = budget.left_ns();
            let n = self.guard.write_output(
                &mut corrected.q,
                &mut corrected.dq,
                &mut corrected.ddq,
                &mut corrected.flags,
            );
            if bad || stale {
                for f in corrected.flags.iter_mut().take(n) {
                    *f |= flags::HELD;
                }
            }
            // Samples past `len` are zero.
            for ((q, dq), ddq) in corrected
                .q
                .iter_mut()
                .zip(corrected.dq.iter_mut())
                .zip(corrected.ddq.iter_mut())
                .skip(n)
            {
                *q = [0.0; DOF];
                *dq = [0.0; DOF];
                *ddq = [0.0; DOF];
            }
            corrected.flags.iter_mut().skip(n).for_each(|f| *f = 0);
            if !unbounded {
                self.output_cost
                    .record(out_start.saturating_sub(budget.left_ns()));
            }
            corrected.len = n as u32;
            // After the cycle's step: the output's first sample depends on its time.
            let t0 = self.guard.output_t0_ns();
            corrected.t0_ns = t0;
            corrected.lag_ns = self.guard.lag_ns(t0);
            corrected.dt_ns = dt;
            written = n > 0;
            if written {
                self.keep_published(corrected);
            }
        }
        let horizon_state = report.map(|r| match r.state {
            HorizonState::Ok => state::OK,
            HorizonState::Corrected => state::CORRECTED,
            HorizonState::Unresolved => state::UNRESOLVED,
        });
        let st = if bad {
            state::BAD_INPUT
        } else if stale {
            state::STALE_INPUT
        } else {
            horizon_state.unwrap_or(state::STALE_INPUT)
        };
        if written {
            self.corrected_seq += 1;
            corrected.seq = self.corrected_seq;
            corrected.state = st;
        }
        self.status_seq += 1;
        *status = Status {
            version: VERSION,
            state: st,
            seq: self.status_seq,
            cycle: self.cycle,
            t_ns: now,
            last_cycle_ns: self.last_cycle_ns,
            max_cycle_ns: self.max_cycle_ns,
            overruns: self.overruns,
            min_margin: report.map_or(f64::NAN, |r| r.worst_margin),
            first_violation_ns: report
                .and_then(|r| r.first_violation_ns)
                .map_or(-1, |t| i64::try_from(t).unwrap_or(i64::MAX)),
            corrections: self.guard.total_corrections(),
            rejected_inputs: self.rejected,
            lag_ns: self.guard.lag_ns(now),
            skipped_ticks: self.breaches.skipped_ticks,
            off_clock_lookaheads: self.breaches.off_clock_lookaheads,
            off_stream_ticks: self.breaches.off_stream_ticks,
            grasp_revision: self.guard.grasp_revision(),
            grasp_build_ns: self.grasp.build_ns(),
            grasp_refused: self.grasp.refused(),
            friction_estimates: self.grasp.estimates(),
        };
        CycleOutcome {
            state: st,
            corrected: written,
            report,
        }
    }
}
