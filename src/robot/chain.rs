use nalgebra::{Matrix3, Rotation3, Translation3, Unit, Vector3};

use super::JointLimits;
use crate::spatial::Pose;

/// One revolute joint of a serial chain.
///
/// The pose of joint frame `i` in its parent frame `i−1` is `origin · Rot(axis, q)`:
/// `origin` is the joint frame at `q = 0` (a URDF `<origin>`, or
/// `RotX(α_{i−1}) TransX(a_{i−1}) TransZ(d_i)` for modified DH) and `axis` is the unit
/// rotation axis in the joint frame (a URDF `<axis>`, `z` for DH).
#[derive(Debug, Clone, PartialEq)]
pub struct RevoluteJoint {
    /// Joint name (e.g. `panda_joint1`).
    pub name: String,
    /// Pose of the joint frame in the parent frame at `q = 0` (m).
    pub origin: Pose,
    /// Unit rotation axis in the joint frame.
    pub axis: Unit<Vector3<f64>>,
}

impl RevoluteJoint {
    /// Pose of the joint frame in its parent frame at joint angle `q` (rad).
    #[inline]
    pub fn pose(&self, q: f64) -> Pose {
        let mut p = self.origin;
        p.rotation = self.origin.rotation * rotation_about(&self.axis, q);
        p
    }
}

/// Rotation by `q` (rad) about the unit axis `k` (Rodrigues); the `z` axis of DH chains
/// (and of most URDFs) takes a direct path.
#[inline]
fn rotation_about(k: &Unit<Vector3<f64>>, q: f64) -> Rotation3<f64> {
    if k.x == 0.0 && k.y == 0.0 && k.z == 1.0 {
        let (s, c) = q.sin_cos();
        Rotation3::from_matrix_unchecked(Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0))
    } else {
        Rotation3::from_axis_angle(k, q)
    }
}

/// Errors building or using a [`Chain`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum ChainError {
    /// A joint vector had the wrong number of entries.
    #[error("expected {expected} joint values, found {found}")]
    DofMismatch {
        /// The chain's number of joints.
        expected: usize,
        /// What was passed.
        found: usize,
    },
    /// The limits do not have one entry per joint.
    #[error("joint limits have {found} entries for a chain of {expected} joints")]
    LimitsMismatch {
        /// The chain's number of joints.
        expected: usize,
        /// Entries in the limits.
        found: usize,
    },
    /// A chain needs at least one joint.
    #[error("a chain needs at least one revolute joint")]
    Empty,
}

/// A serial kinematic chain of revolute joints from the base `W` to a tip frame (the
/// flange `F`): the immutable model, built once. Per-sample buffers live in
/// [`crate::robot::ChainData`].
#[derive(Debug, Clone, PartialEq)]
pub struct Chain {
    pub(super) name: String,
    pub(super) joints: Vec<RevoluteJoint>,
    pub(super) tip: Pose,
    pub(super) tip_name: String,
    pub(super) limits: JointLimits,
}

/// Modified (Craig) Denavit–Hartenberg parameters of one joint: the joint frame is
/// `RotX(alpha) TransX(a) RotZ(q + theta_offset) TransZ(d)` of its parent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModifiedDh {
    /// `a_{i−1}` (m).
    pub a: f64,
    /// `d_i` (m).
    pub d: f64,
    /// `α_{i−1}` (rad).
    pub alpha: f64,
}

impl Chain {
    /// A chain from its joints, the pose of the tip frame in the last joint frame, and
    /// per-joint limits.
    pub fn new(
        name: impl Into<String>,
        joints: Vec<RevoluteJoint>,
        tip: Pose,
        tip_name: impl Into<String>,
        limits: JointLimits,
    ) -> Result<Self, ChainError> {
        if joints.is_empty() {
            return Err(ChainError::Empty);
        }
        if limits.len() != joints.len()
            || [
                &limits.q_max,
                &limits.dq_max,
                &limits.ddq_max,
                &limits.dddq_max,
            ]
            .iter()
            .any(|v| v.len() != joints.len())
        {
            return Err(ChainError::LimitsMismatch {
                expected: joints.len(),
                found: limits.len(),
            });
        }
        Ok(Self {
            name: name.into(),
            joints,
            tip,
            tip_name: tip_name.into(),
            limits,
        })
    }

    /// A chain from modified-DH parameters (one per joint, all joints about their `z`),
    /// a tip offset `d_tip` (m) along the last joint's `z`, and the limits. Joint names
    /// are `joint1..jointN`.
    pub fn from_modified_dh(
        name: impl Into<String>,
        dh: &[ModifiedDh],
        d_tip: f64,
        tip_name: impl Into<String>,
        limits: JointLimits,
    ) -> Result<Self, ChainError> {
        Self::new(
            name,
            dh_joints(dh, "joint"),
            dh_tip(d_tip),
            tip_name,
            limits,
        )
    }

    /// Chain name (the robot).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// The joints, base to tip.
    pub fn joints(&self) -> &[RevoluteJoint] {
        &self.joints
    }

    /// Pose of the tip frame (flange) in the last joint frame.
    pub fn tip(&self) -> &Pose {
        &self.tip
    }

    /// Name of the tip frame.
    pub fn tip_name(&self) -> &str {
        &self.tip_name
    }

    /// Joint limits.
    pub fn limits(&self) -> &JointLimits {
        &self.limits
    }

    /// Replaces the joint limits (for example with datasheet acceleration and jerk limits
    /// that a URDF does not carry).
    pub fn set_limits(&mut self, limits: JointLimits) -> Result<(), ChainError> {
        if limits.len() != self.dof() {
            return Err(ChainError::LimitsMismatch {
                expected: self.dof(),
                found: limits.len(),
            });
        }
        self.limits = limits;
        Ok(())
    }

    /// Checks that a joint vector has one value per joint.
    #[inline]
    pub fn check_dof(&self, n: usize) -> Result<(), ChainError> {
        if n == self.joints.len() {
            Ok(())
        } else {
            Err(ChainError::DofMismatch {
                expected: self.joints.len(),
                found: n,
            })
        }
    }
}

/// Revolute joints about `z` from modified-DH parameters, named `{prefix}1..N`.
pub(super) fn dh_joints(dh: &[ModifiedDh], prefix: &str) -> Vec<RevoluteJoint> {
    dh.iter()
        .enumerate()
        .map(|(i, p)| RevoluteJoint {
            name: format!("{prefix}{}", i + 1),
            origin: dh_origin(p),
            axis: Vector3::z_axis(),
        })
        .collect()
}

/// The tip frame `TransZ(d_tip)` of the last DH joint frame.
pub(super) fn dh_tip(d_tip: f64) -> Pose {
    Pose::from_parts(Translation3::new(0.0, 0.0, d_tip), Rotation3::identity())
}

/// `RotX(α) TransX(a) TransZ(d)`: the modified-DH joint frame at `q = 0` (the `RotZ(q)`
/// is the joint's own rotation and commutes with `TransZ(d)`).
fn dh_origin(p: &ModifiedDh) -> Pose {
    let rx = Rotation3::from_axis_angle(&Vector3::x_axis(), p.alpha);
    // RotX(α)·TransX(a)·TransZ(d): translation = RotX(α)·(a, 0, d).
    let t = rx * Vector3::new(p.a, 0.0, p.d);
    Pose::from_parts(Translation3::from(t), rx)
}
