//! The online guard's settings and their defaults.

use super::*;

/// Settings, with the defaults of [`OnlineOptions::default`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OnlineOptions {
    /// The offline guard's settings (reorientation, re-timing, IK). The reach of a
    /// correction is tried from `retime.half_window` on, widened by 1.5× up to
    /// `retime.max_half_window`.
    pub guard: GuardOptions,
    /// Commit window: samples less than this far ahead of now are never modified
    /// (ns, default 20 ms).
    pub commit_ns: u64,
    /// Reuse the predictions of unchanged samples (default true). `false` predicts the whole
    /// horizon every cycle (for comparison).
    pub incremental: bool,
    /// Samples re-predicted per cycle after a correction changed them (default 128): the
    /// work of a correction is spread over cycles so that no cycle grows long.
    pub repredict_per_cycle: usize,
    /// The cycle's period (ns, default 1 ms): how far the commit window moves between two
    /// calls of [`OnlineGuard::step`], used to keep a release revertible until its check is
    /// done.
    pub cycle_ns: u64,
    /// Duration of a release move (s, default 0.5), shortened to what the horizon holds.
    pub release_s: f64,
    /// Shortest release move (s, default 0.1): a release waits until the horizon holds it.
    pub min_release_s: f64,
    /// Slow down (time-scale the uncommitted plan) when no reorientation can be in place
    /// before a predicted slip (default true).
    pub slow_down: bool,
    /// Ramp of the speed factor down to its hold value and back up (s, default 0.25; the
    /// ramp down is shortened to what the time before the slip allows, down to 0.05 s).
    pub slow_ramp_s: f64,
    /// The speed factors tried, largest first (default 0.9 to 0.4 in steps of 0.1).
    pub slow_factors: [f64; 6],
    /// How long before the commit window reaches it a run that is still growing at the
    /// horizon's end is corrected anyway (s, default 0.45); before, it waits for its end.
    pub wait_s: f64,
}

/// LM starts of an online reorientation (a cycle's budget; the offline guard tries all 13).
pub const ONLINE_LM_STARTS: usize = 5;

impl Default for OnlineOptions {
    fn default() -> Self {
        let mut guard = GuardOptions::default();
        // The work budget of a cycle that reorients: 5 LM starts of 60 iterations (no
        // rotation, then ±0.3 rad about x and y), where the offline guard tries 13.
        guard.reorient.starts = ONLINE_LM_STARTS;
        Self {
            guard,
            commit_ns: 20_000_000,
            incremental: true,
            repredict_per_cycle: 128,
            cycle_ns: 1_000_000,
            release_s: 0.5,
            min_release_s: 0.1,
            wait_s: 0.45,
            slow_down: true,
            slow_ramp_s: 0.25,
            slow_factors: [0.9, 0.8, 0.7, 0.6, 0.5, 0.4],
        }
    }
}
