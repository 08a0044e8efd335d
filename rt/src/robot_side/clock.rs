//! The plan on the robot's clock: which sample a tick is at, and the plan's state there.

use super::*;

/// The plan on the plan clock.
#[derive(Debug)]
pub(super) struct PlanClock {
    pub(super) q: Vec<Joints>,
    pub(super) dq: Vec<Joints>,
    pub(super) ddq: Vec<Joints>,
    pub(super) dt_ns: u64,
    /// Wall time of the plan's t = 0 (ns).
    pub(super) t_plan_ns: u64,
    /// The lag followed (ns).
    pub(super) lag_ns: u64,
}

impl PlanClock {
    /// The plan sample index the robot is at at the robot's time `t_ns`.
    pub(super) fn index(&self, t_ns: u64) -> usize {
        let k = t_ns
            .saturating_sub(self.t_plan_ns)
            .saturating_sub(self.lag_ns)
            / self.dt_ns.max(1);
        usize::try_from(k)
            .unwrap_or(usize::MAX)
            .min(self.q.len().saturating_sub(1))
    }

    /// The plan's state at the robot's time `t_ns` (its first pose, at rest, before it starts).
    pub(super) fn at(&self, t_ns: u64) -> [Joints; 3] {
        let start = self.t_plan_ns.saturating_add(self.lag_ns);
        let k = self.index(t_ns);
        match (self.q.get(k), self.dq.get(k), self.ddq.get(k)) {
            (Some(q), Some(dq), Some(ddq)) if t_ns >= start => [*q, *dq, *ddq],
            _ => [
                self.q.first().copied().unwrap_or([0.0; DOF]),
                [0.0; DOF],
                [0.0; DOF],
            ],
        }
    }
}
