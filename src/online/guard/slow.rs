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
    fn slow_factor(&mut self, k: usize, below: f64, safety: f64) -> (Option<f64>, Option<f64>) {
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
        let up_ns = e
            .start_ns
            .saturating_add(((e.ramp_down + e.hold) * 1e9) as u64);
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
        let up_ns = e
            .start_ns
            .saturating_add(((e.ramp_down + e.hold) * 1e9) as u64);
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
        let up_ns = e
            .start_ns
            .saturating_add(((e.ramp_down + e.hold) * 1e9) as u64);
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

    /// The slow-down under way leaves samples slipping ([`Slowing::bad`]: a later replan's
    /// arrivals, or its check): once its ramp must begin within [`DEEPEN_LEAD_NS`] (what
    /// was noted waits until then), and if the worst of them still slips as executed, it is
    /// deepened ([`SlowDown::deepened`]) to the largest speed factor below its own (of
    /// `slow_factors`) at which that sample is safe — the slowest when none is — inside its
    /// hold, reached as late as lets the ramp end before the worst sample's run (followed
    /// [`DEEPEN_SCAN`] samples either way), held until the plan has passed the run, then back
    /// to its level before its ramp up (its hold lengthened when needed), and only when
    /// that leaves no sample less safe ([`OnlineGuard::deeper_does_no_harm`]); then checked
    /// from the deeper level's start as the robot will execute it. Once an event, not
    /// before it has begun (its own check plans it again slower) nor once its ramp back up
    /// is under way. The phase that checks it and the report, `None` when it was not
    /// deepened (the samples noted are forgotten, unless it waits).
    pub(super) fn deepen_slow(
        &mut self,
        now_ns: u64,
        safety: f64,
    ) -> Option<(Phase, OnlineCorrection)> {
        let noted = self.slow.bad?;
        let limit = now_ns.saturating_add(self.model.opts.commit_ns);
        let Some(e) = self
            .speed
            .event
            .filter(|e| e.start_ns <= limit && e.up_ns() > limit && e.deeper.is_none())
            .filter(|_| !self.slow.deep_refused)
        else {
            self.slow.bad = None; // one deeper level an event, while it is held
            return None;
        };
        // It waits (what was noted kept) until its ramp must begin within `DEEPEN_LEAD_NS`:
        // a later replan may still make the slip go away, or move it.
        let w_first = self.speed.wall_time(self.t_abs(noted.first) as f64);
        let ramp_ns = self.model.opts.slow_ramp_s * 1e9;
        if w_first - ramp_ns > limit as f64 + DEEPEN_LEAD_NS {
            return None;
        }
        self.slow.bad = None;
        let w_d = (limit as f64).max(e.start_ns as f64 + e.ramp_down * 1e9);
        let s1 = e.s_min;
        // Still slipping as it is executed now?
        if self.scaled_margin(noted.worst_at) <= 0.0 {
            return None;
        }
        let bad = noted;
        let kw = idx(bad.worst_at);
        if !self.ring.holds(kw, bad.worst_at) {
            return None;
        }
        let (safe, slowest) = self.slow_factor(kw, s1, safety);
        let c = safe.or(slowest)?;
        // The run of the worst sample as executed now (bounded): the deeper level holds
        // over it, not over every sample noted.
        let (run_first, run_last) = self.scaled_run(bad.worst_at, safety);
        let bad = Unsafe {
            first: run_first,
            last: run_last,
            ..bad
        };
        let free = self.first_free(now_ns);
        let rel = |abs: i64| usize::try_from(abs - self.base).unwrap_or(0).max(free);
        let last = rel(bad.last);
        let t_up_min = self.ramp_floor_at(last, self.len.saturating_sub(1), s1, s1 - c)?;
        // Before the first unsafe sample; when there is no room for that, before the worst.
        // It starts as late as lets its ramp end there (a step early), so that it holds
        // over the run and not before it.
        let ramp_before = |g: &Self, abs: i64| -> Option<(f64, f64)> {
            let t_min = g.ramp_floor_at(free, rel(abs), s1, s1 - c)?;
            let w_abs = g.speed.wall_time(g.t_abs(abs) as f64) - g.dt_ns as f64;
            let t = g
                .model
                .opts
                .slow_ramp_s
                .max(t_min)
                .min((w_abs - w_d) * 1e-9);
            (t >= MIN_SLOW_RAMP_S.max(t_min)).then_some((t, w_d.max(w_abs - t * 1e9)))
        };
        let (t_down, w_d) =
            ramp_before(self, bad.first).or_else(|| ramp_before(self, bad.worst_at))?;
        let t_up = self.model.opts.slow_ramp_s.max(t_up_min);
        let tau_hold = self.speed.plan_time(w_d as u64) + t_down * (s1 + c) / 2.0 * 1e9;
        let tau_last = self.t_abs(bad.last) as f64 + self.dt_ns as f64;
        let hold = ((tau_last - tau_hold) * 1e-9 / c).max(0.0);
        let d = Deeper {
            at: (w_d - e.start_ns as f64) * 1e-9,
            s_min: c,
            ramp_down: t_down,
            hold,
            ramp_up: t_up,
        };
        let ev = e.deepened(d, self.dt_ns)?;
        if !self.deeper_does_no_harm(e, ev, w_d, safety) {
            return None;
        }
        self.speed.event = Some(ev);
        self.slow.deep_judge = Some(bad.worst);
        self.totals.slowdowns += 1;
        let tau_end = self.speed.plan_time(ev.end_ns());
        let t0 = self.t_ns(0) as f64;
        let from = self.base
            + ((self.speed.plan_time(w_d as u64) - t0) / self.dt_ns as f64).floor() as i64;
        let end = self.base + ((tau_end - t0) / self.dt_ns as f64).ceil() as i64;
        let check = Phase::SlowCheck {
            next: from.max(self.base),
            end: end.min(self.base + self.len as i64 - 1),
            worst: f64::NEG_INFINITY,
        };
        let report = OnlineCorrection {
            kind: CorrectionKind::Deepen,
            t_ns: self.t_abs(bad.worst_at),
            angle_deg: c,
            margin_before: bad.worst,
            margin_after: bad.worst,
            window_ns: (w_d as u64, (w_d + d.duration() * 1e9) as u64),
        };
        Some((check, report))
    }

    /// Whether the event deepened, `ev`, leaves every plan sample it executes differently
    /// from `e` (from wall time `w_d` to the end of either event) no less safe than `e`
    /// does: at or below `e`'s executed margin there, or below `−safety`. Both profiles are
    /// evaluated here, four samples a pass; the profile in force is `e` again on return.
    fn deeper_does_no_harm(&mut self, e: SlowDown, ev: SlowDown, w_d: f64, safety: f64) -> bool {
        let t0 = self.t_ns(0) as f64;
        let dt = self.dt_ns.max(1) as f64;
        let rel = |tau: f64| ((tau - t0) / dt).floor() as i64;
        let from = self.base + rel(self.speed.plan_time(w_d as u64)).max(0);
        let tau_e = self.speed.plan_time(e.end_ns());
        self.speed.event = Some(ev);
        let tau_ev = self.speed.plan_time(ev.end_ns());
        let to = (self.base + rel(tau_e.max(tau_ev)) + 1).min(self.base + self.len as i64 - 1);
        let mut ok = true;
        let mut abs = from;
        while ok && abs <= to {
            let mut batch = [0i64; LANES];
            let mut n = 0;
            for slot in batch.iter_mut() {
                if abs > to {
                    break;
                }
                *slot = abs;
                n += 1;
                abs += 1;
            }
            self.speed.event = Some(e);
            let before = self.scaled_margins4(&batch, n);
            self.speed.event = Some(ev);
            let after = self.scaled_margins4(&batch, n);
            ok = before
                .iter()
                .zip(&after)
                .take(n)
                .all(|(b, a)| *a <= b.max(-safety) + 1e-9);
        }
        self.speed.event = Some(e);
        ok
    }

    /// Do no harm for a deeper level: when its check found the event, deepened, worse
    /// (`worst`) than the worst it was made for (`before`) and than `−safety`, the deeper
    /// level is undone while it has not begun (at `limit`, the commit window's end), and the
    /// event is not deepened again. The revert, or `None`.
    pub(super) fn undo_deeper(
        &mut self,
        worst: f64,
        before: f64,
        limit: u64,
        safety: f64,
    ) -> Option<OnlineCorrection> {
        let e = self.speed.event?;
        let d = e.deeper?;
        let start = e.start_ns as f64 + d.at * 1e9;
        if worst <= before.max(-safety) || start <= limit as f64 {
            return None;
        }
        self.speed.event = Some(e.shallower(self.dt_ns));
        self.slow.bad = None;
        self.slow.deep_refused = true;
        Some(OnlineCorrection {
            kind: CorrectionKind::Revert,
            t_ns: start as u64,
            angle_deg: d.s_min,
            margin_before: before,
            margin_after: worst,
            window_ns: (start as u64, (start + d.duration() * 1e9) as u64),
        })
    }

    /// The first and last absolute plan samples of the run of `abs` as executed under the
    /// speed profile: the samples either side of it whose executed margins stay above
    /// `−safety`, at most [`DEEPEN_SCAN`] each way, within the horizon.
    fn scaled_run(&mut self, abs: i64, safety: f64) -> (i64, i64) {
        let (lo, hi) = (self.base, self.base + self.len as i64 - 1);
        let (first, last) = (
            self.scaled_run_end(abs, -1, lo.max(abs - DEEPEN_SCAN), safety),
            self.scaled_run_end(abs, 1, hi.min(abs + DEEPEN_SCAN), safety),
        );
        (first, last)
    }

    /// The last sample from `abs` in direction `step` (±1), up to `bound`, before the first
    /// whose executed margin is at or below `−safety` (four per batched pass).
    fn scaled_run_end(&mut self, abs: i64, step: i64, bound: i64, safety: f64) -> i64 {
        let mut end = abs;
        loop {
            let mut batch = [0i64; LANES];
            let mut n = 0;
            for (j, slot) in batch.iter_mut().enumerate() {
                let a = end + step * (j as i64 + 1);
                if (a - bound) * step > 0 {
                    break;
                }
                *slot = a;
                n += 1;
            }
            if n == 0 {
                return end;
            }
            let m = self.scaled_margins4(&batch, n);
            for (&a, &m) in batch.iter().zip(&m).take(n) {
                if m <= -safety {
                    return end;
                }
                end = a;
            }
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
                return None;
            }
            t = t.max(1.875 * drop * vmax[j] / room);
        }
        Some(t)
    }
}
