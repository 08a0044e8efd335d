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
    /// Made: its first and last sample times (ns), and the absolute samples it changed,
    /// which are re-predicted next.
    Done {
        window_ns: (u64, u64),
        changed: (i64, i64),
    },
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
    /// Deepening a slow-down under way (its run's scan, its check that it does no harm).
    pub(super) deepen: Cost,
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

/// What the scheduler is doing: one heavy step per cycle. [`OnlineGuard::step_within`]
/// assigns it from what the phase's handler returns; [`OnlineGuard::cancel_work`] sets it back
/// to `Idle` from outside the scheduler.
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

/// What the guard has done since it started (kept by [`OnlineGuard::reset`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(super) struct Totals {
    /// Reaches made.
    pub(super) corrections: u64,
    /// Releases of held offsets made (reverted ones included).
    pub(super) releases: u64,
    /// Slow-downs planned (replanned slower ones included).
    pub(super) slowdowns: u64,
    /// Cycles that deferred work ([`Work::Deferred`]).
    pub(super) deferred: u64,
}

/// The reorientations of the plan itself being judged against it (do no harm).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct PlanReach {
    /// A reorientation made from the plan itself (nothing else modified): its first changed
    /// sample and the sample it targeted (absolute), checked once its re-prediction is done:
    /// undone when it leaves the samples it changed less safe than the plan, and unsafe.
    pub(super) check: Option<(i64, i64)>,
    /// Runs that start at or before this absolute sample are not reoriented again (a
    /// reorientation there was undone as harmful): they are slowed down, or left as planned.
    pub(super) blocked_to: i64,
}

impl PlanReach {
    pub(super) fn new() -> Self {
        Self {
            check: None,
            blocked_to: i64::MIN,
        }
    }
}

/// Where the next release of a held offset may go, and when it is tried.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct Releasing {
    /// A release starts no earlier than this absolute sample (after the unsafe sample that
    /// reverted the last one).
    pub(super) after: i64,
    /// Where the hold of the last reorientation of the plan will be released (absolute,
    /// [`OnlineGuard::release_start`]): the hold is judged up to there (the release is judged
    /// as any release is, and made slower or later when it does harm). `None`: no release
    /// can be made there, and the hold is judged to the horizon's end.
    pub(super) from: Option<i64>,
    /// The shortest release tried next (samples): grown when a release is reverted or
    /// Ruckig finds none that short.
    pub(super) min: usize,
    /// Cycles until the next release attempt (one Ruckig call per attempt, so that a
    /// release that cannot be placed yet costs little).
    pub(super) wait: u32,
}

impl Releasing {
    pub(super) fn new() -> Self {
        Self {
            after: i64::MIN,
            from: None,
            min: 0,
            wait: 0,
        }
    }

    /// Forgets where releases go on the horizon, keeping when the next one is tried.
    pub(super) fn forget_placement(&mut self) {
        *self = Self {
            wait: self.wait,
            ..Self::new()
        };
    }
}

/// Slow-downs: the runs they take care of and the limits of the next.
#[derive(Debug, Clone)]
pub(super) struct Slowing {
    /// Runs a slow-down takes care of (their unscaled margins stay above `−safety`).
    pub(super) slowed: Spans,
    /// The largest speed factor the next slow-down may use (lowered when a check fails).
    pub(super) cap: f64,
    /// Worst margin of the last slow-down check (`−∞` when none).
    pub(super) worst: f64,
    /// The samples the slow-down under way leaves slipping, as checked or as they arrived,
    /// since it was last deepened (or tried to be).
    pub(super) bad: Option<Unsafe>,
    /// The worst executed margin the deeper level (or its lengthening) was made for, while
    /// its check runs, and the deeper level's hold before a lengthening (s; `None` for the
    /// level itself).
    pub(super) deep_judge: Option<(f64, Option<f64>)>,
    /// The event's deeper level was undone: it is not deepened again.
    pub(super) deep_refused: bool,
}

/// Samples a slow-down leaves slipping (their executed margins above 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Unsafe {
    /// The first and the last of them, and the worst (absolute).
    pub(super) first: i64,
    pub(super) last: i64,
    pub(super) worst_at: i64,
    /// The worst one's executed margin.
    pub(super) worst: f64,
}

impl Slowing {
    pub(super) fn new() -> Self {
        Self {
            slowed: Spans::new(),
            cap: 1.0,
            worst: f64::NEG_INFINITY,
            bad: None,
            deep_judge: None,
            deep_refused: false,
        }
    }

    /// Forgets what belongs to the event that ended: its check's worst margin, the cap on
    /// the next one's factor, the samples it left slipping and its deeper level's state (the
    /// runs it slowed are kept).
    pub(super) fn event_over(&mut self) {
        *self = Self {
            slowed: std::mem::replace(&mut self.slowed, Spans::new()),
            ..Self::new()
        };
    }

    /// Notes absolute plan sample `abs`, executed at margin `m` under the slow-down, when
    /// it slips there (`m > 0`).
    pub(super) fn note(&mut self, abs: i64, m: f64) {
        if m <= 0.0 {
            return;
        }
        self.bad = Some(match self.bad {
            None => Unsafe {
                first: abs,
                last: abs,
                worst_at: abs,
                worst: m,
            },
            Some(b) => Unsafe {
                first: b.first.min(abs),
                last: b.last.max(abs),
                worst_at: if m > b.worst { abs } else { b.worst_at },
                worst: b.worst.max(m),
            },
        });
    }
}
