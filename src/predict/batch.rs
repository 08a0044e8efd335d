//! Batched prediction: the required wrench of four samples per pass, each quantity a
//! [`f64x4`] with one sample per lane (structure of arrays). The same equations as
//! [`Predictor`](super::Predictor) — Featherstone's forward recursion, then
//! `w = I a_B + v_B ×* I v_B − I a_g` — written so that every operation is one 4-wide
//! instruction on x86-64-v3 (AVX2 + FMA; see `.cargo/config.toml`) and the joint angles'
//! sines and cosines are taken four at a time ([`wide`]'s vectorised `sin_cos`).
//!
//! Two things make it cheaper than four scalar predictions beyond the lanes:
//! - gravity enters as the base's acceleration (`a_0 = −a_g`, Featherstone's device), so the
//!   recursion carries `a − a_g` and no chain of base-frame rotations is needed;
//! - it returns the wrench only, not the object's pose, velocity and acceleration: the
//!   margin needs nothing else, and the online guard predicts the few samples a
//!   reorientation needs (their pose) with the scalar path.
//!
//! The lanes are independent: a sample's wrench does not depend on which lane it is in or on
//! the other three, so batches of any make-up give bit-for-bit the same result for a sample.
//! Against the scalar path it agrees to rounding (fused multiply-adds, gravity folded into
//! the recursion, the tip and mount transforms into one); `tests/batch_prediction.rs` holds
//! the two to 1e-12 relative.

use nalgebra::{Matrix3, Vector3};
use wide::f64x4;

use crate::dynamics::GraspedObject;
use crate::robot::{Chain, ChainError};
use crate::spatial::{Force, Transform};

/// Samples per pass.
pub const LANES: usize = 4;

/// The most joints a batched chain may have (the payloads' joint slots).
pub const MAX_JOINTS: usize = 7;

/// A 3-vector, one sample per lane.
#[derive(Clone, Copy)]
struct V3 {
    x: f64x4,
    y: f64x4,
    z: f64x4,
}

/// A 3×3 matrix `m[row][col]`, one sample per lane.
#[derive(Clone, Copy)]
struct M3 {
    m: [[f64x4; 3]; 3],
}

#[inline(always)]
fn s(x: f64) -> f64x4 {
    f64x4::splat(x)
}

impl V3 {
    const ZERO: V3 = V3 {
        x: f64x4::ZERO,
        y: f64x4::ZERO,
        z: f64x4::ZERO,
    };

    #[inline(always)]
    fn cross(self, o: V3) -> V3 {
        V3 {
            x: self.y.mul_sub(o.z, self.z * o.y),
            y: self.z.mul_sub(o.x, self.x * o.z),
            z: self.x.mul_sub(o.y, self.y * o.x),
        }
    }

    #[inline(always)]
    fn add(self, o: V3) -> V3 {
        V3 {
            x: self.x + o.x,
            y: self.y + o.y,
            z: self.z + o.z,
        }
    }

    #[inline(always)]
    fn sub(self, o: V3) -> V3 {
        V3 {
            x: self.x - o.x,
            y: self.y - o.y,
            z: self.z - o.z,
        }
    }

    #[inline(always)]
    fn scale(self, k: f64x4) -> V3 {
        V3 {
            x: self.x * k,
            y: self.y * k,
            z: self.z * k,
        }
    }

    /// `self + k·c` for a constant vector `c`.
    #[inline(always)]
    fn add_scaled_const(self, c: &[f64; 3], k: f64x4) -> V3 {
        V3 {
            x: k.mul_add(s(c[0]), self.x),
            y: k.mul_add(s(c[1]), self.y),
            z: k.mul_add(s(c[2]), self.z),
        }
    }

    /// `c × self` for a constant vector `c`.
    #[inline(always)]
    fn const_cross(c: &[f64; 3], v: V3) -> V3 {
        V3 {
            x: s(c[1]).mul_sub(v.z, s(c[2]) * v.y),
            y: s(c[2]).mul_sub(v.x, s(c[0]) * v.z),
            z: s(c[0]).mul_sub(v.y, s(c[1]) * v.x),
        }
    }

    /// The four samples' vectors.
    fn lanes(&self) -> [Vector3<f64>; LANES] {
        let ([x0, x1, x2, x3], [y0, y1, y2, y3], [z0, z1, z2, z3]) =
            (self.x.to_array(), self.y.to_array(), self.z.to_array());
        [
            Vector3::new(x0, y0, z0),
            Vector3::new(x1, y1, z1),
            Vector3::new(x2, y2, z2),
            Vector3::new(x3, y3, z3),
        ]
    }
}

impl M3 {
    /// `selfᵀ · v`.
    #[inline(always)]
    fn tr_mul_v(&self, v: V3) -> V3 {
        let m = &self.m;
        let c = |j: usize| m[0][j].mul_add(v.x, m[1][j].mul_add(v.y, m[2][j] * v.z));
        V3 {
            x: c(0),
            y: c(1),
            z: c(2),
        }
    }
}

/// One revolute joint as the batch needs it.
#[derive(Debug, Clone, Copy)]
struct JointModel {
    /// `R0`: the joint frame's rotation in its parent at `q = 0`, `r0[row][col]`.
    r0: [[f64; 3]; 3],
    /// The joint frame's origin in its parent (m).
    p0: [f64; 3],
    /// The unit axis in the joint frame.
    axis: [f64; 3],
    /// The axis is `z` (DH chains, most URDFs): `Rz(q)` directly.
    z_axis: bool,
}

fn arr3(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

fn mat3(m: &Matrix3<f64>) -> [[f64; 3]; 3] {
    [
        [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
        [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
        [m[(2, 0)], m[(2, 1)], m[(2, 2)]],
    ]
}

/// The chain and the object, laid out for four samples per pass: built once from a
/// [`Chain`] and a [`GraspedObject`], then [`BatchPredictor::wrenches4`] allocates nothing.
#[derive(Debug, Clone)]
pub struct BatchPredictor {
    joints: Vec<JointModel>,
    /// `B_X_L`, the object frame from the last joint's (tip pose, then mount): `E = L_R_Bᵀ`.
    e_bl: [[f64; 3]; 3],
    /// ... and `r = L_p_B` (m).
    p_lb: [f64; 3],
    /// Mass (kg), centre of mass in `B` (m), rotational inertia about it (kg·m²).
    mass: f64,
    com: [f64; 3],
    rot_com: [[f64; 3]; 3],
    /// The base's acceleration that stands for gravity, `−g` in base coordinates (m/s²).
    minus_g: [f64; 3],
}

/// Joint positions, velocities and accelerations of one sample (rad, rad/s, rad/s²), each
/// at least the chain's joints long (extra entries are ignored).
pub type SampleRef<'a> = (&'a [f64], &'a [f64], &'a [f64]);

impl BatchPredictor {
    /// The batch layout of `chain` holding `object`; an error for a chain of more than
    /// [`MAX_JOINTS`] joints.
    pub fn new(chain: &Chain, object: &GraspedObject) -> Result<Self, ChainError> {
        if chain.dof() > MAX_JOINTS {
            return Err(ChainError::DofMismatch {
                expected: MAX_JOINTS,
                found: chain.dof(),
            });
        }
        let joints = chain
            .joints()
            .iter()
            .map(|j| {
                let a = j.axis.into_inner();
                JointModel {
                    r0: mat3(j.origin.rotation.matrix()),
                    p0: arr3(&j.origin.translation.vector),
                    axis: arr3(&a),
                    z_axis: a.x == 0.0 && a.y == 0.0 && a.z == 1.0,
                }
            })
            .collect();
        let l_t_b = chain.tip() * object.mount;
        let e = Transform::from_pose(&l_t_b);
        Ok(Self {
            joints,
            e_bl: mat3(&e.rot),
            p_lb: arr3(&l_t_b.translation.vector),
            mass: object.inertia.mass,
            com: arr3(&object.inertia.com),
            rot_com: mat3(&object.inertia.rot_com),
            minus_g: arr3(&(-object.gravity)),
        })
    }

    /// The chain's joints.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// The required wrench in `B` (N·m about the centre of mass, N) of four samples in one
    /// pass, as [`Predictor::predict`](super::Predictor::predict) gives it. An error when a
    /// sample has fewer values than the chain has joints. Allocation-free.
    pub fn wrenches4(&self, samples: [SampleRef<'_>; LANES]) -> Result<[Force; LANES], ChainError> {
        let d = self.joints.len();
        for (q, dq, ddq) in &samples {
            for len in [q.len(), dq.len(), ddq.len()] {
                if len < d {
                    return Err(ChainError::DofMismatch {
                        expected: d,
                        found: len,
                    });
                }
            }
        }
        // The samples transposed: joint `i`'s q, q̇, q̈ of the four lanes side by side.
        let mut lanes = [[[0.0; LANES]; 3]; MAX_JOINTS];
        for (l, (q, dq, ddq)) in samples.iter().enumerate() {
            for (f, x) in [q, dq, ddq].into_iter().enumerate() {
                for (joint, v) in lanes.iter_mut().zip(x.iter().take(d)) {
                    if let Some(slot) = joint.get_mut(f).and_then(|j| j.get_mut(l)) {
                        *slot = *v;
                    }
                }
            }
        }
        // Each link's velocity and acceleration (minus gravity's) in its own coordinates:
        // angular, linear. The base: at rest, accelerating at −g.
        let (mut w, mut v, mut dw) = (V3::ZERO, V3::ZERO, V3::ZERO);
        let mut dv = V3 {
            x: s(self.minus_g[0]),
            y: s(self.minus_g[1]),
            z: s(self.minus_g[2]),
        };
        for (j, [qi, dqi, ddqi]) in self.joints.iter().zip(lanes) {
            let (qi, dqi, ddqi) = (f64x4::new(qi), f64x4::new(dqi), f64x4::new(ddqi));
            let (sn, cs) = qi.sin_cos();
            // The joint's rotation in its parent, R = R0 · Rk(q).
            let r = if j.z_axis {
                let mut m = [[f64x4::ZERO; 3]; 3];
                for (mr, r0) in m.iter_mut().zip(&j.r0) {
                    mr[0] = s(r0[0]).mul_add(cs, s(r0[1]) * sn);
                    mr[1] = s(r0[1]).mul_sub(cs, s(r0[0]) * sn);
                    mr[2] = s(r0[2]);
                }
                M3 { m }
            } else {
                // Rodrigues: Rk = c·I + s·[k]× + (1 − c)·k kᵀ.
                let k = j.axis;
                let omc = s(1.0) - cs;
                let kx = [[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]];
                let mut rk = [[f64x4::ZERO; 3]; 3];
                for (a, (ra, kxa)) in rk.iter_mut().zip(&kx).enumerate() {
                    for (b, (rab, kxab)) in ra.iter_mut().zip(kxa).enumerate() {
                        let id = if a == b { cs } else { f64x4::ZERO };
                        let kk =
                            k.get(a).copied().unwrap_or(0.0) * k.get(b).copied().unwrap_or(0.0);
                        *rab = omc.mul_add(s(kk), s(*kxab).mul_add(sn, id));
                    }
                }
                let [rk0, rk1, rk2] = rk;
                let mut m = [[f64x4::ZERO; 3]; 3];
                for (ma, r0) in m.iter_mut().zip(&j.r0) {
                    for (((mab, x0), x1), x2) in ma.iter_mut().zip(rk0).zip(rk1).zip(rk2) {
                        *mab = s(r0[0]).mul_add(x0, s(r0[1]).mul_add(x1, s(r0[2]) * x2));
                    }
                }
                M3 { m }
            };
            // X = [E 0; −E r× E] with E = Rᵀ, r = p0; v_i = X v_{i−1} + S q̇.
            let t = |ang: V3, lin: V3| -> (V3, V3) {
                (
                    r.tr_mul_v(ang),
                    r.tr_mul_v(lin.sub(V3::const_cross(&j.p0, ang))),
                )
            };
            let (w1, v1) = t(w, v);
            let (dw1, dv1) = t(dw, dv);
            w = w1.add_scaled_const(&j.axis, dqi);
            v = v1;
            // a_i = X a_{i−1} + S q̈ + v_i × S q̇.
            let sdq = V3 {
                x: s(j.axis[0]) * dqi,
                y: s(j.axis[1]) * dqi,
                z: s(j.axis[2]) * dqi,
            };
            dw = dw1.add_scaled_const(&j.axis, ddqi).add(w.cross(sdq));
            dv = dv1.add(v.cross(sdq));
        }
        // The object frame: v_B = B_X_L v_L, and the same for a − a_g.
        let e = |x: V3| -> V3 { const_mat_v(&self.e_bl, x) };
        let xb = |ang: V3, lin: V3| -> (V3, V3) {
            (e(ang), e(lin.sub(V3::const_cross(&self.p_lb, ang))))
        };
        let (wb, vb) = xb(w, v);
        let (dwb, dvb) = xb(dw, dv);
        // w = I (a_B − a_g) + v_B ×* I v_B, with v ×* f = [ω × n + v × f; ω × f].
        let (ia_n, ia_f) = self.inertia_apply(dwb, dvb);
        let (iv_n, iv_f) = self.inertia_apply(wb, vb);
        let n = ia_n.add(wb.cross(iv_n)).add(vb.cross(iv_f));
        let f = ia_f.add(wb.cross(iv_f));
        let (n, f) = (n.lanes(), f.lanes());
        let mut out = [Force::ZERO; LANES];
        for ((o, n), f) in out.iter_mut().zip(n).zip(f) {
            *o = Force::new(n, f);
        }
        Ok(out)
    }

    /// The spatial inertia applied to a motion `[ω; v]`: `n = Ī_c ω + c × (m v − m c × ω)`,
    /// `f = m v − m c × ω`.
    #[inline(always)]
    fn inertia_apply(&self, w: V3, v: V3) -> (V3, V3) {
        let m = s(self.mass);
        let mc = [
            self.mass * self.com[0],
            self.mass * self.com[1],
            self.mass * self.com[2],
        ];
        let f = v.scale(m).sub(V3::const_cross(&mc, w));
        let n = const_mat_v(&self.rot_com, w).add(V3::const_cross(&self.com, f));
        (n, f)
    }
}

/// `C · v` for a constant matrix `C`.
#[inline(always)]
fn const_mat_v(c: &[[f64; 3]; 3], v: V3) -> V3 {
    let r = |row: &[f64; 3]| s(row[0]).mul_add(v.x, s(row[1]).mul_add(v.y, s(row[2]) * v.z));
    let [c0, c1, c2] = c;
    V3 {
        x: r(c0),
        y: r(c1),
        z: r(c2),
    }
}
