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

six_vector!(Force);
