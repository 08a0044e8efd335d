//! The online slow-down's scheduling: planning it for a run no reorientation can reach in
//! time, lengthening it while the run grows, and checking it as the robot will execute it
//! (see [`crate::online::speed`] for the speed factor itself).

use super::*;

impl OnlineGuard {
    /// The margin of absolute plan sample `abs` as the robot will execute it under the speed
    /// profile: `q̇ = p′·s`, `q̈ = p″·s² + p′·ṡ` at the wall time it is reached; `+∞` when
    /// that acceleration is past a limit or the prediction fails.
    pub(super) fn scaled_margin(&mut self, abs: i64) -> f64 {
        let k = idx(abs);
        let w = self.speed.wall_time(self.t_abs(abs) as f64).max(0.0) as u64;
        let (sp, ds) = self.speed.speed(w);
        let r = &self.ring;
        let q = r.out_q[k];
        let dq: Joints = std::array::from_fn(|j| r.out_dq[k][j] * sp);
        let ddq: Joints = std::array::from_fn(|j| r.out_ddq[k][j] * sp * sp + r.out_dq[k][j] * ds);
        if self.model.chain.limits().check_acceleration(&ddq).is_some() {
            return f64::INFINITY;
        }
        self.scaled_predict(&q, &dq, &ddq)
    }

    /// The speed factors of `slow_factors` below `below` for the output in ring slot `k`,
    /// held (`q̇·c`, `q̈·c²`): the largest at which it is safe by [`SLOW_MARGIN`], and the
    /// slowest tried.
    pub(super) fn slow_factor(
        &mut self,
        k: usize,
        below: f64,
        safety: f64,
    ) -> (Option<f64>, Option<f64>) {
        let (q, dq, ddq) = (
            self.ring.out_q[k],
            self.ring.out_dq[k],
            self.ring.out_ddq[k],
        );
        let mut slowest = None;
        for c in self.model.opts.slow_factors {
            if !(c > 0.0 && c < below - 1e-9) {
                continue;
            }
            slowest = Some(c);
            let dqs: Joints = std::array::from_fn(|j| dq[j] * c);
            let ddqs: Joints = std::array::from_fn(|j| ddq[j] * c * c);
            if self.scaled_predict(&q, &dqs, &ddqs) <= -safety - SLOW_MARGIN {
                return (Some(c), slowest);
            }
        }
        (None, slowest)
    }

    pub(super) fn scaled_predict(&mut self, q: &Joints, dq: &Joints, ddq: &Joints) -> f64 {
        let d = self.model.dof;
        match self
            .model
            .predict(&mut self.data, used(d, q), used(d, dq), used(d, ddq))
        {
            Ok(p) => self.model.gsfs.margin(&p.wrench),
            Err(_) => f64::INFINITY,
        }
    }

    /// The last resort for the run `run_start..=run_end` (worst sample `k`) when no reorientation
    /// can be in place in time: slows the plan down from the commit window on — the largest speed
    /// factor (of `slow_factors`, below any that failed its check) at which the worst sample is
    /// safe, reached before the run starts, held until it ends, then back to full speed — and
    /// checks it over the next cycles: the phase that checks it, `None` when none fits (or
    /// one is already planned).
    pub(super) fn try_slow(
        &mut self,
        now_ns: u64,
        run_start: usize,
        k: usize,
        run_end: usize,
        report: &mut CycleReport,
    ) -> Option<Phase> {
        if !self.model.opts.slow_down || self.speed.event.is_some() || k >= self.len {
            return None;
        }
        let safety = self.model.opts.guard.reorient.safety;
        let kk = self.k(k);
        let c = self.slow_factor(kk, self.slow.cap, safety).0?;
        let w_s = now_ns.saturating_add(self.model.opts.commit_ns);
        let tau_s = self.speed.plan_time(w_s);
        let tau_rs = self.t_ns(run_start) as f64;
        let avail = (tau_rs - tau_s) * 1e-9;
        // A ramp adds `p′·ṡ` to the acceleration (|ṡ| ≤ 1.875·(1 − c)/T): each ramp is at
        // least as long as the acceleration headroom of the samples it may run over allows.
        let free = self.first_free(now_ns);
        let (Some(t_down_min), Some(t_up_min)) = (
            self.ramp_floor(free, run_start, c),
            self.ramp_floor(run_end, self.len.saturating_sub(1), c),
        ) else {
            return None;
        };
        let t_down = self
            .model
            .opts
            .slow_ramp_s
            .max(t_down_min)
            .min(2.0 * avail / (1.0 + c));
        if t_down < MIN_SLOW_RAMP_S.max(t_down_min) {
            return None;
        }
        let t_up = self.model.opts.slow_ramp_s.max(t_up_min);
        let tau_down_end = tau_s + t_down * (1.0 + c) / 2.0 * 1e9;
        let tau_re = self.t_ns(run_end) as f64 + self.dt_ns as f64;
        let hold = ((tau_re - tau_down_end) * 1e-9 / c).max(0.0);
        let ev = SlowDown::quantized(w_s, c, t_down, hold, t_up, self.dt_ns);
        self.speed.event = Some(ev);
        self.totals.slowdowns += 1;
        self.slow.slowed.push(Span {
            start: self.base + run_start as i64,
            end: self.base + run_end as i64,
        });
        // Check every plan sample the event touches that the horizon holds.
        let first = self.base + ((tau_s - self.t_ns(0) as f64) / self.dt_ns as f64).floor() as i64;
        let tau_end = self.speed.plan_time(ev.end_ns());
        let last = self.base + ((tau_end - self.t_ns(0) as f64) / self.dt_ns as f64).ceil() as i64;
        let check = Phase::SlowCheck {
            next: first.max(self.base),
            end: last.min(self.base + self.len as i64 - 1),
            worst: f64::NEG_INFINITY,
        };
        report.last_correction = Some(OnlineCorrection {
            kind: CorrectionKind::SlowDown,
            t_ns: self.t_ns(k),
            angle_deg: c,
            margin_before: self.ring.margin[kk],
            margin_after: self.ring.margin[kk],
            window_ns: (ev.start_ns, ev.end_ns()),
        });
        Some(check)
    }

    /// A slowed run that was still growing at the horizon's end when its slow-down was
    /// planned, and has grown since: the slow-down's hold is lengthened to cover it (while
    /// its ramp back up is still outside the commit window) and the new part is checked: the
    /// phase that checks it, `None` when it did not.
    pub(super) fn extend_slow(&mut self, now_ns: u64, safety: f64) -> Option<Phase> {
        let e = self.speed.event?;
        let base = self.base;
        let span = self
            .slow
            .slowed
            .first_overlapping(base, base + self.len as i64 - 1)?;
        let Ok(mut i) = usize::try_from(span.end - base) else {
            return None;
        };
        while i + 1 < self.len && self.margin_at(i + 1) > -safety {
            i += 1;
        }
        let new_end = base + i as i64;
        let up_ns = e.up_ns();
        if new_end <= span.end || up_ns <= now_ns.saturating_add(self.model.opts.commit_ns) {
            return None;
        }
        let grow = (new_end - span.end) as f64 * self.dt_ns as f64 * 1e-9 / e.s_min;
        let ev = e.held_longer(grow, self.dt_ns);
        self.speed.event = Some(ev);
        self.slow.slowed.set_end(span.start, new_end);
        let tau_end = self.speed.plan_time(ev.end_ns());
        let last = base + ((tau_end - self.t_ns(0) as f64) / self.dt_ns as f64).ceil() as i64;
        Some(Phase::SlowCheck {
            next: span.end.max(base),
            end: last.min(base + self.len as i64 - 1),
            worst: self.slow.worst,
        })
    }

    /// No reorientation for the run `run_start..=run_end` (horizon indices, worst `k`): its
    /// slow-down is planned next cycle (one heavy step per cycle), or it joins the slow-down
    /// planned, or it fails now when slowing down is off or the slow-down cannot take it. The
    /// phase that follows (`Idle` when it failed).
    pub(super) fn slow_next(&mut self, run_start: usize, k: i64, run_end: usize) -> Phase {
        if self.model.opts.slow_down && self.speed.event.is_none() {
            return Phase::SlowPlan {
                run_start: self.base + run_start as i64,
                k: self.base + k.max(run_start as i64),
                run_end: self.base + run_end as i64,
            };
        }
        let joined = if self.model.opts.slow_down {
            self.join_slow(run_start, run_end)
        } else {
            None
        };
        joined.unwrap_or_else(|| {
            self.fail(run_start, run_end);
            Phase::Idle
        })
    }

    /// A run no reorientation reaches in time, found while a slow-down is planned (a replan
    /// moved a run under it, or a new one came into view): the slow-down's hold is lengthened
    /// to the run's end, while its ramp back up is still outside the commit window, and checked
    /// from there as the robot will execute it (planned again slower when that is not slow
    /// enough and it has not begun): the phase that checks it, `None` when it did not.
    pub(super) fn join_slow(&mut self, run_start: usize, run_end: usize) -> Option<Phase> {
        let e = self.speed.event?;
        let up_ns = e.up_ns();
        if up_ns <= self.now_ns.saturating_add(self.model.opts.commit_ns) || run_end >= self.len {
            return None;
        }
        let tau_up = self.speed.plan_time(up_ns);
        if (self.t_ns(run_start) as f64) < self.speed.plan_time(e.start_ns) {
            return None; // before the slow-down begins: not this one's to cover
        }
        let tau_re = self.t_ns(run_end) as f64 + self.dt_ns as f64;
        let ev = if tau_re > tau_up {
            e.held_longer((tau_re - tau_up) * 1e-9 / e.s_min, self.dt_ns)
        } else {
            e
        };
        self.speed.event = Some(ev);
        self.slow.slowed.push(Span {
            start: self.base + run_start as i64,
            end: self.base + run_end as i64,
        });
        let t0 = self.t_ns(0) as f64;
        let first = self.base
            + ((tau_up.min(self.t_ns(run_start) as f64) - t0) / self.dt_ns as f64).floor() as i64;
        let tau_end = self.speed.plan_time(ev.end_ns());
        let last = self.base + ((tau_end - t0) / self.dt_ns as f64).ceil() as i64;
        Some(Phase::SlowCheck {
            next: first.max(self.base),
            end: last.min(self.base + self.len as i64 - 1),
            worst: self.slow.worst,
        })
    }

    /// The margins of the first `n` (at most four) absolute plan samples of `abs` as the robot
    /// will execute them under the speed profile (as [`OnlineGuard::scaled_margin`]), predicted
    /// in one batched pass; `+∞` for one whose acceleration is past a limit, and past `n`.
    pub(super) fn scaled_margins4(&mut self, abs: &[i64; LANES], n: usize) -> [f64; LANES] {
        let zero = ([0.0; DOF], [0.0; DOF], [0.0; DOF]);
        let mut states = [zero; LANES];
        let mut ok = [false; LANES];
        let limits = self.model.chain.limits();
        for ((&a, st), ok) in abs.iter().zip(states.iter_mut()).zip(ok.iter_mut()).take(n) {
            let k = idx(a);
            let w = self.speed.wall_time(self.t_abs(a) as f64).max(0.0) as u64;
            let (sp, ds) = self.speed.speed(w);
            let r = &self.ring;
            let dq: Joints = std::array::from_fn(|j| r.out_dq[k][j] * sp);
            let ddq: Joints =
                std::array::from_fn(|j| r.out_ddq[k][j] * sp * sp + r.out_dq[k][j] * ds);
            *ok = limits.check_acceleration(&ddq).is_none();
            *st = (r.out_q[k], dq, ddq);
        }
        let mut out = [f64::INFINITY; LANES];
        // Lanes not asked for, or past a limit, repeat the first one predicted.
        let Some(first) = ok.iter().position(|&o| o) else {
            return out;
        };
        let d = self.model.dof;
        let lane = |l: usize| {
            let s = if ok[l] { &states[l] } else { &states[first] };
            (used(d, &s.0), used(d, &s.1), used(d, &s.2))
        };
        if let Ok(w) = self.model.batch.wrenches4(std::array::from_fn(lane)) {
            let m = self.model.gsfs.margins4_scan(&w, &mut self.scan_slow);
            for ((o, m), ok) in out.iter_mut().zip(m).zip(ok) {
                if ok {
                    *o = m;
                }
            }
        }
        out
    }

    /// A sample that arrives inside a slow-down is checked as it will be executed; one that
    /// the ramp back to full speed makes unsafe moves the ramp after it (the hold is
    /// lengthened) while the ramp has not begun.
    pub(super) fn check_arrival(&mut self, abs: i64, now_ns: u64) {
        if self.arrives_in_slow_down(abs) {
            let m = self.scaled_margin(abs);
            self.judge_arrival(abs, m, now_ns);
        }
    }

    /// [`OnlineGuard::check_arrival`] for the first `n` (at most four) samples of `abs`, in
    /// their order, predicted in one batched pass (one by one after a lengthened hold, which
    /// moves the times of the rest).
    pub(super) fn check_arrivals(&mut self, abs: &[i64; LANES], n: usize, now_ns: u64) {
        let Some(e) = self.speed.event else { return };
        let mut inside = [0i64; LANES];
        let mut m = 0;
        for &a in abs.iter().take(n) {
            if self.arrives_in_slow_down(a)
                && let Some(slot) = inside.get_mut(m)
            {
                *slot = a;
                m += 1;
            }
        }
        if m == 0 {
            return;
        }
        let margins = self.scaled_margins4(&inside, m);
        for (j, (&a, &mg)) in inside.iter().zip(&margins).take(m).enumerate() {
            if self.speed.event != Some(e) {
                for &b in inside.iter().take(m).skip(j) {
                    self.check_arrival(b, now_ns);
                }
                return;
            }
            self.judge_arrival(a, mg, now_ns);
        }
    }

    /// Whether absolute plan sample `abs` is reached while the slow-down is under way.
    fn arrives_in_slow_down(&self, abs: i64) -> bool {
        let Some(e) = self.speed.event else {
            return false;
        };
        let tau = self.t_abs(abs) as f64;
        tau >= self.speed.plan_time(e.start_ns) && tau <= self.speed.plan_time(e.end_ns())
    }

    /// The verdict on an arrival inside the slow-down with executed margin `m`.
    fn judge_arrival(&mut self, abs: i64, m: f64, now_ns: u64) {
        let Some(e) = self.speed.event else { return };
        let tau = self.t_abs(abs) as f64;
        let safety = self.model.opts.guard.reorient.safety;
        let up_ns = e.up_ns();
        let tau_up = self.speed.plan_time(up_ns);
        if m > -safety && tau >= tau_up && up_ns > now_ns.saturating_add(self.model.opts.commit_ns)
        {
            let grow = (tau - tau_up + self.dt_ns as f64) * 1e-9 / e.s_min;
            self.speed.event = Some(e.held_longer(grow, self.dt_ns));
            let m = self.scaled_margin(abs);
            self.slow.worst = self.slow.worst.max(m);
            self.slow.note(abs, m);
        } else {
            self.slow.worst = self.slow.worst.max(m);
            self.slow.note(abs, m);
        }
    }

    /// The shortest ramp of the speed factor between 1 and `c` (s) that keeps the executed
    /// acceleration `p″·s² + p′·ṡ` of horizon samples `from..=to` within `limit_factor` of
    /// the limits; `None` when some joint has no headroom there.
    pub(super) fn ramp_floor(&self, from: usize, to: usize, c: f64) -> Option<f64> {
        self.ramp_floor_at(from, to, 1.0, 1.0 - c)
    }

    /// [`OnlineGuard::ramp_floor`] for a ramp of the speed factor by `drop` below `level`
    /// (the factor is at most `level` all along it: `|p″|·level²` of the acceleration is the
    /// plan's, the rest is headroom for `p′·ṡ`).
    pub(super) fn ramp_floor_at(
        &self,
        from: usize,
        to: usize,
        level: f64,
        drop: f64,
    ) -> Option<f64> {
        let lim = self.model.chain.limits();
        let f = self.model.opts.guard.retime.limit_factor;
        let (mut vmax, mut amax) = ([0.0f64; DOF], [0.0f64; DOF]);
        for i in from..=to.min(self.len.saturating_sub(1)) {
            let k = self.k(i);
            for j in 0..DOF {
                vmax[j] = vmax[j].max(self.ring.out_dq[k][j].abs());
                amax[j] = amax[j].max(self.ring.out_ddq[k][j].abs());
            }
        }
        let mut t: f64 = 0.0;
        for j in 0..DOF {
            let room =
                f * lim.ddq_max.get(j).copied().unwrap_or(f64::INFINITY) - amax[j] * level * level;
            if room <= 0.0 {
                return self.ramp_floor_per_sample(from, to, level, drop);
            }
            t = t.max(1.875 * drop * vmax[j] / room);
        }
        Some(t)
    }

    /// [`OnlineGuard::ramp_floor_at`] for a span where some joint's largest acceleration
    /// leaves no headroom within `limit_factor` of its limit for the largest velocity (a plan
    /// that itself uses its acceleration up to that factor, as the UR5e swing does): each
    /// sample's velocity weighed against its own headroom, which is up to the limit itself
    /// where the plan's acceleration there is already past the factor; `None` when a moving
    /// joint has none at a sample.
    fn ramp_floor_per_sample(&self, from: usize, to: usize, level: f64, drop: f64) -> Option<f64> {
        let lim = self.model.chain.limits();
        let f = self.model.opts.guard.retime.limit_factor;
        let mut t: f64 = 0.0;
        for i in from..=to.min(self.len.saturating_sub(1)) {
            let k = self.k(i);
            for j in 0..DOF {
                let v = self.ring.out_dq[k][j].abs();
                if v == 0.0 {
                    continue;
                }
                let a_max = lim.ddq_max.get(j).copied().unwrap_or(f64::INFINITY);
                let a = self.ring.out_ddq[k][j].abs() * level * level;
                let room = if f * a_max > a {
                    f * a_max - a
                } else {
                    a_max - a
                };
                if room <= 0.0 {
                    return None;
                }
                t = t.max(1.875 * drop * v / room);
            }
        }
        Some(t)
    }
}
