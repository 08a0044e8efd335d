//! Featherstone spatial algebra on fixed-size nalgebra types (no heap).
//!
//! Conventions (docs/conventions.md), used everywhere in slipguard:
//! - Spatial vectors are Plücker coordinates with the **angular part first**: a motion
//!   vector is `[ω; v_O]` (rad/s; m/s of the body-fixed point at the frame origin `O`),
//!   a force vector is `[n_O; f]` (N·m about `O`; N).
//! - A Plücker transform `B_X_A` maps motion vectors from `A` coordinates to `B`
//!   coordinates; its dual `B_X_A*` maps force vectors the same way.
//! - Quaternions are Hamilton, stored `[w, x, y, z]`. SI units throughout.
//!
//! The types mirror Pinocchio's `Motion`, `Force`, `Inertia` and `SE3` so that code
//! reads like the equations: `inertia.apply(&a) + v.cross_force(&inertia.apply(&v))`.

#[macro_use]
mod six;

mod force;
mod inertia;
mod motion;
mod transform;

pub use force::Force;
pub use inertia::{Inertia, InertiaError};
pub use motion::Motion;
pub use transform::{Transform, rotation_log, skew};

/// A rigid pose: rotation matrix and translation, `A_T_B` maps `B` coordinates of a point
/// to `A` coordinates (`p_A = R p_B + t`). Translation in m.
pub type Pose = nalgebra::IsometryMatrix3<f64>;
