//! The robot side of the online guard: which setpoint a robot executes each tick, given the
//! newest corrected horizon it holds and its own plan — and never a step.

use rsruckig::prelude::*;

use super::input::{DOF, InputFault, Joints, check_joints};
use crate::guard::retime::{MIN_DOF, QuietErrors};
use crate::online::flags;
use crate::robot::JointLimits;
use crate::trajectory::hermite5_joints;

/// A corrected horizon as the robot holds it (borrowed): sample `i` is for the robot's time
/// `t0_ns + i·dt_ns` (ns, CLOCK_MONOTONIC), positions `q[i]` (rad), velocities `dq[i]`
/// (rad/s), accelerations `ddq[i]` (rad/s²) and [`flags`] bits `flags[i]`.
#[derive(Debug, Clone, Copy)]
pub struct CorrectedRef<'a> {
    /// Wall time of sample 0 (ns).
    pub t0_ns: u64,
    /// Sample spacing (ns).
    pub dt_ns: u64,
    /// Positions (rad).
    pub q: &'a [Joints],
    /// Velocities (rad/s).
    pub dq: &'a [Joints],
    /// Accelerations (rad/s²).
    pub ddq: &'a [Joints],
    /// Flags per sample.
    pub flags: &'a [u8],
}

impl CorrectedRef<'_> {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.q.len()
    }

    /// True when there are no samples.
    pub fn is_empty(&self) -> bool {
        self.q.is_empty()
    }

    /// Wall time just past the last sample (ns): the horizon covers `[t0_ns, end_ns)`.
    pub fn end_ns(&self) -> u64 {
        self.t0_ns.saturating_add(
            (self.len() as u64)
                .saturating_sub(1)
                .saturating_mul(self.dt_ns),
        )
    }

    fn usable(&self, i: usize) -> bool {
        self.flags.get(i).is_some_and(|f| f & flags::UNCHECKED == 0)
    }

    fn sample(&self, i: usize) -> Option<[Joints; 3]> {
        Some([*self.q.get(i)?, *self.dq.get(i)?, *self.ddq.get(i)?])
    }

    /// The state at the robot's time `t_ns` (interpolated) and whether the guard modified it;
    /// `None` when the horizon does not cover `t_ns` with samples the guard checked.
    pub fn at(&self, t_ns: u64) -> Option<([Joints; 3], bool)> {
        if t_ns < self.t0_ns || self.dt_ns == 0 {
            return None;
        }
        let off = t_ns - self.t0_ns;
        let i = usize::try_from(off / self.dt_ns).ok()?;
        let rem = off % self.dt_ns;
        let modified = |i: usize| self.flags.get(i).is_some_and(|f| f & flags::MODIFIED != 0);
        if rem == 0 {
            return self
                .usable(i)
                .then(|| self.sample(i).map(|s| (s, modified(i))))
                .flatten();
        }
        if !self.usable(i) || !self.usable(i + 1) {
            return None;
        }
        let (a, b) = (self.sample(i)?, self.sample(i + 1)?);
        let s = rem as f64 / self.dt_ns as f64;
        Some((
            hermite5_joints(&a, &b, self.dt_ns as f64 * 1e-9, s),
            modified(i) || modified(i + 1),
        ))
    }
}

/// Checks a corrected horizon before the robot may hold it: a positive step, the slices of
/// one length, every value finite and inside the joint limits.
pub fn check_corrected(limits: &JointLimits, c: &CorrectedRef<'_>) -> Result<(), InputFault> {
    let n = c.len();
    if n == 0 {
        return Err(InputFault::TooShort(0));
    }
    if c.dt_ns == 0 {
        return Err(InputFault::Step);
    }
    if c.dq.len() != n || c.ddq.len() != n || c.flags.len() != n {
        return Err(InputFault::TooShort(
            n.min(c.dq.len()).min(c.ddq.len()).min(c.flags.len()),
        ));
    }
    for (i, ((q, dq), ddq)) in c.q.iter().zip(c.dq).zip(c.ddq).enumerate() {
        check_joints(limits, i, q, dq, ddq)?;
    }
    Ok(())
}

/// The most ticks in a row the control box extrapolates: at the 20th lost command in a row
/// it stops the motion (`communication_constraints_violation`, libfranka's
/// `docs/overview.rst`), so a longer gap ends no motion that goes on.
pub const MAX_LOST_TICKS: u64 = 19;

/// The commanded positions as a Franka control box differences them: the last command and
/// its first and second backward differences over one tick (libfranka's FCI; franka-sim's
/// `limits/differencing.py` does the same). A command is judged by the three differences it
/// makes with this history (velocity, acceleration, jerk against the joint limits), and a
/// lost one is replaced by extrapolating the history at frozen acceleration.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct FciHistory {
    /// The last command (rad).
    q: Joints,
    /// Its first backward difference (rad/s).
    v: Joints,
    /// Its second backward difference (rad/s²).
    a: Joints,
    /// Whether there is a history (a first command has been recorded).
    seeded: bool,
}

impl FciHistory {
    /// Records the command `s[0]` executed one tick (`dt_ns`) after the last. The first
    /// command seeds the differences from the state's own velocity and acceleration (zero
    /// for a robot at rest, where a libfranka motion starts).
    fn advance(&mut self, s: &[Joints; 3], dt_ns: u64) {
        let h = dt_ns as f64 * 1e-9;
        let [q, dq, ddq] = s;
        let seeded = self.seeded;
        let hist = self.q.iter_mut().zip(&mut self.v).zip(&mut self.a);
        for (((hq, hv), ha), ((q, dq), ddq)) in hist.zip(q.iter().zip(dq).zip(ddq)) {
            if seeded {
                let v = (q - *hq) / h;
                *ha = (v - *hv) / h;
                *hv = v;
            } else {
                // The backward difference of a smooth motion is its velocity half a tick ago.
                *hv = dq - 0.5 * h * ddq;
                *ha = *ddq;
            }
            *hq = *q;
        }
        self.seeded = true;
    }

    /// The command the control box substitutes for a lost one after `last` (the state one
    /// tick of `h` s earlier): velocity advanced by the frozen acceleration, then position by
    /// the velocity (`v += a·h; q += v·h`), recorded as the history. Returned as a state
    /// (the quadratic's velocity at the sample, and its acceleration).
    fn extrapolate(&mut self, last: &[Joints; 3], h: f64) -> [Joints; 3] {
        if !self.seeded {
            self.advance(last, (h * 1e9) as u64);
        }
        let [mut q, mut dq, mut ddq] = [[0.0; DOF]; 3];
        let hist = self.q.iter_mut().zip(&mut self.v).zip(&self.a);
        for (((hq, hv), ha), ((q, dq), ddq)) in hist.zip(q.iter_mut().zip(&mut dq).zip(&mut ddq)) {
            *hv += ha * h;
            *hq += *hv * h;
            *q = *hq;
            *dq = *hv + 0.5 * h * ha;
            *ddq = *ha;
        }
        [q, dq, ddq]
    }

    /// Whether the command `q` one tick after the history passes the control box's checks:
    /// per joint, the first, second and third backward differences within `f`'s velocity,
    /// acceleration and jerk limits (to rounding).
    fn accepts(&self, q: &Joints, f: &Follower) -> bool {
        if !self.seeded {
            return true;
        }
        let h = f.dt_ns as f64 * 1e-9;
        let within = |x: f64, lim: f64| x.abs() <= lim * (1.0 + 1e-6) + 1e-9;
        (0..DOF).all(|k| {
            let v = (q[k] - self.q[k]) / h;
            let a = (v - self.v[k]) / h;
            let j = (a - self.a[k]) / h;
            within(v, f.v[k]) && within(a, f.a[k]) && within(j, f.j[k])
        })
    }
}

/// Settings of the [`Follower`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FollowOptions {
    /// Ticks without a fresh valid corrected horizon after which the guard is silent
    /// (default 20): its last horizon is then executed only while it reaches `blend_s`
    /// ahead (to its end when it ends on the plan), and the robot returns to its plan.
    pub silent_ticks: u64,
    /// The duration a blend first aims at (s, default 0.2): it arrives then, or as soon
    /// after as the limits allow.
    pub blend_s: f64,
    /// Fraction of the joint limits a blend may use (default 0.99: strictly inside them,
    /// with nearly all of the room a target moving near them needs).
    pub blend_limit_factor: f64,
}

impl Default for FollowOptions {
    fn default() -> Self {
        Self {
            silent_ticks: 20,
            blend_s: 0.2,
            blend_limit_factor: 0.99,
        }
    }
}

/// Where a setpoint came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SetpointSource {
    /// The guard's corrected horizon.
    Guard,
    /// The robot's own plan (no live guard covering now).
    Plan,
    /// A blend toward the guard's horizon.
    BlendToGuard,
    /// A blend toward the plan.
    BlendToPlan,
}

/// The setpoint of one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Setpoint {
    /// Positions (rad).
    pub q: Joints,
    /// Velocities (rad/s).
    pub dq: Joints,
    /// Accelerations (rad/s²).
    pub ddq: Joints,
    /// Where it came from.
    pub source: SetpointSource,
    /// Whether the guard modified it (a guard sample, or a blend toward one).
    pub modified: bool,
    /// Whether the guard counts as silent this tick.
    pub guard_silent: bool,
}

/// What the follower did so far.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FollowStats {
    /// Ticks run.
    pub ticks: u64,
    /// Blends started.
    pub blends: u64,
    /// Ticks spent blending.
    pub blend_ticks: u64,
    /// Times the guard went silent.
    pub guard_lost: u64,
    /// Blend ticks on which Ruckig found no move (the state then coasts within the limits).
    pub blend_failures: u64,
    /// Ticks that came more than one tick after the last (a libfranka `Duration` of 2 ms or
    /// more: the control box lost the commands in between and extrapolated them).
    pub late_ticks: u64,
    /// Ticks the control box extrapolated (lost commands), summed over the late ticks.
    pub lost_ticks: u64,
    /// The longest time between two ticks (ns).
    pub longest_tick_ns: u64,
    /// Ticks at the time of the last one or before it (executed as a repeat of the last
    /// setpoint: no step).
    pub repeated_ticks: u64,
    /// Setpoints the robot did not send ([`Follower::not_sent`]: already late, which the
    /// control box drops), replaced by the box's extrapolation.
    pub unsent_ticks: u64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Target {
    Guard,
    Plan,
}

/// The robot-side setpoint selector.
///
/// Each tick the [`Follower`] takes the guard's sample for now (quintic Hermite between the
/// guard's samples, which may be coarser than the tick) when the guard is live and covers
/// now with samples it checked, else the robot's own plan. It executes that sample directly
/// only when the step from the last executed state is one the robot can make: per joint,
/// `|Δq| ≤ v_max·dt`, `|Δq̇| ≤ a_max·dt`, `|Δq̈| ≤ j_max·dt`, and the position and velocity
/// consistent with their derivatives over the tick (trapezoid rule, to `j_max·dt³` and
/// `j_max·dt²`). Otherwise — the guard went silent and the robot returns to its plan, the
/// guard came back, a restarted guard sends a stream that differs from what the robot
/// executes — it *blends*: a jerk-limited Ruckig move from the executed state to the
/// source's state a little later, re-planned every tick toward the moving target, until it
/// arrives. Allocation-free after [`Follower::new`], on success and on failure.
///
/// The guard is *silent* after [`FollowOptions::silent_ticks`] ticks without a fresh,
/// valid corrected horizon. Its last horizon is still its word (checked, with its
/// corrections): the robot executes it while it reaches [`FollowOptions::blend_s`] ahead,
/// then blends back to its plan — or, when the horizon ends on the plan (its last sample one
/// continuous step from the plan's next), to its end, and goes on with the plan without a
/// blend. A guard that comes back is joined by a blend too.
pub struct Follower {
    v: Joints,
    a: Joints,
    j: Joints,
    q_lo: Joints,
    q_hi: Joints,
    dt_ns: u64,
    opts: FollowOptions,
    otg: Ruckig<DOF, QuietErrors>,
    input: InputParameter<DOF>,
    traj: Trajectory<DOF>,
    last: Option<[Joints; 3]>,
    /// When `last` was executed (ns, the robot's clock).
    last_t: Option<u64>,
    /// The commanded positions as the control box differences them.
    fci: FciHistory,
    /// The history and the state before the last setpoint was executed, for
    /// [`Follower::not_sent`] (`None` once used, or after a repeated tick).
    before: Option<(FciHistory, [Joints; 3])>,
    target: Target,
    /// While blending: the time (s) after the last tick at which the blend aims to arrive.
    blend: Option<f64>,
    silent: u64,
    stats: FollowStats,
}

impl std::fmt::Debug for Follower {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Follower")
            .field("opts", &self.opts)
            .field("stats", &self.stats)
            .finish()
    }
}

/// Why a follower cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FollowError {
    /// The limits are not for 6 or 7 joints, or not positive and finite.
    #[error(
        "the joint limits must give 6 or 7 positive, finite velocity, acceleration and jerk limits"
    )]
    Limits,
    /// The tick is 0.
    #[error("the tick must be at least 1 ns")]
    Tick,
}

/// The `limits` of 6 or 7 joints in the 7 slots; an unused seventh slot gets `unused`
/// (it never moves: every accepted state holds 0 there, see [`check_joints`]).
fn arr(v: &[f64], unused: f64) -> Option<Joints> {
    (MIN_DOF..=DOF)
        .contains(&v.len())
        .then(|| std::array::from_fn(|k| v.get(k).copied().unwrap_or(unused)))
}

impl Follower {
    /// A follower for a robot with `limits` (6 or 7 joints, in the payloads' 7 slots) ticking
    /// every `dt_ns` (ns).
    pub fn new(limits: &JointLimits, dt_ns: u64, opts: FollowOptions) -> Result<Self, FollowError> {
        let (Some(v), Some(a), Some(j), Some(q_lo), Some(q_hi)) = (
            arr(&limits.dq_max, 1.0),
            arr(&limits.ddq_max, 1.0),
            arr(&limits.dddq_max, 1.0),
            arr(&limits.q_min, -1.0),
            arr(&limits.q_max, 1.0),
        ) else {
            return Err(FollowError::Limits);
        };
        if !v
            .iter()
            .chain(&a)
            .chain(&j)
            .all(|x| *x > 0.0 && x.is_finite())
        {
            return Err(FollowError::Limits);
        }
        if dt_ns == 0 {
            return Err(FollowError::Tick);
        }
        let dt = dt_ns as f64 * 1e-9;
        let f = opts.blend_limit_factor.clamp(0.1, 1.0);
        let mut input = InputParameter::<DOF>::new(None);
        for k in 0..DOF {
            input.max_velocity[k] = f * v[k];
            input.max_acceleration[k] = f * a[k];
            input.max_jerk[k] = f * j[k];
        }
        input.min_position = Some(DataArrayOrVec::new(None, 0.0));
        input.max_position = Some(DataArrayOrVec::new(None, 0.0));
        if let (Some(lo), Some(hi)) = (&mut input.min_position, &mut input.max_position) {
            for k in 0..DOF {
                lo[k] = q_lo[k];
                hi[k] = q_hi[k];
            }
        }
        Ok(Self {
            v,
            a,
            j,
            q_lo,
            q_hi,
            dt_ns,
            opts,
            otg: Ruckig::new(None, dt),
            input,
            traj: Trajectory::new(None),
            last: None,
            last_t: None,
            fci: FciHistory::default(),
            before: None,
            target: Target::Plan,
            blend: None,
            silent: u64::MAX / 2,
            stats: FollowStats::default(),
        })
    }

    /// The options.
    pub fn options(&self) -> &FollowOptions {
        &self.opts
    }

    /// What it did so far.
    pub fn stats(&self) -> FollowStats {
        self.stats
    }

    /// The last executed state (positions, velocities, accelerations), if any.
    pub fn last(&self) -> Option<[Joints; 3]> {
        self.last
    }

    /// Starts from the robot's measured state (a robot side that restarts mid-motion
    /// passes what the robot executes, so that its first setpoint continues from it).
    pub fn start_from(&mut self, state: [Joints; 3]) {
        self.last = Some(state);
        self.last_t = None;
        self.fci = FciHistory::default();
        self.before = None;
        self.blend = None;
    }

    /// The setpoint the last tick returned never reached the control box: the robot did not
    /// send it because it was already late (past the next state; the control box drops a
    /// late command, libfranka's "Packet Handling"), so the box extrapolated that tick at
    /// frozen acceleration from the commands before it, and the next tick continues from
    /// that extrapolation. Returns whether there was such a setpoint to take back (not
    /// after a repeated tick, nor twice, nor for a first command, which the box has no
    /// history to extrapolate from and holds).
    pub fn not_sent(&mut self) -> bool {
        let Some((fci, prev)) = self.before.take() else {
            return false;
        };
        if !fci.seeded {
            return false;
        }
        self.fci = fci;
        self.last = Some(self.fci.extrapolate(&prev, self.dt_ns as f64 * 1e-9));
        self.stats.unsent_ticks += 1;
        true
    }

    /// Whether the step from `a` to `b` is one the robot can make in one tick (the test in
    /// [`Follower`]'s documentation).
    pub fn continuous(&self, a: &[Joints; 3], b: &[Joints; 3]) -> bool {
        self.continuous_over(a, b, self.dt_ns)
    }

    /// [`Follower::continuous`] for a step of `h_ns` ns instead of one tick.
    fn continuous_over(&self, a: &[Joints; 3], b: &[Joints; 3], h_ns: u64) -> bool {
        let dt = h_ns as f64 * 1e-9;
        (0..DOF).all(|k| {
            let (dq, ddq, dddq) = (b[0][k] - a[0][k], b[1][k] - a[1][k], b[2][k] - a[2][k]);
            let q_pred = 0.5 * dt * (a[1][k] + b[1][k]) + dt * dt / 12.0 * (a[2][k] - b[2][k]);
            let dq_pred = 0.5 * dt * (a[2][k] + b[2][k]);
            let jt = self.j[k] * dt;
            dq.abs() <= self.v[k] * dt
                && ddq.abs() <= self.a[k] * dt
                && dddq.abs() <= jt
                && (dq - q_pred).abs() <= jt * dt * dt + 1e-12
                && (ddq - dq_pred).abs() <= jt * dt + 1e-12
        })
    }

    /// One tick at the robot's time `t_ns` (ns): `guard` is the newest valid corrected horizon the
    /// robot holds (checked with [`check_corrected`]), `fresh` whether it arrived this tick,
    /// and `plan(t)` the robot's own plan state at the robot's time `t` (for `t ≥ t_ns`).
    pub fn tick(
        &mut self,
        t_ns: u64,
        guard: Option<&CorrectedRef<'_>>,
        fresh: bool,
        plan: &dyn Fn(u64) -> [Joints; 3],
    ) -> Setpoint {
        self.stats.ticks += 1;
        // The step from the last executed state: one tick, or — after ticks the control box
        // extrapolated — one tick from where its extrapolation left the command.
        let h_ns = match self.catch_up(t_ns) {
            Some(h) => h,
            None => {
                // The same time again (or earlier): the last setpoint, no step.
                self.stats.repeated_ticks += 1;
                self.before = None;
                if let Some(l) = self.last {
                    return Setpoint {
                        q: l[0],
                        dq: l[1],
                        ddq: l[2],
                        source: match self.target {
                            Target::Guard => SetpointSource::Guard,
                            Target::Plan => SetpointSource::Plan,
                        },
                        modified: false,
                        guard_silent: self.silent >= self.opts.silent_ticks,
                    };
                }
                self.dt_ns
            }
        };
        let was_silent = self.silent >= self.opts.silent_ticks;
        self.silent = if fresh {
            0
        } else {
            self.silent.saturating_add(1)
        };
        let silent = self.silent >= self.opts.silent_ticks;
        if silent && !was_silent {
            self.stats.guard_lost += 1;
        }
        // A silent guard's last horizon is still its word: it is executed while it reaches
        // `blend_s` ahead, or to its end when it ends on the plan; then the robot goes back
        // to its plan (blending when the two differ).
        let margin_ns = (self.opts.blend_s * 1e9) as u64;
        let live = if silent {
            guard.filter(|g| {
                g.end_ns() > t_ns.saturating_add(margin_ns) || self.rejoins_plan(g, t_ns, plan)
            })
        } else {
            guard
        };
        let from_guard = live.and_then(|g| g.at(t_ns));
        let (target, now, modified) = match from_guard {
            Some((s, m)) => (Target::Guard, s, m),
            None => (Target::Plan, plan(t_ns), false),
        };
        let source = |blend: bool| match (target, blend) {
            (Target::Guard, false) => SetpointSource::Guard,
            (Target::Plan, false) => SetpointSource::Plan,
            (Target::Guard, true) => SetpointSource::BlendToGuard,
            (Target::Plan, true) => SetpointSource::BlendToPlan,
        };
        let out = |s: [Joints; 3], blend: bool| Setpoint {
            q: s[0],
            dq: s[1],
            ddq: s[2],
            source: source(blend),
            modified: modified || (blend && target == Target::Guard),
            guard_silent: silent,
        };
        let Some(last) = self.last else {
            self.executed(t_ns, now, h_ns);
            self.target = target;
            return out(now, false);
        };
        // A step the robot can make, and one the control box's differencing accepts.
        let steps = |f: &Self| {
            f.continuous_over(&last, &now, h_ns) && (!f.on_grid(h_ns) || f.fci.accepts(&now[0], f))
        };
        self.target = target;
        if self.blend.is_none() && !steps(self) {
            self.blend = Some(self.opts.blend_s);
            self.stats.blends += 1;
        }
        let Some(tau) = self.blend else {
            self.executed(t_ns, now, h_ns);
            return out(now, false);
        };
        self.stats.blend_ticks += 1;
        let next = self.blend_step(&last, t_ns, h_ns, tau, live, plan, &now);
        self.executed(t_ns, next, h_ns);
        out(next, self.blend.is_some())
    }

    /// Records `s` as executed at `t_ns`, `h_ns` after the last state. The control box's
    /// history follows a robot that ticks on its grid (one tick, or whole ticks lost); a
    /// step off the grid (another kind of robot) starts it afresh from `s`.
    fn executed(&mut self, t_ns: u64, s: [Joints; 3], h_ns: u64) {
        self.before = self.last.map(|l| (self.fci, l));
        self.last = Some(s);
        self.last_t = Some(t_ns);
        if !self.on_grid(h_ns) {
            self.fci.seeded = false;
        }
        self.fci.advance(&s, self.dt_ns);
    }

    /// Whether a step of `h_ns` is one tick (to 1 %).
    fn on_grid(&self, h_ns: u64) -> bool {
        h_ns.abs_diff(self.dt_ns) <= self.dt_ns / 100
    }

    /// Brings the last executed state to one tick before `t_ns` when the robot's clock
    /// moved on by more than a tick since it (ticks lost, as a libfranka `Duration` of
    /// 2 ms or more says): the control box extrapolated the commands it did not get, the
    /// acceleration frozen (libfranka: "the robot takes the previous waypoints and performs
    /// a linear extrapolation (keep acceleration constant and integrate) for the missed
    /// time step"), and the next command is judged against that. Returns the step from the
    /// (extrapolated) last state to `t_ns` (ns), or `None` when `t_ns` is not after the
    /// last tick.
    fn catch_up(&mut self, t_ns: u64) -> Option<u64> {
        let (Some(lt), Some(last)) = (self.last_t, self.last) else {
            return Some(self.dt_ns);
        };
        if t_ns <= lt {
            return None;
        }
        let gap = t_ns - lt;
        self.stats.longest_tick_ns = self.stats.longest_tick_ns.max(gap);
        let dt = self.dt_ns;
        if gap <= dt + dt / 2 {
            return Some(gap);
        }
        // Whole ticks lost; what is left of the gap is this tick's step (½ to 1½ ticks).
        let lost = ((gap + dt / 2) / dt).saturating_sub(1);
        self.stats.late_ticks += 1;
        self.stats.lost_ticks = self.stats.lost_ticks.saturating_add(lost);
        // Past MAX_LOST_TICKS the control box has stopped the motion anyway; extrapolating
        // further would only run the state away.
        let n = lost.min(MAX_LOST_TICKS);
        let h = dt as f64 * 1e-9;
        let mut s = last;
        for _ in 0..n {
            s = self.fci.extrapolate(&s, h);
        }
        self.last = Some(s);
        let at = lt.saturating_add(lost.saturating_mul(dt));
        self.last_t = Some(at);
        Some(t_ns - at)
    }

    /// Whether a held horizon that still covers now (`t_ns`) ends on the robot's plan: the
    /// plan's state one tick after the horizon's last sample is a step the robot can make
    /// from that sample ([`Follower::continuous`]). Such a horizon — a correction that has
    /// rejoined the plan, or that comes to rest with it at the plan's end — is executed to
    /// its end by a silent guard and handed to the plan there without a blend; blending back
    /// to the plan earlier would leave a correction the guard checked for a plan it found
    /// unsafe.
    fn rejoins_plan(
        &self,
        g: &CorrectedRef<'_>,
        t_ns: u64,
        plan: &dyn Fn(u64) -> [Joints; 3],
    ) -> bool {
        let end = g.end_ns();
        end >= t_ns
            && g.at(end).is_some_and(|(last, _)| {
                self.continuous(&last, &plan(end.saturating_add(self.dt_ns)))
            })
    }

    /// The target's state at the robot's time `t` (ns): the guard's horizon (clamped to what it
    /// covers) or the plan.
    fn target_at(
        &self,
        t: u64,
        guard: Option<&CorrectedRef<'_>>,
        plan: &dyn Fn(u64) -> [Joints; 3],
    ) -> Option<[Joints; 3]> {
        match self.target {
            Target::Plan => Some(plan(t)),
            Target::Guard => {
                let g = guard?;
                let t = t.min(g.end_ns());
                g.at(t).map(|(s, _)| s)
            }
        }
    }

    /// One blend step from `last` (executed `h_ns` before `t_ns`), aiming to arrive `tau`
    /// seconds after it; `now` is the target's state at `t_ns`.
    #[allow(clippy::too_many_arguments)]
    fn blend_step(
        &mut self,
        last: &[Joints; 3],
        t_ns: u64,
        h_ns: u64,
        tau: f64,
        guard: Option<&CorrectedRef<'_>>,
        plan: &dyn Fn(u64) -> [Joints; 3],
        now: &[Joints; 3],
    ) -> [Joints; 3] {
        let dt = h_ns as f64 * 1e-9;
        let t_last = t_ns.saturating_sub(h_ns);
        let mut tau = tau.max(dt);
        for _ in 0..4 {
            let aim = t_last.saturating_add((tau * 1e9).round() as u64);
            let Some(target) = self.target_at(aim, guard, plan) else {
                break;
            };
            match self.plan_move(last, &target, tau) {
                Some(d) if d <= dt * (1.0 + 1e-9) => {
                    // Arrives this tick: join the target.
                    self.blend = None;
                    return *now;
                }
                Some(d) => {
                    let mut p = DataArrayOrVec::<f64, DOF>::new(None, 0.0);
                    let mut v = DataArrayOrVec::<f64, DOF>::new(None, 0.0);
                    let mut a = DataArrayOrVec::<f64, DOF>::new(None, 0.0);
                    self.traj.at_time(
                        dt,
                        &mut Some(&mut p),
                        &mut Some(&mut v),
                        &mut Some(&mut a),
                        &mut None,
                        &mut None,
                    );
                    self.blend = Some(d - dt);
                    return [
                        std::array::from_fn(|k| p[k]),
                        std::array::from_fn(|k| v[k]),
                        std::array::from_fn(|k| a[k]),
                    ];
                }
                None => tau *= 2.0,
            }
        }
        // No move found: coast, the acceleration brought toward zero within the jerk limit.
        self.stats.blend_failures += 1;
        self.blend = Some(self.opts.blend_s);
        let mut s = *last;
        for k in 0..DOF {
            let a0 = last[2][k];
            let a1 = a0 - a0.signum() * (self.j[k] * 0.5 * dt).min(a0.abs());
            s[2][k] = a1;
            s[1][k] = (last[1][k] + 0.5 * dt * (a0 + a1)).clamp(-self.v[k], self.v[k]);
            s[0][k] =
                (last[0][k] + 0.5 * dt * (last[1][k] + s[1][k])).clamp(self.q_lo[k], self.q_hi[k]);
        }
        s
    }

    /// Plans a move from `from` to `to` taking at least `tau` s; its duration, or `None`
    /// when Ruckig finds none (or the inputs are ones Ruckig would reject).
    fn plan_move(&mut self, from: &[Joints; 3], to: &[Joints; 3], tau: f64) -> Option<f64> {
        // Ruckig validates the rest (limits, states it cannot leave within them) and, with
        // the vendored rsruckig and `QuietErrors`, fails without allocating.
        if !from.iter().chain(to).flatten().all(|x| x.is_finite()) {
            return None;
        }
        for k in 0..DOF {
            self.input.current_position[k] = from[0][k];
            self.input.current_velocity[k] = from[1][k];
            self.input.current_acceleration[k] = from[2][k];
            self.input.target_position[k] = to[0][k];
            self.input.target_velocity[k] = to[1][k];
            self.input.target_acceleration[k] = to[2][k];
        }
        self.input.minimum_duration = Some(tau);
        match self.otg.calculate(&self.input, &mut self.traj) {
            Ok(RuckigResult::Working) | Ok(RuckigResult::Finished) => {
                Some(self.traj.get_duration())
            }
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::panda;

    const DT: u64 = 1_000_000;
    const N: usize = 500;

    /// A held horizon of `N` samples from t = 0 on joint 1: a bump of 0.05 rad (zero
    /// velocity and acceleration at both ends) and, with `end_off`, a quintic move to
    /// `end_off` rad at rest.
    fn horizon(end_off: f64) -> (Vec<Joints>, Vec<Joints>, Vec<Joints>) {
        let t_end = (N - 1) as f64 * 1e-3;
        let (mut q, mut dq, mut ddq) = (vec![], vec![], vec![]);
        for i in 0..N {
            let s = i as f64 * 1e-3 / t_end;
            let bump = [
                64.0 * (s * (1.0 - s)).powi(3),
                192.0 * (s * (1.0 - s)).powi(2) * (1.0 - 2.0 * s) / t_end,
                384.0 * s * (1.0 - s) * ((1.0 - 2.0 * s).powi(2) - s * (1.0 - s)) / t_end.powi(2),
            ];
            let step = [
                s.powi(3) * (10.0 - 15.0 * s + 6.0 * s * s),
                30.0 * (s * (1.0 - s)).powi(2) / t_end,
                60.0 * s * (1.0 - s) * (1.0 - 2.0 * s) / t_end.powi(2),
            ];
            let (mut a, mut b, mut c) = (panda::Q_READY, [0.0; DOF], [0.0; DOF]);
            a[0] += 0.05 * bump[0] + end_off * step[0];
            b[0] = 0.05 * bump[1] + end_off * step[1];
            c[0] = 0.05 * bump[2] + end_off * step[2];
            q.push(a);
            dq.push(b);
            ddq.push(c);
        }
        (q, dq, ddq)
    }

    /// Plays a guard that sends one horizon at t = 0 and falls silent, against a plan at
    /// rest at the ready pose; returns the sources per tick and the follower's statistics.
    fn play(end_off: f64) -> (Vec<SetpointSource>, FollowStats) {
        let (q, dq, ddq) = horizon(end_off);
        let flags = vec![0u8; N];
        let g = CorrectedRef {
            t0_ns: 0,
            dt_ns: DT,
            q: &q,
            dq: &dq,
            ddq: &ddq,
            flags: &flags,
        };
        let mut f = Follower::new(&panda::limits(), DT, FollowOptions::default()).unwrap();
        let rest = [panda::Q_READY, [0.0; DOF], [0.0; DOF]];
        let plan = |_t: u64| rest;
        let mut last: Option<[Joints; 3]> = None;
        let mut sources = vec![];
        for k in 0..N as u64 + 600 {
            let sp = f.tick(k * DT, Some(&g), k == 0, &plan);
            let now = [sp.q, sp.dq, sp.ddq];
            if let Some(l) = last {
                assert!(f.continuous(&l, &now), "a step at tick {k}");
            }
            last = Some(now);
            sources.push(sp.source);
        }
        (sources, f.stats())
    }

    /// The plan of the robot-clock tests: joint 6 swings up to 0.05 rad at 3 Hz from the
    /// ready pose for 1.5 s, then rests (well inside the Panda's 2.61 rad/s, 20 rad/s² and
    /// 10 000 rad/s³).
    fn swing(t_ns: u64) -> [Joints; 3] {
        let t = (t_ns as f64 * 1e-9).min(1.5);
        let w = 2.0 * std::f64::consts::PI * 3.0;
        let moving = t_ns < 1_500_000_000;
        let (mut q, mut dq, mut ddq) = (panda::Q_READY, [0.0; DOF], [0.0; DOF]);
        // A sine under the window 16 s²(1 − s)², s = t / 1.5 s: at rest at both ends.
        let s = t / 1.5;
        let win = 16.0 * (s * (1.0 - s)).powi(2);
        let dwin = 32.0 * s * (1.0 - s) * (1.0 - 2.0 * s) / 1.5;
        let ddwin = 32.0 * (1.0 - 6.0 * s + 6.0 * s * s) / (1.5 * 1.5);
        if moving {
            let (sn, cs) = (w * t).sin_cos();
            q[5] += 0.05 * win * sn;
            dq[5] = 0.05 * (dwin * sn + win * w * cs);
            ddq[5] = 0.05 * (ddwin * sn + 2.0 * dwin * w * cs - win * w * w * sn);
        }
        [q, dq, ddq]
    }

    /// Plays the swing on the robot's clock with the ticks `gaps(k)` ticks long (1 = on
    /// time; 2, 3, 20 = that many milliseconds since the last, the control box extrapolating
    /// the commands in between) and returns the commanded position of every 1 ms cycle (the
    /// lost ones as the box extrapolates them: `3q₀ − 3q₁ + q₂`, written out here) and the
    /// follower's statistics.
    fn play_on_robot_clock(gaps: &dyn Fn(u64) -> u64) -> (Vec<Joints>, FollowStats) {
        play_with_unsent(gaps, &|_| false, true)
    }

    /// The box's substitute for a lost command after `cycles`: `3q₀ − 3q₁ + q₂` (frozen
    /// acceleration), or the last command while there are fewer than three.
    fn box_extrapolation(cycles: &[Joints]) -> Joints {
        let n = cycles.len();
        if n >= 3 {
            std::array::from_fn(|j| {
                3.0 * cycles[n - 1][j] - 3.0 * cycles[n - 2][j] + cycles[n - 3][j]
            })
        } else {
            cycles[n - 1]
        }
    }

    /// [`play_on_robot_clock`] where the robot does not send the setpoint of tick `k` when
    /// `unsent(k)` (the box extrapolates that cycle instead), telling the follower so when
    /// `tell`.
    fn play_with_unsent(
        gaps: &dyn Fn(u64) -> u64,
        unsent: &dyn Fn(u64) -> bool,
        tell: bool,
    ) -> (Vec<Joints>, FollowStats) {
        let mut f = Follower::new(&panda::limits(), DT, FollowOptions::default()).unwrap();
        let mut cycles: Vec<Joints> = vec![];
        let (mut t, mut k) = (0u64, 0u64);
        while t <= 1_700_000_000 {
            let sp = f.tick(t, None, false, &swing);
            if unsent(k) && !cycles.is_empty() {
                cycles.push(box_extrapolation(&cycles));
                if tell {
                    f.not_sent();
                }
            } else {
                cycles.push(sp.q);
            }
            let g = gaps(k).max(1);
            for _ in 1..g {
                cycles.push(box_extrapolation(&cycles));
            }
            t += g * DT;
            k += 1;
        }
        (cycles, f.stats())
    }

    /// The largest backward differences of the commanded positions per 1 ms cycle, as
    /// fractions of the Panda's velocity, acceleration and jerk limits (what a Franka
    /// control box checks every cycle).
    fn worst_differences(cycles: &[Joints]) -> [f64; 3] {
        let l = panda::limits();
        slipguard_test_support::worst_backward_differences(
            cycles,
            DT as f64 * 1e-9,
            &l.dq_max,
            &l.ddq_max,
            &l.dddq_max,
        )
    }

    #[test]
    fn ticks_of_one_two_and_three_ms_follow_the_plan_without_a_blend_or_a_step() {
        let end = swing(2_000_000_000)[0];
        for (name, gaps) in [
            ("1 ms", &(|_k: u64| 1u64) as &dyn Fn(u64) -> u64),
            ("every 7th 2 ms", &|k: u64| if k % 7 == 3 { 2 } else { 1 }),
            ("every 11th 3 ms", &|k: u64| if k % 11 == 5 { 3 } else { 1 }),
        ] {
            let (cycles, st) = play_on_robot_clock(gaps);
            let w = worst_differences(&cycles);
            println!("{name}: worst v/a/j {w:.3?}, {st:?}");
            assert!(w.iter().all(|x| *x <= 1.0), "{name}: {w:?}");
            assert_eq!(st.blends, 0, "{name}: {st:?}");
            let last = cycles.last().unwrap();
            assert!(
                last.iter().zip(&end).all(|(a, b)| (a - b).abs() < 1e-9),
                "{name}"
            );
            if name != "1 ms" {
                assert!(
                    st.late_ticks > 10 && st.lost_ticks >= st.late_ticks,
                    "{st:?}"
                );
            }
        }
    }

    #[test]
    fn a_tick_of_twenty_ms_mid_swing_rejoins_the_plan_by_a_blend_within_the_limits() {
        // 19 commands lost at 0.6 s, where the swing moves fastest through its turn.
        let (cycles, st) = play_on_robot_clock(&|k| if k == 600 { 20 } else { 1 });
        let w = worst_differences(&cycles[600 + 19..]);
        println!("20 ms: worst v/a/j after the gap {w:.3?}, {st:?}");
        assert_eq!((st.late_ticks, st.lost_ticks), (1, 19), "{st:?}");
        assert!(w.iter().all(|x| *x <= 1.0), "{w:?}");
        assert!(st.blends >= 1, "the extrapolation left the plan: {st:?}");
        let end = swing(2_000_000_000)[0];
        let last = cycles.last().unwrap();
        assert!(last.iter().zip(&end).all(|(a, b)| (a - b).abs() < 1e-9));
    }

    #[test]
    fn setpoints_not_sent_mid_blend_are_continued_from_the_boxs_extrapolation() {
        // A 20 ms gap at 0.6 s starts a blend back to the swing (jerk near the limits); the
        // robot then sends none of every 5th setpoint for the next 300 ms, which the box
        // replaces by its extrapolation. Told so, the follower continues from what the box
        // commanded, and every 1 ms cycle stays within the limits.
        let gaps = |k: u64| if k == 600 { 20 } else { 1 };
        let unsent = |k: u64| (601..900).contains(&k) && k.is_multiple_of(5);
        let (cycles, st) = play_with_unsent(&gaps, &unsent, true);
        let w = worst_differences(&cycles[600 + 19..]);
        println!("told: worst v/a/j {w:.3?}, {st:?}");
        assert!(w.iter().all(|x| *x <= 1.0), "{w:?}");
        let n = (0..2000).filter(|k| unsent(*k)).count() as u64;
        assert!(st.blends >= 1 && st.unsent_ticks == n, "{st:?}");
        let end = swing(2_000_000_000)[0];
        let last = cycles.last().unwrap();
        assert!(last.iter().zip(&end).all(|(a, b)| (a - b).abs() < 1e-9));
        // Not told, it differences its next setpoints against a command the box never got.
        let (cycles, _) = play_with_unsent(&gaps, &unsent, false);
        let w = worst_differences(&cycles[600 + 19..]);
        println!("not told: worst v/a/j {w:.3?}");
        assert!(w.iter().any(|x| *x > 1.0), "{w:?}");
    }

    #[test]
    fn the_same_time_twice_repeats_the_last_setpoint() {
        let mut f = Follower::new(&panda::limits(), DT, FollowOptions::default()).unwrap();
        let a = f.tick(100 * DT, None, false, &swing);
        let b = f.tick(100 * DT, None, false, &swing);
        assert_eq!((a.q, a.dq), (b.q, b.dq));
        assert_eq!(f.stats().repeated_ticks, 1);
    }

    #[test]
    fn a_silent_guards_horizon_that_ends_on_the_plan_is_executed_to_its_end() {
        let (src, stats) = play(0.0);
        assert_eq!(stats.guard_lost, 1);
        assert!(
            src[..N].iter().all(|s| *s == SetpointSource::Guard),
            "left before its end"
        );
        assert!(src[N..].iter().all(|s| *s == SetpointSource::Plan));
        assert_eq!(stats.blends, 0, "{stats:?}");
    }

    #[test]
    fn a_silent_guards_horizon_that_ends_off_the_plan_is_left_by_a_blend_before_its_end() {
        let (src, stats) = play(0.02);
        let blend_from = src
            .iter()
            .position(|s| *s == SetpointSource::BlendToPlan)
            .expect("a blend back to the plan");
        // Left `blend_s` (0.2 s) before the end, not later.
        assert!(blend_from <= N - 199, "blend from tick {blend_from}");
        assert!(
            src[..blend_from]
                .iter()
                .all(|s| *s == SetpointSource::Guard)
        );
        assert!(stats.blends >= 1 && *src.last().unwrap() == SetpointSource::Plan);
    }
}
