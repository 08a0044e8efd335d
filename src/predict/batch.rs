//! Batched prediction: the required wrench of four samples per pass, each quantity a
//! [`f64x4`] with one sample per lane (structure of arrays). The same equations as
//! [`Predictor`](super::Predictor) — Featherstone's forward recursion, then
//! `w = I a_B + v_B ×* I v_B − I a_g` — written so that every operation is one 4-wide
//! instruction on x86-64-v3 (AVX2 + FMA; see `.cargo/config.toml`) and the joint angles'
//! sines and cosines are taken four at a time (`sin_cos4`: fdlibm's polynomials after a
//! fused-multiply-add reduction).
//!
//! Four things make it cheaper than four scalar predictions beyond the lanes:
//! - a joint about `z` whose frame is a signed permutation of its parent's (modified DH's
//!   `Rx(0, ±π/2, π)`, the UR URDFs' quarter turns) is compiled as what it is: its rotation
//!   is a reordering and four multiplications, not a 3×3 product;
//! - gravity enters as the base's acceleration (`a_0 = −a_g`, Featherstone's device), so the
//!   recursion carries `a − a_g` and no chain of base-frame rotations is needed;
//! - the first joint moves its link from the base at rest, so its link's motion is the
//!   joint's own and its acceleration a rotation of `−g`, three multiply-adds per component
//!   ([`FirstLink`]);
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

mod lanes;

use lanes::*;

/// Samples per pass.
pub const LANES: usize = 4;

/// The most joints a batched chain may have: the joint slots, [`crate::robot::DOF`].
pub const MAX_JOINTS: usize = crate::robot::DOF;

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
    /// `R0` by kind: most are signed permutations (every modified-DH joint with
    /// `α ∈ {0, ±π/2, π}`, and the UR URDFs' `rpy` of multiples of π/2), and then the
    /// joint costs a third of the general one's multiplications.
    frame0: Frame0,
}

/// `R0` by kind, so that each kind's `R0ᵀ u` is compiled as what it is: modified DH's
/// `Rx(α)` for `α ∈ {0, ±π/2, π}`, any other signed permutation, or a general rotation.
#[derive(Debug, Clone, Copy)]
enum Frame0 {
    Identity,
    /// `Rx(+π/2)`: `R0ᵀ u = (u_x, u_z, −u_y)`.
    RxPlus90,
    /// `Rx(−π/2)`: `R0ᵀ u = (u_x, −u_z, u_y)`.
    RxMinus90,
    /// `Rx(π)`: `R0ᵀ u = (u_x, −u_y, −u_z)`.
    Rx180,
    Perm(SignedPerm),
    General,
}

impl Frame0 {
    fn of(r0: &[[f64; 3]; 3]) -> Frame0 {
        match SignedPerm::of(r0) {
            None => Frame0::General,
            Some(p) => match (p.src, p.neg) {
                ([0, 1, 2], [false, false, false]) => Frame0::Identity,
                ([0, 2, 1], [false, false, true]) => Frame0::RxPlus90,
                ([0, 2, 1], [false, true, false]) => Frame0::RxMinus90,
                ([0, 1, 2], [false, true, true]) => Frame0::Rx180,
                _ => Frame0::Perm(p),
            },
        }
    }
}

/// A rotation matrix whose entries are 0 or ±1, applied transposed: `(R0ᵀ u)_i =
/// sign_i · u_{src_i}`.
#[derive(Debug, Clone, Copy)]
struct SignedPerm {
    src: [u8; 3],
    neg: [bool; 3],
}

/// Within this of 0 or ±1 (rounding of `cos(π/2)` and the like, ~6e-17), a rotation
/// entry is taken as exactly that: the difference it makes is below the 1e-12 agreement
/// with the scalar path by four orders of magnitude.
const PERM_TOLERANCE: f64 = 1e-12;

impl SignedPerm {
    /// `r` as a signed permutation, if it is one.
    fn of(r: &[[f64; 3]; 3]) -> Option<SignedPerm> {
        let mut src = [0u8; 3];
        let mut neg = [false; 3];
        let mut used = [false; 3];
        for i in 0..3 {
            // (R0ᵀ u)_i = Σ_j R0[j][i] u_j: one entry of column i is ±1, the others 0.
            let mut found = None;
            for (j, row) in r.iter().enumerate() {
                let x = row[i];
                if (x.abs() - 1.0).abs() <= PERM_TOLERANCE {
                    if found.is_some() {
                        return None;
                    }
                    found = Some((j, x < 0.0));
                } else if x.abs() > PERM_TOLERANCE {
                    return None;
                }
            }
            let (j, n) = found?;
            if used[j] {
                return None;
            }
            used[j] = true;
            src[i] = j as u8;
            neg[i] = n;
        }
        Some(SignedPerm { src, neg })
    }

    /// `R0ᵀ u`.
    #[inline(always)]
    fn apply_t(&self, u: V3) -> V3 {
        let pick = |i: usize| {
            let v = match self.src[i] {
                0 => u.x,
                1 => u.y,
                _ => u.z,
            };
            if self.neg[i] { -v } else { v }
        };
        V3 {
            x: pick(0),
            y: pick(1),
            z: pick(2),
        }
    }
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
    /// The first link's share of it, for the first joint's angle; `None` for a chain of no
    /// joints.
    first: Option<FirstLink>,
}

/// The first joint moves its link from the base at rest (`ω = v = ω̇ = 0`, `v̇ = −g`), so
/// the link's velocity is `k q̇`, its angular acceleration `k q̈` (`k q̇ × k q̇ = 0`), its linear
/// velocity 0, and its linear acceleration `Rᵀ(−g)` with `R = R0 Rk(q)`. With `u = R0ᵀ(−g)`,
/// `Rk(q)ᵀ u = cos q (u − (k·u) k) + sin q (u × k) + (k·u) k` (Rodrigues, transposed):
/// three fused multiply-adds per component instead of a joint's whole transform.
#[derive(Debug, Clone, Copy)]
struct FirstLink {
    /// `u − (k·u) k` (m/s²).
    cos: [f64; 3],
    /// `u × k` (m/s²).
    sin: [f64; 3],
    /// `(k·u) k` (m/s²).
    fixed: [f64; 3],
}

impl FirstLink {
    fn of(joint: &JointModel, minus_g: &[f64; 3]) -> FirstLink {
        let r = Matrix3::from_fn(|i, j| joint.r0[i][j]);
        let k = Vector3::from(joint.axis);
        let u = r.transpose() * Vector3::from(*minus_g);
        let ku = k.dot(&u);
        FirstLink {
            cos: arr3(&(u - ku * k)),
            sin: arr3(&u.cross(&k)),
            fixed: arr3(&(ku * k)),
        }
    }

    /// The first link's `(ω, v, ω̇, v̇ − g)` in its own coordinates.
    #[inline(always)]
    fn motion(&self, j: &JointModel, sn: f64x4, cs: f64x4, dq: f64x4, ddq: f64x4) -> [V3; 4] {
        let k = |i: usize| s(j.axis[i]);
        let g = |i: usize| cs.mul_add(s(self.cos[i]), sn.mul_add(s(self.sin[i]), s(self.fixed[i])));
        [
            V3 {
                x: k(0) * dq,
                y: k(1) * dq,
                z: k(2) * dq,
            },
            V3::ZERO,
            V3 {
                x: k(0) * ddq,
                y: k(1) * ddq,
                z: k(2) * ddq,
            },
            V3 {
                x: g(0),
                y: g(1),
                z: g(2),
            },
        ]
    }
}

/// Joint positions, velocities and accelerations of one sample (rad, rad/s, rad/s²), each
/// at least the chain's joints long (extra entries are ignored).
pub type SampleRef<'a> = (&'a [f64], &'a [f64], &'a [f64]);

impl BatchPredictor {
    /// The batch layout of `chain` holding `object`; an error for a chain of more than
    /// [`crate::robot::DOF`] joints.
    pub fn new(chain: &Chain, object: &GraspedObject) -> Result<Self, ChainError> {
        if chain.dof() > MAX_JOINTS {
            return Err(ChainError::DofMismatch {
                expected: MAX_JOINTS,
                found: chain.dof(),
            });
        }
        let joints: Vec<JointModel> = chain
            .joints()
            .iter()
            .map(|j| {
                let a = j.axis.into_inner();
                let r0 = mat3(j.origin.rotation.matrix());
                JointModel {
                    r0,
                    frame0: Frame0::of(&r0),
                    p0: arr3(&j.origin.translation.vector),
                    axis: arr3(&a),
                    z_axis: a.x == 0.0 && a.y == 0.0 && a.z == 1.0,
                }
            })
            .collect();
        let l_t_b = chain.tip() * object.mount;
        let e = Transform::from_pose(&l_t_b);
        let minus_g = arr3(&(-object.gravity));
        Ok(Self {
            first: joints.first().map(|j| FirstLink::of(j, &minus_g)),
            joints,
            e_bl: mat3(&e.rot),
            p_lb: arr3(&l_t_b.translation.vector),
            mass: object.inertia.mass,
            com: arr3(&object.inertia.com),
            rot_com: mat3(&object.inertia.rot_com),
            minus_g,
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
        // The four lanes' joint slots, read in place (or padded), and joint `i`'s q, q̇, q̈
        // of the four lanes side by side.
        let mut pad = [[[0.0; MAX_JOINTS]; LANES]; 3];
        let [pq, pdq, pddq] = &mut pad;
        let qs = joint_slots(samples.map(|s| s.0), pq);
        let dqs = joint_slots(samples.map(|s| s.1), pdq);
        let ddqs = joint_slots(samples.map(|s| s.2), pddq);
        let lane = |x: &[&[f64; MAX_JOINTS]; LANES], i: usize| -> f64x4 {
            f64x4::new(x.map(|v| v.get(i).copied().unwrap_or(0.0)))
        };
        let mut joints = (0..MAX_JOINTS)
            .zip(&self.joints)
            .map(|(i, j)| (j, lane(&qs, i), lane(&dqs, i), lane(&ddqs, i)));
        // Each link's velocity and acceleration (minus gravity's) in its own coordinates:
        // angular, linear. The base: at rest, accelerating at −g.
        let (mut w, mut v, mut dw) = (V3::ZERO, V3::ZERO, V3::ZERO);
        let mut dv = V3 {
            x: s(self.minus_g[0]),
            y: s(self.minus_g[1]),
            z: s(self.minus_g[2]),
        };
        if let Some(first) = &self.first
            && let Some((j, q, dq, ddq)) = joints.next()
        {
            let (sn, cs) = sin_cos4(q);
            [w, v, dw, dv] = first.motion(j, sn, cs, dq, ddq);
        }
        for (j, qi, dqi, ddqi) in joints {
            let (sn, cs) = sin_cos4(qi);
            let link = (w, v, dw, dv);
            (w, v, dw, dv) = match (j.z_axis, j.frame0) {
                (true, Frame0::Identity) => z_joint(link, &j.p0, sn, cs, dqi, ddqi, |u| u),
                (true, Frame0::RxPlus90) => z_joint(link, &j.p0, sn, cs, dqi, ddqi, |u| V3 {
                    x: u.x,
                    y: u.z,
                    z: -u.y,
                }),
                (true, Frame0::RxMinus90) => z_joint(link, &j.p0, sn, cs, dqi, ddqi, |u| V3 {
                    x: u.x,
                    y: -u.z,
                    z: u.y,
                }),
                (true, Frame0::Rx180) => z_joint(link, &j.p0, sn, cs, dqi, ddqi, |u| V3 {
                    x: u.x,
                    y: -u.y,
                    z: -u.z,
                }),
                (true, Frame0::Perm(p)) => {
                    z_joint(link, &j.p0, sn, cs, dqi, ddqi, |u| p.apply_t(u))
                }
                _ => general_joint(j, link, sn, cs, dqi, ddqi),
            };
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

/// Each lane's joint slots: a lane of at least [`MAX_JOINTS`] values (as the guard's ring
/// holds them) read in place, a shorter one copied into its `pad` and padded with 0.
#[inline(always)]
fn joint_slots<'a>(
    x: [&'a [f64]; LANES],
    pad: &'a mut [[f64; MAX_JOINTS]; LANES],
) -> [&'a [f64; MAX_JOINTS]; LANES] {
    let slots = |v: &'a [f64], p: &'a mut [f64; MAX_JOINTS]| -> &'a [f64; MAX_JOINTS] {
        match v.first_chunk::<MAX_JOINTS>() {
            Some(a) => a,
            None => {
                for (p, v) in p.iter_mut().zip(v) {
                    *p = *v;
                }
                p
            }
        }
    };
    let [p0, p1, p2, p3] = pad;
    let [x0, x1, x2, x3] = x;
    [slots(x0, p0), slots(x1, p1), slots(x2, p2), slots(x3, p3)]
}

/// One joint of any axis and frame: the link's `(ω, v, ω̇, v̇ − g)` from its parent's, with
/// the joint's rotation `R = R0 · Rk(q)` built in full (`Rz(q)` directly for an axis `z`,
/// Rodrigues for any other).
#[inline(always)]
fn general_joint(
    j: &JointModel,
    (w, v, dw, dv): (V3, V3, V3, V3),
    sn: f64x4,
    cs: f64x4,
    dqi: f64x4,
    ddqi: f64x4,
) -> (V3, V3, V3, V3) {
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
                let kk = k.get(a).copied().unwrap_or(0.0) * k.get(b).copied().unwrap_or(0.0);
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
            r.tr_mul_v(sub_const_cross(lin, &j.p0, ang)),
        )
    };
    let (w1, v1) = t(w, v);
    let (dw1, dv1) = t(dw, dv);
    let w = w1.add_scaled_const(&j.axis, dqi);
    // a_i = X a_{i−1} + S q̈ + v_i × S q̇.
    let sdq = V3 {
        x: s(j.axis[0]) * dqi,
        y: s(j.axis[1]) * dqi,
        z: s(j.axis[2]) * dqi,
    };
    let dw = dw1.add_scaled_const(&j.axis, ddqi).add(w.cross(sdq));
    let dv = dv1.add(v1.cross(sdq));
    (w, v1, dw, dv)
}

/// One joint about `z` whose frame at `q = 0` is a signed permutation of its parent's:
/// the link's `(ω, v, ω̇, v̇ − g)` from its parent's, with `r0t` applying `R0ᵀ`. `Rᵀ u =
/// Rz(q)ᵀ (R0ᵀ u)` is then a reordering and four multiplications, and the joint's motion
/// `z q̇` enters as `u × z q̇ = (u_y q̇, −u_x q̇, 0)`.
#[inline(always)]
fn z_joint(
    (w, v, dw, dv): (V3, V3, V3, V3),
    p0: &[f64; 3],
    sn: f64x4,
    cs: f64x4,
    dq: f64x4,
    ddq: f64x4,
    r0t: impl Fn(V3) -> V3,
) -> (V3, V3, V3, V3) {
    let rzt = |u: V3| V3 {
        x: cs.mul_add(u.x, sn * u.y),
        y: cs.mul_sub(u.y, sn * u.x),
        z: u.z,
    };
    // X = [E 0; −E r× E] with E = Rᵀ, r = p0: (Rᵀ ω, Rᵀ (v − p0 × ω)).
    let t =
        |ang: V3, lin: V3| -> (V3, V3) { (rzt(r0t(ang)), rzt(r0t(sub_const_cross(lin, p0, ang)))) };
    let (w1, v1) = t(w, v);
    let (dw1, dv1) = t(dw, dv);
    // v_i = X v_{i−1} + z q̇; a_i = X a_{i−1} + z q̈ + v_i × z q̇.
    let w = V3 { z: w1.z + dq, ..w1 };
    let dw = V3 {
        x: w.y.mul_add(dq, dw1.x),
        y: w.x.mul_neg_add(dq, dw1.y),
        z: dw1.z + ddq,
    };
    let dv = V3 {
        x: v1.y.mul_add(dq, dv1.x),
        y: v1.x.mul_neg_add(dq, dv1.y),
        z: dv1.z,
    };
    (w, v1, dw, dv)
}

#[cfg(test)]
mod tests;
