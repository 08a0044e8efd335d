//! The online guard's core: a sliding lookahead checked and corrected incrementally, cycle
//! by cycle, without allocating. The transport (shared memory, clocks, threads) lives in
//! `slipguard-rt`; this module only sees borrowed slices and times.

pub mod follow;
pub mod guard;
pub mod input;
pub mod model;
pub mod ring;
pub mod speed;

pub use follow::{
    CorrectedRef, FollowError, FollowOptions, FollowStats, Follower, Setpoint, SetpointSource,
    check_corrected,
};
pub use guard::{
    CorrectionKind, CycleReport, HorizonState, IngestReport, OnlineCorrection, OnlineGuard,
    OnlineOptions, Work, flags,
};
pub use input::{
    DOF, InputFault, Joints, LookaheadRef, Revision, check_joints, check_lookahead, check_shape,
};
pub use model::GuardModel;
pub use ring::CAPACITY;
