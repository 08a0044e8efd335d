//! The robot side of the guard's services, one library for every robot loop: `slipguard
//! sim`, the tests, the C shared library (`rt/capi`) and, through it, the Python client.
//!
//! A [`RobotSide`] owns the robot's plan (a joint trajectory at the robot's tick) and runs on
//! the plan clock: once the guard has slowed the plan down, the robot runs `lag_ns` behind
//! it. Every tick it
//! 1. takes the newest `Corrected` and `Status` ([`RobotSide::take_corrected`] checks the
//!    version, `len`, step, `seq` and every value — finite, inside the joint limits — and
//!    holds a copy of a valid one; an invalid one is counted and ignored);
//! 2. picks the setpoint ([`RobotSide::tick`], through the core's
//!    [`slipguard::online::Follower`]): the guard's sample when the guard is live and
//!    covers now, else the plan, and a jerk-limited blend wherever the two differ — when the
//!    guard goes silent (no fresh valid `Corrected` for `silent_ticks`), comes back, or
//!    restarts;
//! 3. writes its `JointState` (the setpoint executed) and its `Lookahead` (the plan ahead,
//!    from a few samples before its plan position) for the guard.
//!
//! Every time here is the robot's (ns): the time of its tick as its controller counts it —
//! for a libfranka loop, the sum of the `Duration`s `readOnce` returns from a start taken on
//! `CLOCK_MONOTONIC` — never the caller's wall clock. A tick of 2 ms or more after the last
//! is a normal event: the control box extrapolated the commands it did not get (the
//! acceleration frozen), and the setpoint continues from where that left the command, within
//! the limits and the box's backward-difference checks ([`slipguard::online::Follower`]).
//!
//! [`RobotNode`] is the same over iceoryx2: it opens the four services and runs a whole
//! tick. `RobotSide` allocates nothing after construction (counted in
//! `rt/tests/no_alloc_cycle.rs`); `RobotNode` adds iceoryx2's 48-byte allocation per publish,
//! as the sidecar does. A valid `Corrected` is copied whole (173 kB) into the held buffer: the
//! received sample is not kept, because holding two iceoryx2 samples starves the subscriber.

use slipguard::online::{
    FollowOptions, FollowStats, Follower, Joints, Setpoint, SetpointSource, check_corrected,
};
use slipguard::robot::JointLimits;

use crate::ipc::{self, IpcError, RobotPorts};
use crate::messages::{Corrected, DOF, H, JointState, Lookahead, Status, VERSION};

mod clock;
mod error;
mod node;

use clock::PlanClock;
pub use error::{CorrectedFault, RobotError};
pub use node::RobotNode;
#[cfg(feature = "testing")]
pub use node::{Inject, NoFaults};

/// Samples the lookahead starts before the robot's plan position: the lag is read from the
/// newest `Corrected` or `Status`, which may be a cycle old while a slow-down makes it grow.
pub const LAG_SLACK: u64 = 10;

/// Every how many ticks [`RobotNode`] publishes the horizon it executes on
/// `PREFIX/executing` (a 173 kB copy into shared memory): a restarted guard waits for one
/// ([`crate::cycle::ADOPT_WAIT_CYCLES`]) before it corrects.
pub const EXECUTING_EVERY_TICKS: u64 = 10;

/// The largest lag followed (ns): a guard reporting more is not believed.
pub const MAX_LAG_NS: u64 = 10_000_000_000;

/// Settings of the robot side.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotOptions {
    /// Plan samples per lookahead sample (default 1).
    pub lookahead_step: usize,
    /// Lookahead samples sent (2 ..= 1024, default 1024).
    pub horizon: usize,
    /// The setpoint selector's settings (silent guard, blends).
    pub follow: FollowOptions,
    /// Plan samples the lookahead starts before the one the robot reaches next (default
    /// [`LAG_SLACK`]; 0: from the robot's next sample on, as a robot written from the
    /// protocol page alone sends it).
    pub lookahead_slack: u64,
}

impl Default for RobotOptions {
    fn default() -> Self {
        Self {
            lookahead_step: 1,
            horizon: H,
            follow: FollowOptions::default(),
            lookahead_slack: LAG_SLACK,
        }
    }
}

/// What the robot side did so far (`#[repr(C)]`: `slipguard_robot_stats` in the C header).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct RobotStats {
    /// Ticks executed on the plan (after the preroll).
    pub samples: u64,
    /// Samples taken from the guard's stream.
    pub from_guard: u64,
    /// Samples from the plan.
    pub from_plan: u64,
    /// Samples of a blend (toward the guard or the plan).
    pub blended: u64,
    /// Executed samples the guard had modified.
    pub modified: u64,
    /// Valid `Corrected` messages taken.
    pub corrected_taken: u64,
    /// `Corrected` messages refused (version, `len`, `seq`, values).
    pub corrected_refused: u64,
    /// Blends started.
    pub blends: u64,
    /// Times the guard went silent.
    pub guard_lost: u64,
    /// The lag followed (ns).
    pub lag_ns: u64,
    /// Ticks that came more than one tick after the last (the robot's clock moved on by
    /// 2 ms or more: the control box extrapolated the commands in between).
    pub late_ticks: u64,
    /// Ticks lost in those (commands the control box extrapolated).
    pub lost_ticks: u64,
    /// Setpoints the robot did not send because they were already late
    /// ([`RobotSide::not_sent`]; the control box extrapolated those ticks).
    pub unsent_ticks: u64,
}

/// A plan whose last sample's speeds and accelerations are all within these (rad/s, rad/s²)
/// ends at rest: finite differences of a plan solved by IK leave ~1e-10 rad/s² there (Task 1,
/// Task 2), which is rest by any physical measure (one tick at 1e-4 rad/s² moves a joint
/// 5e-11 rad) and must not make the lookahead shrink to the plan's end.
pub const AT_REST: [f64; 2] = [1e-6, 1e-4];

use crate::cycle::corrected_view as view;

/// The robot side of the services. See the module documentation.
pub struct RobotSide {
    plan: PlanClock,
    opts: RobotOptions,
    limits: JointLimits,
    follower: Follower,
    held: Box<Corrected>,
    held_valid: bool,
    last_seq: Option<u64>,
    last_first: usize,
    fresh: bool,
    /// Where the last setpoint came from.
    last_source: SetpointSource,
    stats: RobotStats,
    js_seq: u64,
    la_seq: u64,
    /// The first lookahead `seq` this robot sent: a `Corrected` for an earlier one
    /// (`source_seq` below it) answers another robot.
    first_la_seq: u64,
    /// The plan's revision (`Lookahead::revision`): starts at 1 (from the plan start in µs
    /// once it is set, as `seq`, so that a restarted robot does not reuse numbers) and
    /// grows by one with each replan.
    revision: u64,
    /// The plan index of the first sample the last replan changed (`usize::MAX`: none yet).
    changed_at: usize,
}

impl std::fmt::Debug for RobotSide {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RobotSide")
            .field("samples", &self.plan.q.len())
            .field("dt_ns", &self.plan.dt_ns)
            .field("opts", &self.opts)
            .field("stats", &self.stats)
            .finish()
    }
}

impl RobotSide {
    /// A robot side for the plan `q`, `dq`, `ddq` (one row per tick of `dt_ns` ns; rad,
    /// rad/s, rad/s²) on a robot with `limits`.
    pub fn new(
        q: Vec<Joints>,
        dq: Vec<Joints>,
        ddq: Vec<Joints>,
        dt_ns: u64,
        limits: &JointLimits,
        opts: RobotOptions,
    ) -> Result<Self, RobotError> {
        let n = q.len();
        if n < 2 || dq.len() != n || ddq.len() != n {
            return Err(RobotError::Plan(format!(
                "the plan needs at least 2 samples with q, dq and ddq of one length (found {}, {}, {})",
                n,
                dq.len(),
                ddq.len()
            )));
        }
        if opts.lookahead_step == 0 {
            return Err(RobotError::Plan(
                "lookahead_step: expected at least 1, found 0".into(),
            ));
        }
        if !(2..=H).contains(&opts.horizon) {
            return Err(RobotError::Plan(format!(
                "horizon: expected 2 to {H} samples, found {}",
                opts.horizon
            )));
        }
        // A 6-joint robot's plan leaves the seventh slot at 0, as every payload does.
        for (i, ((q, dq), ddq)) in q.iter().zip(&dq).zip(&ddq).enumerate() {
            for (field, v) in [("q", q), ("dq", dq), ("ddq", ddq)] {
                if let Some((j, x)) = v
                    .iter()
                    .enumerate()
                    .skip(limits.len())
                    .find(|(_, x)| **x != 0.0)
                {
                    return Err(RobotError::Plan(format!(
                        "plan sample {i}: {field}[{j}] is {x}, but the robot has {} joints: unused slots must be 0",
                        limits.len()
                    )));
                }
            }
        }
        let follower = Follower::new(limits, dt_ns, opts.follow)
            .map_err(|e| RobotError::Plan(e.to_string()))?;
        Ok(Self {
            plan: PlanClock {
                q,
                dq,
                ddq,
                dt_ns,
                t_plan_ns: 0,
                lag_ns: 0,
            },
            opts,
            limits: limits.clone(),
            follower,
            held: Box::new(crate::sidecar::zeroed()),
            held_valid: false,
            last_seq: None,
            last_first: 0,
            fresh: false,
            last_source: SetpointSource::Plan,
            stats: RobotStats::default(),
            js_seq: 0,
            la_seq: 0,
            first_la_seq: 1,
            revision: 1,
            changed_at: usize::MAX,
        })
    }

    /// Sets when the plan's first sample is due (ns, CLOCK_MONOTONIC): the plan's t = 0.
    /// The lookahead's `seq` then starts from the plan start in µs, so that a restarted robot
    /// numbers its lookaheads above any earlier one's and can tell the guard's answers to
    /// them (`Corrected.source_seq`) from answers to a robot before it.
    pub fn set_plan_start(&mut self, t_plan_ns: u64) {
        self.plan.t_plan_ns = t_plan_ns;
        self.la_seq = self.la_seq.max(t_plan_ns / 1_000);
        self.first_la_seq = self.la_seq + 1;
        self.revision = self.revision.max(t_plan_ns / 1_000 + 1);
    }

    /// The plan's t = 0 (ns).
    pub fn plan_start_ns(&self) -> u64 {
        self.plan.t_plan_ns
    }

    /// The plan's tick (ns).
    pub fn dt_ns(&self) -> u64 {
        self.plan.dt_ns
    }

    /// The lag followed (ns): the robot executes plan time `t − lag`.
    pub fn lag_ns(&self) -> u64 {
        self.plan.lag_ns
    }

    /// What it did so far.
    pub fn stats(&self) -> RobotStats {
        let f: FollowStats = self.follower.stats();
        RobotStats {
            blends: f.blends,
            guard_lost: f.guard_lost,
            late_ticks: f.late_ticks,
            lost_ticks: f.lost_ticks,
            unsent_ticks: f.unsent_ticks,
            lag_ns: self.plan.lag_ns,
            ..self.stats
        }
    }

    /// What its setpoint selector did so far (more than [`RobotSide::stats`]: blends
    /// rebased on the control box's history, blend failures, repeated ticks).
    pub fn follow_stats(&self) -> FollowStats {
        self.follower.stats()
    }

    /// Plan samples.
    pub fn len(&self) -> usize {
        self.plan.q.len()
    }

    /// Always false (a plan has at least two samples).
    pub fn is_empty(&self) -> bool {
        self.plan.q.is_empty()
    }

    /// Whether the plan's last sample has been executed by the robot's time `t_ns`.
    pub fn done(&self, t_ns: u64) -> bool {
        t_ns >= self
            .plan
            .t_plan_ns
            .saturating_add(self.plan.lag_ns)
            .saturating_add(self.plan.q.len() as u64 * self.plan.dt_ns)
    }

    /// Replans: adds `bump` to the plan from `lead_ns` after the robot's plan position at
    /// the robot's time `t_ns` on (see [`slipguard::perturb::add_bump`]: smooth, halved until it
    /// stays within 90% of the velocity and acceleration limits). The next lookahead
    /// carries the changed plan. Returns the amplitude used (rad), `None` when the bump did
    /// not fit or starts past the plan's end.
    pub fn replan(
        &mut self,
        t_ns: u64,
        lead_ns: u64,
        bump: &slipguard::perturb::Bump,
    ) -> Option<f64> {
        self.change_plan(t_ns, lead_ns, |plan, from, dt, limits| {
            slipguard::perturb::add_bump(plan, from, dt, bump, limits, 0.9)
        })
    }

    /// Changes the goal, as a planner given a new target mid-motion does: adds `shifts` (one
    /// revision) to the plan from `lead_ns` after the robot's plan position at the robot's
    /// time `t_ns` on, each holding its change to the plan's end (see
    /// [`slipguard::perturb::add_shifts`]: smooth, halved until it stays within 90% of the
    /// velocity and acceleration limits), so that the plan ends on the new goal at rest. The
    /// next lookahead carries the changed plan. Returns the amplitudes used (rad), `None` when
    /// none fits or the change starts past the plan's end.
    pub fn retarget<const N: usize>(
        &mut self,
        t_ns: u64,
        lead_ns: u64,
        shifts: &[slipguard::perturb::Shift; N],
    ) -> Option<[f64; N]> {
        self.change_plan(t_ns, lead_ns, |plan, from, dt, limits| {
            slipguard::perturb::add_shifts(plan, from, dt, shifts, limits, 0.9)
        })
    }

    /// One revision of the plan from `lead_ns` after the robot's plan position at `t_ns` on:
    /// `change(plan rows, first sample, dt (s), limits)`; the revision counts up when it
    /// changed something (`Some`).
    fn change_plan<R>(
        &mut self,
        t_ns: u64,
        lead_ns: u64,
        change: impl FnOnce([&mut [Joints]; 3], usize, f64, &JointLimits) -> Option<R>,
    ) -> Option<R> {
        let p = &mut self.plan;
        let from = p.index(t_ns.saturating_add(lead_ns));
        if t_ns.saturating_add(lead_ns) < p.t_plan_ns.saturating_add(p.lag_ns) {
            return None;
        }
        let dt = p.dt_ns as f64 * 1e-9;
        let used = change([&mut p.q, &mut p.dq, &mut p.ddq], from, dt, &self.limits)?;
        self.revision += 1;
        self.changed_at = from;
        Some(used)
    }

    /// Whether the command `cmd` (positions, velocities, accelerations) is the plan's last
    /// pose at rest: every joint within 1e-9 rad of it and below 1e-9 rad/s.
    pub fn at_plan_end(&self, cmd: &[Joints; 3]) -> bool {
        self.plan_end_error(&cmd[0]) <= 1e-9 && cmd[1].iter().all(|v| v.abs() <= 1e-9)
    }

    /// How far positions `q` are from the plan's last pose (rad, largest over the joints).
    pub fn plan_end_error(&self, q: &Joints) -> f64 {
        let q_end = self.plan.q.last().copied().unwrap_or([0.0; DOF]);
        q.iter()
            .zip(&q_end)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
    }

    /// The plan as it stands (after every replan): positions, velocities, accelerations, one
    /// row per tick (rad, rad/s, rad/s²).
    pub fn plan(&self) -> [&[Joints]; 3] {
        [&self.plan.q, &self.plan.dq, &self.plan.ddq]
    }

    /// Starts from the robot's measured state (a robot side restarted mid-motion), so
    /// that the first setpoint continues from it.
    pub fn start_from(&mut self, state: [Joints; 3]) {
        self.follower.start_from(state);
    }

    /// The last executed state, if any.
    pub fn last(&self) -> Option<[Joints; 3]> {
        self.follower.last()
    }

    fn check(&self, c: &Corrected) -> Result<(), CorrectedFault> {
        if c.version != VERSION {
            return Err(CorrectedFault::Version(c.version));
        }
        if c.len == 0 || c.len as usize > H {
            return Err(CorrectedFault::Length(c.len));
        }
        if c.source_seq < self.first_la_seq {
            return Err(CorrectedFault::NotOurs {
                source_seq: c.source_seq,
                first: self.first_la_seq,
            });
        }
        if let Some(last) = self.last_seq
            && c.seq == last
        {
            return Err(CorrectedFault::Sequence { last, found: c.seq });
        }
        let v = view(c).ok_or(CorrectedFault::Length(c.len))?;
        check_corrected(&self.limits, &v).map_err(CorrectedFault::Value)?;
        if !(0..=MAX_LAG_NS as i64).contains(&c.lag_ns) {
            return Err(CorrectedFault::Lag(c.lag_ns));
        }
        Ok(())
    }

    /// Checks `c` and holds a copy when it is valid; the held one is kept instead when the
    /// new one does not cover `t_ns` (the robot's next tick) and the held one does (the lag
    /// grew faster than the lookahead followed). The lag is taken from it, never backwards
    /// (a restarted guard reporting less is not followed back). A `seq` equal to the last
    /// one taken is refused (the same message again); a smaller one is a restarted guard.
    pub fn take_corrected(&mut self, c: &Corrected, t_ns: u64) -> Result<(), CorrectedFault> {
        if let Err(f) = self.check(c) {
            self.stats.corrected_refused += 1;
            return Err(f);
        }
        let covers_new = view(c).is_some_and(|v| v.at(t_ns).is_some());
        let covers_held = self.held_valid && view(&self.held).is_some_and(|h| h.at(t_ns).is_some());
        if covers_new || !covers_held {
            *self.held = *c;
            self.held_valid = true;
        }
        self.last_seq = Some(c.seq);
        self.plan.lag_ns = self.plan.lag_ns.max(c.lag_ns.unsigned_abs());
        self.fresh = true;
        self.stats.corrected_taken += 1;
        Ok(())
    }

    /// Takes the lag of the guard's latest cycle from its status (never backwards).
    pub fn take_status(&mut self, s: &Status) {
        if s.version == VERSION && (0..=MAX_LAG_NS as i64).contains(&s.lag_ns) {
            self.plan.lag_ns = self.plan.lag_ns.max(s.lag_ns.unsigned_abs());
        }
    }

    /// The setpoint to execute at the robot's time `t_ns` (the robot's tick). Before the plan
    /// starts, the plan's first pose at rest.
    pub fn tick(&mut self, t_ns: u64) -> Setpoint {
        let fresh = std::mem::take(&mut self.fresh);
        let started = t_ns >= self.plan.t_plan_ns;
        let held = if self.held_valid {
            view(&self.held)
        } else {
            None
        };
        let plan = &self.plan;
        let sp = self
            .follower
            .tick(t_ns, held.as_ref(), fresh, &|t| plan.at(t));
        self.last_source = sp.source;
        if started {
            self.stats.samples += 1;
            match sp.source {
                SetpointSource::Guard => self.stats.from_guard += 1,
                SetpointSource::Plan => self.stats.from_plan += 1,
                SetpointSource::BlendToGuard | SetpointSource::BlendToPlan => {
                    self.stats.blended += 1
                }
            }
            self.stats.modified += u64::from(sp.modified);
        }
        sp
    }

    /// The setpoint the last [`RobotSide::tick`] returned was not sent: it was already late
    /// (the robot's next state was out), and the control box drops a late command and
    /// extrapolates that tick. The next tick continues from the box's extrapolation.
    /// Returns whether there was a setpoint to take back.
    pub fn not_sent(&mut self) -> bool {
        self.follower.not_sent()
    }

    /// The corrected horizon the robot is executing — the held `Corrected` while the last
    /// setpoint came from it (not from the plan or a blend) — for `PREFIX/executing`, from
    /// which a restarted guard takes over the correction in progress.
    pub fn executing(&self) -> Option<&Corrected> {
        (self.held_valid && self.last_source == SetpointSource::Guard).then_some(&*self.held)
    }

    /// Writes the joint state executed at `t_ns` (the setpoint `sp`) into `m`.
    pub fn write_joint_state(&mut self, t_ns: u64, sp: &Setpoint, m: &mut JointState) {
        self.js_seq += 1;
        m.version = VERSION;
        m._pad = 0;
        m.seq = self.js_seq;
        m.t_ns = t_ns;
        m.q = sp.q;
        m.dq = sp.dq;
        m.ddq = sp.ddq;
    }

    /// Writes the plan ahead of the robot's time `t_ns` into `m`: every `lookahead_step`-th plan
    /// sample from `lookahead_slack` samples before the one the robot reaches next (never
    /// back), `horizon` samples, on the plan clock; past the plan's end its last pose at
    /// rest when the plan ends at rest. Returns whether there was anything to send.
    pub fn write_lookahead(&mut self, t_ns: u64, m: &mut Lookahead) -> bool {
        let p = &self.plan;
        let n = p.q.len();
        let step = self.opts.lookahead_step;
        let next = (t_ns.saturating_add(p.dt_ns))
            .saturating_sub(p.t_plan_ns.saturating_add(p.lag_ns))
            / p.dt_ns.max(1);
        let next =
            usize::try_from(next.saturating_sub(self.opts.lookahead_slack)).unwrap_or(usize::MAX);
        // A plan that ends at rest is held there: the window goes on with its last pose at
        // rest, so that the guard sees a full horizon to the end (one that does not end at
        // rest shrinks to its last sample), and past the end it moves on with the robot's
        // time, so that the guard can bring back what it still holds (an offset it could not
        // release before the end) on a horizon that keeps reaching ahead.
        let (Some(q_end), Some(dq_end), Some(ddq_end)) = (p.q.last(), p.dq.last(), p.ddq.last())
        else {
            return false;
        };
        let at_rest = dq_end.iter().all(|x| x.abs() <= AT_REST[0])
            && ddq_end.iter().all(|x| x.abs() <= AT_REST[1]);
        let first = (next / step * step).max(self.last_first);
        let first = if at_rest { first } else { first.min(n - 1) };
        self.last_first = first;
        let len = if at_rest {
            self.opts.horizon
        } else {
            n.saturating_sub(first)
                .div_ceil(step)
                .min(self.opts.horizon)
        };
        if len == 0 {
            return false;
        }
        self.la_seq += 1;
        m.version = VERSION;
        m.len = len as u32;
        m.seq = self.la_seq;
        m.t0_ns = p.t_plan_ns.saturating_add(first as u64 * p.dt_ns);
        m.dt_ns = step as u64 * p.dt_ns;
        // Sample i is plan sample first + i·step: those before the last replan's first
        // change are the previous revision's.
        m.revision = self.revision;
        m.changed_from =
            u32::try_from(self.changed_at.saturating_sub(first).div_ceil(step)).unwrap_or(u32::MAX);
        m._pad = 0;
        let last = (*q_end, [0.0; DOF], [0.0; DOF]);
        let rows =
            p.q.iter()
                .zip(&p.dq)
                .zip(&p.ddq)
                .map(|((q, dq), ddq)| (*q, *dq, *ddq))
                .chain(std::iter::repeat(last))
                .skip(first)
                .step_by(step);
        let slots = m.q.iter_mut().zip(m.dq.iter_mut()).zip(m.ddq.iter_mut());
        for (((q, dq), ddq), (pq, pdq, pddq)) in slots.zip(rows).take(len) {
            (*q, *dq, *ddq) = (pq, pdq, pddq);
        }
        true
    }
}
