//! Deepening a slow-down under way: samples still slipping under it (noted by its check and
//! by replans arriving under it) lower its speed factor once more, inside its hold
//! ([`crate::online::speed::Deeper`]), or hold that lower level longer, when that leaves no
//! sample less safe; and undoing either when its check finds it worse.

use super::*;

impl OnlineGuard {
    /// The slow-down under way leaves samples slipping ([`Slowing::bad`]: a later replan's
    /// arrivals, or its check): when [`OnlineGuard::deepen_due`], and if the worst of them
    /// still slips as executed, it is
    /// deepened ([`SlowDown::deepened`]) to the largest speed factor below its own (of
    /// `slow_factors`) at which that sample is safe — the slowest when none is — inside its
    /// hold, reached as late as lets the ramp end before the worst sample's run (followed
    /// [`DEEPEN_SCAN`] samples either way), held until the plan has passed the run, then back
    /// to its level before its ramp up (its hold lengthened when needed), and only when
    /// that leaves no sample less safe ([`OnlineGuard::deeper_does_no_harm`]); then checked
    /// from the deeper level's start as the robot will execute it. One deeper level an
    /// event, not before it has begun (its own check plans it again slower) nor once its
    /// ramp back up is under way; later slipping samples past its hold lengthen that hold
    /// ([`OnlineGuard::hold_deeper_longer`]) until its own ramp back up begins. The phase
    /// that checks it and the report, `None` when it was not deepened; the samples noted
    /// are forgotten either way.
    /// Whether the slipping samples noted ([`Slowing::bad`]) are to be taken on now: the
    /// event can still be deepened ([`OnlineGuard::deepenable`]; when it cannot they are
    /// forgotten) and a ramp before the first of them must begin within
    /// [`DEEPEN_LEAD_NS`] — before, they wait, since a later replan may still take the slip
    /// away or move it. A few time conversions: it runs every idle cycle they wait.
    pub(super) fn deepen_due(&mut self, now_ns: u64) -> bool {
        let Some(noted) = self.slow.bad else {
            return false;
        };
        let limit = now_ns.saturating_add(self.model.opts.commit_ns);
        if self.deepenable(limit).is_none() {
            self.slow.bad = None;
            return false;
        }
        let w_first = self.speed.wall_time(self.t_abs(noted.first) as f64);
        // A deeper level in force is held longer before its ramp back up begins.
        let up = self
            .speed
            .event
            .and_then(|e| e.deeper.map(|d| deeper_up_ns(&e, &d)))
            .unwrap_or(f64::INFINITY);
        (w_first - self.model.opts.slow_ramp_s * 1e9).min(up) <= limit as f64 + DEEPEN_LEAD_NS
    }

    /// The event in force when a deeper level may still be added to it or its deeper level
    /// held longer (the commit window ending at `limit`): begun (until then its own check
    /// plans it again slower), its ramp back up not yet within the window, nor its deeper
    /// level's, none undone.
    fn deepenable(&self, limit: u64) -> Option<SlowDown> {
        self.speed
            .event
            .filter(|e| e.start_ns <= limit && e.up_ns() > limit)
            .filter(|e| e.deeper.is_none_or(|d| deeper_up_ns(e, &d) > limit as f64))
            .filter(|_| !self.slow.deep_refused)
    }

    pub(super) fn deepen_slow(
        &mut self,
        now_ns: u64,
        safety: f64,
    ) -> Option<(Phase, OnlineCorrection)> {
        let noted = self.slow.bad.take()?;
        let limit = now_ns.saturating_add(self.model.opts.commit_ns);
        let e = self.deepenable(limit)?;
        // Still slipping as it is executed now?
        let bad = noted;
        let kw = idx(bad.worst_at);
        if !self.ring.holds(kw, bad.worst_at) {
            return None;
        }
        let now_m = self.scaled_margin(bad.worst_at);
        if now_m <= 0.0 {
            return None;
        }
        if let Some(d) = e.deeper {
            return self.hold_deeper_longer(e, d, bad, now_m, safety);
        }
        let w_d = (limit as f64).max(e.start_ns as f64 + e.ramp_down * 1e9);
        let s1 = e.s_min;
        let (safe, slowest) = self.slow_factor(kw, s1, safety);
        let c0 = safe.or(slowest)?;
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
        // Before the first unsafe sample; when there is no room for that, before the worst.
        // It starts as late as lets its ramp end there (a step early), so that it holds
        // over the run and not before it.
        let ramp_before = |g: &Self, abs: i64, c: f64| -> Option<(f64, f64)> {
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
        // Its ramps for level `c` (down, its start, and the shortest up), if they fit.
        let ramps = |g: &Self, c: f64| -> Option<(f64, f64, f64)> {
            let t_up_min = g.ramp_floor_at(last, g.len.saturating_sub(1), s1, s1 - c)?;
            let (t_down, w_d) =
                ramp_before(g, bad.first, c).or_else(|| ramp_before(g, bad.worst_at, c))?;
            Some((t_down, w_d, t_up_min))
        };
        // The level chosen; when its ramps do not fit before the run (a robot with little
        // acceleration headroom, the FR3), the deepest of `slow_factors` above it that fit.
        let factors = self.model.opts.slow_factors;
        let shallower = factors
            .iter()
            .rev()
            .copied()
            .filter(|&f| f > c0 + 1e-9 && f < s1 - 1e-9);
        let (c, (t_down, w_d, t_up_min)) = std::iter::once(c0)
            .chain(shallower)
            .find_map(|c| ramps(self, c).map(|r| (c, r)))?;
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
        self.slow.deep_judge = Some((bad.worst, None));
        self.totals.slowdowns += 1;
        let check = self.check_from(w_d, ev);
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
        hold: Option<f64>,
        limit: u64,
        safety: f64,
    ) -> Option<OnlineCorrection> {
        let e = self.speed.event?;
        let d = e.deeper?;
        // A lengthening is undone back to the hold it had, from where that hold ended.
        let (start, undone) = match hold {
            Some(h) => {
                let was = Deeper { hold: h, ..d };
                (deeper_up_ns(&e, &was), e.deepened(was, self.dt_ns)?)
            }
            None => (e.start_ns as f64 + d.at * 1e9, e.shallower(self.dt_ns)),
        };
        if worst <= before.max(-safety) || start <= limit as f64 {
            return None;
        }
        self.speed.event = Some(undone);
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

    /// The deeper level `d` of event `e` in force, when the worst sample noted (`bad`) still
    /// slips as executed (at margin `before`) and its run ends after the deeper level's hold: that hold is
    /// lengthened, its level and start kept, until the plan has passed the run, when that
    /// makes the worst sample safer and leaves no sample less safe
    /// ([`OnlineGuard::deeper_does_no_harm`]); then checked from where the hold ended, and
    /// undone while that is not yet executed if its check finds it worse.
    fn hold_deeper_longer(
        &mut self,
        e: SlowDown,
        d: Deeper,
        bad: Unsafe,
        before: f64,
        safety: f64,
    ) -> Option<(Phase, OnlineCorrection)> {
        let (_, run_last) = self.scaled_run(bad.worst_at, safety);
        let up = deeper_up_ns(&e, &d);
        let tau_up = self.speed.plan_time(up as u64);
        let tau_last = self.t_abs(run_last) as f64 + self.dt_ns as f64;
        let more = (tau_last - tau_up) * 1e-9 / d.s_min;
        if more <= 0.0 {
            return None;
        }
        let longer = Deeper {
            hold: d.hold + more,
            ..d
        };
        let ev = e.deepened(longer, self.dt_ns)?;
        if !self.deeper_does_no_harm(e, ev, up, safety) {
            return None;
        }
        self.speed.event = Some(ev);
        if self.scaled_margin(bad.worst_at) >= before {
            self.speed.event = Some(e);
            return None;
        }
        self.slow.deep_judge = Some((before, Some(d.hold)));
        let check = self.check_from(up, ev);
        let report = OnlineCorrection {
            kind: CorrectionKind::Deepen,
            t_ns: self.t_abs(bad.worst_at),
            angle_deg: d.s_min,
            margin_before: before,
            margin_after: before,
            window_ns: (up as u64, (up + more * 1e9) as u64),
        };
        Some((check, report))
    }

    /// The check of event `ev` (in force) from wall time `w_ns` (ns) to its end: every plan
    /// sample the horizon holds from the one executed at `w_ns` on.
    fn check_from(&self, w_ns: f64, ev: SlowDown) -> Phase {
        let t0 = self.t_ns(0) as f64;
        let dt = self.dt_ns.max(1) as f64;
        let from = self.base + ((self.speed.plan_time(w_ns as u64) - t0) / dt).floor() as i64;
        let end = self.base + ((self.speed.plan_time(ev.end_ns()) - t0) / dt).ceil() as i64;
        Phase::SlowCheck {
            next: from.max(self.base),
            end: end.min(self.base + self.len as i64 - 1),
            worst: f64::NEG_INFINITY,
        }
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
}

/// Wall time where deeper level `d` of event `e` begins its ramp back up (ns).
fn deeper_up_ns(e: &SlowDown, d: &Deeper) -> f64 {
    e.start_ns as f64 + (d.at + d.ramp_down + d.hold) * 1e9
}
