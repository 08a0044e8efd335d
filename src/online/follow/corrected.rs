//! The corrected horizon a robot holds, as a view, and its check against the robot's limits.

use super::*;

/// A corrected horizon as the robot holds it (borrowed): sample `i` is for the robot's time
/// `t0_ns + i·dt_ns` (ns, CLOCK_MONOTONIC), positions `q[i]` (rad), velocities `dq[i]`
/// (rad/s), accelerations `ddq[i]` (rad/s²) and [`flags`] bits `flags[i]`.
#[derive(Debug, Clone, Copy)]
pub struct CorrectedRef<'a> {
    /// Wall time of sample 0 (ns).
    pub t0_ns: u64,
    /// Sample spacing (ns).
    pub dt_ns: u64,
    /// Positions (rad).
    pub q: &'a [Joints],
    /// Velocities (rad/s).
    pub dq: &'a [Joints],
    /// Accelerations (rad/s²).
    pub ddq: &'a [Joints],
    /// Flags per sample.
    pub flags: &'a [u8],
}

impl CorrectedRef<'_> {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.q.len()
    }

    /// True when there are no samples.
    pub fn is_empty(&self) -> bool {
        self.q.is_empty()
    }

    /// Wall time just past the last sample (ns): the horizon covers `[t0_ns, end_ns)`.
    pub fn end_ns(&self) -> u64 {
        self.t0_ns.saturating_add(
            (self.len() as u64)
                .saturating_sub(1)
                .saturating_mul(self.dt_ns),
        )
    }

    pub(super) fn usable(&self, i: usize) -> bool {
        self.flags.get(i).is_some_and(|f| f & flags::UNCHECKED == 0)
    }

    pub(super) fn sample(&self, i: usize) -> Option<[Joints; 3]> {
        Some([*self.q.get(i)?, *self.dq.get(i)?, *self.ddq.get(i)?])
    }

    /// The state at the robot's time `t_ns` (interpolated) and whether the guard modified it;
    /// `None` when the horizon does not cover `t_ns` with samples the guard checked.
    pub fn at(&self, t_ns: u64) -> Option<([Joints; 3], bool)> {
        if t_ns < self.t0_ns || self.dt_ns == 0 {
            return None;
        }
        let off = t_ns - self.t0_ns;
        let i = usize::try_from(off / self.dt_ns).ok()?;
        let rem = off % self.dt_ns;
        let modified = |i: usize| self.flags.get(i).is_some_and(|f| f & flags::MODIFIED != 0);
        if rem == 0 {
            return self
                .usable(i)
                .then(|| self.sample(i).map(|s| (s, modified(i))))
                .flatten();
        }
        if !self.usable(i) || !self.usable(i + 1) {
            return None;
        }
        let (a, b) = (self.sample(i)?, self.sample(i + 1)?);
        let s = rem as f64 / self.dt_ns as f64;
        Some((
            hermite5_joints(&a, &b, self.dt_ns as f64 * 1e-9, s),
            modified(i) || modified(i + 1),
        ))
    }
}

/// Checks a corrected horizon before the robot may hold it: a positive step, the slices of
/// one length, every value finite and inside the joint limits.
pub fn check_corrected(limits: &JointLimits, c: &CorrectedRef<'_>) -> Result<(), InputFault> {
    let n = c.len();
    if n == 0 {
        return Err(InputFault::TooShort(0));
    }
    if c.dt_ns == 0 {
        return Err(InputFault::Step);
    }
    if c.dq.len() != n || c.ddq.len() != n || c.flags.len() != n {
        return Err(InputFault::TooShort(
            n.min(c.dq.len()).min(c.ddq.len()).min(c.flags.len()),
        ));
    }
    for (i, ((q, dq), ddq)) in c.q.iter().zip(c.dq).zip(c.ddq).enumerate() {
        check_joints(limits, i, q, dq, ddq)?;
    }
    Ok(())
}
