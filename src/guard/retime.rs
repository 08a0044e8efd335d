//! Jerk-limited re-timing of a window of a joint trajectory with Ruckig (rsruckig): from the
//! original state at the window's start through the corrected configuration at the slip
//! sample, back onto the original state at the window's end (see [`Retimer::retime`]). Each segment keeps its original
//! duration (`minimum_duration`, checked), stays within the joint position limits and within
//! the velocity, acceleration and jerk limits scaled by a safety factor, and matches position,
//! velocity and acceleration at both ends (so the result is C2 across the window's edges).
//! Samples outside the window are not touched. Fixed seven joints on the stack.

#![allow(clippy::needless_range_loop)] // per-joint arrays of Ruckig's input read clearer by index

use rsruckig::prelude::*;

use crate::robot::JointLimits;

mod error;
mod limits;
mod options;

pub use error::{Infeasibility, QuietErrors, RetimeError, RuckigFailure};
use limits::*;
pub use options::{HoldWindow, RetimeOptions, Window};

/// The lowest and highest position (rad) of each of the 7 slots over samples `samples` of
/// the flat (`n × 7`) positions (`+∞` and `−∞` for none).
fn position_range(q: &[f64], samples: std::ops::Range<usize>) -> ([f64; DOF], [f64; DOF]) {
    let (mut lo, mut hi) = ([f64::INFINITY; DOF], [f64::NEG_INFINITY; DOF]);
    for i in samples {
        for k in 0..DOF {
            let x = q[i * DOF + k];
            lo[k] = lo[k].min(x);
            hi[k] = hi[k].max(x);
        }
    }
    (lo, hi)
}

/// Adds the constant offset `d` (rad) to the positions of samples `samples` of the flat
/// (`n × 7`) positions.
fn add_position(q: &mut [f64], samples: std::ops::Range<usize>, d: &[f64; DOF]) {
    for i in samples {
        for k in 0..DOF {
            q[i * DOF + k] += d[k];
        }
    }
}

/// Joints of the re-timed chain, [`crate::robot::DOF`] (the Panda; 7-joint URDF chains
/// alike); a 6-joint chain is carried in these 7 slots with a phantom seventh joint that
/// never moves.
pub use crate::robot::DOF;

/// The fewest joints a re-timed chain may have (a 6-joint arm, e.g. a UR5e).
pub const MIN_DOF: usize = 6;

/// The Ruckig generator and its buffers.
pub struct Retimer {
    /// The limits in 7 slots ([`pack_limits`]), packed once here rather than from the
    /// `Vec`s on every call.
    limits: LimitArrays,
    /// Joints of the arrays it re-times: 7, or 6 (then carried in 7 slots, the seventh a
    /// phantom that never moves; [`Retimer::retime`] takes 6-joint arrays, the 7-slot methods
    /// take arrays of 7 slots whose seventh stays 0).
    dof: usize,
    /// The window of 6-joint arrays in 7 slots, for [`Retimer::retime`].
    padded: [Vec<f64>; 3],
    dt: f64,
    otg: Ruckig<DOF, QuietErrors>,
    input: InputParameter<DOF>,
    traj: Trajectory<DOF>,
    /// Segment A's samples before they are applied (grown once, then reused).
    scratch: Vec<f64>,
    opts: RetimeOptions,
}

impl std::fmt::Debug for Retimer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Retimer").field("opts", &self.opts).finish()
    }
}

/// Velocity, acceleration and jerk headroom per joint.
type Room = (
    DataArrayOrVec<f64, DOF>,
    DataArrayOrVec<f64, DOF>,
    DataArrayOrVec<f64, DOF>,
);

type State<'a> = (&'a [f64; DOF], &'a [f64; DOF], &'a [f64; DOF]);

impl Retimer {
    /// A re-timer for `limits` (of 7 joints, or of 6: see [`Retimer::retime`]) at time step
    /// `dt` (s).
    pub fn new(limits: &JointLimits, dt: f64, opts: RetimeOptions) -> Result<Self, RetimeError> {
        if !(MIN_DOF..=DOF).contains(&limits.len()) {
            return Err(RetimeError::Shape);
        }
        let input = InputParameter::<DOF>::new(None);
        Ok(Self {
            limits: pack_limits(limits),
            dof: limits.len(),
            padded: [Vec::new(), Vec::new(), Vec::new()],
            dt,
            otg: Ruckig::new(None, dt),
            input,
            traj: Trajectory::new(None),
            scratch: Vec::new(),
            opts,
        })
    }

    /// Sets the time step (s) of the arrays [`Retimer::retime`] works on.
    pub fn set_dt(&mut self, dt: f64) {
        self.dt = dt;
    }

    /// Grows the scratch buffer for windows of up to `samples` samples now, so that
    /// [`Retimer::retime`] never allocates later.
    pub fn reserve(&mut self, samples: usize) {
        let need = 3 * DOF * samples;
        if self.scratch.len() < need {
            self.scratch.resize(need, 0.0);
        }
    }

    /// The options.
    pub fn options(&self) -> &RetimeOptions {
        &self.opts
    }

    fn segment(
        &mut self,
        from: State<'_>,
        to: State<'_>,
        duration: f64,
    ) -> Result<(), RetimeError> {
        for k in 0..DOF {
            self.input.current_position[k] = from.0[k];
            self.input.current_velocity[k] = from.1[k];
            self.input.current_acceleration[k] = from.2[k];
            self.input.target_position[k] = to.0[k];
            self.input.target_velocity[k] = to.1[k];
            self.input.target_acceleration[k] = to.2[k];
        }
        self.input.minimum_duration = Some(duration);
        let infeasible = |reason| RetimeError::Infeasible { duration, reason };
        // Ruckig formats a message (allocating) for inputs it rejects; the one it can be
        // given here, a target past the position limits, is caught first.
        for k in 0..DOF {
            let (lo, hi) = match (&self.input.min_position, &self.input.max_position) {
                (Some(lo), Some(hi)) => (lo[k], hi[k]),
                _ => (f64::NEG_INFINITY, f64::INFINITY),
            };
            if !(lo <= to.0[k] && to.0[k] <= hi) {
                return Err(infeasible(Infeasibility::PositionLimit(k + 1)));
            }
        }
        if let Some(why) = RuckigFailure::of(self.otg.calculate(&self.input, &mut self.traj)) {
            return Err(infeasible(Infeasibility::NoProfile(why)));
        }
        let got = self.traj.get_duration();
        if (got - duration).abs() > 1e-9 {
            return Err(infeasible(Infeasibility::Slower(got)));
        }
        Ok(())
    }

    /// Limits for a rest-to-rest offset of `d` (per joint) over `t` seconds that spread it
    /// over the whole segment instead of using the joint's full (very high) jerk limit: jerk
    /// `36·|d|/t³` (a bang-bang jerk profile needs `32·|d|/t³`), acceleration `9·|d|/t²`
    /// (it peaks at `8·|d|/t²`), velocity `2.25·|d|/t` (peak `2·|d|/t`), each capped by the
    /// headroom `room`; when a cap binds, Ruckig decides whether the duration is still
    /// reachable.
    fn gentle(&mut self, room: &Room, d: &[f64; DOF], t: f64) {
        for k in 0..DOF {
            let m = d[k].abs().max(1e-9);
            self.input.max_velocity[k] = (2.25 * m / t).min(room.0[k]);
            self.input.max_acceleration[k] = (9.0 * m / (t * t)).min(room.1[k]);
            self.input.max_jerk[k] = (36.0 * m / (t * t * t)).min(room.2[k]);
        }
    }

    fn write(&self, t: f64, q: &mut [f64], dq: &mut [f64], ddq: &mut [f64]) {
        let mut p = DataArrayOrVec::<f64, DOF>::new(None, 0.0);
        let mut v = DataArrayOrVec::<f64, DOF>::new(None, 0.0);
        let mut a = DataArrayOrVec::<f64, DOF>::new(None, 0.0);
        self.traj.at_time(
            t,
            &mut Some(&mut p),
            &mut Some(&mut v),
            &mut Some(&mut a),
            &mut None,
            &mut None,
        );
        for k in 0..DOF {
            q[k] = p[k];
            dq[k] = v[k];
            ddq[k] = a[k];
        }
    }

    /// Re-times `window` of the flat (`n × dof`, 7 or 6 joints) arrays so that sample
    /// `window.slip` reaches `q_new` (rad, `dof` values). The correction is added to the original motion as a jerk-limited offset
    /// `δ(t)`: from zero at `start` to `q_new − q(slip)` (at rest) at `slip` and back to zero at
    /// `end`, each segment of its original duration. `δ`'s limits are the headroom the original
    /// motion leaves in the window (`factor·limit − max |original|` per joint and derivative,
    /// positions within the joint limits), so the sum stays within the limits; the original
    /// motion's own shape is kept, and only the correction is added. The result matches
    /// position, velocity and acceleration at both window edges (C2). On error nothing is
    /// changed.
    pub fn retime(
        &mut self,
        q: &mut [f64],
        dq: &mut [f64],
        ddq: &mut [f64],
        window: Window,
        q_new: &[f64],
    ) -> Result<(), RetimeError> {
        let d = self.dof;
        let n = q.len() / d;
        let Window { start, slip, end } = window;
        if q_new.len() != d
            || dq.len() != q.len()
            || ddq.len() != q.len()
            || !(start < slip && slip < end && end < n)
        {
            return Err(RetimeError::Shape);
        }
        let delta: [f64; DOF] = std::array::from_fn(|k| {
            if k < d {
                q_new[k] - q[slip * d + k]
            } else {
                0.0
            }
        });
        if d < DOF {
            return self.retime_padded(q, dq, ddq, window, &delta);
        }
        self.hold_in_slots(
            q,
            dq,
            ddq,
            HoldWindow {
                start,
                hold_start: slip,
                hold_end: slip,
                end,
            },
            &delta,
        )
    }

    /// Adds to the flat (`n × 7` slots; on a 6-joint re-timer the seventh slot is unused and
    /// stays as it is) arrays a jerk-limited, rest-to-rest joint offset move of
    /// `delta` (rad) from sample `start` to sample `reach`, held from there to the arrays'
    /// end: sample `i` of `start+1..=reach` gets `δ(t_i − t_start)` added (position,
    /// velocity and acceleration), every later sample gets `delta`. On arrays that hold no
    /// offset this *reaches* one; on arrays that hold a constant offset `d` from `start` on,
    /// `delta = −d` *releases* it. The move's limits are the headroom the arrays' motion
    /// leaves over `start..=reach` (positions over `start..n`), so the sum stays within the
    /// limits scaled by `limit_factor`; the result is C2 at `start` and `reach`, and samples
    /// up to `start` are not touched. On error nothing is changed. Allocation-free on
    /// success and on failure (inputs Ruckig would reject with a formatted message are
    /// caught first).
    pub fn retime_move(
        &mut self,
        q: &mut [f64],
        dq: &mut [f64],
        ddq: &mut [f64],
        start: usize,
        reach: usize,
        delta: &[f64; DOF],
    ) -> Result<(), RetimeError> {
        let dt = self.dt;
        let n = q.len() / DOF;
        if dq.len() != q.len()
            || ddq.len() != q.len()
            || !(start < reach && reach < n)
            || !delta.iter().all(|d| d.is_finite())
            || !self.unused_clear(delta)
        {
            return Err(RetimeError::Shape);
        }
        let lim = self.limits;
        let (qlo, qhi) = position_range(q, start..n);
        let room = room_over(&lim, self.opts.limit_factor, dt, dq, ddq, start, reach)?;
        // The move starts at 0: when the arrays' own motion is past a limit, that is not the
        // move's to fix (and Ruckig must not be handed a start it rejects).
        self.bound_positions(
            std::array::from_fn(|k| (lim.q_min[k] - qlo[k]).min(0.0)),
            std::array::from_fn(|k| (lim.q_max[k] - qhi[k]).max(0.0)),
        );
        let duration = (reach - start) as f64 * dt;
        self.gentle(&room, delta, duration);
        let zero = [0.0; DOF];
        self.segment((&zero, &zero, &zero), (delta, &zero, &zero), duration)?;
        self.add_segment((q, dq, ddq), start + 1..=reach, |i| (i - start) as f64 * dt);
        add_position(q, reach + 1..n, delta);
        Ok(())
    }

    /// Adds to the flat (`n × 7` slots, as [`Retimer::retime_move`]) arrays a jerk-limited
    /// joint offset that starts in motion
    /// and comes to rest: sample `start + j` (`j ≥ 0`, sample `start` included) gets
    /// `δ(t0 + j·dt)` added, where `δ` runs from `from` (offset position, velocity and
    /// acceleration; rad, rad/s, rad/s²) at `δ`'s time 0 to `to` at rest at time
    /// `t0 + (reach − start)·dt`, and every sample after `reach` gets `to`. `t0` (s, ≥ 0,
    /// less than a step) places `δ`'s start before sample `start`, for a state measured
    /// between samples. This is how a guard that starts while the robot executes someone
    /// else's correction continues from what the robot does. The limits are the headroom
    /// the arrays' motion leaves over `start..=reach` (scaled by `limit_factor`), made gentle
    /// for the size of the move like [`Retimer::retime_move`]'s; positions stay inside the
    /// joint limits. On error nothing is changed; allocation-free on success and failure.
    #[allow(clippy::too_many_arguments)]
    pub fn retime_settle(
        &mut self,
        q: &mut [f64],
        dq: &mut [f64],
        ddq: &mut [f64],
        start: usize,
        reach: usize,
        t0: f64,
        from: &[[f64; DOF]; 3],
        to: &[f64; DOF],
    ) -> Result<(), RetimeError> {
        let dt = self.dt;
        let n = q.len() / DOF;
        if dq.len() != q.len()
            || ddq.len() != q.len()
            || !(start < reach && reach < n)
            || !(t0.is_finite() && (0.0..dt).contains(&t0))
            || !from
                .iter()
                .chain(std::iter::once(to))
                .flatten()
                .all(|x| x.is_finite())
            || !from
                .iter()
                .chain(std::iter::once(to))
                .all(|v| self.unused_clear(v))
        {
            return Err(RetimeError::Shape);
        }
        let lim = self.limits;
        let (qlo, qhi) = position_range(q, start..n);
        let room = room_over(&lim, self.opts.limit_factor, dt, dq, ddq, start, reach)?;
        // The offset's own start is where the robot is: allowed, even where the arrays'
        // motion plus it is at a limit (not the settle's to fix).
        self.bound_positions(
            std::array::from_fn(|k| (lim.q_min[k] - qlo[k]).min(from[0][k]).min(to[k])),
            std::array::from_fn(|k| (lim.q_max[k] - qhi[k]).max(from[0][k]).max(to[k])),
        );
        let duration = t0 + (reach - start) as f64 * dt;
        // Gentle for the largest of the move, the distance the velocity carries over the
        // move and the acceleration's; never below the start state's own velocity and
        // acceleration (Ruckig cannot start outside its limits).
        let size: [f64; DOF] = std::array::from_fn(|k| {
            (to[k] - from[0][k])
                .abs()
                .max(from[1][k].abs() * duration)
                .max(from[2][k].abs() * duration * duration)
        });
        self.gentle(&room, &size, duration);
        for k in 0..DOF {
            let (v, a) = (from[1][k].abs(), from[2][k].abs());
            if v > room.0[k] || a > room.1[k] {
                return Err(RetimeError::Infeasible {
                    duration,
                    reason: Infeasibility::NoHeadroom(k + 1),
                });
            }
            self.input.max_velocity[k] = self.input.max_velocity[k].max(v * 1.01).min(room.0[k]);
            self.input.max_acceleration[k] =
                self.input.max_acceleration[k].max(a * 1.01).min(room.1[k]);
        }
        let zero = [0.0; DOF];
        self.segment((&from[0], &from[1], &from[2]), (to, &zero, &zero), duration)?;
        self.add_segment((q, dq, ddq), start..=reach, |i| {
            t0 + (i - start) as f64 * dt
        });
        add_position(q, reach + 1..n, to);
        Ok(())
    }

    /// [`Retimer::retime`] of `d < 7`-joint arrays: their window copied into 7 slots (the
    /// phantom joints at rest at 0, so their offset is 0), re-timed there, copied back.
    fn retime_padded(
        &mut self,
        q: &mut [f64],
        dq: &mut [f64],
        ddq: &mut [f64],
        window: Window,
        delta: &[f64; DOF],
    ) -> Result<(), RetimeError> {
        let d = self.dof;
        let Window { start, slip, end } = window;
        let len = end - start + 1;
        let mut padded = std::mem::take(&mut self.padded);
        for (buf, src) in padded.iter_mut().zip([&*q, &*dq, &*ddq]) {
            buf.clear();
            buf.resize(len * DOF, 0.0);
            for i in 0..len {
                buf[i * DOF..i * DOF + d]
                    .copy_from_slice(&src[(start + i) * d..(start + i + 1) * d]);
            }
        }
        let [pq, pdq, pddq] = &mut padded;
        let r = self.hold_in_slots(
            pq,
            pdq,
            pddq,
            HoldWindow {
                start: 0,
                hold_start: slip - start,
                hold_end: slip - start,
                end: len - 1,
            },
            delta,
        );
        if r.is_ok() {
            for (buf, dst) in padded.iter().zip([q, dq, ddq]) {
                for i in 0..len {
                    dst[(start + i) * d..(start + i + 1) * d]
                        .copy_from_slice(&buf[i * DOF..i * DOF + d]);
                }
            }
        }
        self.padded = padded;
        r
    }

    /// Adds the joint offset `delta` (rad) to samples `hold_start..=hold_end` of the flat
    /// (`n × 7`) arrays, reached from zero at `start` and returning to zero at `end` by
    /// jerk-limited segments of their original durations, within the headroom the motion
    /// leaves (see [`Retimer::retime`], which is the case `hold_start == hold_end`). C2 at the
    /// window's edges; on error nothing is changed. Allocation-free once
    /// [`Retimer::reserve`] covered the window.
    pub fn retime_hold(
        &mut self,
        q: &mut [f64],
        dq: &mut [f64],
        ddq: &mut [f64],
        window: HoldWindow,
        delta: &[f64; DOF],
    ) -> Result<(), RetimeError> {
        if !self.unused_clear(delta) {
            return Err(RetimeError::Shape);
        }
        self.hold_in_slots(q, dq, ddq, window, delta)
    }

    /// Bounds the move's positions (rad, relative to where it starts) for the next segment.
    fn bound_positions(&mut self, lo: [f64; DOF], hi: [f64; DOF]) {
        let mut l = DataArrayOrVec::<f64, DOF>::new(None, 0.0);
        let mut h = DataArrayOrVec::<f64, DOF>::new(None, 0.0);
        for k in 0..DOF {
            l[k] = lo[k];
            h[k] = hi[k];
        }
        self.input.min_position = Some(l);
        self.input.max_position = Some(h);
    }

    /// Adds the segment planned last, sampled at `t_of(i)` (s), to samples `samples` of the
    /// flat (`n × 7`) arrays: position, velocity and acceleration.
    fn add_segment(
        &self,
        (q, dq, ddq): (&mut [f64], &mut [f64], &mut [f64]),
        samples: std::ops::RangeInclusive<usize>,
        t_of: impl Fn(usize) -> f64,
    ) {
        let mut s = [[0.0; DOF]; 3];
        for i in samples {
            let [sp, sv, sa] = &mut s;
            self.write(t_of(i), sp, sv, sa);
            for k in 0..DOF {
                q[i * DOF + k] += s[0][k];
                dq[i * DOF + k] += s[1][k];
                ddq[i * DOF + k] += s[2][k];
            }
        }
    }

    /// True when the slots of `v` past the chain's joints (the seventh, on a 6-joint chain)
    /// are 0: the 7-slot methods move the chain's joints only.
    fn unused_clear(&self, v: &[f64; DOF]) -> bool {
        v.iter().skip(self.dof).all(|x| *x == 0.0)
    }

    /// [`Retimer::retime_hold`] on arrays of 7 slots per sample, whatever the chain's joints.
    fn hold_in_slots(
        &mut self,
        q: &mut [f64],
        dq: &mut [f64],
        ddq: &mut [f64],
        window: HoldWindow,
        delta: &[f64; DOF],
    ) -> Result<(), RetimeError> {
        let dt = self.dt;
        let lim = self.limits;
        let n = q.len() / DOF;
        let HoldWindow {
            start,
            hold_start: hs,
            hold_end: he,
            end,
        } = window;
        if dq.len() != q.len()
            || ddq.len() != q.len()
            || !(start < hs && hs <= he && he < end && end < n)
            || !delta.iter().all(|d| d.is_finite())
        {
            return Err(RetimeError::Shape);
        }
        let f = self.opts.limit_factor;
        let (qlo, qhi) = position_range(q, start..end + 1);
        let room_a = room_over(&lim, f, dt, dq, ddq, start, hs)?;
        let room_b = room_over(&lim, f, dt, dq, ddq, he, end)?;
        self.bound_positions(
            std::array::from_fn(|k| lim.q_min[k] - qlo[k]),
            std::array::from_fn(|k| lim.q_max[k] - qhi[k]),
        );
        let zero = [0.0; DOF];
        let delta = *delta;
        // Segment A (start → hold start) into scratch; segment B (hold end → end) after it,
        // so that a failure of either leaves the arrays intact.
        self.gentle(&room_a, &delta, (hs - start) as f64 * dt);
        self.segment(
            (&zero, &zero, &zero),
            (&delta, &zero, &zero),
            (hs - start) as f64 * dt,
        )?;
        let need = 3 * DOF * (hs - start);
        if self.scratch.len() < need {
            // The only allocation: the first time a window this long is re-timed.
            self.scratch.resize(need, 0.0);
        }
        let mut a_part = std::mem::take(&mut self.scratch);
        for (j, i) in (start + 1..=hs).enumerate() {
            let (qa, rest) = a_part[3 * DOF * j..3 * DOF * (j + 1)].split_at_mut(DOF);
            let (va, aa) = rest.split_at_mut(DOF);
            self.write((i - start) as f64 * dt, qa, va, aa);
        }
        self.gentle(&room_b, &delta, (end - he) as f64 * dt);
        if let Err(e) = self.segment(
            (&delta, &zero, &zero),
            (&zero, &zero, &zero),
            (end - he) as f64 * dt,
        ) {
            self.scratch = a_part;
            return Err(e);
        }
        add_position(q, hs + 1..he + 1, &delta);
        if he + 1 < end {
            self.add_segment((q, dq, ddq), he + 1..=end - 1, |i| (i - he) as f64 * dt);
        }
        for (j, i) in (start + 1..=hs).enumerate() {
            let chunk = &a_part[3 * DOF * j..3 * DOF * (j + 1)];
            for k in 0..DOF {
                q[i * DOF + k] += chunk[k];
                dq[i * DOF + k] += chunk[DOF + k];
                ddq[i * DOF + k] += chunk[2 * DOF + k];
            }
        }
        self.scratch = a_part;
        Ok(())
    }
}
