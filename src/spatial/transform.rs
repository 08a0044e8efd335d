use nalgebra::{Matrix3, Matrix6, Quaternion, Rotation3, Translation3, UnitQuaternion, Vector3};

use super::{Force, Motion, Pose};

/// The skew-symmetric matrix `[v]×` with `[v]× u = v × u`.
#[inline]
pub fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// A Plücker coordinate transform `B_X_A` from frame `A` to frame `B` (paper eq. 5, 6):
///
/// `B_X_A = [E, 0; −E r×, E]` for motion vectors, `B_X_A* = [E, −E r×; 0, E]` for forces,
///
/// with `E = B_R_A` (the rotation taking `A` coordinates to `B` coordinates) and `r` the
/// position (m) of `B`'s origin in `A` coordinates. If `A_T_B` is the pose of `B` in `A`,
/// then `E = A_R_Bᵀ` and `r = A_p_B` ([`Transform::from_pose`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transform {
    /// `E = B_R_A`.
    pub rot: Matrix3<f64>,
    /// `r`: origin of `B` in `A` coordinates (m).
    pub trans: Vector3<f64>,
}

impl Default for Transform {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Transform {
    /// The identity transform.
    pub const IDENTITY: Transform = Transform {
        rot: Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
        trans: Vector3::new(0.0, 0.0, 0.0),
    };

    /// `B_X_A` from `E = B_R_A` and `r` = origin of `B` in `A` coordinates (m).
    #[inline]
    pub fn new(rot: Matrix3<f64>, trans: Vector3<f64>) -> Self {
        Self { rot, trans }
    }

    /// `B_X_A` from the pose `A_T_B` of frame `B` in frame `A` (rotation `A_R_B`,
    /// translation `A_p_B` in m).
    #[inline]
    pub fn from_pose(a_t_b: &Pose) -> Self {
        Self::new(
            a_t_b.rotation.matrix().transpose(),
            a_t_b.translation.vector,
        )
    }

    /// `B_X_A` from the pose of `B` in `A` given as a rotation matrix `A_R_B` and a
    /// translation `A_p_B` (m).
    #[inline]
    pub fn from_rotation_translation(a_r_b: &Matrix3<f64>, a_p_b: &Vector3<f64>) -> Self {
        Self::new(a_r_b.transpose(), *a_p_b)
    }

    /// `B_X_A` from the pose of `B` in `A` given as a Hamilton quaternion `[w, x, y, z]`
    /// (rotating `B` coordinates into `A` coordinates; normalised here) and a translation
    /// `A_p_B` (m).
    pub fn from_quaternion_translation(q_wxyz: [f64; 4], a_p_b: &Vector3<f64>) -> Self {
        let q = UnitQuaternion::from_quaternion(Quaternion::new(
            q_wxyz[0], q_wxyz[1], q_wxyz[2], q_wxyz[3],
        ));
        Self::new(q.to_rotation_matrix().matrix().transpose(), *a_p_b)
    }

    /// The pose `A_T_B` of frame `B` in frame `A` that this transform describes.
    pub fn to_pose(&self) -> Pose {
        Pose::from_parts(
            Translation3::from(self.trans),
            Rotation3::from_matrix_unchecked(self.rot.transpose()),
        )
    }

    /// Composition: `self ∘ other`, i.e. `C_X_A = C_X_B B_X_A` with `self = C_X_B` and
    /// `other = B_X_A`.
    #[inline]
    pub fn compose(&self, other: &Transform) -> Transform {
        Transform::new(
            self.rot * other.rot,
            other.trans + other.rot.transpose() * self.trans,
        )
    }

    /// The inverse `A_X_B` of `B_X_A`.
    #[inline]
    pub fn inverse(&self) -> Transform {
        Transform::new(self.rot.transpose(), -(self.rot * self.trans))
    }

    /// `B_X_A m`: a motion vector in `A` coordinates expressed in `B` coordinates.
    #[inline]
    pub fn apply_motion(&self, m: &Motion) -> Motion {
        Motion::new(
            self.rot * m.angular,
            self.rot * (m.linear - self.trans.cross(&m.angular)),
        )
    }

    /// `B_X_A* f`: a force vector in `A` coordinates expressed in `B` coordinates.
    #[inline]
    pub fn apply_force(&self, f: &Force) -> Force {
        Force::new(
            self.rot * (f.angular - self.trans.cross(&f.linear)),
            self.rot * f.linear,
        )
    }

    /// `A_X_B m`: a motion vector in `B` coordinates expressed in `A` coordinates.
    #[inline]
    pub fn inverse_apply_motion(&self, m: &Motion) -> Motion {
        let w = self.rot.transpose() * m.angular;
        Motion::new(w, self.rot.transpose() * m.linear + self.trans.cross(&w))
    }

    /// `A_X_B* f`: a force vector in `B` coordinates expressed in `A` coordinates.
    #[inline]
    pub fn inverse_apply_force(&self, f: &Force) -> Force {
        let lin = self.rot.transpose() * f.linear;
        Force::new(
            self.rot.transpose() * f.angular + self.trans.cross(&lin),
            lin,
        )
    }

    /// The 6×6 motion-transform matrix `[E, 0; −E r×, E]`.
    pub fn motion_matrix(&self) -> Matrix6<f64> {
        let mut m = Matrix6::zeros();
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.rot);
        m.fixed_view_mut::<3, 3>(3, 0)
            .copy_from(&(-self.rot * skew(&self.trans)));
        m.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.rot);
        m
    }

    /// The 6×6 force-transform matrix `[E, −E r×; 0, E]`.
    pub fn force_matrix(&self) -> Matrix6<f64> {
        let mut m = Matrix6::zeros();
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.rot);
        m.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&(-self.rot * skew(&self.trans)));
        m.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.rot);
        m
    }
}

/// The rotation vector `θ k` (rad) of a rotation, accurate near the identity: `θ` from
/// `atan2(|v|, (tr R − 1)/2)` with `v = vee(R − Rᵀ)/2 = sin θ k`, instead of the `acos` of
/// nalgebra's `scaled_axis`, which loses half the digits for small angles (1e-8 rad).
pub fn rotation_log(r: &Rotation3<f64>) -> Vector3<f64> {
    let m = r.matrix();
    let v = Vector3::new(
        m[(2, 1)] - m[(1, 2)],
        m[(0, 2)] - m[(2, 0)],
        m[(1, 0)] - m[(0, 1)],
    ) * 0.5;
    let s = v.norm();
    let c = (m.trace() - 1.0) * 0.5;
    if c > -0.9 {
        let theta = s.atan2(c);
        if s > 1e-300 {
            v * (theta / s)
        } else {
            Vector3::zeros()
        }
    } else {
        // Near π the antisymmetric part vanishes; nalgebra's axis (from the symmetric part)
        // is well conditioned there.
        r.scaled_axis()
    }
}
