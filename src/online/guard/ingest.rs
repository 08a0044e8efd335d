//! Ingest: a lookahead compared with the horizon held, new and changed samples predicted
//! (batched), offsets carried over a replan, and the planner's revision account.

use super::*;

impl OnlineGuard {
    /// Queues slot `k`'s output for prediction (and its input's margin with `input`); the
    /// queue is predicted four slots per pass ([`BatchPredictor`](crate::predict::BatchPredictor)) when it is full and by
    /// [`OnlineGuard::flush_predictions`]. A slot's margins do not depend on which others
    /// share its pass, so incremental and full re-prediction agree bit for bit.
    pub(super) fn queue_prediction(&mut self, k: usize, input: bool) {
        if let Some(p) = self.pending.get_mut(self.n_pending) {
            *p = (k, input);
            self.n_pending += 1;
        }
        if self.n_pending >= LANES {
            self.flush_predictions();
        }
    }

    /// Predicts the queued slots: each output's margin; each input's margin where asked —
    /// the output's when the slot is not modified, else the input's own (`+∞` for a sample
    /// that cannot be predicted).
    pub(super) fn flush_predictions(&mut self) {
        let n = self.n_pending.min(LANES);
        self.n_pending = 0;
        let Some(&(k0, _)) = self.pending.first() else {
            return;
        };
        if n == 0 {
            return;
        }
        // Short passes repeat the first slot in the unused lanes.
        let slots: [(usize, bool); LANES] = std::array::from_fn(|l| {
            if l < n {
                self.pending.get(l).copied().unwrap_or((k0, false))
            } else {
                (k0, false)
            }
        });
        let d = self.model.dof;
        let r = &self.ring;
        let out = |(k, _): (usize, bool)| {
            (
                used(d, &r.out_q[k]),
                used(d, &r.out_dq[k]),
                used(d, &r.out_ddq[k]),
            )
        };
        let m = match self.model.batch.wrenches4(slots.map(out)) {
            Ok(w) => self.model.gsfs.margins4_scan(&w, &mut self.scan_out),
            Err(_) => [f64::INFINITY; LANES],
        };
        for (&(k, _), m) in slots.iter().zip(m).take(n) {
            self.ring.margin[k] = m;
        }
        // The inputs of modified slots, in one more pass.
        let mut inputs = [k0; LANES];
        let mut ni = 0;
        for &(k, input) in slots.iter().take(n) {
            if !input {
                continue;
            }
            if self.ring.modified[k] {
                if let Some(x) = inputs.get_mut(ni) {
                    *x = k;
                    ni += 1;
                }
            } else {
                self.ring.in_margin[k] = self.ring.margin[k];
            }
        }
        if ni > 0 {
            let first = inputs[0];
            for x in inputs.iter_mut().skip(ni) {
                *x = first;
            }
            let r = &self.ring;
            let inp = |k: usize| {
                (
                    used(d, &r.in_q[k]),
                    used(d, &r.in_dq[k]),
                    used(d, &r.in_ddq[k]),
                )
            };
            let m = match self.model.batch.wrenches4(inputs.map(inp)) {
                Ok(w) => self.model.gsfs.margins4_scan(&w, &mut self.scan_in),
                Err(_) => [f64::INFINITY; LANES],
            };
            for (&k, m) in inputs.iter().zip(m).take(ni) {
                self.ring.in_margin[k] = m;
            }
        }
    }

    /// Takes a new lookahead: validates it (nothing changes when it is rejected), then
    /// predicts the samples that are new or changed and reuses the rest. A new sample right
    /// after a held offset inherits it; a changed sample keeps the offset it carried — unless
    /// that would take some changed sample outside the robot's limits (a replan under a move
    /// in progress): then every changed sample keeps the output it had, and the difference
    /// to the new plan is an offset released later ([`IngestReport::kept`]).
    /// `now_ns` (ns, CLOCK_MONOTONIC) is the time of the cycle. Allocation-free.
    pub fn ingest(
        &mut self,
        la: &LookaheadRef<'_>,
        now_ns: u64,
    ) -> Result<IngestReport, InputFault> {
        self.ingest_within(la, now_ns, &Unbounded)
    }

    /// [`OnlineGuard::ingest`] within a time budget, as the caller measures it: it predicts at
    /// most as many new or changed samples as half of what is left of `budget` holds (by the
    /// largest a sample has recently cost), and never fewer than reach [`INGEST_FLOOR`]
    /// samples into the lookahead. The horizon then ends before the first sample not taken
    /// ([`IngestReport::postponed`]): everything published is checked, the horizon is
    /// shorter for a few cycles, and the next lookaheads, which bring those samples again,
    /// lengthen it. Taking over a horizon (the first lookahead, or one off the grid) takes it
    /// whole. Allocation-free.
    pub fn ingest_within(
        &mut self,
        la: &LookaheadRef<'_>,
        now_ns: u64,
        budget: &dyn Budget,
    ) -> Result<IngestReport, InputFault> {
        if la.len() > CAPACITY {
            return Err(InputFault::Length {
                len: la.len() as u64,
                capacity: CAPACITY,
            });
        }
        check_shape(la)?;
        let on_grid = la.dt_ns == self.dt_ns
            && la.t0_ns >= self.epoch_ns
            && (la.t0_ns - self.epoch_ns).is_multiple_of(la.dt_ns);
        let epoch = if on_grid { self.epoch_ns } else { la.t0_ns };
        let base = i64::try_from((la.t0_ns - epoch) / la.dt_ns).unwrap_or(i64::MAX / 2);
        // Pass 1, changing nothing: which samples are new or changed, and are those valid?
        // (Cached samples were checked when they arrived.)
        let limits = self.model.chain.limits();
        let mut report = IngestReport::default();
        let mut n_changed = 0;
        let trusted = self.trusted_prefix(la, on_grid, base, &mut report);
        // The horizon occupies the ring from slot idx(base) on, wrapping once: two contiguous
        // runs of slots, compared without index arithmetic per sample.
        let k0 = idx(base);
        let split = la.len().min(SLOTS - k0);
        for (offset, slots) in [(0, k0..k0 + split), (split, 0..la.len() - split)] {
            let r = &self.ring;
            let (Some(abs), Some(cq), Some(cdq), Some(cddq)) = (
                r.abs.get(slots.clone()),
                r.in_q.get(slots.clone()),
                r.in_dq.get(slots.clone()),
                r.in_ddq.get(slots.clone()),
            ) else {
                continue;
            };
            let msg = offset..offset + slots.len();
            let (Some(q), Some(dq), Some(ddq)) = (
                la.q.get(msg.clone()),
                la.dq.get(msg.clone()),
                la.ddq.get(msg),
            ) else {
                continue;
            };
            for (j, (((((a, cq), cdq), cddq), q), (dq, ddq))) in abs
                .iter()
                .zip(cq)
                .zip(cdq)
                .zip(cddq)
                .zip(q)
                .zip(dq.iter().zip(ddq))
                .enumerate()
            {
                let i = offset + j;
                let cached = on_grid && *a == base + i as i64;
                let same = cached
                    && (i < trusted || {
                        report.compared += 1;
                        same_bits(q, cq, dq, cdq, ddq, cddq)
                    });
                if !same {
                    check_joints(limits, i, q, dq, ddq)?;
                    if let Some(c) = self.changed.get_mut(n_changed) {
                        *c = i;
                        n_changed += 1;
                    }
                }
            }
        }
        // A replan under an offset that is moving (a reach or a release in progress) can add
        // up to more than the robot can do: the changed plan plus the offset it carried leaves
        // the limits. Then the checked output of every changed sample stays what it was (the
        // offset absorbs the change: `out − in`), continuous as it was, and the guard brings it
        // to the new plan afterwards by releases, checked like any other move.
        // How many of them this cycle takes: the horizon ends before the first one left.
        let l0 = budget.left_ns();
        let took_over = !on_grid || self.len == 0;
        let cap = if took_over || self.costs.sample.0 <= 0 {
            usize::MAX
        } else {
            usize::try_from(l0 / 2 / self.costs.sample.0).unwrap_or(0)
        };
        let floor = self
            .changed
            .get(..n_changed)
            .map_or(n_changed, |c| c.partition_point(|&i| i < INGEST_FLOOR));
        let taken = n_changed.min(cap.max(floor).max(INGEST_MIN_TAKE));
        let la_len = match self.changed.get(taken) {
            Some(&cut) if taken < n_changed => cut,
            _ => la.len(),
        };
        report.postponed = n_changed - taken;
        // Judged on every changed sample, and kept for the rest of a replan taken in parts:
        // its parts must take the same rule to join up.
        let keep = match self.partial_keep.filter(|_| on_grid) {
            Some(k) => k,
            None => on_grid && self.exceeds_with_offsets(la, base, n_changed),
        };
        let n_changed = taken;
        report.kept = keep;
        // Pass 2: take it.
        self.now_ns = now_ns;
        if !on_grid {
            self.forget_horizon();
            self.epoch_ns = la.t0_ns;
            self.dt_ns = la.dt_ns;
            self.retimer.set_dt(la.dt_ns as f64 * 1e-9);
        }
        let mut replan_from: Option<i64> = None;
        report.reused = la_len - n_changed;
        // Samples arriving inside a slow-down are checked as executed, four per batched pass.
        let slowing = self.speed.event.is_some();
        let mut arrivals = [0i64; LANES];
        let mut n_arrivals = 0;
        if !self.model.opts.incremental {
            for i in 0..la_len {
                let k = idx(base + i as i64);
                if self.ring.abs[k] == base + i as i64 {
                    self.queue_prediction(k, true);
                }
            }
        }
        for j in 0..n_changed {
            let i = self.changed[j];
            let (Some(q), Some(dq), Some(ddq)) = (la.q.get(i), la.dq.get(i), la.ddq.get(i)) else {
                continue;
            };
            let abs = base + i as i64;
            let k = idx(abs);
            let kp = idx(abs - 1);
            // A changed sample whose output stays (see `keep` above).
            if keep && self.ring.holds(k, abs) {
                report.replanned += 1;
                replan_from.get_or_insert(abs);
                let r = &mut self.ring;
                (r.in_q[k], r.in_dq[k], r.in_ddq[k]) = (*q, *dq, *ddq);
                r.modified[k] = !same_bits(q, &r.out_q[k], dq, &r.out_dq[k], ddq, &r.out_ddq[k]);
                self.queue_prediction(k, true);
                if slowing {
                    self.queue_arrival(&mut arrivals, &mut n_arrivals, abs, now_ns);
                }
                report.predicted += 1;
                continue;
            }
            // The offset this sample carries on: its own (a replan), or the hold of the
            // sample before it (a new sample at the horizon's end).
            let offset = if self.ring.holds(k, abs) {
                report.replanned += 1;
                replan_from.get_or_insert(abs);
                self.ring.modified[k].then(|| self.ring.offset(k))
            } else if self.ring.holds(kp, abs - 1) && self.ring.modified[kp] {
                Some([self.ring.offset(kp)[0], [0.0; DOF], [0.0; DOF]])
            } else {
                None
            };
            let r = &mut self.ring;
            r.abs[k] = abs;
            (r.in_q[k], r.in_dq[k], r.in_ddq[k]) = (*q, *dq, *ddq);
            match offset {
                Some([d, dd, ddd]) => {
                    let add =
                        |x: &Joints, o: &Joints| -> Joints { std::array::from_fn(|j| x[j] + o[j]) };
                    r.set_out(k, add(q, &d), add(dq, &dd), add(ddq, &ddd));
                    r.modified[k] = true;
                }
                None => r.revert(k),
            }
            self.queue_prediction(k, true);
            if slowing {
                self.queue_arrival(&mut arrivals, &mut n_arrivals, abs, now_ns);
            }
            report.predicted += 1;
        }
        self.check_arrivals(&arrivals, n_arrivals, now_ns);
        self.flush_predictions();
        // Measured on ingests large enough for the per-sample cost to dominate; smaller ones
        // that it held back let the estimate decay, so that one slow measure (a preemption)
        // does not keep the horizon short for long.
        if n_changed >= INGEST_MEASURED {
            let per = l0.saturating_sub(budget.left_ns()) / n_changed as i64;
            self.costs.sample.record(per);
        } else if report.postponed > 0 {
            self.costs.sample.record(0);
        }
        self.base = base;
        self.len = la_len;
        self.partial = report.postponed > 0;
        self.partial_keep = self.partial.then_some(keep);
        self.revision = la.revision.map(|r| r.number);
        self.failed.expire(base);
        if let Some(from) = replan_from {
            // A stacked reach's saved outputs and margins are of the old plan.
            self.stacked.active = false;
            // A reorientation in progress or found is of two samples: searched afresh when a
            // replan changed them (and, as before the work budget, when the one found is not
            // yet being reached: its reach would be tried next cycle anyway).
            let keep = match self.phase {
                Phase::Reorienting => self
                    .reorienting
                    .is_some_and(|r| self.outputs_are(&r.from, r.k_abs)),
                Phase::Targeted(t) => self.reaching.is_some() && self.outputs_are(&t.from, t.k_abs),
                _ => true,
            };
            if !keep {
                self.cancel_work();
                self.reaching = None;
                self.reorienting = None;
            }
            self.failed.drop_from(from);
        }
        Ok(report)
    }

    /// Whether the outputs a reorientation of absolute sample `k_abs` depends on are still
    /// `from` ([`Reorienting::from`]), bit for bit.
    pub(super) fn outputs_are(&self, from: &[Joints; 4], k_abs: i64) -> bool {
        let (kp, k) = (idx(k_abs - 1), idx(k_abs));
        let r = &self.ring;
        r.holds(kp, k_abs - 1)
            && r.holds(k, k_abs)
            && same_bits(
                &from[0],
                &r.out_q[kp],
                &from[1],
                &r.out_q[k],
                &from[2],
                &r.out_dq[k],
            )
            && from[3]
                .iter()
                .zip(&r.out_ddq[k])
                .all(|(a, b)| a.to_bits() == b.to_bits())
    }

    /// Adds `abs` to the arrivals waiting for their check under the slow-down, checking the
    /// four when full.
    pub(super) fn queue_arrival(
        &mut self,
        buf: &mut [i64; LANES],
        n: &mut usize,
        abs: i64,
        now_ns: u64,
    ) {
        if let Some(slot) = buf.get_mut(*n) {
            *slot = abs;
            *n += 1;
        }
        if *n >= LANES {
            self.check_arrivals(buf, *n, now_ns);
            *n = 0;
        }
    }

    /// Whether a changed sample of `la` (the first `n_changed` of `self.changed`) that the ring
    /// holds with an offset would leave the robot's limits with that offset added.
    pub(super) fn exceeds_with_offsets(
        &self,
        la: &LookaheadRef<'_>,
        base: i64,
        n_changed: usize,
    ) -> bool {
        let limits = self.model.chain.limits();
        self.changed.iter().take(n_changed).any(|&i| {
            let abs = base + i as i64;
            let k = idx(abs);
            if !(self.ring.holds(k, abs) && self.ring.modified[k]) {
                return false;
            }
            let (Some(q), Some(dq), Some(ddq)) = (la.q.get(i), la.dq.get(i), la.ddq.get(i)) else {
                return false;
            };
            let [d, dd, ddd] = self.ring.offset(k);
            let add = |x: &Joints, o: &Joints| -> Joints { std::array::from_fn(|j| x[j] + o[j]) };
            check_joints(limits, i, &add(q, &d), &add(dq, &dd), &add(ddq, &ddd)).is_err()
        })
    }

    /// How many leading samples of `la` the planner's [`Revision`](crate::online::Revision) vouches for, so
    /// that they need no comparison: none without one, off the grid, or unless its number is the
    /// last taken one's (all) or one more (those before `changed_from`); never past the last taken
    /// horizon's end (samples cached from earlier, longer horizons are compared). The first and the
    /// last vouched-for samples are compared anyway; if either differs the account is refused
    /// (`report.revision_refused`) and none is trusted.
    pub(super) fn trusted_prefix(
        &self,
        la: &LookaheadRef<'_>,
        on_grid: bool,
        base: i64,
        report: &mut IngestReport,
    ) -> usize {
        let (true, Some(last), Some(rev)) = (on_grid, self.revision, la.revision) else {
            return 0;
        };
        let vouched = if rev.number == last {
            la.len()
        } else if Some(rev.number) == last.checked_add(1) {
            (rev.changed_from as usize).min(la.len())
        } else {
            return 0;
        };
        let held = usize::try_from(self.base.saturating_add(self.len as i64) - base).unwrap_or(0);
        let n = vouched.min(held);
        if n == 0 {
            return 0;
        }
        let r = &self.ring;
        // (One comparison when they are the same sample.)
        for i in [0, n - 1].into_iter().take(if n > 1 { 2 } else { 1 }) {
            let abs = base + i as i64;
            let k = idx(abs);
            let (Some(q), Some(dq), Some(ddq), Some(cq), Some(cdq), Some(cddq)) = (
                la.q.get(i),
                la.dq.get(i),
                la.ddq.get(i),
                r.in_q.get(k),
                r.in_dq.get(k),
                r.in_ddq.get(k),
            ) else {
                return 0;
            };
            report.compared += 1;
            if !(r.holds(k, abs) && same_bits(q, cq, dq, cdq, ddq, cddq)) {
                report.revision_refused = true;
                return 0;
            }
        }
        n
    }

    /// The first unsafe run at or after `from` that has not failed before; sets `unresolved`
    /// for each failed one passed over.
    pub(super) fn first_open_run(
        &self,
        from: usize,
        safety: f64,
        unresolved: &mut bool,
    ) -> Option<(usize, usize, usize)> {
        let mut from = from;
        while let Some((run_start, k, run_end)) =
            first_unsafe(|i| self.margin_at(i), from, self.len, safety)
        {
            // A run is known by its start: its end and worst sample move while it grows
            // at the horizon's end.
            let start = self.base + run_start as i64;
            if self.slow.slowed.covers(start) {
                from = run_end + 1; // a slow-down takes care of it
                continue;
            }
            if !self.failed.covers(start) {
                return Some((run_start, k, run_end));
            }
            *unresolved = true;
            from = run_end + 1;
        }
        None
    }
}
