//! The online guard's sample cache: a ring of [`SLOTS`] slots (a full horizon and some
//! history), structure of arrays, keyed by each sample's absolute index on the lookahead's
//! time grid (`slot = abs mod SLOTS`).
//! A slot holds the sample as received (the plan), the sample as output (plan + the guard's
//! joint offset) and the margins of both. The per-cycle comparison touches
//! only the inputs, the output copy only the outputs.

use crate::online::input::{DOF, Joints};

/// Lookahead capacity of the guard (samples), `H` of the shared-memory payloads.
pub const CAPACITY: usize = 1024;

/// Samples the ring keeps before a full horizon's first: a robot that sends its plan from
/// its next sample on while a slow-down adds lag (the robot learns the lag a cycle late)
/// is behind its own lookahead by a few samples, and the output must still start at its
/// tick, from samples of earlier lookaheads.
pub(crate) const HISTORY: usize = 64;

/// Slots of the ring: a full horizon and [`HISTORY`] samples before it.
pub(crate) const SLOTS: usize = CAPACITY + HISTORY;

/// The slot of absolute sample `abs`.
#[inline]
pub(crate) fn idx(abs: i64) -> usize {
    abs.rem_euclid(SLOTS as i64) as usize
}

/// The cache (see the module documentation). Every vector has [`SLOTS`] entries.
#[derive(Debug, Clone)]
pub(crate) struct Ring {
    /// Absolute index on the time grid; −1 when empty.
    pub abs: Vec<i64>,
    /// The plan as received: positions (rad), velocities (rad/s), accelerations (rad/s²).
    pub in_q: Vec<Joints>,
    pub in_dq: Vec<Joints>,
    pub in_ddq: Vec<Joints>,
    /// The output: the plan plus the guard's offset, same units.
    pub out_q: Vec<Joints>,
    pub out_dq: Vec<Joints>,
    pub out_ddq: Vec<Joints>,
    /// Whether the output differs from the input.
    pub modified: Vec<bool>,
    /// Margin of the output (`+∞` when it could not be predicted).
    pub margin: Vec<f64>,
    /// Margin of the input, the plan without the guard's offset (`+∞` likewise): where the
    /// plan is safe and the output is not, the offset is what makes it unsafe.
    pub in_margin: Vec<f64>,
    /// When each slot's output was last written ([`Ring::touch`]: a count of writes, never
    /// reused), so that what was computed from it can tell whether it still holds.
    pub touched: Vec<u64>,
    /// The next write's count.
    writes: u64,
}

impl Ring {
    /// An empty ring.
    pub fn new() -> Self {
        let z = vec![[0.0; DOF]; SLOTS];
        Self {
            abs: vec![-1; SLOTS],
            in_q: z.clone(),
            in_dq: z.clone(),
            in_ddq: z.clone(),
            out_q: z.clone(),
            out_dq: z.clone(),
            out_ddq: z,
            modified: vec![false; SLOTS],
            margin: vec![f64::INFINITY; SLOTS],
            in_margin: vec![f64::INFINITY; SLOTS],
            touched: vec![0; SLOTS],
            writes: 1,
        }
    }

    /// Marks slot `k`'s output as written: every write of `out_q`, `out_dq` or `out_ddq`
    /// goes through this (or [`Ring::set_out`], [`Ring::revert`], [`Ring::hold`]).
    #[inline]
    pub fn touch(&mut self, k: usize) {
        if let Some(t) = self.touched.get_mut(k) {
            *t = self.writes;
        }
        self.writes += 1;
    }

    /// Slot `k`'s output set to `q`, `dq`, `ddq` (rad, rad/s, rad/s²).
    #[inline]
    pub fn set_out(&mut self, k: usize, q: Joints, dq: Joints, ddq: Joints) {
        if let (Some(a), Some(b), Some(c)) = (
            self.out_q.get_mut(k),
            self.out_dq.get_mut(k),
            self.out_ddq.get_mut(k),
        ) {
            (*a, *b, *c) = (q, dq, ddq);
        }
        self.touch(k);
    }

    /// Whether slot `k` holds absolute sample `abs`.
    #[inline]
    pub fn holds(&self, k: usize, abs: i64) -> bool {
        self.abs.get(k).is_some_and(|&a| a == abs)
    }

    /// Slot `k`'s output reset to its input.
    pub fn revert(&mut self, k: usize) {
        self.out_q[k] = self.in_q[k];
        self.out_dq[k] = self.in_dq[k];
        self.out_ddq[k] = self.in_ddq[k];
        self.modified[k] = false;
        self.touch(k);
    }

    /// Slot `k`'s output set to its input plus the constant joint offset `d` (rad), at rest.
    pub fn hold(&mut self, k: usize, d: &Joints) {
        self.out_q[k] = std::array::from_fn(|j| self.in_q[k][j] + d[j]);
        self.out_dq[k] = self.in_dq[k];
        self.out_ddq[k] = self.in_ddq[k];
        self.modified[k] = d.iter().any(|&x| x != 0.0);
        self.touch(k);
    }

    /// The joint offset of slot `k`'s output: (position, velocity, acceleration).
    pub fn offset(&self, k: usize) -> [Joints; 3] {
        let d = |o: &Joints, i: &Joints| -> Joints { std::array::from_fn(|j| o[j] - i[j]) };
        [
            d(&self.out_q[k], &self.in_q[k]),
            d(&self.out_dq[k], &self.in_dq[k]),
            d(&self.out_ddq[k], &self.in_ddq[k]),
        ]
    }
}

/// Whether two samples are bit for bit the same (branch-free over the 21 values, so that it
/// vectorises).
#[inline]
pub(crate) fn same_bits(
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
pub(crate) fn copy_ring(src: &[Joints], k0: usize, len: usize, dst: &mut [Joints]) -> usize {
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
