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
use crate::online::input::{DOF, InputFault, Joints, LookaheadRef, check_joints, check_shape};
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
    /// Samples re-predicted per cycle after a correction changed them (default 128): the
    /// work of a correction is spread over cycles so that no cycle grows long.
    pub repredict_per_cycle: usize,
}

impl Default for OnlineOptions {
    fn default() -> Self {
        Self {
            guard: GuardOptions::default(),
            commit_ns: 20_000_000,
            corrections_per_cycle: 1,
            incremental: true,
            repredict_per_cycle: 128,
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

/// The correction work a cycle did, besides the incremental prediction.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Work {
    /// None: the nominal cycle.
    None,
    /// Reoriented the object at a violation and solved IK for it.
    Target,
    /// Re-timed a window around a violation (a correction made).
    Apply,
    /// Re-predicted samples a correction changed.
    Repredict,
}

/// What a cycle found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleReport {
    /// The correction work done.
    pub work: Work,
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

/// The cache, structure of arrays indexed by slot (`abs mod CAPACITY`): the per-cycle
/// comparison touches only the inputs, the output copy only the outputs.
#[derive(Debug, Clone)]
struct Ring {
    /// Absolute index on the time grid; −1 when empty.
    abs: Vec<i64>,
    in_q: Vec<Joints>,
    in_dq: Vec<Joints>,
    in_ddq: Vec<Joints>,
    out_q: Vec<Joints>,
    out_dq: Vec<Joints>,
    out_ddq: Vec<Joints>,
    modified: Vec<bool>,
    pred: Vec<Prediction>,
    margin: Vec<f64>,
}

impl Ring {
    fn new(pred: Prediction) -> Self {
        let z = vec![[0.0; DOF]; CAPACITY];
        Self {
            abs: vec![-1; CAPACITY],
            in_q: z.clone(),
            in_dq: z.clone(),
            in_ddq: z.clone(),
            out_q: z.clone(),
            out_dq: z.clone(),
            out_ddq: z,
            modified: vec![false; CAPACITY],
            pred: vec![pred; CAPACITY],
            margin: vec![f64::INFINITY; CAPACITY],
        }
    }

    /// Slot `k`'s output reset to its input.
    fn revert(&mut self, k: usize) {
        self.out_q[k] = self.in_q[k];
        self.out_dq[k] = self.in_dq[k];
        self.out_ddq[k] = self.in_ddq[k];
        self.modified[k] = false;
    }
}

/// Whether two samples are bit for bit the same (branch-free over the 21 values, so that it
/// vectorises).
#[inline]
fn same_bits(
    q: &Joints,
    cq: &Joints,
    dq: &Joints,
    cdq: &Joints,
    ddq: &Joints,
    cddq: &Joints,
) -> bool {
    let mut diff = 0u64;
    for j in 0..DOF {
        diff |= (q[j].to_bits() ^ cq[j].to_bits())
            | (dq[j].to_bits() ^ cdq[j].to_bits())
            | (ddq[j].to_bits() ^ cddq[j].to_bits());
    }
    diff == 0
}

/// Copies the ring's `len` samples from slot `k0` on (wrapping) into `dst`, as two
/// contiguous copies; returns how many were copied (`len`, capped by `dst`).
fn copy_ring(src: &[Joints], k0: usize, len: usize, dst: &mut [Joints]) -> usize {
    let len = len.min(dst.len()).min(src.len());
    let first = len.min(src.len() - k0.min(src.len()));
    if let (Some(d), Some(s)) = (dst.get_mut(..first), src.get(k0..k0 + first)) {
        d.copy_from_slice(s);
    }
    if let (Some(d), Some(s)) = (dst.get_mut(first..len), src.get(..len - first)) {
        d.copy_from_slice(s);
    }
    len
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Span {
    start: i64,
    end: i64,
}

const SPANS: usize = 16;

/// Samples the horizon must grow by before a window its end cut short is tried again.
const RETRY_SAMPLES: i64 = 25;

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
    ring: Ring,
    /// Indices of the samples of the lookahead being ingested that are new or changed.
    changed: Vec<usize>,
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
    /// Absolute range whose outputs changed and whose predictions are not yet redone.
    dirty: Option<(i64, i64)>,
    /// The horizon's (absolute) end when a window was last cut short by it.
    clipped_at: Option<i64>,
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
            ring: Ring::new(pred),
            changed: vec![0; CAPACITY],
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
            dirty: None,
            clipped_at: None,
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
    /// first lookahead.
    pub fn horizon(&self) -> Option<(u64, u64, usize)> {
        (self.len > 0).then(|| (self.t_ns(0), self.dt_ns, self.len))
    }

    fn t_ns(&self, i: usize) -> u64 {
        let abs = self.base.saturating_add(i as i64).max(0) as u64;
        self.epoch_ns.saturating_add(abs.saturating_mul(self.dt_ns))
    }

    /// The slot of horizon sample `i`.
    #[inline]
    fn k(&self, i: usize) -> usize {
        idx(self.base + i as i64)
    }

    /// Whether absolute sample `abs` awaits re-prediction.
    #[inline]
    fn is_dirty(&self, abs: i64) -> bool {
        self.dirty.is_some_and(|(lo, hi)| lo <= abs && abs <= hi)
    }

    /// The margin of horizon sample `i`.
    #[inline]
    fn margin_at(&self, i: usize) -> f64 {
        self.ring.margin[self.k(i)]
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

    /// Predicts slot `k`'s output and its margin.
    fn predict_into(&mut self, k: usize) {
        let r = &mut self.ring;
        match self
            .predictor
            .predict(&r.out_q[k], &r.out_dq[k], &r.out_ddq[k])
        {
            Ok(p) => {
                r.margin[k] = self.gsfs.margin(&p.wrench);
                r.pred[k] = p;
            }
            Err(_) => r.margin[k] = f64::INFINITY,
        }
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
        check_shape(la)?;
        let on_grid = la.dt_ns == self.dt_ns
            && la.t0_ns >= self.epoch_ns
            && (la.t0_ns - self.epoch_ns).is_multiple_of(la.dt_ns);
        let epoch = if on_grid { self.epoch_ns } else { la.t0_ns };
        let base = i64::try_from((la.t0_ns - epoch) / la.dt_ns).unwrap_or(i64::MAX / 2);
        // Pass 1, changing nothing: which samples are new or changed, and are those valid?
        // (Cached samples were checked when they arrived.)
        let limits = self.chain.limits();
        let mut report = IngestReport::default();
        let mut n_changed = 0;
        // The horizon occupies the ring from slot idx(base) on, wrapping once: two contiguous
        // runs of slots, compared without index arithmetic per sample.
        let k0 = idx(base);
        let split = la.len().min(CAPACITY - k0);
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
                let same = on_grid && *a == base + i as i64 && same_bits(q, cq, dq, cdq, ddq, cddq);
                if !same {
                    check_joints(limits, i, q, dq, ddq)?;
                    if let Some(c) = self.changed.get_mut(n_changed) {
                        *c = i;
                        n_changed += 1;
                    }
                }
            }
        }
        // Pass 2: take it.
        if !on_grid {
            self.ring.abs.fill(-1);
            self.ring.modified.fill(false);
            self.patches.clear();
            self.failed.clear();
            self.pending = None;
            self.dirty = None;
            self.epoch_ns = la.t0_ns;
            self.dt_ns = la.dt_ns;
            self.retimer.set_dt(la.dt_ns as f64 * 1e-9);
        }
        let mut replan_from: Option<i64> = None;
        report.reused = la.len() - n_changed;
        if !self.opts.incremental {
            for i in 0..la.len() {
                let k = idx(base + i as i64);
                if self.ring.abs[k] == base + i as i64 {
                    self.predict_into(k);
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
            if self.ring.abs[k] == abs {
                report.replanned += 1;
                replan_from.get_or_insert(abs);
            }
            let r = &mut self.ring;
            r.abs[k] = abs;
            (r.in_q[k], r.in_dq[k], r.in_ddq[k]) = (*q, *dq, *ddq);
            (r.out_q[k], r.out_dq[k], r.out_ddq[k]) = (*q, *dq, *ddq);
            r.modified[k] = false;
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
                if self.ring.abs[k] == abs && self.ring.modified[k] {
                    self.ring.revert(k);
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
        let start = (from..self.len).find(|&i| self.margin_at(i) > -safety)?;
        let mut end = start;
        let mut worst = start;
        while end + 1 < self.len && self.margin_at(end + 1) > -safety {
            end += 1;
            if self.margin_at(end) > self.margin_at(worst) {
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
            work: Work::None,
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
        if let Some((lo, hi)) = self.dirty {
            let end = hi.min(lo + self.opts.repredict_per_cycle.max(1) as i64 - 1);
            for abs in lo..=end {
                let k = idx(abs);
                if self.ring.abs[k] == abs {
                    self.predict_into(k);
                }
            }
            self.dirty = (end < hi).then_some((end + 1, hi));
            report.work = Work::Repredict;
        }
        while self.dirty.is_none()
            && report.work == Work::None
            && report.corrections < self.opts.corrections_per_cycle
        {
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
                _ => {
                    report.work = Work::Target;
                    match self.target(ib, k) {
                        // Applied next cycle: one heavy step per cycle.
                        Some(p) => self.pending = Some(p),
                        None => {
                            fail(self);
                            unresolved = true;
                        }
                    }
                    break;
                }
            };
            // A window cut short by the horizon's end is tried again only once the horizon
            // has grown by `RETRY_SAMPLES` (a lookahead that reaches the plan's end never
            // grows; then the run is corrected or given up when it becomes urgent).
            let end_abs = self.base + self.len as i64;
            if !urgent && self.clipped_at.is_some_and(|c| end_abs < c + RETRY_SAMPLES) {
                break;
            }
            report.work = Work::Apply;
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
                }
                // The window needed samples beyond the horizon: try again next cycle, when
                // one more has arrived.
                Err(Fail::Clipped) if !urgent => {
                    self.clipped_at = Some(end_abs);
                    break;
                }
                Err(_) => {
                    fail(self);
                    unresolved = true;
                    from = re + 1;
                }
            }
        }
        let mut modified = false;
        for i in 0..self.len {
            let k = self.k(i);
            modified |= self.ring.modified[k];
            if self.is_dirty(self.base + i as i64) {
                continue; // not known until re-predicted
            }
            let m = self.ring.margin[k];
            if m > report.min_margin {
                report.min_margin = m;
            }
            if m > 0.0 && report.first_violation_ns.is_none() {
                report.first_violation_ns = Some(self.t_ns(i));
            }
            if i < ib && m > -safety {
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
        let (prev, cur) = (self.ring.pred[self.k(k - 1)], self.ring.pred[self.k(k)]);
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
        let qk = self.ring.out_q[self.k(k)];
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
            let k = self.k(lo + j);
            let r = j * DOF..(j + 1) * DOF;
            let (Some(a), Some(b), Some(c)) = (
                self.wq.get_mut(r.clone()),
                self.wdq.get_mut(r.clone()),
                self.wddq.get_mut(r),
            ) else {
                return Err(Fail::Other);
            };
            a.copy_from_slice(&self.ring.out_q[k]);
            b.copy_from_slice(&self.ring.out_dq[k]);
            c.copy_from_slice(&self.ring.out_ddq[k]);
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
            let ring = &mut self.ring;
            ring.out_q[k].copy_from_slice(a);
            ring.out_dq[k].copy_from_slice(b);
            ring.out_ddq[k].copy_from_slice(c);
            ring.modified[k] = true;
        }
        if start + 1 < end {
            self.dirty = Some((self.base + start as i64 + 1, self.base + end as i64 - 1));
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
        let k0 = self.k(0);
        let n = copy_ring(&self.ring.out_q, k0, self.len, q)
            .min(copy_ring(&self.ring.out_dq, k0, self.len, dq))
            .min(copy_ring(&self.ring.out_ddq, k0, self.len, ddq));
        let safety = self.opts.guard.reorient.safety;
        let mut written = 0;
        for (i, f) in flags.iter_mut().take(n).enumerate() {
            let k = self.k(i);
            *f = if self.ring.modified[k] {
                flags::MODIFIED
            } else {
                0
            } | if self.ring.margin[k] > -safety && !self.is_dirty(self.base + i as i64) {
                flags::UNSAFE
            } else {
                0
            };
            written += 1;
        }
        written
    }

    /// Writes the horizon's *input* (the plan as received, unchanged) into `q`, `dq`, `ddq`
    /// (rad, rad/s, rad/s²), as many samples as fit; returns how many were written. For
    /// passing the plan through when the guard cannot vouch for it.
    pub fn write_input(&self, q: &mut [Joints], dq: &mut [Joints], ddq: &mut [Joints]) -> usize {
        let k0 = self.k(0);
        copy_ring(&self.ring.in_q, k0, self.len, q)
            .min(copy_ring(&self.ring.in_dq, k0, self.len, dq))
            .min(copy_ring(&self.ring.in_ddq, k0, self.len, ddq))
    }
}
