//! What an ingest, a cycle and a correction report to the caller.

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
    /// Cached samples compared bit for bit with the new ones (the others were new, or
    /// vouched for by the planner's [`Revision`](crate::online::Revision)).
    pub compared: usize,
    /// The planner's [`Revision`](crate::online::Revision) was refused: a sample it vouched for differed
    /// (every sample was compared instead).
    pub revision_refused: bool,
    /// The changed plan with the offsets its samples carried would have left the robot's
    /// limits, so the changed samples kept the output they had (see [`OnlineGuard::ingest`](super::OnlineGuard::ingest)).
    pub kept: bool,
    /// New or changed samples not taken in this cycle for want of budget
    /// ([`OnlineGuard::ingest_within`](super::OnlineGuard::ingest_within)): the horizon ends before the first of them, and the
    /// next lookahead brings them again.
    pub postponed: usize,
}

/// What a correction did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum CorrectionKind {
    /// Moved the offset to a reorientation and holds it.
    Reach,
    /// Moved a held offset back to zero.
    Release,
    /// Restored a hold whose release left an unsafe sample.
    Revert,
    /// Planned a slow-down of the plan: `angle_deg` holds the speed factor (0–1), the
    /// window the event's start and end (wall time).
    SlowDown,
    /// Deepened the slow-down under way (a second, slower level in its hold): `angle_deg`
    /// holds the deeper speed factor (0–1), the window the deeper level's start and end
    /// (wall time).
    Deepen,
}

/// One correction made.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OnlineCorrection {
    /// What it did.
    pub kind: CorrectionKind,
    /// Time of the corrected sample (ns): the reoriented sample of a reach, the start of a
    /// release, the unsafe sample that reverted a release.
    pub t_ns: u64,
    /// Reorientation from the previous sample (degrees; 0 for a release).
    pub angle_deg: f64,
    /// Margin there before.
    pub margin_before: f64,
    /// Margin of the rotated wrench (a reach), or the margin before (otherwise).
    pub margin_after: f64,
    /// The move: its first (unchanged) sample and the sample where it arrives (ns).
    pub window_ns: (u64, u64),
}

/// The correction work a cycle did, besides the incremental prediction.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Work {
    /// None: the nominal cycle.
    None,
    /// Reoriented the object at a violation and solved IK for it (the reach's target).
    Reorient,
    /// Tried a reach (a correction made when it fits), or planned the slow-down for a run
    /// no reach fits.
    Apply,
    /// Applied a release of a held offset, or reverted one.
    Release,
    /// Re-predicted samples a correction changed, or checked a slow-down as it will be
    /// executed.
    Repredict,
    /// Nothing: the cycle's budget ([`OnlineGuard::step_within`](super::OnlineGuard::step_within)) could not hold the next
    /// piece of correction work, which runs next cycle (never twice in a row).
    Deferred,
}

/// What a cycle found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleReport {
    /// The correction work done.
    pub work: Work,
    /// The horizon's state.
    pub state: HorizonState,
    /// Margin of the least safe sample of the horizon (max over samples; `−∞` when empty).
    pub worst_margin: f64,
    /// Time of the first sample with margin > 0 (ns).
    pub first_violation_ns: Option<u64>,
    /// Reaches made in this cycle (0 or 1).
    pub corrections: usize,
    /// The correction (reach, release or revert) of this cycle.
    pub last_correction: Option<OnlineCorrection>,
}
