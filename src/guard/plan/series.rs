//! The series the offline guard edits in place: margins predicted over a range, splices of a
//! corrected window, and the snapshot that undoes a correction that did not help.

use super::*;

/// The margin of every sample of `t`, predicted one at a time (no series kept: a long
/// trajectory's predictions would cost far more memory than its margins).
pub(super) fn margin_series(
    p: &mut Predictor,
    gsfs: &Gsfs,
    t: &JointTrajectory,
) -> Result<MarginSeries, GuardError> {
    let mut margins = Vec::with_capacity(t.len());
    for s in t.samples() {
        let pr = p.predict(s.q, s.dq, s.ddq)?;
        margins.push(gsfs.margin(&pr.wrench));
    }
    Ok(MarginSeries::from_margins(margins, t.t0(), t.dt()))
}

/// Predicts the samples `range` of `(q, dq, ddq)` again into `m`.
pub(super) fn predict_range(
    p: &mut Predictor,
    gsfs: &Gsfs,
    (q, dq, ddq): (&[f64], &[f64], &[f64]),
    m: &mut [f64],
    range: std::ops::RangeInclusive<usize>,
) -> Result<(), GuardError> {
    let dof = p.chain().dof();
    for i in range {
        let row = i * dof..(i + 1) * dof;
        let (Some(a), Some(b), Some(c), Some(out)) = (
            q.get(row.clone()),
            dq.get(row.clone()),
            ddq.get(row),
            m.get_mut(i),
        ) else {
            return Err(GuardError::SampleOutside {
                index: i,
                len: m.len(),
            });
        };
        let pr = p.predict(a, b, c)?;
        *out = gsfs.margin(&pr.wrench);
    }
    Ok(())
}

/// A copy of `x` with 1 % spare capacity: room for the samples local slow-downs add, so that
/// a long trajectory's buffers are not reallocated (which doubles them) when they grow.
pub(super) fn with_slack(x: &[f64]) -> Vec<f64> {
    let mut v = Vec::with_capacity(x.len() + x.len() / 100 + 64);
    v.extend_from_slice(x);
    v
}

/// Replaces `range` of `v` by `new`, growing the capacity by what is needed plus 1 %
/// (not doubling) when it must grow.
pub(super) fn splice(v: &mut Vec<f64>, range: std::ops::Range<usize>, new: &[f64]) {
    let grow = new.len().saturating_sub(range.len());
    if v.len() + grow > v.capacity() {
        v.reserve_exact(grow + v.len() / 100);
    }
    v.splice(range, new.iter().copied());
}

/// Samples `lo..lo + len` of the trajectory as they were before a violation's first
/// correction, grown as its corrections reach further (every sample outside is unchanged
/// since, so it can be copied when the range grows).
#[derive(Debug, Default)]
pub(super) struct Snapshot {
    pub(super) lo: usize,
    pub(super) q: Vec<f64>,
    pub(super) dq: Vec<f64>,
    pub(super) ddq: Vec<f64>,
    pub(super) m: Vec<f64>,
    /// Corrections made before the violation.
    pub(super) corrections: usize,
    /// Joints per sample.
    pub(super) dof: usize,
    /// False once something that shifts samples (a slow-down) happened since.
    pub(super) valid: bool,
}

impl Snapshot {
    /// Starts empty for a new violation, after `corrections` earlier corrections.
    pub(super) fn start(&mut self, corrections: usize, dof: usize) {
        self.dof = dof;
        self.m.clear();
        self.q.clear();
        self.dq.clear();
        self.ddq.clear();
        self.corrections = corrections;
        self.valid = true;
    }

    pub(super) fn invalidate(&mut self) {
        self.valid = false;
    }

    /// True when it can be restored and there is something to undo.
    pub(super) fn holds(&self) -> bool {
        self.valid && !self.m.is_empty()
    }

    /// Grows the saved range to cover samples `lo..=hi` of the current state.
    pub(super) fn cover(
        &mut self,
        (q, dq, ddq, m): (&[f64], &[f64], &[f64], &[f64]),
        lo: usize,
        hi: usize,
    ) {
        if !self.valid || hi >= m.len() || lo > hi {
            return;
        }
        if self.m.is_empty() {
            self.lo = lo;
            self.q
                .extend_from_slice(&q[lo * self.dof..(hi + 1) * self.dof]);
            self.dq
                .extend_from_slice(&dq[lo * self.dof..(hi + 1) * self.dof]);
            self.ddq
                .extend_from_slice(&ddq[lo * self.dof..(hi + 1) * self.dof]);
            self.m.extend_from_slice(&m[lo..=hi]);
            return;
        }
        let end = self.lo + self.m.len(); // one past the saved range
        if lo < self.lo {
            let (a, b) = (lo, self.lo);
            self.q
                .splice(0..0, q[a * self.dof..b * self.dof].iter().copied());
            self.dq
                .splice(0..0, dq[a * self.dof..b * self.dof].iter().copied());
            self.ddq
                .splice(0..0, ddq[a * self.dof..b * self.dof].iter().copied());
            self.m.splice(0..0, m[a..b].iter().copied());
            self.lo = lo;
        }
        if hi >= end {
            self.q
                .extend_from_slice(&q[end * self.dof..(hi + 1) * self.dof]);
            self.dq
                .extend_from_slice(&dq[end * self.dof..(hi + 1) * self.dof]);
            self.ddq
                .extend_from_slice(&ddq[end * self.dof..(hi + 1) * self.dof]);
            self.m.extend_from_slice(&m[end..=hi]);
        }
    }

    /// Writes the saved samples back; returns the first of them.
    pub(super) fn restore(
        &self,
        q: &mut [f64],
        dq: &mut [f64],
        ddq: &mut [f64],
        m: &mut [f64],
    ) -> usize {
        let (lo, n, d) = (self.lo, self.m.len(), self.dof);
        q[lo * d..(lo + n) * d].copy_from_slice(&self.q);
        dq[lo * d..(lo + n) * d].copy_from_slice(&self.dq);
        ddq[lo * d..(lo + n) * d].copy_from_slice(&self.ddq);
        m[lo..lo + n].copy_from_slice(&self.m);
        lo
    }
}
