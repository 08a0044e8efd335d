//! Leaving a horizon for the plan: where to rejoin it, and the jerk-limited blend there.

use super::*;

impl Follower {
    /// Whether a held horizon that still covers now (`t_ns`) ends on the robot's plan: the
    /// plan's state one tick after the horizon's last sample is a step the robot can make
    /// from that sample ([`Follower::continuous`]). Such a horizon — a correction that has
    /// rejoined the plan, or that comes to rest with it at the plan's end — is executed to
    /// its end by a silent guard and handed to the plan there without a blend; blending back
    /// to the plan earlier would leave a correction the guard checked for a plan it found
    /// unsafe.
    pub(super) fn rejoins_plan(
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
    pub(super) fn target_at(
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
    pub(super) fn blend_step(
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
    pub(super) fn plan_move(
        &mut self,
        from: &[Joints; 3],
        to: &[Joints; 3],
        tau: f64,
    ) -> Option<f64> {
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
