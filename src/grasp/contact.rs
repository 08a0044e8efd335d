use nalgebra::{Unit, Vector3};

/// One contact between the hand (or a supporting surface) and the object, in object
/// coordinates `B` (origin at the centre of mass).
///
/// The contact can push along `normal` (into the object) and resist tangential force up to
/// `mu` times the normal force; a soft finger (`torsion > 0`) also resists a moment about
/// the normal up to `torsion` times the normal force. The normal force is bounded by
/// `normal_force` (the finger's grip force, N), or unbounded (`f64::INFINITY`) for an object
/// resting on a surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    /// Contact point in `B` (m).
    pub position: Vector3<f64>,
    /// Unit normal in `B`, pointing into the object.
    pub normal: Unit<Vector3<f64>>,
    /// Coulomb friction coefficient μ (dimensionless, ≥ 0).
    pub mu: f64,
    /// Torsional friction coefficient μ_r (m, ≥ 0); 0 for a point contact with friction.
    pub torsion: f64,
    /// Largest normal force (N), the friction cone's height; `f64::INFINITY` for a resting
    /// contact (unbounded cone).
    pub normal_force: f64,
}

impl Contact {
    /// True when the normal force is unbounded (a resting contact).
    pub fn is_unbounded(&self) -> bool {
        self.normal_force.is_infinite()
    }
}
