//! What the cycle did with each grasp message, kept without allocating (for `Status` and the
//! sidecar's statistics).

use super::check::GraspFault;
use crate::kept::Kept;

/// Grasp events a [`GraspLog`] keeps (the oldest are overwritten).
pub const GRASP_EVENTS_KEPT: usize = 16;

/// One grasp message the cycle dealt with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GraspEvent {
    /// The cycle it was dealt with before (1-based: swapped in ahead of that cycle's work).
    pub cycle: u64,
    /// The message's `seq`.
    pub seq: u64,
    /// The message's `revision` (for a friction estimate: the grasp's it lowered).
    pub revision: u64,
    /// Whether it was a friction estimate (else a [`Grasp`](crate::messages::Grasp)).
    pub friction: bool,
    /// What became of it.
    pub outcome: GraspOutcome,
}

/// What became of a grasp message.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GraspOutcome {
    /// Swapped in.
    Swapped {
        /// How long building it took, off the cycle (ns).
        build_ns: u64,
        /// Horizon samples judged again against it at the swap.
        repredicted: usize,
        /// The horizon's worst margin against it at the swap, before any correction.
        worst_margin: f64,
    },
    /// Refused; the grasp in force stayed.
    Refused(GraspFault),
}

/// The grasp changes a cycle has seen: the last [`GRASP_EVENTS_KEPT`], the build time of
/// the grasp in force and the refusals (for `Status`). Fixed size: recording allocates
/// nothing.
#[derive(Debug, Clone, Default)]
pub struct GraspLog {
    events: Kept<GraspEvent, GRASP_EVENTS_KEPT>,
    build_ns: u64,
    refused: u64,
    estimates: u64,
}

impl GraspLog {
    /// Records `event`.
    pub fn record(&mut self, event: GraspEvent) {
        match event.outcome {
            GraspOutcome::Swapped { build_ns, .. } => {
                self.build_ns = build_ns;
                self.estimates = if event.friction {
                    self.estimates + 1
                } else {
                    0
                };
            }
            GraspOutcome::Refused(_) => self.refused += 1,
        }
        self.events.push(event);
    }

    /// The kept events, oldest first.
    pub fn events(&self) -> impl Iterator<Item = &GraspEvent> {
        self.events.iter()
    }

    /// How long building the grasp in force took (ns; 0 for the grasp file).
    pub fn build_ns(&self) -> u64 {
        self.build_ns
    }

    /// Grasp messages and friction estimates refused so far.
    pub fn refused(&self) -> u64 {
        self.refused
    }

    /// Friction estimates applied to the grasp in force (0 after a new grasp).
    pub fn estimates(&self) -> u64 {
        self.estimates
    }
}
