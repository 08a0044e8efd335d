//! Grasp changes while the sidecar runs (`docs/protocol.md`, "Grasp changes"): a
//! [`Grasp`](crate::messages::Grasp) message on `PREFIX/grasp`, or a [`FrictionEstimate`](crate::messages::FrictionEstimate) on `PREFIX/friction` that
//! lowers the grasp in force, is checked and built — the GSFS's convex hull, the model — on a
//! thread of its own ([`GraspService`]), handed to the cycle through a one-slot channel,
//! swapped in between two cycles
//! ([`GuardCycle::take_grasp`](crate::cycle::GuardCycle::take_grasp)) and the old model handed
//! back to that thread to be dropped there. The cycle only ever polls: it never waits, allocates or
//! frees for a grasp change. A message that is not a grasp (NaN, μ ≤ 0, degenerate contacts,
//! an old revision) is refused with a reason, and the grasp in force stays.

mod check;
mod log;
mod service;

pub use check::{
    Degeneracy, Field, GraspFault, UNIT_TOLERANCE, build_swap, grasp_message, grasp_parts, lowered,
};
pub use log::{GRASP_EVENTS_KEPT, GraspEvent, GraspLog, GraspOutcome};
pub use service::{Built, GraspService};
