use nalgebra::{Vector3, Vector6};
use std::ops::{Add, AddAssign, Mul, Neg, Sub};

use super::Force;

/// A spatial motion vector `[ω; v_O]`: angular velocity (rad/s) and the linear velocity
/// (m/s) of the body-fixed point at the coordinate frame's origin `O`, both expressed in
/// that frame. Also used for spatial accelerations (`[ω̇; v̇_O]`, rad/s², m/s²), which are
/// *spatial*, not classical: the classical acceleration of the origin is `v̇_O + ω × v_O`
/// in body coordinates.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Motion {
    /// Angular part `ω` (rad/s, or rad/s² for an acceleration).
    pub angular: Vector3<f64>,
    /// Linear part `v_O` (m/s, or m/s² for an acceleration).
    pub linear: Vector3<f64>,
}

six_vector!(Motion);

impl Motion {
    /// Spatial cross product for motions, `self × m` (Featherstone `crm(self) m`):
    /// `[ω × ω_m; ω × v_m + v × ω_m]`.
    #[inline]
    pub fn cross(&self, m: &Motion) -> Motion {
        Motion::new(
            self.angular.cross(&m.angular),
            self.angular.cross(&m.linear) + self.linear.cross(&m.angular),
        )
    }

    /// Spatial cross product for forces, `self ×* f` (Featherstone `crf(self) f`):
    /// `[ω × n + v × f; ω × f]`.
    #[inline]
    pub fn cross_force(&self, f: &Force) -> Force {
        Force::new(
            self.angular.cross(&f.angular) + self.linear.cross(&f.linear),
            self.angular.cross(&f.linear),
        )
    }

    /// The power `m · f` (W) of a force acting along this motion (both in the same frame).
    #[inline]
    pub fn dot(&self, f: &Force) -> f64 {
        self.angular.dot(&f.angular) + self.linear.dot(&f.linear)
    }
}
