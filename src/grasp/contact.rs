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

    /// The same contact with its friction coefficients μ and μ_r times `kappa`.
    pub fn with_friction_scaled(&self, kappa: f64) -> Self {
        Self {
            mu: self.mu * kappa,
            torsion: self.torsion * kappa,
            ..*self
        }
    }
}

/// A scaled wrench `[n/s; f]` (torque divided by the torque scale `s`, in N; force in N).
pub type ScaledWrench = [f64; 6];

impl Contact {
    /// The tangent basis `(t1, t2)` of the pyramid (docs/formats.md): `t1` is the unit
    /// projection of `x_B` onto the plane ⟂ `n` (of `y_B` when `|n·x_B| > 0.9`), `t2 = n × t1`.
    pub fn tangents(&self) -> (Vector3<f64>, Vector3<f64>) {
        let n = self.normal.into_inner();
        let seed = if n.x.abs() > 0.9 {
            Vector3::y()
        } else {
            Vector3::x()
        };
        let t1 = (seed - n * n.dot(&seed)).normalize();
        (t1, n.cross(&t1))
    }

    /// The contact forces along the pyramid's edges, in `B` (N): edge `j` is
    /// `F (n + μ (cos θj t1 + sin θj t2))`, `θj = 2πj/edges`, with `F` the cone height
    /// (`normal_force`; 1 N for an unbounded cone, whose edges are then directions).
    pub fn edge_forces(&self, edges: usize) -> Vec<Vector3<f64>> {
        let n = self.normal.into_inner();
        let (t1, t2) = self.tangents();
        let height = if self.is_unbounded() {
            1.0
        } else {
            self.normal_force
        };
        (0..edges)
            .map(|j| {
                let th = std::f64::consts::TAU * j as f64 / edges as f64;
                (n + (t1 * th.cos() + t2 * th.sin()) * self.mu) * height
            })
            .collect()
    }

    /// The generators of this contact's cone spatial force space (paper eq. 8, pyramid
    /// model) as scaled wrenches `[(c × f ± μ_r f_n n)/s; f]`: for each edge force `f` one
    /// generator for a point contact, two (± torsion) for a soft finger. For a bounded cone
    /// they are the pyramid's tips (its other vertex is the origin); for an unbounded cone
    /// they are the directions of its extreme rays.
    pub fn generators(&self, edges: usize, torque_scale: f64) -> Vec<ScaledWrench> {
        let n = self.normal.into_inner();
        let mut out = Vec::with_capacity(edges * 2);
        for f in self.edge_forces(edges) {
            let m = self.position.cross(&f);
            let fn_ = f.dot(&n);
            let signs: &[f64] = if self.torsion > 0.0 {
                &[1.0, -1.0]
            } else {
                &[0.0]
            };
            for &s in signs {
                let t = (m + n * (s * self.torsion * fn_)) / torque_scale;
                out.push([t.x, t.y, t.z, f.x, f.y, f.z]);
            }
        }
        out
    }
}
