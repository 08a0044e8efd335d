//! One guard cycle, independent of the transport: the newest joint state and lookahead in,
//! `Corrected` and `Status` out. Checks every received field (version, `len`, sequence and
//! time per publisher, then the values through the core), tracks staleness, and decides what
//! the corrected stream carries. The 1 kHz loop ([`crate::sidecar`]) feeds it from shared
//! memory; tests feed it from plain memory. Allocation-free, lock-free, panic-free.
//!
//! Failure behaviour (the state written to `Status` and `Corrected`, worst first):
//! - `BAD_INPUT`: a message of this cycle was rejected (wrong version, `len` past capacity,
//!   sequence or time going backwards on the same publisher, a non-finite value or one past a
//!   joint limit). A rejected lookahead is passed through as received (at most `H` samples)
//!   with every sample flagged `UNCHECKED`; the guard's state is untouched, so the next good
//!   message continues where the last good one left off. A rejected joint state changes only
//!   the status.
//! - `STALE_INPUT`: no accepted joint state or no accepted lookahead for `stale_cycles`
//!   cycles, or the lookahead no longer reaches past the commit window. The last accepted
//!   plan is passed through unchanged, flagged `UNCHECKED`.
//! - `UNRESOLVED`: a sample stays unsafe (inside the commit window, or no correction found);
//!   such samples are flagged `UNSAFE` and otherwise passed as the guard has them.
//! - `CORRECTED` / `OK`: the horizon holds corrections / is clean.
//!
//! A publisher is recognised by its iceoryx2 id: one that restarts (a new id) starts a new
//! sequence, so a restarted robot or planner is picked up at once.

use slipguard::online::{
    CycleReport, HorizonState, InputFault, LookaheadRef, OnlineCorrection, OnlineGuard,
    check_joints,
};

use crate::messages::{Corrected, H, JointState, Lookahead, Status, VERSION, flags, state};

/// Settings of the cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleConfig {
    /// Cycles without an accepted joint state or lookahead after which the input is stale
    /// (default 20).
    pub stale_cycles: u64,
    /// Whether an old lookahead goes stale by age (default true); `false` for planners that
    /// publish only when the plan changes (the lookahead then goes stale only when it no
    /// longer reaches past the commit window).
    pub lookahead_ages: bool,
}

impl Default for CycleConfig {
    fn default() -> Self {
        Self {
            stale_cycles: 20,
            lookahead_ages: true,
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
    /// The guard's clock (ns, CLOCK_MONOTONIC).
    pub now_ns: u64,
    /// The newest joint state and its publisher.
    pub joint_state: Option<(&'a JointState, u128)>,
    /// The newest lookahead and its publisher.
    pub lookahead: Option<(&'a Lookahead, u128)>,
}

/// What a cycle decided.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleOutcome {
    /// The state written.
    pub state: u32,
    /// Whether `Corrected` was written (there is a plan to pass on).
    pub corrected: bool,
    /// The core's report, when the guard ran.
    pub report: Option<CycleReport>,
}

#[derive(Debug, Clone, Copy, Default)]
struct Track {
    publisher: Option<u128>,
    seq: u64,
    t_ns: u64,
    /// Cycle of the last accepted message (0 = never).
    cycle: u64,
}

impl Track {
    /// Sequence and time checks for a message from `publisher`; a new publisher starts over.
    fn check(&self, publisher: u128, seq: u64, t_ns: u64) -> Result<(), InputFault> {
        if self.publisher != Some(publisher) {
            return Ok(());
        }
        if seq <= self.seq {
            return Err(InputFault::Sequence {
                last: self.seq,
                found: seq,
            });
        }
        if t_ns < self.t_ns {
            return Err(InputFault::Time {
                last: self.t_ns,
                found: t_ns,
            });
        }
        Ok(())
    }

    fn accept(&mut self, publisher: u128, seq: u64, t_ns: u64, cycle: u64) {
        *self = Track {
            publisher: Some(publisher),
            seq,
            t_ns,
            cycle,
        };
    }
}

/// Rejections kept for the exit report (the newest overwrite the oldest).
pub const REJECTIONS_KEPT: usize = 64;

/// The guard cycle. See the module documentation.
#[derive(Debug)]
pub struct GuardCycle {
    guard: OnlineGuard,
    cfg: CycleConfig,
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
    rejections: [Option<Rejection>; REJECTIONS_KEPT],
    corrections: [Option<OnlineCorrection>; REJECTIONS_KEPT],
    corrections_made: usize,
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
            rejections: [None; REJECTIONS_KEPT],
            corrections: [None; REJECTIONS_KEPT],
            corrections_made: 0,
        }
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
        let start = (self.rejected as usize) % REJECTIONS_KEPT;
        self.rejections[start..]
            .iter()
            .chain(&self.rejections[..start])
            .flatten()
    }

    /// The corrections made (the last [`REJECTIONS_KEPT`]), oldest first.
    pub fn corrections(&self) -> impl Iterator<Item = &OnlineCorrection> {
        let start = self.corrections_made % REJECTIONS_KEPT;
        self.corrections[start..]
            .iter()
            .chain(&self.corrections[..start])
            .flatten()
    }

    /// Records the duration (ns) of the cycle just finished and whether it overran its
    /// period; the next `Status` reports them.
    pub fn record_timing(&mut self, cycle_ns: u64, overrun: bool) {
        self.last_cycle_ns = cycle_ns;
        self.max_cycle_ns = self.max_cycle_ns.max(cycle_ns);
        self.overruns += u64::from(overrun);
    }

    fn reject(&mut self, source: Source, seq: u64, fault: InputFault) {
        if let Some(slot) = self
            .rejections
            .get_mut((self.rejected as usize) % REJECTIONS_KEPT)
        {
            *slot = Some(Rejection {
                cycle: self.cycle,
                source,
                seq,
                fault,
            });
        }
        self.rejected += 1;
    }

    fn take_joint_state(&mut self, js: &JointState, publisher: u128) -> Result<(), InputFault> {
        version(js.version)?;
        self.js.check(publisher, js.seq, js.t_ns)?;
        check_joints(self.guard.chain().limits(), 0, &js.q, &js.dq, &js.ddq)?;
        self.js.accept(publisher, js.seq, js.t_ns, self.cycle);
        self.robot_now_ns = js.t_ns;
        Ok(())
    }

    fn take_lookahead(
        &mut self,
        la: &Lookahead,
        publisher: u128,
        now_ns: u64,
    ) -> Result<(), InputFault> {
        version(la.version)?;
        let len = la.len as usize;
        if len > H {
            return Err(InputFault::Length {
                len: u64::from(la.len),
                capacity: H,
            });
        }
        self.la.check(publisher, la.seq, la.t0_ns)?;
        let (Some(q), Some(dq), Some(ddq)) = (la.q.get(..len), la.dq.get(..len), la.ddq.get(..len))
        else {
            return Err(InputFault::TooShort(len));
        };
        let view = LookaheadRef {
            t0_ns: la.t0_ns,
            dt_ns: la.dt_ns,
            q,
            dq,
            ddq,
        };
        self.guard.ingest(&view, now_ns)?;
        self.la.accept(publisher, la.seq, la.t0_ns, self.cycle);
        Ok(())
    }

    fn stale(&self, track: &Track, ages: bool) -> bool {
        track.cycle == 0 || (ages && self.cycle - track.cycle >= self.cfg.stale_cycles)
    }

    /// Runs one cycle on `input`, writing `corrected` (when the outcome says so) and
    /// `status` completely.
    pub fn run(
        &mut self,
        input: CycleInput<'_>,
        corrected: &mut Corrected,
        status: &mut Status,
    ) -> CycleOutcome {
        self.cycle += 1;
        let mut bad = false;
        if let Some((js, publisher)) = input.joint_state
            && let Err(f) = self.take_joint_state(js, publisher)
        {
            self.reject(Source::JointState, js.seq, f);
            bad = true;
        }
        let now = input.now_ns.max(self.robot_now_ns);
        let mut bad_lookahead = None;
        if let Some((la, publisher)) = input.lookahead
            && let Err(f) = self.take_lookahead(la, publisher, now)
        {
            self.reject(Source::Lookahead, la.seq, f);
            bad = true;
            bad_lookahead = Some(la);
        }
        let reaches = self.guard.reaches_past_commit(now);
        let stale =
            self.stale(&self.js, true) || self.stale(&self.la, self.cfg.lookahead_ages) || !reaches;
        let mut report = None;
        let mut written = false;
        corrected.version = VERSION;
        corrected._pad = 0;
        corrected.source_seq = self.la.seq;
        if let Some(la) = bad_lookahead {
            // Pass the rejected plan through as received, unchecked.
            let n = (la.len as usize).min(H);
            corrected.q = la.q;
            corrected.dq = la.dq;
            corrected.ddq = la.ddq;
            for (i, f) in corrected.flags.iter_mut().enumerate() {
                *f = if i < n { flags::UNCHECKED } else { 0 };
            }
            corrected.len = n as u32;
            // The plan clock runs the guard's lag behind the robot's.
            let lag = self.guard.lag_ns(now);
            corrected.t0_ns = la.t0_ns.saturating_add(u64::try_from(lag).unwrap_or(0));
            corrected.lag_ns = lag;
            corrected.dt_ns = la.dt_ns;
            corrected.source_seq = la.seq;
            written = true;
        } else if let Some((_, dt, _)) = self.guard.horizon() {
            let n = if stale {
                let n =
                    self.guard
                        .write_input(&mut corrected.q, &mut corrected.dq, &mut corrected.ddq);
                for f in corrected.flags.iter_mut().take(n) {
                    *f = flags::UNCHECKED;
                }
                n
            } else {
                let r = self.guard.step(now);
                if let Some(c) = r.last_correction
                    && let Some(slot) = self
                        .corrections
                        .get_mut(self.corrections_made % REJECTIONS_KEPT)
                {
                    *slot = Some(c);
                    self.corrections_made += 1;
                }
                report = Some(r);
                self.guard.write_output(
                    &mut corrected.q,
                    &mut corrected.dq,
                    &mut corrected.ddq,
                    &mut corrected.flags,
                )
            };
            // Samples past `len` are zero.
            for ((q, dq), ddq) in corrected
                .q
                .iter_mut()
                .zip(corrected.dq.iter_mut())
                .zip(corrected.ddq.iter_mut())
                .skip(n)
            {
                *q = [0.0; 7];
                *dq = [0.0; 7];
                *ddq = [0.0; 7];
            }
            corrected.flags.iter_mut().skip(n).for_each(|f| *f = 0);
            corrected.len = n as u32;
            // After the cycle's step: the output's first sample depends on its time.
            let t0 = self.guard.output_t0_ns();
            corrected.t0_ns = t0;
            corrected.lag_ns = self.guard.lag_ns(t0);
            corrected.dt_ns = dt;
            written = true;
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
            t_ns: input.now_ns,
            last_cycle_ns: self.last_cycle_ns,
            max_cycle_ns: self.max_cycle_ns,
            overruns: self.overruns,
            min_margin: report.map_or(f64::NAN, |r| r.min_margin),
            first_violation_ns: report
                .and_then(|r| r.first_violation_ns)
                .map_or(-1, |t| i64::try_from(t).unwrap_or(i64::MAX)),
            corrections: self.guard.total_corrections(),
            rejected_inputs: self.rejected,
            lag_ns: self.guard.lag_ns(input.now_ns),
        };
        CycleOutcome {
            state: st,
            corrected: written,
            report,
        }
    }
}
