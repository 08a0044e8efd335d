//! The Franka Emika Panda, built in: modified-DH kinematics and the limits of Franka's
//! interface specification (checked against `shared/reference/panda_kinematics.json`,
//! which was generated from the official URDF).

use super::chain::{ModifiedDh, dh_joints, dh_tip};
use super::{Chain, JointLimits};
use std::f64::consts::FRAC_PI_2;

/// Number of joints: 7, the slots of the fixed-size paths ([`super::DOF`]).
pub use super::DOF;

/// Modified-DH `a_{i−1}` (m).
pub const DH_A: [f64; DOF] = [0.0, 0.0, 0.0, 0.0825, -0.0825, 0.0, 0.088];
/// Modified-DH `d_i` (m).
pub const DH_D: [f64; DOF] = [0.333, 0.0, 0.316, 0.0, 0.384, 0.0, 0.0];
/// Modified-DH `α_{i−1}` (rad).
pub const DH_ALPHA: [f64; DOF] = [
    0.0, -FRAC_PI_2, FRAC_PI_2, FRAC_PI_2, -FRAC_PI_2, FRAC_PI_2, FRAC_PI_2,
];
/// Flange (`panda_link8`) offset along joint 7's `z` (m).
pub const FLANGE_D: f64 = 0.107;

/// Lower joint position limits (rad).
pub const Q_MIN: [f64; DOF] = [
    -2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973,
];
/// Upper joint position limits (rad).
pub const Q_MAX: [f64; DOF] = [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973];
/// Joint velocity limits (rad/s).
pub const DQ_MAX: [f64; DOF] = [2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61];
/// Joint acceleration limits (rad/s²).
pub const DDQ_MAX: [f64; DOF] = [15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0];
/// Joint jerk limits (rad/s³).
pub const DDDQ_MAX: [f64; DOF] = [7500.0, 3750.0, 5000.0, 6250.0, 7500.0, 10000.0, 10000.0];

/// The "ready" configuration of Franka's examples (rad).
pub const Q_READY: [f64; DOF] = [
    0.0,
    -std::f64::consts::FRAC_PI_4,
    0.0,
    -3.0 * std::f64::consts::FRAC_PI_4,
    0.0,
    FRAC_PI_2,
    std::f64::consts::FRAC_PI_4,
];

/// The Panda's limits.
pub fn limits() -> JointLimits {
    JointLimits {
        q_min: Q_MIN.to_vec(),
        q_max: Q_MAX.to_vec(),
        dq_max: DQ_MAX.to_vec(),
        ddq_max: DDQ_MAX.to_vec(),
        dddq_max: DDDQ_MAX.to_vec(),
    }
}

/// The Panda as a chain from `panda_link0` (base `W`) to `panda_link8` (flange `F`), from
/// modified DH. Joint names are `panda_joint1..7`.
pub fn chain() -> Chain {
    dh_chain("panda", "panda_joint", "panda_link8", limits())
}

/// A chain with the Panda's kinematics (modified DH and flange) under another name, joint
/// prefix, flange link name and limits: the FR3 ([`super::fr3`]).
pub(crate) fn dh_chain(
    name: &str,
    joint_prefix: &str,
    tip_name: &str,
    limits: JointLimits,
) -> Chain {
    let dh: Vec<ModifiedDh> = (0..DOF)
        .map(|i| ModifiedDh {
            a: DH_A[i],
            d: DH_D[i],
            alpha: DH_ALPHA[i],
        })
        .collect();
    // Seven joints and seven limits by construction: the checks of `Chain::new` hold.
    Chain {
        name: name.into(),
        joints: dh_joints(&dh, joint_prefix),
        tip: dh_tip(FLANGE_D),
        tip_name: tip_name.into(),
        limits,
    }
}
