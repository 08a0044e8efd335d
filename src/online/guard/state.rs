//! The scheduler's private state: failed and slowed runs, a reorientation and a reach in
//! progress, their targets, releases awaiting their check, the phase, the work costs.

use super::*;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct Span {
    pub(super) start: i64,
    pub(super) end: i64,
}

/// Failed runs remembered at once. A run that fails is not tried again until its input
/// changes or the horizon passes it; when more fail, the one that ends first is forgotten
/// first (it is the nearest to leaving the horizon), never the newest.
pub(super) const FAILED_RUNS: usize = 16;

/// A fixed-capacity set of absolute index ranges.
#[derive(Debug, Clone)]
pub(super) struct Spans {
    pub(super) items: [Option<Span>; FAILED_RUNS],
}

impl Spans {
    pub(super) fn new() -> Self {
        Self {
            items: [None; FAILED_RUNS],
        }
    }
    pub(super) fn push(&mut self, s: Span) {
        let slot = match self.items.iter().position(|x| x.is_none()) {
            Some(i) => i,
            None => self
                .items
                .iter()
                .enumerate()
                .min_by_key(|(_, x)| x.map_or(i64::MIN, |x| x.end))
                .map_or(0, |(i, _)| i),
        };
        if let Some(x) = self.items.get_mut(slot) {
            *x = Some(s);
        }
    }
    pub(super) fn covers(&self, abs: i64) -> bool {
        self.items
            .iter()
            .flatten()
            .any(|s| s.start <= abs && abs <= s.end)
    }
    pub(super) fn clear(&mut self) {
        self.items = [None; FAILED_RUNS];
    }
    pub(super) fn is_empty(&self) -> bool {
        self.items.iter().all(Option::is_none)
    }
    /// Drops the spans that end before `abs`.
    pub(super) fn expire(&mut self, abs: i64) {
        for s in self.items.iter_mut() {
            if s.is_some_and(|x| x.end < abs) {
                *s = None;
            }
        }
    }
    /// The span overlapping `lo..=hi` that reaches into it first, if any.
    pub(super) fn first_overlapping(&self, lo: i64, hi: i64) -> Option<Span> {
        self.items
            .iter()
            .flatten()
            .filter(|s| s.end >= lo && s.start <= hi)
            .min_by_key(|s| s.start.max(lo))
            .copied()
    }

    /// Sets the end of the span that starts at `start`.
    pub(super) fn set_end(&mut self, start: i64, end: i64) {
        for s in self.items.iter_mut().flatten() {
            if s.start == start {
                s.end = end;
            }
        }
    }

    /// Drops the spans that reach `abs` or later.
    pub(super) fn drop_from(&mut self, abs: i64) {
        for s in self.items.iter_mut() {
            if s.is_some_and(|x| x.end >= abs) {
                *s = None;
            }
        }
    }
}

/// A reorientation in progress, spread over cycles by their budget: its search (one LM
/// start at a time), then its IK.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Reorienting {
    /// The run's first and last samples and its worst, the one reoriented (absolute).
    pub(super) run_start: i64,
    pub(super) k_abs: i64,
    pub(super) run_end: i64,
    pub(super) search: ReorientSearch,
    /// The object's pose at the worst sample (world, `W_T_B`).
    pub(super) pose: Pose,
    /// The output's joints there (rad).
    pub(super) qk: Joints,
    /// The outputs it depends on: positions of the sample before, positions, velocities and
    /// accelerations of the worst sample (rad, rad/s, rad/s²). A replan that leaves them as
    /// they are leaves it valid.
    pub(super) from: [Joints; 4],
    /// The search's result once it is over (the IK comes next).
    pub(super) found: Option<Reorientation>,
}

/// Where a reach's search for a window stands (the windows tried so far), carried over
/// cycles by their budget ([`OnlineGuard::reach_within`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(super) struct ReachSearch {
    /// The arrival tried (0: the run's start, 1: halfway to the worst sample, 2: at it).
    pub(super) arrival: usize,
    /// The window width tried (of `window_halves`).
    pub(super) width: usize,
    /// The shortest move Ruckig has said it needs to arrive there (s).
    pub(super) need: f64,
    /// The window (samples) of the width tried.
    pub(super) w: usize,
    /// Whether that is the exact duration Ruckig said it needs (the width's second try).
    pub(super) exact: bool,
    /// The move that fits (absolute first sample and arrival), when what follows it did
    /// not fit in the budget of the call that found it.
    pub(super) found: Option<(i64, i64)>,
}

impl ReachSearch {
    pub(super) fn next_width(&mut self) {
        self.width += 1;
        self.exact = false;
    }

    pub(super) fn next_arrival(&mut self) {
        *self = Self {
            arrival: self.arrival + 1,
            ..Self::default()
        };
    }
}

/// What a reach's search came to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Reached {
    /// Made: its first and last sample times (ns).
    Done((u64, u64)),
    /// No window fits (or the reach was undone as harmful).
    None,
    /// The budget ran out: goes on next cycle from there.
    Later(ReachSearch),
}

/// The cost estimates of the pieces of correction work a cycle's budget is weighed against
/// (ns, as the budget measures them; 0 with no budget).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(super) struct Costs {
    /// [`LM_CHUNK`] iterations of a reorientation's LM search.
    pub(super) start: Cost,
    /// A reorientation's IK and its check at rest.
    pub(super) ik: Cost,
    /// Planning a slow-down.
    pub(super) apply: Cost,
    /// One Ruckig move a reach tries.
    pub(super) ruckig: Cost,
    /// What follows the move that fits: writing it, placing its release, its first check.
    pub(super) post: Cost,
    /// A release (one move, or its placement).
    pub(super) release: Cost,
    /// Starting a reorientation (two predictions and its first LM start).
    pub(super) begin: Cost,
    /// Taking one new or changed sample of a lookahead (its predictions and checks).
    pub(super) sample: Cost,
}

/// A reorientation found for a violation, applied the next cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Target {
    /// Absolute index of the corrected (worst) sample.
    pub(super) k_abs: i64,
    /// The outputs it was found from ([`Reorienting::from`]).
    pub(super) from: [Joints; 4],
    /// Joint offset (rad) that reorients the object there, relative to the output.
    pub(super) delta: Joints,
    pub(super) angle_deg: f64,
    pub(super) margin_before: f64,
    pub(super) margin_after: f64,
}

/// A release whose re-prediction is not yet done.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Release {
    /// Absolute index of its first (unchanged) sample.
    pub(super) start: i64,
    /// The offset it released (rad).
    pub(super) offset: Joints,
    /// The worst margin of the samples it changed while they held the offset.
    pub(super) worst_before: f64,
    /// How many samples (from `start`) it changed.
    pub(super) len: usize,
    /// The move's duration (samples).
    pub(super) len_move: usize,
}

/// What the scheduler is doing: one heavy step per cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Phase {
    /// Nothing in progress: look for the first unsafe run, else for a hold to release.
    Idle,
    /// A reorientation is being searched for (its LM starts and IK spread over cycles by
    /// their budget; its state is `OnlineGuard::reorienting`).
    Reorienting,
    /// A reorientation was found; its reach is applied next cycle.
    Targeted(Target),
    /// Absolute samples `lo..=hi` changed and are re-predicted, `repredict_per_cycle` a
    /// cycle; then the release that changed them, if any, is checked.
    Repredict {
        lo: i64,
        hi: i64,
        release: Option<Release>,
    },
    /// No reorientation could be placed for the run `run_start..=run_end` (absolute, worst sample
    /// `k`): a slow-down is planned for it in this cycle.
    SlowPlan {
        run_start: i64,
        k: i64,
        run_end: i64,
    },
    /// The slow-down just planned is checked: absolute plan samples `next..=end` are
    /// predicted as the robot will execute them (time-scaled), `repredict_per_cycle` a cycle.
    SlowCheck { next: i64, end: i64, worst: f64 },
}
