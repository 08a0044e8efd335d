use nalgebra::{Matrix6xX, Vector3};

use super::{Chain, ChainError};
use crate::spatial::{Motion, Pose, Transform};

/// Per-sample buffers for one [`Chain`] (Pinocchio's `Data`): allocated once by
/// [`ChainData::new`], overwritten by every call, never reallocated.
#[derive(Debug, Clone)]
pub struct ChainData {
    /// `W_T_i`: pose of each joint frame `i` in the base (m).
    pub joint_poses: Vec<Pose>,
    /// `i_X_{i−1}`: Plücker transform from each link's parent to the link.
    pub parent_transforms: Vec<Transform>,
    /// Spatial velocity of each link in its own coordinates (rad/s, m/s).
    pub velocities: Vec<Motion>,
    /// Spatial acceleration of each link in its own coordinates, gravity excluded
    /// (rad/s², m/s²).
    pub accelerations: Vec<Motion>,
    /// `W_T_F`: pose of the tip frame (flange) in the base.
    pub tip_pose: Pose,
    /// Spatial velocity of the tip frame in tip coordinates.
    pub tip_velocity: Motion,
    /// Spatial acceleration of the tip frame in tip coordinates (gravity excluded).
    pub tip_acceleration: Motion,
    /// Geometric Jacobian `6 × n` of the frame last passed to [`Chain::jacobian`] or
    /// [`Chain::frame_jacobian`], LOCAL_WORLD_ALIGNED: rows 0–2 map `q̇` to the angular
    /// velocity in base axes, rows 3–5 to the linear velocity of the frame's origin in base
    /// axes.
    pub jacobian: Matrix6xX<f64>,
    tip_transform: Transform,
}

impl ChainData {
    /// Buffers sized for `chain`.
    pub fn new(chain: &Chain) -> Self {
        let n = chain.dof();
        Self {
            joint_poses: vec![Pose::identity(); n],
            parent_transforms: vec![Transform::IDENTITY; n],
            velocities: vec![Motion::ZERO; n],
            accelerations: vec![Motion::ZERO; n],
            tip_pose: Pose::identity(),
            tip_velocity: Motion::ZERO,
            tip_acceleration: Motion::ZERO,
            jacobian: Matrix6xX::zeros(n),
            tip_transform: Transform::from_pose(chain.tip()),
        }
    }

    fn check(&self, chain: &Chain) -> Result<(), ChainError> {
        let n = self.joint_poses.len();
        if n != chain.dof() || self.jacobian.ncols() != n {
            return Err(ChainError::DofMismatch {
                expected: chain.dof(),
                found: n,
            });
        }
        Ok(())
    }
}

/// The classical (Newtonian) linear acceleration of a frame's origin, in the frame's own
/// coordinates, from its spatial velocity `v` and spatial acceleration `a` in the same
/// coordinates: `p̈ = v̇_O + ω × v_O` (m/s²). The angular parts coincide (`ω̇`).
#[inline]
pub fn classical_acceleration(v: &Motion, a: &Motion) -> Vector3<f64> {
    a.linear + v.angular.cross(&v.linear)
}

impl Chain {
    /// Forward kinematics: fills `data.joint_poses` and `data.tip_pose` for joint
    /// positions `q` (rad) and returns the flange pose `W_T_F`.
    pub fn forward_kinematics<'d>(
        &self,
        data: &'d mut ChainData,
        q: &[f64],
    ) -> Result<&'d Pose, ChainError> {
        self.check_dof(q.len())?;
        data.check(self)?;
        let mut parent = Pose::identity();
        for ((joint, &qi), pose) in self.joints.iter().zip(q).zip(data.joint_poses.iter_mut()) {
            parent *= joint.pose(qi);
            *pose = parent;
        }
        data.tip_pose = parent * self.tip;
        Ok(&data.tip_pose)
    }

    /// One Featherstone forward recursion for joint positions `q` (rad), velocities `dq`
    /// (rad/s) and accelerations `ddq` (rad/s²):
    ///
    /// `v_i = i_X_{i−1} v_{i−1} + S_i q̇_i`,
    /// `a_i = i_X_{i−1} a_{i−1} + S_i q̈_i + v_i × S_i q̇_i`, with `v_0 = a_0 = 0`
    /// (gravity is not included; the object dynamics adds it),
    ///
    /// then the fixed transform to the tip. Fills poses, link and tip velocities and
    /// accelerations in `data`. Allocation-free.
    pub fn forward_motion(
        &self,
        data: &mut ChainData,
        q: &[f64],
        dq: &[f64],
        ddq: &[f64],
    ) -> Result<(), ChainError> {
        self.check_dof(q.len())?;
        self.check_dof(dq.len())?;
        self.check_dof(ddq.len())?;
        data.check(self)?;
        let mut pose = Pose::identity();
        let (mut v, mut a) = (Motion::ZERO, Motion::ZERO);
        let rows = data
            .joint_poses
            .iter_mut()
            .zip(data.parent_transforms.iter_mut())
            .zip(
                data.velocities
                    .iter_mut()
                    .zip(data.accelerations.iter_mut()),
            );
        for ((joint, ((&qi, &dqi), &ddqi)), ((pose_i, x_i), (v_i, a_i))) in
            self.joints.iter().zip(q.iter().zip(dq).zip(ddq)).zip(rows)
        {
            let local = joint.pose(qi);
            pose *= local;
            let x = Transform::from_pose(&local);
            let s = joint.axis.into_inner();
            let vj = Motion::new(s * dqi, Vector3::zeros());
            v = x.apply_motion(&v) + vj;
            a = x.apply_motion(&a) + Motion::new(s * ddqi, Vector3::zeros()) + v.cross(&vj);
            *pose_i = pose;
            *x_i = x;
            *v_i = v;
            *a_i = a;
        }
        data.tip_pose = pose * self.tip;
        data.tip_velocity = data.tip_transform.apply_motion(&v);
        data.tip_acceleration = data.tip_transform.apply_motion(&a);
        Ok(())
    }

    /// Forward kinematics and the geometric Jacobian of the tip frame (flange) into
    /// `data.jacobian` (LOCAL_WORLD_ALIGNED, see [`ChainData::jacobian`]).
    pub fn jacobian(&self, data: &mut ChainData, q: &[f64]) -> Result<(), ChainError> {
        self.frame_jacobian(data, q, &Pose::identity())
    }

    /// Forward kinematics and the geometric Jacobian of the frame `F_T_X` rigidly attached
    /// to the tip (`offset` is its pose in the tip frame) into `data.jacobian`: column `i`
    /// is `[z_i; z_i × (p_X − p_i)]` in base axes, with `z_i` joint `i`'s axis and `p_i`
    /// its frame origin.
    pub fn frame_jacobian(
        &self,
        data: &mut ChainData,
        q: &[f64],
        offset: &Pose,
    ) -> Result<(), ChainError> {
        self.forward_kinematics(data, q)?;
        let p_x = (data.tip_pose * offset).translation.vector;
        for ((joint, pose), mut col) in self
            .joints
            .iter()
            .zip(&data.joint_poses)
            .zip(data.jacobian.column_iter_mut())
        {
            let z = pose.rotation * joint.axis.into_inner();
            let lin = z.cross(&(p_x - pose.translation.vector));
            col.copy_from_slice(&[z.x, z.y, z.z, lin.x, lin.y, lin.z]);
        }
        Ok(())
    }
}
