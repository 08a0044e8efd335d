//! A cycle's time budget: how much of it is left, as the caller measures it (the core reads
//! no clock). [`OnlineGuard::step_within`](crate::online::OnlineGuard::step_within) stops
//! starting pieces of work when the budget cannot hold the next one and goes on from there
//! next cycle.

/// A cycle's time budget as its caller measures it.
pub trait Budget {
    /// Time left in this cycle's budget (ns; ≤ 0 once spent).
    fn left_ns(&self) -> i64;
}

/// No budget: every piece of a step's work runs in the one call, as
/// [`OnlineGuard::step`](crate::online::OnlineGuard::step) does (deterministic: what the
/// offline campaigns and in-process tests use).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Unbounded;

impl Budget for Unbounded {
    fn left_ns(&self) -> i64 {
        i64::MAX
    }
}

/// A budget that is spent after a number of checks (each [`Budget::left_ns`] call costs
/// `per_check_ns` of `budget_ns`): deterministic, for tests of the resumable work.
#[derive(Debug)]
pub struct Counted {
    /// The budget (ns).
    pub budget_ns: i64,
    /// What each check costs (ns).
    pub per_check_ns: i64,
    checks: std::cell::Cell<i64>,
}

impl Counted {
    /// A budget of `budget_ns` spent by `per_check_ns` per check.
    pub fn new(budget_ns: i64, per_check_ns: i64) -> Self {
        Self {
            budget_ns,
            per_check_ns,
            checks: std::cell::Cell::new(0),
        }
    }
}

impl Budget for Counted {
    fn left_ns(&self) -> i64 {
        let c = self.checks.get() + 1;
        self.checks.set(c);
        self.budget_ns
            .saturating_sub(c.saturating_mul(self.per_check_ns))
    }
}

/// A piece of work's cost estimate (ns): the largest it was, decayed by 1/16 each time it is
/// measured again, so that one slow run (a preemption) does not keep it high for long.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Cost(pub i64);

impl Cost {
    /// Records a measured cost (ns).
    pub fn record(&mut self, ns: i64) {
        let decayed = self.0 - self.0 / 16;
        self.0 = decayed.max(ns.max(0));
    }

    /// Whether `budget` still holds one more piece of this cost.
    pub fn fits(&self, budget: &dyn Budget) -> bool {
        budget.left_ns() > self.0
    }
}
