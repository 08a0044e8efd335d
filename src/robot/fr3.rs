//! The Franka Research 3 (FR3), built in: the Panda's kinematics (the same modified DH
//! and flange, [`super::panda`]) with the FR3's own joint limits, from Franka's "Control
//! Interface Specification and Robot Limits", table "Limits for Franka Research 3 (FR3)"
//! (<https://frankarobotics.github.io/docs/robot_specifications.html>; the table's source
//! is `source/control-parameters-joint-fr3.csv` of github.com/frankarobotics/docs, commit
//! a76efff7; a copy is `tests/data/franka_fr3_joint_limits.csv`, against which
//! `tests/robots.rs` checks every number here).
//!
//! Not modelled: the FR3's position-dependent velocity limits (its `q̇_offset` and `q̈_dec`
//! rows: near a position limit the allowed velocity toward it shrinks). slipguard checks
//! the constant `q̇_max` below; a trajectory that is fast close to a position limit can
//! pass here and still be refused by the robot.

use super::panda::DOF;
use super::{Chain, JointLimits};

/// Lower joint position limits (rad).
pub const Q_MIN: [f64; DOF] = [-2.9007, -1.8361, -2.9007, -3.0770, -2.8763, 0.4398, -3.0508];
/// Upper joint position limits (rad).
pub const Q_MAX: [f64; DOF] = [2.9007, 1.8361, 2.9007, -0.1169, 2.8763, 4.6216, 3.0508];
/// Joint velocity limits (rad/s).
pub const DQ_MAX: [f64; DOF] = [2.62, 2.62, 2.62, 2.62, 5.26, 4.18, 5.26];
/// Joint acceleration limits (rad/s²).
pub const DDQ_MAX: [f64; DOF] = [10.0; DOF];
/// Joint jerk limits (rad/s³).
pub const DDDQ_MAX: [f64; DOF] = [5000.0; DOF];

/// The FR3's limits.
pub fn limits() -> JointLimits {
    JointLimits {
        q_min: Q_MIN.to_vec(),
        q_max: Q_MAX.to_vec(),
        dq_max: DQ_MAX.to_vec(),
        ddq_max: DDQ_MAX.to_vec(),
        dddq_max: DDDQ_MAX.to_vec(),
    }
}

/// The FR3 as a chain from `fr3_link0` (base `W`) to `fr3_link8` (flange `F`): the Panda's
/// kinematics with [`limits`]. Joint names are `fr3_joint1..7`.
pub fn chain() -> Chain {
    super::panda::dh_chain("fr3", "fr3_joint", "fr3_link8", limits())
}
