//! Releases: moving a held offset back to zero once nothing it protects is left ahead,
//! checked, and undone when it leaves a sample worse than the hold did.

use super::*;

impl OnlineGuard {
    /// Whether horizon sample `i` holds the constant offset `d` (at rest).
    pub(super) fn holds_offset(&self, i: usize, d: &Joints) -> bool {
        let k = self.k(i);
        let [oq, odq, oddq] = self.ring.offset(k);
        self.ring.modified[k]
            && (0..DOF).all(|j| {
                (oq[j] - d[j]).abs() <= HOLD_TOL
                    && odq[j].abs() <= HOLD_TOL
                    && oddq[j].abs() <= HOLD_TOL
            })
    }

    /// Releases the offset held at the horizon's end, when nothing unsafe is left to
    /// correct: from the first sample of the hold (no earlier than the commit window plus
    /// the cycles its check takes, nor than `release_after`), over `release_s` or what the
    /// horizon holds (at least `min_release_s`). `None` when there is nothing to release or
    /// it cannot be placed yet; else the release and the phase that re-predicts and checks it.
    pub(super) fn release(&mut self, free: usize) -> Option<(OnlineCorrection, Phase)> {
        if self.releasing.wait > 0 {
            self.releasing.wait -= 1;
            return None;
        }
        let placed = self.try_release(free);
        if placed.is_none() {
            self.releasing.wait = RELEASE_RETRY_CYCLES;
        }
        placed
    }

    /// Where a release of the offset held at the horizon's end would be placed now: the
    /// offset, the move's first sample `r`, its length `w` (what the horizon holds, up to
    /// `want`), the shortest length `min`, the lead its check needs, and the last sample.
    /// From the first sample of the hold (no earlier than the commit window plus the cycles
    /// its check takes, nor than `release_after`, nor than the worst sample of the first
    /// run the hold protects, whose end must be in view). `None`: nothing to release.
    fn release_placement(&self, free: usize) -> Option<Placement> {
        let last = self.len.checked_sub(1)?;
        let kl = self.k(last);
        if !self.ring.modified[kl] {
            return None;
        }
        let d = self.ring.offset(kl)[0];
        let mut from = last;
        while from > 0 && self.holds_offset(from - 1, &d) {
            from -= 1;
        }
        // The check re-predicts up to `len` samples, `repredict_per_cycle` a cycle; the
        // release must still be outside the commit window when it may be reverted.
        let cycles = self
            .len
            .div_ceil(self.model.opts.repredict_per_cycle.max(1)) as u64
            + 2;
        let lead = (cycles * self.model.opts.cycle_ns).div_ceil(self.dt_ns.max(1)) as usize;
        let after = usize::try_from(self.releasing.after.saturating_sub(self.base)).unwrap_or(0);
        // Not before the end of the first run the hold protects (where the plan itself is
        // unsafe).
        let safety = self.model.opts.guard.reorient.safety;
        let plan_unsafe = |g: &Self, i: usize| g.ring.in_margin[g.k(i)] > -safety;
        if let Some(i0) = (from..=last).find(|&i| plan_unsafe(self, i)) {
            // Its end must be in view; from its worst sample on, the offset may already wane
            // (the offline guard's window does the same); the check decides.
            let i1 = (i0..=last).find(|&i| !plan_unsafe(self, i))?;
            let worst = (i0..i1)
                .max_by(|&a, &b| {
                    let m = |i: usize| self.ring.in_margin[self.k(i)];
                    m(a).total_cmp(&m(b))
                })
                .unwrap_or(i0);
            from = worst + 1;
        }
        let r = from.max(free + lead).max(after);
        let dt = self.dt_ns as f64 * 1e-9;
        let want = ((self.model.opts.release_s / dt).round() as usize).max(self.releasing.min);
        let min = ((self.model.opts.min_release_s / dt).round() as usize).max(1);
        Some(Placement {
            d,
            r,
            w: want.min(last.saturating_sub(r)),
            want,
            min,
            lead,
            last,
        })
    }

    /// Where the hold a reach just made will be released (absolute sample), for judging
    /// the hold up to there ([`OnlineGuard::check_reach`]): where a release would start now,
    /// when a move as long as the horizon holds there can be made (a dry run; nothing is
    /// placed, the release comes as any release does). `None` when none can: the plan leaves
    /// the joints no room to bring the offset back there.
    pub(super) fn release_start(&mut self, free: usize) -> Option<i64> {
        let p = self.release_placement(free)?;
        if p.w < p.min {
            return None;
        }
        let n = self.copy_window(p.r, p.last);
        let minus: Joints = std::array::from_fn(|j| -p.d[j]);
        self.move_window(n, 0, p.w, &minus).ok()?;
        Some(self.base + p.r as i64)
    }

    /// One release attempt (see [`OnlineGuard::release`]).
    pub(super) fn try_release(&mut self, free: usize) -> Option<(OnlineCorrection, Phase)> {
        let Placement {
            d,
            r,
            w,
            want,
            min,
            lead,
            last,
        } = self.release_placement(free)?;
        // A shorter move than wanted only when waiting longer would let the commit window
        // push the start later.
        if w < min || (w < want && r > free + lead) {
            return None;
        }
        let worst_before = (r..=last)
            .map(|i| self.margin_at(i))
            .fold(f64::NEG_INFINITY, f64::max);
        let n = self.copy_window(r, last);
        let minus: Joints = std::array::from_fn(|j| -d[j]);
        // One Ruckig call per attempt: when it needs more time, the next attempt asks for
        // 1.5× as long (up to `max_half_window`).
        let wmax = self
            .samples(self.model.opts.guard.retime.max_half_window)
            .max(w);
        if self.move_window(n, 0, w, &minus).is_err() {
            self.releasing.min = (w + w / 2).min(wmax);
            return None;
        }
        for j in 1..w {
            self.write_back(r, j);
        }
        // From the move's end on, the output is the plan again, exactly.
        for i in r + w..=last {
            let k = self.k(i);
            self.ring.revert(k);
        }
        self.totals.releases += 1;
        let start = self.base + r as i64;
        let check = Phase::Repredict {
            lo: start + 1,
            hi: self.base + last as i64,
            release: Some(Release {
                start,
                offset: d,
                worst_before,
                len: last + 1 - r,
                len_move: w,
            }),
        };
        let m = self.margin_at(r);
        let made = OnlineCorrection {
            kind: CorrectionKind::Release,
            t_ns: self.t_ns(r),
            angle_deg: 0.0,
            margin_before: m,
            margin_after: m,
            window_ns: (self.t_ns(r), self.t_ns(r + w)),
        };
        Some((made, check))
    }

    /// After a release's re-prediction: when the release made the worst of the samples it
    /// changed unsafe and worse than the hold had it, the hold is restored (if the release is
    /// still outside the commit window) and the next release starts after that sample: the
    /// revert, and the phase that re-predicts the restored hold. `None`: the release stays.
    pub(super) fn check_release(
        &mut self,
        rel: &Release,
        free: usize,
        safety: f64,
    ) -> Option<(OnlineCorrection, Phase)> {
        let from = usize::try_from(rel.start - self.base).ok()?;
        let end = (from + rel.len).min(self.len);
        let u = (from..end).max_by(|&a, &b| self.margin_at(a).total_cmp(&self.margin_at(b)))?;
        let m = self.margin_at(u);
        if m <= -safety || m <= rel.worst_before || from < free {
            // Kept: safe, or better than the hold. (Too late to undo otherwise: what is
            // unsafe is corrected like any other run.)
            return None;
        }
        for i in from + 1..self.len {
            let k = self.k(i);
            self.ring.hold(k, &rel.offset);
        }
        // Next, a slower release from the same start; when even the slowest one fails,
        // one that starts after the sample this one made unsafe.
        let wmax = self.samples(self.model.opts.guard.retime.max_half_window);
        if rel.len_move < wmax {
            self.releasing.min = (rel.len_move + rel.len_move / 2).min(wmax);
        } else {
            self.releasing.min = 0;
            self.releasing.after = self.base + u as i64 + 1;
        }
        let check = Phase::Repredict {
            lo: rel.start + 1,
            hi: self.base + self.len as i64 - 1,
            release: None,
        };
        let reverted = OnlineCorrection {
            kind: CorrectionKind::Revert,
            t_ns: self.t_ns(u),
            angle_deg: 0.0,
            margin_before: rel.worst_before,
            margin_after: m,
            window_ns: (self.t_ns(from), self.t_ns(u)),
        };
        Some((reverted, check))
    }
}

/// Where a release would be placed ([`OnlineGuard::release_placement`]); horizon samples.
#[derive(Debug, Clone, Copy)]
struct Placement {
    /// The offset held at the horizon's end (rad).
    d: Joints,
    /// The move's first (unchanged) sample.
    r: usize,
    /// Its length: what the horizon holds, up to `want`.
    w: usize,
    /// The length wanted (`release_s`, or longer after a release that needed more).
    want: usize,
    /// The shortest length (`min_release_s`).
    min: usize,
    /// Samples its check needs ahead of the commit window.
    lead: usize,
    /// The horizon's last sample.
    last: usize,
}
