//! The online guard: the offline guard's steps (predict, find the first violation, reorient,
//! IK, jerk-limited re-timing) run incrementally on a sliding lookahead, one cycle at a time,
//! in buffers allocated once by [`OnlineGuard::new`].
//!
//! Samples are keyed by their absolute index on the lookahead's time grid
//! (`(t − epoch) / dt`) and cached in a ring of [`CAPACITY`] slots: a sample whose input
//! (q, dq, ddq) is bit-for-bit the one cached for its time keeps its prediction, margin and
//! correction; only new or changed samples are predicted. A sliding window that advances one
//! sample per cycle therefore costs one prediction per cycle.
//!
//! Corrections never touch a sample inside the *commit window* (`commit_ns` ahead of now):
//! a re-timed window starts at or after the first sample past it, and the re-timing is C2
//! at the window's edges, so what was published before the window stays as it was and the
//! corrected stream stays continuous. A violation whose run reaches the end of the horizon is
//! deferred while more of it can still arrive (its start is further than `half_window` past
//! the commit window). When the planner changes samples that a correction had modified
//! (a replan), the correction is dropped from the commit window on and the new plan is
//! checked afresh.

use crate::dynamics::GraspedObject;
use crate::grasp::Gsfs;
use crate::guard::plan::{GuardError, GuardOptions};
use crate::guard::reorient::reorient;
use crate::guard::retime::{HoldWindow, Retimer};
use crate::online::input::{DOF, InputFault, Joints, LookaheadRef, check_lookahead};
use crate::predict::{Prediction, Predictor};
use crate::robot::Chain;
use crate::robot::ik::IkSolver;

/// Lookahead capacity of the guard (samples), `H` of the shared-memory payloads.
pub const CAPACITY: usize = 1024;

/// Per-sample output flags (the bits of the `Corrected` payload's `flags`).
pub mod flags {
    /// The sample was modified by the guard.
    pub const MODIFIED: u8 = 1;
    /// The sample is still predicted unsafe (margin above `−safety`).
    pub const UNSAFE: u8 = 2;
    /// The sample was passed through unchecked (set by the transport, never by the core).
    pub const UNCHECKED: u8 = 4;
}

/// Settings, with the defaults of [`OnlineOptions::default`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OnlineOptions {
    /// The offline guard's settings (reorientation, re-timing, IK).
    pub guard: GuardOptions,
    /// Commit window: samples less than this far ahead of now are never modified
    /// (ns, default 20 ms).
    pub commit_ns: u64,
    /// Corrections made per cycle at most (default 1); further violations wait for the next
    /// cycle.
    pub corrections_per_cycle: usize,
    /// Reuse the predictions of unchanged samples (default true). `false` predicts the whole
    /// horizon every cycle (for comparison).
    pub incremental: bool,
}

impl Default for OnlineOptions {
    fn default() -> Self {
        Self {
            guard: GuardOptions::default(),
            commit_ns: 20_000_000,
            corrections_per_cycle: 1,
            incremental: true,
        }
    }
}

/// The state of the horizon after a cycle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HorizonState {
    /// No modified sample and nothing unresolved.
    Ok,
    /// Some upcoming samples were modified by the guard; nothing unresolved.
    Corrected,
    /// A sample stays unsafe: inside the commit window, or no correction was found.
    Unresolved,
}

/// What one ingest did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct IngestReport {
    /// Samples predicted (new or changed).
    pub predicted: usize,
    /// Samples whose cached prediction was reused.
    pub reused: usize,
    /// Samples that were cached with a different input (a replan).
    pub replanned: usize,
}

/// The last correction made.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OnlineCorrection {
    /// Time of the corrected sample (ns).
    pub t_ns: u64,
    /// Reorientation from the previous sample (degrees).
    pub angle_deg: f64,
    /// Margin there before.
    pub margin_before: f64,
    /// Margin of the rotated wrench.
    pub margin_after: f64,
    /// Re-timed window: first and last sample times (ns; both unchanged).
    pub window_ns: (u64, u64),
}

/// What a cycle found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleReport {
    /// The horizon's state.
    pub state: HorizonState,
    /// Margin of the least safe sample of the horizon (max over samples; `−∞` when empty).
    pub min_margin: f64,
    /// Time of the first sample with margin > 0 (ns).
    pub first_violation_ns: Option<u64>,
    /// Corrections made in this cycle.
    pub corrections: usize,
    /// The last correction of this cycle.
    pub last_correction: Option<OnlineCorrection>,
}

#[derive(Debug, Clone, Copy)]
struct Slot {
    /// Absolute index on the time grid; −1 when empty.
    abs: i64,
    input: [Joints; 3],
    out: [Joints; 3],
    modified: bool,
    pred: Prediction,
    margin: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Span {
    start: i64,
    end: i64,
}

const SPANS: usize = 16;

/// A reorientation found for a violation, kept while its re-timing waits for the horizon
/// to grow.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Target {
    /// Absolute index of the corrected (worst) sample.
    k_abs: i64,
    /// Joint offset (rad) that reorients the object there.
    delta: Joints,
    angle_deg: f64,
    margin_before: f64,
    margin_after: f64,
}

/// Why a correction was not made.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Fail {
    /// The window needed samples past the horizon's end.
    Clipped,
    /// No reorientation, IK solution or window.
    Other,
}

/// A fixed-capacity list of absolute index ranges (oldest overwritten when full).
#[derive(Debug, Clone)]
struct Spans {
    items: [Option<Span>; SPANS],
    next: usize,
}

impl Spans {
    fn new() -> Self {
        Self {
            items: [None; SPANS],
            next: 0,
        }
    }
    fn push(&mut self, s: Span) {
        if let Some(slot) = self.items.iter_mut().find(|x| x.is_none()) {
            *slot = Some(s);
        } else if let Some(slot) = self.items.get_mut(self.next % SPANS) {
            *slot = Some(s);
            self.next = self.next.wrapping_add(1);
        }
    }
    fn covers(&self, abs: i64) -> bool {
        self.items
            .iter()
            .flatten()
            .any(|s| s.start <= abs && abs <= s.end)
    }
    fn clear(&mut self) {
        self.items = [None; SPANS];
    }
    /// Drops the spans that end before `abs`.
    fn expire(&mut self, abs: i64) {
        for s in self.items.iter_mut() {
            if s.is_some_and(|x| x.end < abs) {
                *s = None;
            }
        }
    }
}

/// The online guard. See the module documentation.
#[derive(Debug)]
pub struct OnlineGuard {
    chain: Chain,
    object: GraspedObject,
    gsfs: Gsfs,
    opts: OnlineOptions,
    predictor: Predictor,
    ik: IkSolver,
    retimer: Retimer,
    slots: Vec<Slot>,
    /// Linear copies of a window for the re-timer (CAPACITY × DOF each).
    wq: Vec<f64>,
    wdq: Vec<f64>,
    wddq: Vec<f64>,
    epoch_ns: u64,
    dt_ns: u64,
    /// Absolute index of the horizon's sample 0, and its length.
    base: i64,
    len: usize,
    /// Ranges modified by corrections.
    patches: Spans,
    /// Ranges where a correction failed (not retried until their input changes).
    failed: Spans,
    total_corrections: u64,
    /// The reorientation waiting for a window.
    pending: Option<Target>,
}

fn idx(abs: i64) -> usize {
    abs.rem_euclid(CAPACITY as i64) as usize
}

impl OnlineGuard {
    /// A guard for `object` held by the 7-joint `chain` with grasp space `gsfs`; every buffer
    /// is allocated here.
    pub fn new(
        chain: Chain,
        object: GraspedObject,
        gsfs: Gsfs,
        opts: OnlineOptions,
    ) -> Result<Self, GuardError> {
        if chain.dof() != DOF {
            return Err(GuardError::Dof(chain.dof()));
        }
        let mut predictor = Predictor::new(chain.clone(), object.clone());
        let zero = [0.0; DOF];
        let pred = predictor
            .predict(&zero, &zero, &zero)
            .map_err(|e| GuardError::Predict(e.to_string()))?;
        let empty = Slot {
            abs: -1,
            input: [zero; 3],
            out: [zero; 3],
            modified: false,
            pred,
            margin: f64::INFINITY,
        };
        let mut retimer = Retimer::new(chain.limits(), 1e-3, opts.guard.retime)
            .map_err(|_| GuardError::Dof(chain.dof()))?;
        retimer.reserve(CAPACITY);
        Ok(Self {
            ik: IkSolver::new(&chain, opts.guard.ik),
            chain,
            object,
            gsfs,
            opts,
            predictor,
            retimer,
            slots: vec![empty; CAPACITY],
            wq: vec![0.0; CAPACITY * DOF],
            wdq: vec![0.0; CAPACITY * DOF],
            wddq: vec![0.0; CAPACITY * DOF],
            epoch_ns: 0,
            dt_ns: 0,
            base: 0,
            len: 0,
            patches: Spans::new(),
            failed: Spans::new(),
            total_corrections: 0,
            pending: None,
        })
    }

    /// The chain.
    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    /// The grasp space.
    pub fn gsfs(&self) -> &Gsfs {
        &self.gsfs
    }

    /// The settings.
    pub fn options(&self) -> &OnlineOptions {
        &self.opts
    }

    /// Corrections made since start.
    pub fn total_corrections(&self) -> u64 {
        self.total_corrections
    }

    /// The current horizon: time of sample 0 (ns), spacing (ns), samples. `None` before the
    /// first lookahead and after [`OnlineGuard::forget`].
    pub fn horizon(&self) -> Option<(u64, u64, usize)> {
        (self.len > 0).then(|| (self.t_ns(0), self.dt_ns, self.len))
    }

    /// Drops the horizon (for a stale lookahead); the cache is kept, so the same plan coming
    /// back is not predicted again.
    pub fn forget(&mut self) {
        self.len = 0;
    }

    fn t_ns(&self, i: usize) -> u64 {
        let abs = self.base.saturating_add(i as i64).max(0) as u64;
        self.epoch_ns.saturating_add(abs.saturating_mul(self.dt_ns))
    }

    fn slot(&self, i: usize) -> &Slot {
        &self.slots[idx(self.base + i as i64)]
    }

    /// Index of the first sample at or after `now_ns + commit_ns` (clamped to the horizon).
    fn boundary(&self, now_ns: u64) -> usize {
        if self.len == 0 || self.dt_ns == 0 {
            return 0;
        }
        let limit = now_ns.saturating_add(self.opts.commit_ns);
        let t0 = self.t_ns(0);
        if limit <= t0 {
            return 0;
        }
        let d = limit - t0;
        let i = d.div_ceil(self.dt_ns);
        usize::try_from(i).unwrap_or(usize::MAX).min(self.len)
    }

    fn predict_into(&mut self, k: usize) {
        let s = self.slots[k];
        let [q, dq, ddq] = &s.out;
        let (pred, margin) = match self.predictor.predict(q, dq, ddq) {
            Ok(p) => {
                let m = self.gsfs.margin(&p.wrench);
                (p, m)
            }
            Err(_) => (s.pred, f64::INFINITY),
        };
        let slot = &mut self.slots[k];
        slot.pred = pred;
        slot.margin = margin;
    }

    /// Takes a new lookahead: validates it (nothing changes when it is rejected), then
    /// predicts the samples that are new or changed and reuses the rest. `now_ns` (ns,
    /// CLOCK_MONOTONIC) places the commit window for dropping corrections a replan made
    /// obsolete. Allocation-free.
    pub fn ingest(
        &mut self,
        la: &LookaheadRef<'_>,
        now_ns: u64,
    ) -> Result<IngestReport, InputFault> {
        if la.len() > CAPACITY {
            return Err(InputFault::Length {
                len: la.len() as u64,
                capacity: CAPACITY,
            });
        }
        check_lookahead(self.chain.limits(), la)?;
        let on_grid = la.dt_ns == self.dt_ns
            && la.t0_ns >= self.epoch_ns
            && (la.t0_ns - self.epoch_ns).is_multiple_of(la.dt_ns);
        if !on_grid {
            for s in self.slots.iter_mut() {
                s.abs = -1;
                s.modified = false;
            }
            self.patches.clear();
            self.failed.clear();
            self.pending = None;
            self.epoch_ns = la.t0_ns;
            self.dt_ns = la.dt_ns;
            self.retimer.set_dt(la.dt_ns as f64 * 1e-9);
        }
        let base = i64::try_from((la.t0_ns - self.epoch_ns) / la.dt_ns).unwrap_or(i64::MAX / 2);
        let mut report = IngestReport::default();
        let mut replan_from: Option<i64> = None;
        for (i, ((q, dq), ddq)) in la.q.iter().zip(la.dq).zip(la.ddq).enumerate() {
            let abs = base + i as i64;
            let k = idx(abs);
            let input = [*q, *dq, *ddq];
            let s = &mut self.slots[k];
            if s.abs == abs && s.input == input {
                report.reused += 1;
                if !self.opts.incremental {
                    self.predict_into(k);
                }
                continue;
            }
            if s.abs == abs {
                report.replanned += 1;
                replan_from.get_or_insert(abs);
            }
            *s = Slot {
                abs,
                input,
                out: input,
                modified: false,
                ..*s
            };
            self.predict_into(k);
            report.predicted += 1;
        }
        self.base = base;
        self.len = la.len();
        self.patches.expire(base);
        self.failed.expire(base);
        if let Some(from) = replan_from {
            self.pending = None;
            self.drop_corrections_after(from, now_ns);
        }
        Ok(report)
    }

    /// A replan changed samples from `from` on: corrections that reach it are undone from
    /// the commit window on, and failed ranges are tried again.
    fn drop_corrections_after(&mut self, from: i64, now_ns: u64) {
        let first = self.base + self.boundary(now_ns) as i64;
        let last = self.base + self.len as i64 - 1;
        let mut items = self.patches.items;
        for p in items.iter_mut() {
            let Some(span) = *p else { continue };
            if span.end < from {
                continue;
            }
            for abs in span.start.max(first)..=span.end.min(last) {
                let k = idx(abs);
                if self.slots[k].abs == abs && self.slots[k].modified {
                    let s = &mut self.slots[k];
                    s.out = s.input;
                    s.modified = false;
                    self.predict_into(k);
                }
            }
            *p = None;
        }
        self.patches.items = items;
        for f in self.failed.items.iter_mut() {
            if f.is_some_and(|s| s.end >= from) {
                *f = None;
            }
        }
    }

    /// The first run of samples at or after `from` whose margin is above `−safety`:
    /// (start, worst, end) indices.
    fn first_unsafe(&self, from: usize, safety: f64) -> Option<(usize, usize, usize)> {
        let start = (from..self.len).find(|&i| self.slot(i).margin > -safety)?;
        let mut end = start;
        let mut worst = start;
        while end + 1 < self.len && self.slot(end + 1).margin > -safety {
            end += 1;
            if self.slot(end).margin > self.slot(worst).margin {
                worst = end;
            }
        }
        Some((start, worst, end))
    }

    /// Runs the correction part of a cycle at time `now_ns` (ns, CLOCK_MONOTONIC): corrects
    /// up to `corrections_per_cycle` violations past the commit window, then summarises the
    /// horizon. Allocation-free.
    pub fn step(&mut self, now_ns: u64) -> CycleReport {
        let mut report = CycleReport {
            state: HorizonState::Ok,
            min_margin: f64::NEG_INFINITY,
            first_violation_ns: None,
            corrections: 0,
            last_correction: None,
        };
        if self.len == 0 {
            return report;
        }
        let safety = self.opts.guard.reorient.safety;
        let dt = self.dt_ns as f64 * 1e-9;
        let ib = self.boundary(now_ns);
        let w = (self.opts.guard.retime.half_window / dt).round() as usize;
        let mut from = ib;
        let mut unresolved = false;
        while report.corrections < self.opts.corrections_per_cycle {
            let Some((rs, k, re)) = self.first_unsafe(from, safety) else {
                break;
            };
            let base = self.base;
            let abs = |i: usize| base + i as i64;
            if self.failed.covers(abs(k)) {
                unresolved = true;
                from = re + 1;
                continue;
            }
            // While there is time (the run starts more than `half_window` past the commit
            // window), wait until the run's end is inside the horizon: the lookahead grows at
            // its far end every cycle.
            let urgent = rs <= ib + w;
            if !urgent && re + 1 >= self.len {
                break;
            }
            let fail = |g: &mut Self| {
                g.failed.push(Span {
                    start: abs(rs),
                    end: abs(re),
                });
                g.pending = None;
            };
            let target = match self.pending {
                Some(p) if abs(rs) <= p.k_abs && p.k_abs <= abs(re) => p,
                _ => match self.target(ib, k) {
                    Some(p) => {
                        self.pending = Some(p);
                        p
                    }
                    None => {
                        fail(self);
                        unresolved = true;
                        from = re + 1;
                        continue;
                    }
                },
            };
            match self.apply(ib, rs, re, &target) {
                Ok(window_ns) => {
                    self.pending = None;
                    report.corrections += 1;
                    self.total_corrections += 1;
                    report.last_correction = Some(OnlineCorrection {
                        t_ns: self.epoch_ns.saturating_add(
                            (target.k_abs.max(0) as u64).saturating_mul(self.dt_ns),
                        ),
                        angle_deg: target.angle_deg,
                        margin_before: target.margin_before,
                        margin_after: target.margin_after,
                        window_ns,
                    });
                    from = ib;
                }
                // The window needed samples beyond the horizon: try again next cycle, when
                // one more has arrived.
                Err(Fail::Clipped) if !urgent => break,
                Err(_) => {
                    fail(self);
                    unresolved = true;
                    from = re + 1;
                }
            }
        }
        let mut modified = false;
        for i in 0..self.len {
            let s = self.slot(i);
            modified |= s.modified;
            if s.margin > report.min_margin {
                report.min_margin = s.margin;
            }
            if s.margin > 0.0 && report.first_violation_ns.is_none() {
                report.first_violation_ns = Some(self.t_ns(i));
            }
            if i < ib && s.margin > -safety {
                unresolved = true;
            }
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

    /// The reorientation of the object at sample `k` (paper eq. 10) and its joint offset by
    /// IK; `None` when no rotation within the limits is safe or IK fails.
    fn target(&mut self, ib: usize, k: usize) -> Option<Target> {
        if k == 0 || k <= ib || k + 1 >= self.len {
            return None;
        }
        let (prev, cur) = (self.slot(k - 1).pred, self.slot(k).pred);
        let r = reorient(
            &self.gsfs,
            &cur.wrench,
            &(prev.state.pose.rotation.inverse() * cur.state.pose.rotation),
            &self.opts.guard.reorient,
        );
        if !r.success {
            return None;
        }
        let mut new_b = cur.state.pose;
        new_b.rotation = cur.state.pose.rotation * r.rotation;
        let flange = new_b * self.object.mount.inverse();
        let qk = self.slot(k).out[0];
        let mut q_new = [0.0; DOF];
        self.ik
            .solve(&self.chain, &flange, &qk, &qk, &mut q_new)
            .ok()?;
        Some(Target {
            k_abs: self.base + k as i64,
            delta: std::array::from_fn(|j| q_new[j] - qk[j]),
            angle_deg: r.angle.to_degrees(),
            margin_before: r.margin_before,
            margin_after: r.margin_after,
        })
    }

    /// Adds `target`'s joint offset over the run `rs..=re`, reached and left by jerk-limited
    /// segments: the offline guard's windows, from `half_window` on each side of the run,
    /// widened by 1.5× up to `max_half_window`, starting no earlier than the commit window
    /// and ending no later than the horizon. Returns the window's first and last sample
    /// times (ns); nothing changes on error ([`Fail::Clipped`] when a window needed samples
    /// past the horizon).
    fn apply(
        &mut self,
        ib: usize,
        rs: usize,
        re: usize,
        target: &Target,
    ) -> Result<(u64, u64), Fail> {
        let dt = self.dt_ns as f64 * 1e-9;
        let rt = self.opts.guard.retime;
        let wmax = (rt.max_half_window / dt).round() as usize;
        let last = self.len - 1;
        // The widest window's samples, copied once into the linear buffers.
        let lo = ib.max(rs.saturating_sub(wmax));
        let hi = (re + wmax).min(last);
        let m = hi - lo + 1;
        for j in 0..m {
            let out = self.slot(lo + j).out;
            let r = j * DOF..(j + 1) * DOF;
            let (Some(a), Some(b), Some(c)) = (
                self.wq.get_mut(r.clone()),
                self.wdq.get_mut(r.clone()),
                self.wddq.get_mut(r),
            ) else {
                return Err(Fail::Other);
            };
            a.copy_from_slice(&out[0]);
            b.copy_from_slice(&out[1]);
            c.copy_from_slice(&out[2]);
        }
        let n = m * DOF;
        let mut clipped = false;
        let mut half = rt.half_window;
        let mut found = None;
        while half <= rt.max_half_window + 1e-12 {
            let w = (half / dt).round() as usize;
            half *= 1.5;
            let start = ib.max(rs.saturating_sub(w));
            let end = (re + w).min(last);
            clipped |= re + w > last;
            let hs = rs.max(start + 1);
            if !(start < hs && hs <= re && re < end) {
                continue;
            }
            let (Some(wq), Some(wdq), Some(wddq)) = (
                self.wq.get_mut(..n),
                self.wdq.get_mut(..n),
                self.wddq.get_mut(..n),
            ) else {
                return Err(Fail::Other);
            };
            let win = HoldWindow {
                start: start - lo,
                hold_start: hs - lo,
                hold_end: re - lo,
                end: end - lo,
            };
            if self
                .retimer
                .retime_hold(wq, wdq, wddq, win, &target.delta)
                .is_ok()
            {
                found = Some((start, end));
                break;
            }
        }
        let Some((start, end)) = found else {
            return Err(if clipped { Fail::Clipped } else { Fail::Other });
        };
        for i in start + 1..end {
            let j = i - lo;
            let r = j * DOF..(j + 1) * DOF;
            let (Some(a), Some(b), Some(c)) = (
                self.wq.get(r.clone()),
                self.wdq.get(r.clone()),
                self.wddq.get(r),
            ) else {
                return Err(Fail::Other);
            };
            let k = idx(self.base + i as i64);
            let s = &mut self.slots[k];
            s.out[0].copy_from_slice(a);
            s.out[1].copy_from_slice(b);
            s.out[2].copy_from_slice(c);
            s.modified = true;
            self.predict_into(k);
        }
        self.patches.push(Span {
            start: self.base + start as i64,
            end: self.base + end as i64,
        });
        Ok((self.t_ns(start), self.t_ns(end)))
    }

    /// Writes the corrected horizon into `q`, `dq`, `ddq` (rad, rad/s, rad/s²) and `flags`
    /// ([`flags`] bits), as many samples as fit; returns how many were written.
    pub fn write_output(
        &self,
        q: &mut [Joints],
        dq: &mut [Joints],
        ddq: &mut [Joints],
        flags: &mut [u8],
    ) -> usize {
        let safety = self.opts.guard.reorient.safety;
        let mut n = 0;
        for (i, (((q, dq), ddq), f)) in q
            .iter_mut()
            .zip(dq.iter_mut())
            .zip(ddq.iter_mut())
            .zip(flags.iter_mut())
            .take(self.len)
            .enumerate()
        {
            let s = self.slot(i);
            [*q, *dq, *ddq] = s.out;
            *f = if s.modified { flags::MODIFIED } else { 0 }
                | if s.margin > -safety { flags::UNSAFE } else { 0 };
            n += 1;
        }
        n
    }

    /// Writes the horizon's *input* (the plan as received, unchanged) into `q`, `dq`, `ddq`
    /// (rad, rad/s, rad/s²), as many samples as fit; returns how many were written. For
    /// passing the plan through when the guard cannot vouch for it.
    pub fn write_input(&self, q: &mut [Joints], dq: &mut [Joints], ddq: &mut [Joints]) -> usize {
        let mut n = 0;
        for (i, ((q, dq), ddq)) in q
            .iter_mut()
            .zip(dq.iter_mut())
            .zip(ddq.iter_mut())
            .take(self.len)
            .enumerate()
        {
            [*q, *dq, *ddq] = self.slot(i).input;
            n += 1;
        }
        n
    }

    /// Sample `i` of the corrected horizon: (q, dq, ddq, margin). `None` past its end.
    pub fn sample(&self, i: usize) -> Option<([Joints; 3], f64)> {
        (i < self.len).then(|| {
            let s = self.slot(i);
            (s.out, s.margin)
        })
    }
}
