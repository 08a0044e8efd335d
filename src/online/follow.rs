//! The robot side of the online guard: which setpoint a robot executes each tick, given the
//! newest corrected horizon it holds and its own plan — and never a step.

use rsruckig::prelude::*;

use super::input::{DOF, InputFault, Joints, check_joints};
use crate::guard::retime::{MIN_DOF, QuietErrors};
use crate::online::flags;
use crate::robot::JointLimits;
use crate::trajectory::hermite5_joints;

mod blend;
mod corrected;
mod fci;

pub use corrected::{CorrectedRef, check_corrected};
use fci::FciHistory;
pub use fci::MAX_LOST_TICKS;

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

/// What the follower did so far (`#[repr(C)]`, eleven `u64`: `slipguard_follow_stats` in the
/// robot library's C header).
#[repr(C)]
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
    /// Blends started from the state the control box's last three commands are a path of
    /// (the quadratic through them) because the last setpoint's claimed velocity and
    /// acceleration were not a jerk-limited continuation of them: the setpoint's `dq` and
    /// `ddq` change by more than a tick's worth there, its positions do not.
    pub rebased_blends: u64,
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
        let mut from = last;
        if self.blend.is_none() && !steps(self) {
            self.blend = Some(self.opts.blend_s);
            self.stats.blends += 1;
            // The move starts from the last setpoint's state where the box's last three
            // commands are a jerk-limited path to it, else from the state of the quadratic
            // through them. The two part when a setpoint was taken that the box's
            // differences accept but whose derivatives its history does not continue (the
            // first after lost ticks, which the box extrapolated, or a horizon whose `ddq`
            // its `q` does not follow); a jerk-limited move from the claimed state then
            // steps past the jerk limit in the box's differences.
            if self.fci.seeded && self.on_grid(h_ns) && !self.fci.leads_to(&last, self) {
                from = self.fci.state(self.dt_ns as f64 * 1e-9);
                self.stats.rebased_blends += 1;
            }
        }
        let Some(tau) = self.blend else {
            self.executed(t_ns, now, h_ns);
            return out(now, false);
        };
        self.stats.blend_ticks += 1;
        let next = self.blend_step(&from, t_ns, h_ns, tau, live, plan, &now);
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
}

#[cfg(test)]
mod tests;
