//! Reaches: the reorientation target of a run's worst sample and the jerk-limited move of
//! the output's joint offset to it, held to the horizon's end.

use super::*;

impl OnlineGuard {
    /// Begins the reorientation of the object at horizon sample `k` (paper eq. 10), the
    /// worst of the run `run_start..=run_end`: the object's poses and wrench there, and a
    /// search that has run no LM start yet; `None` when `k` cannot be reoriented (in the
    /// commit window, or not predictable).
    pub(super) fn begin_target(
        &mut self,
        free: usize,
        k: usize,
        (run_start, run_end): (usize, usize),
    ) -> Option<Reorienting> {
        if k == 0 || k <= free || k >= self.len {
            return None;
        }
        // The two samples' poses and the wrench, from the scalar path (the horizon keeps
        // margins only).
        let d = self.model.dof;
        let (kp, kk) = (self.k(k - 1), self.k(k));
        let r = &self.ring;
        let prev = self
            .model
            .predict(
                &mut self.data,
                used(d, &r.out_q[kp]),
                used(d, &r.out_dq[kp]),
                used(d, &r.out_ddq[kp]),
            )
            .ok()?;
        let cur = self
            .model
            .predict(
                &mut self.data,
                used(d, &r.out_q[kk]),
                used(d, &r.out_dq[kk]),
                used(d, &r.out_ddq[kk]),
            )
            .ok()?;
        let (prev, pose) = (prev.state.pose, cur.state.pose);
        Some(Reorienting {
            run_start: self.base + run_start as i64,
            k_abs: self.base + k as i64,
            run_end: self.base + run_end as i64,
            search: ReorientSearch::new(
                &cur.wrench,
                &(prev.rotation.inverse() * pose.rotation),
                &self.model.opts.guard.reorient,
            ),
            pose,
            qk: self.ring.out_q[kk],
            from: [
                self.ring.out_q[kp],
                self.ring.out_q[kk],
                self.ring.out_dq[kk],
                self.ring.out_ddq[kk],
            ],
            found: None,
        })
    }

    /// Goes on with reorientation `r`: its LM search, [`LM_CHUNK`] iterations at a time while
    /// `budget` holds one more chunk (at least one piece of work a call), then its IK and the
    /// check at rest when the budget holds them.
    /// `Some(Some(target))` when done and found, `Some(None)` when done and none is safe (or
    /// IK fails), `None` to go on next cycle (`r` holds where it stopped).
    pub(super) fn continue_target(
        &mut self,
        r: &mut Reorienting,
        budget: &dyn Budget,
    ) -> Option<Option<Target>> {
        let mut ran = false;
        while r.found.is_none() {
            if ran && !self.costs.start.fits(budget) {
                return None;
            }
            let l0 = budget.left_ns();
            r.found = r.search.run_iterations(&self.model.gsfs, LM_CHUNK);
            self.costs.start.record(l0.saturating_sub(budget.left_ns()));
            ran = true;
        }
        if ran && !self.costs.ik.fits(budget) {
            return None;
        }
        let l0 = budget.left_ns();
        let t = self.finish_target(r);
        self.costs.ik.record(l0.saturating_sub(budget.left_ns()));
        Some(t)
    }

    /// A reorientation's joint offset by IK, once its search is over; `None` when no
    /// rotation within the limits is safe, IK fails, or the pose would not keep enough room
    /// at rest.
    fn finish_target(&mut self, r: &Reorienting) -> Option<Target> {
        let found = r.found?;
        let d = self.model.dof;
        let t = joint_target(
            &self.model.chain,
            &mut self.ik,
            &self.model.object.mount,
            &r.pose,
            &found,
            used(d, &r.qk),
        )
        .ok()?;
        // The offset is held once reached, into whatever the plan does next, and at rest where
        // the motion ends: the reoriented pose must keep at rest at least a quarter of the room
        // the plan's own pose has there (a tilt toward the friction angle is not held).
        let zero = [0.0; DOF];
        let at_rest = |g: &mut Self, q: &[f64]| -> Option<f64> {
            let p = g
                .model
                .predict(&mut g.data, q, used(d, &zero), used(d, &zero))
                .ok()?;
            Some(g.model.gsfs.margin(&p.wrench))
        };
        let plan_q = self.ring.in_q.get(idx(r.k_abs)).copied()?;
        let room = at_rest(self, used(d, &plan_q))?;
        let held = at_rest(self, t.q.get(..d)?)?;
        if held > HELD_REST_SHARE * room {
            return None;
        }
        Some(Target {
            k_abs: r.k_abs,
            from: r.from,
            // `t.q` holds 0 past the chain's joints, as `qk` does (an unused slot moves 0).
            delta: std::array::from_fn(|j| t.q.get(j).copied().unwrap_or(0.0) - r.qk[j]),
            angle_deg: t.angle.to_degrees(),
            margin_before: t.margin_before,
            margin_after: t.margin_after,
        })
    }

    /// Copies the outputs of horizon samples `lo..=last` into the linear buffers; the number
    /// of values copied.
    pub(super) fn copy_window(&mut self, lo: usize, last: usize) -> usize {
        let m = last + 1 - lo;
        for j in 0..m {
            let k = self.k(lo + j);
            let r = j * DOF..(j + 1) * DOF;
            if let (Some(a), Some(b), Some(c)) = (
                self.wq.get_mut(r.clone()),
                self.wdq.get_mut(r.clone()),
                self.wddq.get_mut(r),
            ) {
                a.copy_from_slice(&self.ring.out_q[k]);
                b.copy_from_slice(&self.ring.out_dq[k]);
                c.copy_from_slice(&self.ring.out_ddq[k]);
            }
        }
        m * DOF
    }

    /// Writes linear-buffer sample `j` (horizon sample `lo + j`) back as an output.
    pub(super) fn write_back(&mut self, lo: usize, j: usize) {
        let r = j * DOF..(j + 1) * DOF;
        let k = self.k(lo + j);
        if let (Some(a), Some(b), Some(c)) = (
            self.wq.get(r.clone()),
            self.wdq.get(r.clone()),
            self.wddq.get(r),
        ) {
            let ring = &mut self.ring;
            ring.out_q[k].copy_from_slice(a);
            ring.out_dq[k].copy_from_slice(b);
            ring.out_ddq[k].copy_from_slice(c);
            ring.modified[k] = true;
            ring.touch(k);
        }
    }

    /// [`Retimer::retime_move`] on the first `n` values of the linear buffers (samples
    /// `start` and `reach` of the window copied there).
    pub(super) fn move_window(
        &mut self,
        n: usize,
        start: usize,
        reach: usize,
        delta: &Joints,
    ) -> Result<(), RetimeError> {
        let (Some(wq), Some(wdq), Some(wddq)) = (
            self.wq.get_mut(..n),
            self.wdq.get_mut(..n),
            self.wddq.get_mut(..n),
        ) else {
            return Err(RetimeError::Shape);
        };
        self.retimer.retime_move(wq, wdq, wddq, start, reach, delta)
    }

    /// Moves the offset by `target.delta`, arriving at the run's start `rs` (or just past
    /// the commit window) and held to the horizon's end: the move starts `half_window`
    /// before, widened by 1.5× up to `max_half_window` (or to exactly the duration Ruckig
    /// says it needs), and never inside the commit window. When no move arrives by the
    /// run's start, one that arrives halfway to the worst sample, then at it (the offline
    /// guard's choice) is tried the same way: the run's first samples then carry part of
    /// the offset, and the re-prediction tells whether that is enough.
    ///
    /// Within `budget`: each Ruckig move tried is a piece of work, and so is what follows the
    /// one that fits (writing it, placing its release, its first check); the search goes on
    /// from `search` (the windows already tried) and stops when the budget cannot hold the
    /// next piece ([`Reached::Later`], at least one piece a call). Nothing changes unless the
    /// reach is made.
    pub(super) fn reach_within(
        &mut self,
        free: usize,
        run_start: usize,
        target: &Target,
        mut search: ReachSearch,
        budget: &dyn Budget,
    ) -> Reached {
        let dt = self.dt_ns as f64 * 1e-9;
        let rt = self.model.opts.guard.retime;
        let Some(last) = self.len.checked_sub(1) else {
            return Reached::None;
        };
        let hs = run_start.max(free + 1);
        if hs > last {
            return Reached::None;
        }
        let wmax = (rt.max_half_window / dt).round() as usize;
        let lo = free.max(hs.saturating_sub(wmax));
        let n = self.copy_window(lo, last);
        let k = usize::try_from(target.k_abs - self.base).unwrap_or(0);
        let later = if k > hs && k <= last {
            [hs + (k - hs) / 2, k]
        } else {
            [hs, hs]
        };
        let arrivals = [hs, later[0], later[1]];
        let note = |e: RetimeError, need: &mut f64| {
            if let RetimeError::Infeasible {
                reason: Infeasibility::Slower(t),
                ..
            } = e
            {
                *need = need.max(t);
            }
        };
        let mut ran = false;
        // A move that fitted in an earlier call is made again on the window as it is now
        // (one Ruckig call), then applied; when it no longer can (its start has come inside
        // the commit window, or the window changed), the search goes on from its width.
        if let Some((start, arrive)) = search.found.take()
            && let (Ok(s), Ok(a)) = (
                usize::try_from(start - self.base),
                usize::try_from(arrive - self.base),
            )
            && s >= lo.max(free)
            && s < a
            && a <= last
        {
            ran = true;
            if self.move_window(n, s - lo, a - lo, &target.delta).is_ok() {
                return self.reach_apply(free, lo, last, (s, a), target);
            }
        }
        let found = loop {
            let Some(&arrive) = arrivals.get(search.arrival) else {
                return Reached::None;
            };
            if search.arrival > 0 && arrive == hs {
                search.next_arrival();
                continue;
            }
            // The shortest move Ruckig has said it needs (s) to arrive here: shorter
            // windows are not tried.
            let Some(half) = window_halves(&rt).nth(search.width) else {
                search.next_arrival();
                continue;
            };
            if !search.exact {
                if half * 1.5 <= search.need {
                    search.width += 1; // the next window is still shorter than needed
                    continue;
                }
                search.w = (half.max(search.need) / dt).round() as usize;
            }
            let start = free.max(lo).max(arrive.saturating_sub(search.w));
            if start >= arrive {
                search.next_width();
                continue;
            }
            if ran && !self.costs.ruckig.fits(budget) {
                return Reached::Later(search);
            }
            let l0 = budget.left_ns();
            let tried = self.move_window(n, start - lo, arrive - lo, &target.delta);
            self.costs
                .ruckig
                .record(l0.saturating_sub(budget.left_ns()));
            ran = true;
            match tried {
                Ok(()) => break (start, arrive),
                Err(e) => note(e, &mut search.need),
            }
            if start == free.max(lo) {
                search.next_arrival(); // wider windows start there too
                continue;
            }
            // A width, then (once) exactly the duration Ruckig said the move needs when
            // that is still shorter than the next width: the shortest window that fits
            // overlaps the least of the motion before it.
            let exact = (search.need / dt).ceil() as usize + 1;
            if search.exact || exact <= search.w || exact as f64 * dt >= half * 1.5 {
                search.next_width();
            } else {
                search.w = exact;
                search.exact = true;
            }
        };
        if !self.costs.post.fits(budget) {
            search.found = Some((self.base + found.0 as i64, self.base + found.1 as i64));
            return Reached::Later(search);
        }
        let l0 = budget.left_ns();
        let r = self.reach_apply(free, lo, last, found, target);
        self.costs.post.record(l0.saturating_sub(budget.left_ns()));
        r
    }

    /// Applies the move in the linear buffers (horizon samples `lo..=last`), from `start`,
    /// arriving at `hs`: written back, its release placed and its first chunk checked.
    fn reach_apply(
        &mut self,
        free: usize,
        lo: usize,
        last: usize,
        found: (usize, usize),
        target: &Target,
    ) -> Reached {
        let (start, hs) = found;
        // A reorientation of the plan itself (nothing else changed; under a slow-down too,
        // whose samples it may move inside) is checked against the plan once re-predicted.
        let from_plan = (0..self.len).all(|i| !self.ring.modified[self.k(i)]);
        self.plan_reach.check = from_plan.then_some((self.base + start as i64, target.k_abs));
        // One made on top of earlier corrections is judged against the outputs it changes.
        self.stacked.active = false;
        if !from_plan {
            self.save_stacked(start + 1, target.k_abs);
        }
        for i in start + 1..=last {
            self.write_back(lo, i - lo);
        }
        // A reorientation of the plan is judged with the hold it leaves up to where its
        // release would start (found now as it would be placed later), or to the horizon's
        // end when no release can be made there (the plan leaves no room for one): so that
        // what is judged is the correction as it will be executed, not only its own run.
        if from_plan {
            self.releasing.from = self.release_start(free);
        }
        let changed = (self.base + start as i64 + 1, self.base + last as i64);
        // Judged at once — all of it when it starts before its re-prediction, a chunk a
        // cycle, would be done (it could not be undone by then: a reorientation that starts
        // at the commit window is executed from the next cycle on), else its first chunk.
        {
            let per = self.model.opts.repredict_per_cycle.max(1);
            let cycles = (last + 1 - start).div_ceil(per) as u64 + 2;
            let lead = (cycles * self.model.opts.cycle_ns).div_ceil(self.dt_ns.max(1)) as usize;
            let end = if start < free + lead {
                last
            } else {
                (start + per).min(last)
            };
            for i in start + 1..=end {
                let k = self.k(i);
                self.queue_prediction(k, false);
            }
            self.flush_predictions();
            let upto = self.base + end as i64;
            let undone = if from_plan {
                self.check_reach((self.base + start as i64, target.k_abs), free, upto)
            } else {
                self.check_stacked(free, upto)
            };
            if undone.is_some() {
                self.plan_reach.check = None;
                return Reached::None;
            }
        }
        Reached::Done {
            window_ns: (self.t_ns(start), self.t_ns(hs)),
            changed,
        }
    }

    /// The samples a release needs after a run: its shortest move and its check.
    pub(super) fn cure(&self) -> usize {
        let opts = &self.model.opts;
        let check_cycles = self.len.div_ceil(opts.repredict_per_cycle.max(1)) as u64 + 2;
        let cure_ns = (opts.min_release_s * 1e9) as u64 + check_cycles * opts.cycle_ns;
        usize::try_from(cure_ns / self.dt_ns.max(1)).unwrap_or(usize::MAX)
    }

    /// Do no harm: while a reorientation made from the plan (its first sample and the
    /// sample it targeted, absolute) is re-predicted (up to absolute sample `upto` so far),
    /// it made the plan less safe when
    /// - the samples from its start to the end of the run it targeted, and as long after as
    ///   a release needs (its shortest move and its check), are unsafe and their worst margin
    ///   is above the plan's own worst there; or
    /// - its hold makes the object slip where the plan does not, worse than the plan's worst
    ///   in view, before the hold can be released ([`OnlineGuard::release_start`], or to the
    ///   horizon's end when no release can be made: the plan leaves the joints no room). A
    ///   slip no worse than that leaves the run no less safe, and the next correction may
    ///   still cure it; one worse, only a release could — and none comes in time.
    ///
    /// Then it is undone (if it is still outside the commit window, `free`), and the runs it
    /// was made for are slowed down or left as planned rather than reoriented again: the
    /// revert is returned, and nothing is left to re-predict (the caller's next phase is
    /// `Idle`, or the slow-down of the run).
    pub(super) fn check_reach(
        &mut self,
        (start, target): (i64, i64),
        free: usize,
        upto: i64,
    ) -> Option<OnlineCorrection> {
        let from = usize::try_from(start - self.base).ok()?;
        if from < free || from >= self.len {
            return None;
        }
        let safety = self.model.opts.guard.reorient.safety;
        let k = usize::try_from(target - self.base)
            .ok()?
            .clamp(from, self.len - 1);
        // Its own run, and the time a release needs after it.
        let run_end = (k..self.len)
            .find(|&i| self.ring.in_margin[self.k(i)] <= -safety)
            .unwrap_or(self.len - 1);
        let run_end = run_end.saturating_add(self.cure()).min(self.len - 1);
        let upto = usize::try_from(upto - self.base).ok()?.min(self.len - 1);
        let seen = upto.min(run_end);
        let worst = (from..=seen)
            .map(|i| self.ring.margin[self.k(i)])
            .fold(f64::NEG_INFINITY, f64::max);
        let plan = (from..=run_end)
            .map(|i| self.ring.in_margin[self.k(i)])
            .fold(f64::NEG_INFINITY, f64::max);
        let (worst, plan) = if worst > 0.0 && worst > plan {
            (worst, plan)
        } else {
            // A slip the hold makes where the plan has none, until it is released (judged
            // only when its own run is not less safe).
            let plan_in_view = (from..self.len)
                .map(|i| self.ring.in_margin[self.k(i)])
                .fold(f64::NEG_INFINITY, f64::max);
            let induced_to = match self.releasing.from {
                Some(r) => usize::try_from(r - self.base).unwrap_or(0).min(upto + 1),
                None => upto + 1,
            };
            let induced = (from..induced_to)
                .map(|i| self.k(i))
                .filter(|&k| self.ring.modified[k] && self.ring.in_margin[k] <= -safety)
                .map(|k| self.ring.margin[k])
                .fold(f64::NEG_INFINITY, f64::max);
            if induced <= plan_in_view.max(0.0) {
                return None;
            }
            (induced, plan_in_view)
        };
        // Back to the plan: each sample's margin is the plan's (a margin is its state's).
        for i in from..self.len {
            let k = self.k(i);
            self.ring.revert(k);
            self.ring.margin[k] = self.ring.in_margin[k];
        }
        self.plan_reach.blocked_to = self.base + self.len as i64 - 1;
        Some(OnlineCorrection {
            kind: CorrectionKind::Revert,
            t_ns: self.t_ns(from),
            angle_deg: 0.0,
            margin_before: plan,
            margin_after: worst,
            window_ns: (self.t_ns(from), self.t_ns(self.len - 1)),
        })
    }
}
