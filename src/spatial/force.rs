use nalgebra::{Vector3, Vector6};
use std::ops::{Add, AddAssign, Mul, Neg, Sub};

/// A spatial force vector `[n_O; f]`: the moment (N·m) about the coordinate frame's
/// origin `O` and the force (N), both expressed in that frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Force {
    /// Angular part: moment `n_O` about the frame origin (N·m).
    pub angular: Vector3<f64>,
    /// Linear part: force `f` (N).
    pub linear: Vector3<f64>,
}

impl Force {
    /// The zero force.
    pub const ZERO: Force = Force {
        angular: Vector3::new(0.0, 0.0, 0.0),
        linear: Vector3::new(0.0, 0.0, 0.0),
    };

    /// Builds a force from its moment (N·m) and linear (N) parts.
    #[inline]
    pub fn new(angular: Vector3<f64>, linear: Vector3<f64>) -> Self {
        Self { angular, linear }
    }

    /// Builds a force from `[nx, ny, nz, fx, fy, fz]`.
    #[inline]
    pub fn from_vector(v: &Vector6<f64>) -> Self {
        Self::new(v.fixed_rows::<3>(0).into(), v.fixed_rows::<3>(3).into())
    }

    /// The 6-vector `[n_O; f]`.
    #[inline]
    pub fn to_vector(&self) -> Vector6<f64> {
        Vector6::new(
            self.angular.x,
            self.angular.y,
            self.angular.z,
            self.linear.x,
            self.linear.y,
            self.linear.z,
        )
    }

    /// The 6 components `[nx, ny, nz, fx, fy, fz]` as an array.
    #[inline]
    pub fn to_array(&self) -> [f64; 6] {
        [
            self.angular.x,
            self.angular.y,
            self.angular.z,
            self.linear.x,
            self.linear.y,
            self.linear.z,
        ]
    }
}

impl Add for Force {
    type Output = Force;
    #[inline]
    fn add(self, o: Force) -> Force {
        Force::new(self.angular + o.angular, self.linear + o.linear)
    }
}

impl AddAssign for Force {
    #[inline]
    fn add_assign(&mut self, o: Force) {
        self.angular += o.angular;
        self.linear += o.linear;
    }
}

impl Sub for Force {
    type Output = Force;
    #[inline]
    fn sub(self, o: Force) -> Force {
        Force::new(self.angular - o.angular, self.linear - o.linear)
    }
}

impl Neg for Force {
    type Output = Force;
    #[inline]
    fn neg(self) -> Force {
        Force::new(-self.angular, -self.linear)
    }
}

impl Mul<f64> for Force {
    type Output = Force;
    #[inline]
    fn mul(self, s: f64) -> Force {
        Force::new(self.angular * s, self.linear * s)
    }
}
