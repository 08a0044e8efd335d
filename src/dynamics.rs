//! Object inverse dynamics: the required wrench (docs/conventions.md).
//!
//! The object `B` is mounted rigidly on the flange `F` at `F_T_B`; `B`'s origin is its
//! centre of mass. From the flange's spatial velocity and acceleration (flange
//! coordinates) the object's `v_B`, `a_B` (object coordinates, spatial) follow by the
//! fixed Plücker transform `B_X_F`, and the wrench the grasp must apply to the object is
//!
//! `w = I a_B + v_B ×* I v_B − I a_g`, with `a_g = [0; B_R_W g]`, `g = [0, 0, −9.81]` m/s²,
//!
//! in `B` coordinates (moment about the centre of mass first, N·m, then force, N). An
//! object at rest held level needs `w = [0, 0, 0, 0, 0, m·9.81]`. The paper plots the
//! opposite sign (the load the object puts on the grasp).

use nalgebra::Vector3;

use crate::robot::ChainData;
use crate::spatial::{Force, Inertia, Motion, Pose, Transform};

/// Standard gravity in the base frame `W` (m/s²): `[0, 0, −9.81]`.
pub const GRAVITY: Vector3<f64> = Vector3::new(0.0, 0.0, -9.81);

/// A rigid object held by the grasp: its inertia about its centre of mass (in `B`) and its
/// pose `F_T_B` on the flange.
#[derive(Debug, Clone, PartialEq)]
pub struct GraspedObject {
    /// Spatial inertia in `B` (centre of mass at `B`'s origin, so `com = 0`).
    pub inertia: Inertia,
    /// `F_T_B`: pose of the object frame in the flange frame (m).
    pub mount: Pose,
    /// Gravity in the base frame (m/s²), [`GRAVITY`] by default.
    pub gravity: Vector3<f64>,
    b_x_f: Transform,
}

/// The object's state at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObjectState {
    /// `W_T_B`: pose of the object frame in the base (m).
    pub pose: Pose,
    /// `v_B`: spatial velocity in `B` coordinates (rad/s, m/s).
    pub velocity: Motion,
    /// `a_B`: spatial acceleration in `B` coordinates, gravity excluded (rad/s², m/s²).
    pub acceleration: Motion,
}

impl GraspedObject {
    /// An object with inertia `inertia` (about its centre of mass, `B` axes) mounted at
    /// `F_T_B` on the flange, under standard gravity.
    pub fn new(inertia: Inertia, mount: Pose) -> Self {
        Self {
            inertia,
            mount,
            gravity: GRAVITY,
            b_x_f: Transform::from_pose(&mount),
        }
    }

    /// The object's pose, velocity and acceleration from the flange's, as left in `data`
    /// by [`crate::robot::Chain::forward_motion`].
    #[inline]
    pub fn state(&self, data: &ChainData) -> ObjectState {
        self.state_from_flange(&data.tip_pose, &data.tip_velocity, &data.tip_acceleration)
    }

    /// The object's state from the flange pose `W_T_F` and the flange's spatial velocity and
    /// acceleration in flange coordinates.
    #[inline]
    pub fn state_from_flange(&self, w_t_f: &Pose, v_f: &Motion, a_f: &Motion) -> ObjectState {
        ObjectState {
            pose: w_t_f * self.mount,
            velocity: self.b_x_f.apply_motion(v_f),
            acceleration: self.b_x_f.apply_motion(a_f),
        }
    }

    /// The required wrench `w = I a_B + v_B ×* I v_B − I a_g` in `B` (N·m about the centre
    /// of mass, N) for the object in `state`.
    #[inline]
    pub fn required_wrench(&self, state: &ObjectState) -> Force {
        required_wrench(
            &self.inertia,
            &state.pose,
            &state.velocity,
            &state.acceleration,
            &self.gravity,
        )
    }
}

/// `w = I a_B + v_B ×* I v_B − I a_g` with `a_g = [0; B_R_W g]`: the wrench (in `B`, N·m and
/// N) a grasp must apply to a body of spatial inertia `inertia` (in `B`) at pose `W_T_B`
/// moving with spatial velocity `v_b` and spatial acceleration `a_b` (both in `B`), under
/// gravity `gravity` (m/s², base frame).
#[inline]
pub fn required_wrench(
    inertia: &Inertia,
    w_t_b: &Pose,
    v_b: &Motion,
    a_b: &Motion,
    gravity: &Vector3<f64>,
) -> Force {
    let g_b = w_t_b.rotation.inverse_transform_vector(gravity);
    let a_g = Motion::new(Vector3::zeros(), g_b);
    inertia.apply(&(*a_b - a_g)) + v_b.cross_force(&inertia.apply(v_b))
}
