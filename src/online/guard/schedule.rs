//! The scheduler: one step of correction work per cycle past the commit window (find the
//! first unsafe run, reorient, reach, re-predict, release, slow down), then the summary.

use super::*;

impl OnlineGuard {
    /// Runs the correction part of a cycle at time `now_ns` (ns, CLOCK_MONOTONIC): one step
    /// of the scheduler past the commit window, then a summary of the horizon; every piece
    /// of the step's work runs in this call ([`OnlineGuard::step_within`] with no budget).
    /// Allocation-free.
    pub fn step(&mut self, now_ns: u64) -> CycleReport {
        self.step_within(now_ns, &Unbounded)
    }

    /// [`OnlineGuard::step`] within a time budget, as the caller measures it: a piece of
    /// correction work (a reorientation's LM start or its IK, a reach, a release, planning a
    /// slow-down) is started only when what is left of `budget` holds it, by the largest
    /// that piece has recently cost; otherwise the cycle defers it ([`Work::Deferred`]) and
    /// the next cycle starts it, budget or not, so that work always advances. A reorientation
    /// runs as many LM starts per cycle as fit (at least one) and goes on next cycle from the
    /// next start. Meanwhile the output is the horizon as last checked: nothing unchecked is
    /// published. Allocation-free.
    pub fn step_within(&mut self, now_ns: u64, budget: &dyn Budget) -> CycleReport {
        let mut report = CycleReport {
            work: Work::None,
            state: HorizonState::Ok,
            worst_margin: f64::NEG_INFINITY,
            first_violation_ns: None,
            corrections: 0,
            last_correction: None,
        };
        if self.len == 0 {
            return report;
        }
        let safety = self.model.opts.guard.reorient.safety;
        self.now_ns = now_ns;
        if self.speed.event.is_some_and(|e| e.end_ns() < now_ns) {
            self.speed.settle(now_ns);
            self.slow.event_over();
        }
        let free = self.first_free(now_ns);
        let mut unresolved = false;
        // While a replan is taken in parts only a reorientation's search goes on (it writes
        // nothing) and a slow-down's check (it reads): the rest waits for the whole horizon.
        if self.partial && !matches!(self.phase, Phase::Reorienting | Phase::SlowCheck { .. }) {
            report.work = Work::Deferred;
            return self.summarise(report, free, unresolved);
        }
        let may_defer = !self.deferred;
        self.deferred = false;
        macro_rules! defer_unless_fits {
            ($cost:expr) => {
                if may_defer && !$cost.fits(budget) {
                    self.deferred = true;
                    self.totals.deferred += 1;
                    report.work = Work::Deferred;
                    return self.summarise(report, free, unresolved);
                }
            };
        }
        // Each phase's handler returns the phase that follows; this is the one place the
        // scheduler assigns it (a replan, a grasp swap and `reset` only cancel it to `Idle`).
        let next = match self.phase {
            Phase::Reorienting => {
                defer_unless_fits!(self.costs.start);
                match self.reorienting.take() {
                    None => Phase::Idle,
                    Some(r) => {
                        report.work = Work::Reorient;
                        if r.k_abs - self.base <= free as i64 {
                            // Too late for a reach now: as when none is found.
                            self.reorientation_failed(&r)
                        } else {
                            self.go_on_reorienting(r, budget)
                        }
                    }
                }
            }
            Phase::SlowPlan {
                run_start,
                k,
                run_end,
            } => {
                defer_unless_fits!(self.costs.apply);
                let l0 = budget.left_ns();
                report.work = Work::Apply;
                let base = self.base;
                let rel = |abs: i64| usize::try_from(abs - base).ok();
                let planned = match (rel(run_start), rel(k), rel(run_end)) {
                    (Some(run_start), Some(k), Some(run_end))
                        if run_start >= free && run_end < self.len =>
                    {
                        self.try_slow(now_ns, run_start, k, run_end, &mut report)
                    }
                    _ => None,
                };
                if planned.is_none()
                    && let (Some(run_start), Some(run_end)) = (rel(run_start), rel(run_end))
                {
                    self.fail(run_start, run_end);
                    unresolved = true;
                }
                self.costs.apply.record(l0.saturating_sub(budget.left_ns()));
                planned.unwrap_or(Phase::Idle)
            }
            Phase::SlowCheck { next, end, worst } => {
                report.work = Work::Repredict;
                // A quarter as many as a re-prediction: each also maps its plan time to the
                // robot's, and the cycle writes a time-scaled output.
                let per = (self.model.opts.repredict_per_cycle / 4).max(1) as i64;
                let stop = end.min(next + per - 1);
                let mut worst = worst;
                let mut batch = [0i64; LANES];
                let mut n = 0;
                for abs in next..=stop {
                    if self.ring.holds(idx(abs), abs)
                        && let Some(slot) = batch.get_mut(n)
                    {
                        *slot = abs;
                        n += 1;
                    }
                    if n == LANES || (abs == stop && n > 0) {
                        let m = self.scaled_margins4(&batch, n);
                        for (&a, &m) in batch.iter().zip(&m).take(n) {
                            worst = worst.max(m);
                            self.slow.note(a, m);
                        }
                        n = 0;
                    }
                }
                if stop < end {
                    Phase::SlowCheck {
                        next: stop + 1,
                        end,
                        worst,
                    }
                } else {
                    self.slow.worst = worst;
                    let limit = now_ns.saturating_add(self.model.opts.commit_ns);
                    if worst > -safety
                        && let Some(e) = self.speed.event
                        && e.start_ns > limit
                    {
                        // Not slow enough, and not yet begun: planned again, slower.
                        self.speed.event = None;
                        self.slow.cap = e.s_min;
                        self.slow.slowed.clear();
                        self.slow.worst = f64::NEG_INFINITY;
                        self.slow.bad = None;
                    }
                    if let Some((before, hold)) = self.slow.deep_judge.take()
                        && let Some(c) = self.undo_deeper(worst, before, hold, limit, safety)
                    {
                        report.last_correction = Some(c);
                    }
                    Phase::Idle
                }
            }
            Phase::Repredict { lo, hi, release } => {
                report.work = Work::Repredict;
                let end = hi.min(lo + self.model.opts.repredict_per_cycle.max(1) as i64 - 1);
                for abs in lo..=end {
                    let k = idx(abs);
                    if self.ring.holds(k, abs) {
                        self.queue_prediction(k, false);
                    }
                }
                self.flush_predictions();
                let mut next = if end < hi {
                    Phase::Repredict {
                        lo: end + 1,
                        hi,
                        release,
                    }
                } else {
                    Phase::Idle
                };
                if next == Phase::Idle
                    && let Some(rel) = release
                    && let Some((c, then)) = self.check_release(&rel, free, safety)
                {
                    report.last_correction = Some(c);
                    next = then;
                }
                // A reorientation from the plan is judged on each chunk as it is re-predicted
                // (its move is in the first), so that it can still be undone when it starts
                // near the commit window.
                if let Some(start) = self.plan_reach.check {
                    if let Some(c) = self.check_reach(start, free, end) {
                        // Undone: back to the plan, nothing left to re-predict.
                        self.plan_reach.check = None;
                        report.last_correction = Some(c);
                        next = Phase::Idle;
                    } else if next == Phase::Idle {
                        self.plan_reach.check = None;
                    }
                }
                // So is one made on top of earlier corrections, against what it changed.
                if let Some(c) = self.check_stacked(free, end) {
                    report.last_correction = Some(c);
                    next = Phase::Idle;
                } else if next == Phase::Idle {
                    self.stacked.active = false;
                }
                next
            }
            Phase::Targeted(target) => {
                // (Its first piece: one Ruckig move, or what follows the one found.)
                defer_unless_fits!(if self.reaching.is_some_and(|(_, s)| s.found.is_some()) {
                    self.costs.post
                } else {
                    self.costs.ruckig
                });
                report.work = Work::Apply;
                let base = self.base;
                let search = self
                    .reaching
                    .take()
                    .filter(|(k, _)| *k == target.k_abs)
                    .map_or_else(ReachSearch::default, |(_, s)| s);
                if let Some((run_start, _, run_end)) =
                    self.first_open_run(free, safety, &mut unresolved)
                    && base + run_start as i64 <= target.k_abs
                    && target.k_abs <= base + run_end as i64
                {
                    match self.reach_within(free, run_start, &target, search, budget) {
                        Reached::Later(search) => {
                            self.reaching = Some((target.k_abs, search));
                            Phase::Targeted(target)
                        }
                        Reached::Done {
                            window_ns,
                            changed: (lo, hi),
                        } => {
                            report.corrections = 1;
                            self.totals.corrections += 1;
                            report.last_correction = Some(OnlineCorrection {
                                kind: CorrectionKind::Reach,
                                t_ns: self.t_abs(target.k_abs),
                                angle_deg: target.angle_deg,
                                margin_before: target.margin_before,
                                margin_after: target.margin_after,
                                window_ns,
                            });
                            Phase::Repredict {
                                lo,
                                hi,
                                release: None,
                            }
                        }
                        Reached::None => self.slow_next(run_start, target.k_abs - base, run_end),
                    }
                } else {
                    // The run moved since it was targeted: targeted afresh next cycle.
                    Phase::Idle
                }
            }
            Phase::Idle => 'idle: {
                if let Some(check) = self.extend_slow(now_ns, safety) {
                    report.work = Work::Repredict;
                    break 'idle check;
                }
                if self.deepen_due(now_ns) {
                    defer_unless_fits!(self.costs.deepen);
                    let l0 = budget.left_ns();
                    let deepened = self.deepen_slow(now_ns, safety);
                    self.costs
                        .deepen
                        .record(l0.saturating_sub(budget.left_ns()));
                    if let Some((check, c)) = deepened {
                        report.work = Work::Apply;
                        report.last_correction = Some(c);
                        break 'idle check;
                    }
                }
                let run = self.first_open_run(free, safety, &mut unresolved);
                // A run where the plan is safe and the output is not is the held offset's
                // doing: releasing it before the run is the cure, not another reach —
                // unless the run is too near for a release to be placed first. So is a run
                // the hold makes worse (by more than `safety`) than the plan's own: after
                // the release the plan's run is corrected from zero offset, a smaller move
                // than one that first undoes the hold.
                let urgent_within = (self.model.opts.guard.retime.half_window
                    / (self.dt_ns.max(1) as f64 * 1e-9))
                    .round() as usize;
                let held_at_end = self.ring.modified[self.k(self.len - 1)];
                let induced = run.is_some_and(|(run_start, k, _)| {
                    let kk = self.k(k);
                    held_at_end
                        && self.ring.modified[kk]
                        && (self.ring.in_margin[kk] <= -safety
                            || self.ring.margin[kk] > self.ring.in_margin[kk] + safety)
                        && run_start > free + urgent_within
                });
                if induced {
                    // Released when it can be; else waits for the horizon to make room
                    // (until the run becomes urgent and is corrected like any other).
                    defer_unless_fits!(self.costs.release);
                    self.measured_release(free, budget, &mut report)
                } else if let Some((run_start, k, run_end)) = run
                    && (run_end + 1 < self.len
                        || run_start <= free + self.samples(self.model.opts.wait_s))
                {
                    // A run still growing at the horizon's end waits for its end while
                    // its start is more than `wait_s` past the commit window.
                    defer_unless_fits!(Cost(self.costs.begin.0.saturating_add(self.costs.start.0)));
                    report.work = Work::Reorient;
                    let blocked = self.base + run_start as i64 <= self.plan_reach.blocked_to;
                    let l0 = budget.left_ns();
                    let begun = if blocked {
                        None
                    } else {
                        self.begin_target(free, k, (run_start, run_end))
                    };
                    self.costs.begin.record(l0.saturating_sub(budget.left_ns()));
                    match begun {
                        Some(r) => self.go_on_reorienting(r, budget),
                        None => self.slow_next(run_start, k as i64, run_end),
                    }
                } else if run.is_none() {
                    defer_unless_fits!(self.costs.release);
                    self.measured_release(free, budget, &mut report)
                } else {
                    Phase::Idle
                }
            }
        };
        self.phase = next;
        if let Some(c) = self.undone.take() {
            report.last_correction = Some(c);
        }
        self.summarise(report, free, unresolved)
    }

    /// Goes on with reorientation `r` within `budget`: its target found (the reach comes
    /// next cycle), none (slowed down or failed, as a run no reorientation reaches), or more
    /// to do next cycle.
    pub(super) fn go_on_reorienting(&mut self, mut r: Reorienting, budget: &dyn Budget) -> Phase {
        match self.continue_target(&mut r, budget) {
            Some(Some(t)) => Phase::Targeted(t),
            Some(None) => self.reorientation_failed(&r),
            None => {
                self.reorienting = Some(r);
                Phase::Reorienting
            }
        }
    }

    /// No reorientation for `r`'s run: it is slowed down, or failed.
    pub(super) fn reorientation_failed(&mut self, r: &Reorienting) -> Phase {
        let rel = |abs: i64| usize::try_from(abs - self.base).unwrap_or(0);
        let (run_start, run_end) = (rel(r.run_start), rel(r.run_end));
        if run_end < self.len {
            self.slow_next(run_start, r.k_abs - self.base, run_end)
        } else {
            Phase::Idle
        }
    }

    /// [`OnlineGuard::release`], its cost measured against `budget` and the release it made
    /// in `report`; the phase that checks it (`Idle` when none was made).
    pub(super) fn measured_release(
        &mut self,
        free: usize,
        budget: &dyn Budget,
        report: &mut CycleReport,
    ) -> Phase {
        let l0 = budget.left_ns();
        let made = self.release(free);
        self.costs
            .release
            .record(l0.saturating_sub(budget.left_ns()));
        match made {
            Some((c, then)) => {
                report.work = Work::Release;
                report.last_correction = Some(c);
                then
            }
            None => Phase::Idle,
        }
    }

    /// The horizon's state after a cycle's work: margins, first violation, state.
    pub(super) fn summarise(
        &self,
        mut report: CycleReport,
        free: usize,
        unresolved: bool,
    ) -> CycleReport {
        let safety = self.model.opts.guard.reorient.safety;
        let mut unresolved = unresolved;
        let mut modified = self.speed.event.is_some();
        let any_slowed = !self.slow.slowed.is_empty();
        for i in 0..self.len {
            let k = self.k(i);
            modified |= self.ring.modified[k];
            let abs = self.base + i as i64;
            if self.is_dirty(abs) || (any_slowed && self.slow.slowed.covers(abs)) {
                continue; // not known until re-predicted; or checked as slowed down
            }
            let m = self.ring.margin[k];
            if m > report.worst_margin {
                report.worst_margin = m;
            }
            if m > 0.0 && report.first_violation_ns.is_none() {
                report.first_violation_ns = Some(self.t_ns(i));
            }
            if i < free && m > -safety {
                unresolved = true;
            }
        }
        if self.speed.event.is_some() {
            report.worst_margin = report.worst_margin.max(self.slow.worst);
            unresolved |= self.slow.worst > -safety;
        }
        report.state = if unresolved {
            HorizonState::Unresolved
        } else if modified {
            HorizonState::Corrected
        } else {
            HorizonState::Ok
        };
        report
    }

    /// Remembers that the run `run_start..=run_end` could not be corrected, and undoes the
    /// corrections that made it worse than the plan ([`OnlineGuard::undo_harm_to`]; the
    /// revert is reported by the cycle).
    pub(super) fn fail(&mut self, run_start: usize, run_end: usize) {
        let free = self.first_free(self.now_ns);
        if let Some(c) = self.undo_harm_to(free, run_start, run_end) {
            self.undone = Some(c);
        }
        self.failed.push(Span {
            start: self.base + run_start as i64,
            end: self.base + run_end as i64,
        });
    }
}
