use nalgebra::{Matrix3, Matrix6, Vector3};

use super::{Force, Motion, skew};

/// Why an [`Inertia`] is not a physical rigid body's ([`Inertia::validate`]).
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum InertiaError {
    /// The mass (kg) is not finite and positive.
    #[error("mass must be a finite positive number (kg), found {0}")]
    Mass(f64),
    /// The centre of mass or the rotational inertia has a value that is not finite.
    #[error("centre of mass and inertia must be finite")]
    NotFinite,
    /// The rotational inertia is not symmetric: the largest asymmetry (kg·m²).
    #[error("rotational inertia must be symmetric, found asymmetry {0:e} kg·m²")]
    Asymmetric(f64),
    /// A principal moment (kg·m², ascending) is not positive.
    #[error("rotational inertia must be positive definite, found principal moments {0:?} kg·m²")]
    NotPositiveDefinite([f64; 3]),
    /// The principal moments (kg·m², ascending) violate the triangle inequality.
    #[error(
        "principal moments {0:?} kg·m² violate the triangle inequality (no rigid body has them)"
    )]
    Triangle([f64; 3]),
}

/// A rigid body's spatial inertia expressed in some frame `O`: mass `m` (kg), centre of
/// mass `c` (m, in `O` coordinates) and rotational inertia `Ī_c` about the centre of mass
/// (kg·m², in `O` axes). As a 6×6 matrix (paper eq. 2):
///
/// `I = [Ī_c + m c× c×ᵀ, m c×; m c×ᵀ, m 1]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inertia {
    /// Mass `m` (kg).
    pub mass: f64,
    /// Centre of mass `c` in the frame's coordinates (m).
    pub com: Vector3<f64>,
    /// Rotational inertia about the centre of mass, in the frame's axes (kg·m²).
    pub rot_com: Matrix3<f64>,
}

impl Inertia {
    /// Builds a spatial inertia from mass (kg), centre of mass (m) and rotational inertia
    /// about the centre of mass (kg·m²). No validation: see [`Inertia::validate`].
    pub fn new(mass: f64, com: Vector3<f64>, rot_com: Matrix3<f64>) -> Self {
        Self { mass, com, rot_com }
    }

    /// A solid box of uniform density with `mass` (kg) and edge lengths `extents`
    /// (m, along the frame's x, y, z axes), centred at the frame origin.
    pub fn solid_box(mass: f64, extents: Vector3<f64>) -> Self {
        let (x2, y2, z2) = (
            extents.x * extents.x,
            extents.y * extents.y,
            extents.z * extents.z,
        );
        let k = mass / 12.0;
        Self::new(
            mass,
            Vector3::zeros(),
            Matrix3::from_diagonal(&Vector3::new(k * (y2 + z2), k * (x2 + z2), k * (x2 + y2))),
        )
    }

    /// Checks that this is a physical rigid body: finite, positive mass, symmetric
    /// positive-definite rotational inertia whose principal moments satisfy the triangle
    /// inequality. Returns the first problem found.
    pub fn validate(&self) -> Result<(), InertiaError> {
        if !(self.mass.is_finite() && self.mass > 0.0) {
            return Err(InertiaError::Mass(self.mass));
        }
        if !self.com.iter().all(|x| x.is_finite()) || !self.rot_com.iter().all(|x| x.is_finite()) {
            return Err(InertiaError::NotFinite);
        }
        let asym = (self.rot_com - self.rot_com.transpose()).abs().max();
        let scale = self.rot_com.abs().max().max(f64::MIN_POSITIVE);
        if asym > 1e-9 * scale {
            return Err(InertiaError::Asymmetric(asym));
        }
        let eig = self.rot_com.symmetric_eigenvalues();
        let (mut p, tol) = ([eig[0], eig[1], eig[2]], 1e-9 * scale);
        p.sort_by(f64::total_cmp);
        if p[0] <= 0.0 {
            return Err(InertiaError::NotPositiveDefinite(p));
        }
        if p[0] + p[1] < p[2] - tol {
            return Err(InertiaError::Triangle(p));
        }
        Ok(())
    }

    /// Rotational inertia about the frame origin: `Ī_c + m c× c×ᵀ` (kg·m²).
    #[inline]
    pub fn rot_origin(&self) -> Matrix3<f64> {
        let cx = skew(&self.com);
        self.rot_com - cx * cx * self.mass
    }

    /// `I v`: the momentum (a force vector) of a body moving with spatial velocity `v`, or
    /// the force needed to give it spatial acceleration `v`, in the same frame.
    #[inline]
    pub fn apply(&self, v: &Motion) -> Force {
        let mc = self.com * self.mass;
        let ang = self.rot_com * v.angular
            + self
                .com
                .cross(&(v.linear * self.mass - mc.cross(&v.angular)));
        // (Ī_c − m c×c×) ω + m c × v  ==  Ī_c ω + c × (m v − m c × ω)
        Force::new(ang, v.linear * self.mass - mc.cross(&v.angular))
    }

    /// The 6×6 matrix of paper eq. 2.
    pub fn matrix(&self) -> Matrix6<f64> {
        let cx = skew(&self.com);
        let mut m = Matrix6::zeros();
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.rot_origin());
        m.fixed_view_mut::<3, 3>(0, 3).copy_from(&(cx * self.mass));
        m.fixed_view_mut::<3, 3>(3, 0)
            .copy_from(&(cx.transpose() * self.mass));
        m.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(Matrix3::identity() * self.mass));
        m
    }
}
