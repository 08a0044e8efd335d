//! The offline guard (paper Fig. 3): predict, find the first violation, reorient the object
//! there, map the new pose to joints, re-time the neighbourhood with jerk-limited motion,
//! predict again — until the trajectory is clean or an iteration bound is hit.
//!
//! The submodules are private; what they hold is used from here (`slipguard::guard::optimize`).
//! The steps the online guard shares with this loop (find the first unsafe sample, the
//! reorientation target, the re-timing window) stay inside the crate.

pub(crate) mod correction;
pub(crate) mod plan;
pub(crate) mod reorient;
pub(crate) mod retime;
pub(crate) mod slowdown;

pub use plan::{
    Correction, DEFAULT_ITERATIONS_PER_VIOLATION, GuardError, GuardOptions, GuardResult,
    LocalSlowdownDone, Strategy, Unresolved, first_limit_violation, optimize, time_scaled,
    uniform_slowdown, within_limits,
};
pub use reorient::{
    ReorientOptions, ReorientSearch, Reorientation, START_COUNT, reorient, rotate_wrench,
};
pub use retime::{
    HoldWindow, Infeasibility, MIN_DOF, QuietErrors, RetimeError, RetimeOptions, Retimer,
    RuckigFailure, Window,
};
pub use slowdown::{LocalSlowdown, Samples, SlowdownError, SlowdownOptions, Stretch};
