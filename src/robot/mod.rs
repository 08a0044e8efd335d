//! Robot kinematics: a serial chain of revolute joints, the built-in Franka Panda and FR3, URDF
//! loading, and per-sample forward kinematics, spatial velocity and acceleration (one
//! Featherstone forward recursion) and the geometric Jacobian.
//!
//! Frames: `W` is the robot base (world), joint frame `i` moves with link `i`, and the
//! chain's tip frame is the flange `F` (`panda_link8` on the Panda). Link velocities and
//! accelerations are spatial, in each link's own coordinates, and exclude gravity.

mod chain;
pub mod fr3;
pub(crate) mod ik;
mod ik_path;
mod kinematics;
mod limits;
pub mod panda;
mod urdf;

pub use chain::{Chain, ChainError, ModifiedDh, RevoluteJoint};
pub use ik::{EXTRA_SEEDS, IkError, IkOptions, IkReport, IkSolver, joint_trajectory_through};
pub use ik_path::{
    FollowError, FollowOptions, Followed, LimitUse, RESOLUTIONS, follow_poses, limit_use,
};

/// Joint slots of every fixed-size path — the online guard and its payloads, the Ruckig
/// re-timer, the batched predictor: 7, the Panda's and the FR3's joints. The one
/// definition: [`panda::DOF`] and [`crate::online::DOF`] are this. A
/// 6-joint arm uses the first six slots and leaves the seventh unused (0, a phantom joint
/// that never moves).
pub const DOF: usize = 7;
pub use kinematics::{ChainData, classical_acceleration};
pub use limits::{JointLimits, LimitKind, LimitViolation};
pub use urdf::UrdfError;

/// The built-in robot called `name` (`panda` or `fr3`), as a grasp file's `robot` names it.
pub fn builtin(name: &str) -> Option<Chain> {
    match name {
        "panda" => Some(panda::chain()),
        "fr3" => Some(fr3::chain()),
        _ => None,
    }
}
