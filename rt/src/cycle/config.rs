//! The cycle's settings and the work budget it hands the guard.

use super::*;

/// Settings of the cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleConfig {
    /// Cycles without an accepted joint state or lookahead after which the input is stale
    /// (default 20). Also how long a second publisher waits before it is followed instead
    /// of the first.
    pub stale_cycles: u64,
    /// Whether an old lookahead goes stale by age (default true); `false` for planners that
    /// publish only when the plan changes (the lookahead then goes stale only when it no
    /// longer reaches past the commit window).
    pub lookahead_ages: bool,
    /// The largest forward step of `seq` taken as normal (default 100), plus 2 per cycle
    /// since the last accepted message (a guard that missed cycles sees larger gaps).
    pub max_seq_jump: u64,
    /// The largest forward step of a message's time taken as normal (ns, default 1 s),
    /// plus 2 cycles' worth per cycle since the last accepted message.
    pub max_time_jump_ns: u64,
    /// Messages in a row that must continue from a forward jump before it is followed
    /// (default 10): a shorter glitch is rejected, and reported once.
    pub jump_confirm: u64,
    /// The guard's cycle period (ns, default 1 ms): scales the allowances above.
    pub cycle_ns: u64,
    /// The cycle's work budget (ns; default 0: none; [`MEASURED_BUDGET_US`] is the one
    /// measured), from the start of [`GuardCycle::run`] on `CLOCK_MONOTONIC`: the guard
    /// starts a piece of correction work only when the rest of it holds that piece
    /// ([`OnlineGuard::step_within`]). Off by default: on a wall clock it moves corrections
    /// later, which cost some in replanned plays (docs/online.md, "Bounded cycles").
    pub budget_ns: u64,
    /// Take a replan too large for the budget in parts (default false;
    /// [`OnlineGuard::ingest_within`]): bounds the cycle of a large replan, but the horizon
    /// is shorter and nothing is corrected until the rest is in, which cost corrections in
    /// replanned plays (docs/online.md, "Bounded cycles").
    pub split_replans: bool,
}

/// The work budget of a cycle the benches measure (µs, `--budget-us 250`): what a 1 kHz
/// cycle can spend on correction work and still answer in time on the 2-core VMs this is
/// measured on, with room for the input, the output and the virtual machine's own tail
/// (docs/performance.md). Not the default (see [`CycleConfig::budget_ns`]).
pub const MEASURED_BUDGET_US: u64 = 250;

/// A cycle's budget on `CLOCK_MONOTONIC` from the cycle's start.
pub(super) struct Deadline {
    pub(super) start: std::time::Instant,
    pub(super) budget_ns: i64,
}

impl Budget for Deadline {
    fn left_ns(&self) -> i64 {
        let spent = i64::try_from(self.start.elapsed().as_nanos()).unwrap_or(i64::MAX);
        self.budget_ns.saturating_sub(spent)
    }
}

impl Default for CycleConfig {
    fn default() -> Self {
        Self {
            stale_cycles: 20,
            lookahead_ages: true,
            max_seq_jump: 100,
            max_time_jump_ns: 1_000_000_000,
            jump_confirm: 10,
            cycle_ns: 1_000_000,
            budget_ns: 0,
            split_replans: false,
        }
    }
}
