//! The online guard's core: a sliding lookahead checked and corrected incrementally, cycle
//! by cycle, without allocating. The transport (shared memory, clocks, threads) lives in
//! `slipguard-rt`; this module only sees borrowed slices and times.
//!
//! The submodules are private; what they hold is used from here
//! (`slipguard::online::OnlineGuard`).

pub(crate) mod budget;
pub(crate) mod commanded;
pub(crate) mod follow;
pub(crate) mod guard;
pub(crate) mod input;
pub(crate) mod model;
pub(crate) mod ring;
pub(crate) mod speed;

pub use budget::{Budget, Cost, Counted, Unbounded};
pub use commanded::CommandedCycles;
pub use follow::{
    CorrectedRef, FollowError, FollowOptions, FollowStats, Follower, Setpoint, SetpointSource,
    check_corrected,
};
pub use guard::{
    ADOPT_AGREE, CorrectionKind, CycleReport, GraspSwap, HorizonState, INGEST_FLOOR, IngestReport,
    ONLINE_LM_STARTS, OnlineCorrection, OnlineGuard, OnlineOptions, SwapError, SwapReport, Work,
    flags,
};
pub use input::{
    DOF, InputFault, Joints, LookaheadRef, Revision, check_joints, check_lookahead, check_shape,
};
pub use model::GuardModel;
pub use ring::CAPACITY;
