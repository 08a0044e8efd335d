//! Do no harm beyond a reorientation of the plan itself ([`OnlineGuard::check_reach`]):
//! - a reach made on top of earlier corrections (a "stacked" reach) saves the outputs it
//!   changes before it writes them, and is undone — those outputs restored — when, once
//!   re-predicted, the worst of the samples it answers for (from its start to the end of the
//!   run it targeted: its move, and the run) is unsafe and worse than both their worst
//!   before it and the plan's own worst there (what its hold does to later runs is left to
//!   their corrections, and to the next check when none reaches them);
//! - a run no correction reaches, made worse than the plan by the offsets of earlier
//!   corrections (a hold, a release moving across it), has those corrections undone back to
//!   the plan while that can still be done continuously, so that it is executed as planned.

use super::*;

/// The outputs a stacked reach changed, as they were before it, and what judges it.
#[derive(Debug, Clone)]
pub(super) struct Stacked {
    /// Whether a stacked reach is being judged (its re-prediction not yet done).
    pub(super) active: bool,
    /// Absolute index of the first saved sample (the reach's first changed one).
    from: i64,
    /// Samples saved (from `from` on, to the horizon's end when the reach was made).
    len: usize,
    /// The last sample the reach answers for (absolute): the end of the run it targeted.
    judged_to: i64,
    /// The saved samples ([`CAPACITY`] of them).
    saved: Vec<Saved>,
    /// The worst of the saved margins up to `judged_to` (`−∞` when none).
    worst_before: f64,
}

/// One saved output sample.
#[derive(Debug, Clone, Copy)]
struct Saved {
    /// Positions (rad), velocities (rad/s), accelerations (rad/s²).
    q: Joints,
    dq: Joints,
    ddq: Joints,
    /// Whether it differed from the plan.
    modified: bool,
    /// Its margin.
    margin: f64,
}

impl Stacked {
    /// Nothing saved; every buffer allocated here.
    pub(super) fn new() -> Self {
        let zero = Saved {
            q: [0.0; DOF],
            dq: [0.0; DOF],
            ddq: [0.0; DOF],
            modified: false,
            margin: f64::INFINITY,
        };
        Self {
            active: false,
            from: 0,
            len: 0,
            judged_to: 0,
            saved: vec![zero; CAPACITY],
            worst_before: f64::NEG_INFINITY,
        }
    }
}

impl OnlineGuard {
    /// Saves the outputs of horizon samples `from..self.len` before a stacked reach for the
    /// run of absolute sample `target` writes them, and starts judging it.
    pub(super) fn save_stacked(&mut self, from: usize, target: i64) {
        let safety = self.model.opts.guard.reorient.safety;
        let k = usize::try_from(target - self.base)
            .unwrap_or(0)
            .clamp(from, self.len.saturating_sub(1));
        let run_end = (k..self.len)
            .find(|&i| self.margin_at(i) <= -safety)
            .unwrap_or(self.len.saturating_sub(1));
        let judged_to = self.base + run_end as i64;
        let s = &mut self.stacked;
        s.from = self.base + from as i64;
        s.judged_to = judged_to;
        s.len = 0;
        s.worst_before = f64::NEG_INFINITY;
        for (j, i) in (from..self.len).enumerate() {
            let abs = self.base + i as i64;
            let k = idx(abs);
            let Some(x) = s.saved.get_mut(j) else {
                break;
            };
            let r = &self.ring;
            *x = Saved {
                q: r.out_q[k],
                dq: r.out_dq[k],
                ddq: r.out_ddq[k],
                modified: r.modified[k],
                margin: r.margin[k],
            };
            if abs <= judged_to {
                s.worst_before = s.worst_before.max(x.margin);
            }
            s.len = j + 1;
        }
        s.active = s.len > 0;
    }

    /// Judges the stacked reach being re-predicted (up to absolute sample `upto` so far):
    /// when the worst of the re-predicted samples it answers for is unsafe (above 0) and
    /// worse than both their worst before it and the plan's own worst there, it made the
    /// horizon less safe (than it was, and than planned); it is undone (when
    /// its first changed sample is still outside the commit window, `free`): the saved
    /// outputs and margins come back, and the runs in view are slowed down or left as they
    /// were rather than reoriented again. The revert, or `None`.
    pub(super) fn check_stacked(&mut self, free: usize, upto: i64) -> Option<OnlineCorrection> {
        if !self.stacked.active {
            return None;
        }
        if self.speed.event.is_some() {
            // The margins are of the unscaled outputs; the slow-down's check judges them as
            // executed.
            self.stacked.active = false;
            return None;
        }
        let s = &self.stacked;
        let first = usize::try_from(s.from - self.base).ok()?;
        let end = usize::try_from(upto.min(s.judged_to) - self.base)
            .ok()?
            .min(self.len.checked_sub(1)?)
            .min(first + s.len.checked_sub(1)?);
        let (worst_at, worst) = worst_of((first..=end).map(|i| (i, self.margin_at(i))));
        let plan = (first..=end)
            .map(|i| self.ring.in_margin[self.k(i)])
            .fold(f64::NEG_INFINITY, f64::max);
        if worst <= 0.0 || worst <= s.worst_before.max(plan) + 1e-9 || first < free {
            return None;
        }
        let before = s.worst_before;
        for j in 0..s.len.min(self.len.saturating_sub(first)) {
            let abs = s.from + j as i64;
            let k = idx(abs);
            if !self.ring.holds(k, abs) {
                continue;
            }
            let Some(x) = self.stacked.saved.get(j).copied() else {
                break;
            };
            let r = &mut self.ring;
            r.set_out(k, x.q, x.dq, x.ddq);
            r.modified[k] = x.modified;
            r.margin[k] = x.margin;
        }
        self.stacked.active = false;
        self.plan_reach.blocked_to = self.plan_reach.blocked_to.max(self.stacked.judged_to);
        Some(OnlineCorrection {
            kind: CorrectionKind::Revert,
            t_ns: self.t_ns(worst_at),
            angle_deg: 0.0,
            margin_before: before,
            margin_after: worst,
            window_ns: (self.t_ns(first), self.t_ns(self.len - 1)),
        })
    }

    /// A run `run_start..=run_end` no correction reaches: when the offsets on it (a hold, or
    /// a release moving across it) leave its worst unsafe and worse than the plan's own worst
    /// there, the corrections they come from are undone — from the first sample of the
    /// modified stretch that reaches the run, when the sample before it is the plan's and
    /// outside the commit window (`free`), back to the plan to the horizon's end — and
    /// the runs in view are slowed down or left as planned rather than reoriented again. The
    /// revert, or `None` (nothing to undo, or too late to undo it continuously).
    pub(super) fn undo_harm_to(
        &mut self,
        free: usize,
        run_start: usize,
        run_end: usize,
    ) -> Option<OnlineCorrection> {
        if self.speed.event.is_some() {
            return None; // the slow-down's check judges the outputs it scales
        }
        let run_end = run_end.min(self.len.checked_sub(1)?);
        let (at, worst) = worst_of((run_start..=run_end).map(|i| (i, self.margin_at(i))));
        let plan = (run_start..=run_end)
            .map(|i| self.ring.in_margin[self.k(i)])
            .fold(f64::NEG_INFINITY, f64::max);
        if worst <= 0.0 || worst <= plan + 1e-9 {
            return None;
        }
        let first = (run_start..=run_end).find(|&i| self.ring.modified[self.k(i)])?;
        let mut from = first;
        while from > 0 && self.ring.modified[self.k(from - 1)] {
            from -= 1;
        }
        if from <= free {
            return None;
        }
        for i in from..self.len {
            let k = self.k(i);
            self.ring.revert(k);
            self.ring.margin[k] = self.ring.in_margin[k];
        }
        self.stacked.active = false;
        self.plan_reach.check = None;
        self.plan_reach.blocked_to = self.base + self.len as i64 - 1;
        self.releasing.forget_placement();
        Some(OnlineCorrection {
            kind: CorrectionKind::Revert,
            t_ns: self.t_ns(at),
            angle_deg: 0.0,
            margin_before: plan,
            margin_after: worst,
            window_ns: (self.t_ns(from), self.t_ns(self.len - 1)),
        })
    }
}

/// The first sample with the largest margin of `(sample, margin)` pairs, `(0, −∞)` when
/// there are none.
fn worst_of(it: impl Iterator<Item = (usize, f64)>) -> (usize, f64) {
    it.fold((0, f64::NEG_INFINITY), |a, b| if b.1 > a.1 { b } else { a })
}
