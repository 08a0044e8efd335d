//! Taking over what the robot executes: an offset, a state in motion, a whole executed
//! horizon, and the settle from it back onto the plan.

use super::*;

impl OnlineGuard {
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
                r.set_out(k, s[0], s[1], s[2]);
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
    pub(super) fn sample_at_or_after(&self, t_ns: u64) -> (usize, f64) {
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
    pub(super) fn settle_from(&mut self, i0: usize, t0: f64, offset: &[Joints; 3]) -> bool {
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
}
