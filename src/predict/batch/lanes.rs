//! Four-lane arithmetic: 3-vectors and 3×3 matrices of `f64x4`, and a four-lane sine and
//! cosine (fdlibm's kernels, the same to the last bit as the scalar path's).

use super::*;

/// A 3-vector, one sample per lane.
#[derive(Clone, Copy)]
pub(super) struct V3 {
    pub(super) x: f64x4,
    pub(super) y: f64x4,
    pub(super) z: f64x4,
}

/// A 3×3 matrix `m[row][col]`, one sample per lane.
#[derive(Clone, Copy)]
pub(super) struct M3 {
    pub(super) m: [[f64x4; 3]; 3],
}

#[inline(always)]
pub(super) fn s(x: f64) -> f64x4 {
    f64x4::splat(x)
}

impl V3 {
    pub(super) const ZERO: V3 = V3 {
        x: f64x4::ZERO,
        y: f64x4::ZERO,
        z: f64x4::ZERO,
    };

    #[inline(always)]
    pub(super) fn cross(self, o: V3) -> V3 {
        V3 {
            x: self.y.mul_sub(o.z, self.z * o.y),
            y: self.z.mul_sub(o.x, self.x * o.z),
            z: self.x.mul_sub(o.y, self.y * o.x),
        }
    }

    #[inline(always)]
    pub(super) fn add(self, o: V3) -> V3 {
        V3 {
            x: self.x + o.x,
            y: self.y + o.y,
            z: self.z + o.z,
        }
    }

    #[inline(always)]
    pub(super) fn sub(self, o: V3) -> V3 {
        V3 {
            x: self.x - o.x,
            y: self.y - o.y,
            z: self.z - o.z,
        }
    }

    #[inline(always)]
    pub(super) fn scale(self, k: f64x4) -> V3 {
        V3 {
            x: self.x * k,
            y: self.y * k,
            z: self.z * k,
        }
    }

    /// `self + k·c` for a constant vector `c`.
    #[inline(always)]
    pub(super) fn add_scaled_const(self, c: &[f64; 3], k: f64x4) -> V3 {
        V3 {
            x: k.mul_add(s(c[0]), self.x),
            y: k.mul_add(s(c[1]), self.y),
            z: k.mul_add(s(c[2]), self.z),
        }
    }

    /// `c × self` for a constant vector `c`.
    #[inline(always)]
    pub(super) fn const_cross(c: &[f64; 3], v: V3) -> V3 {
        V3 {
            x: s(c[1]).mul_sub(v.z, s(c[2]) * v.y),
            y: s(c[2]).mul_sub(v.x, s(c[0]) * v.z),
            z: s(c[0]).mul_sub(v.y, s(c[1]) * v.x),
        }
    }

    /// The four samples' vectors.
    pub(super) fn lanes(&self) -> [Vector3<f64>; LANES] {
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
    pub(super) fn tr_mul_v(&self, v: V3) -> V3 {
        let m = &self.m;
        let c = |j: usize| m[0][j].mul_add(v.x, m[1][j].mul_add(v.y, m[2][j] * v.z));
        V3 {
            x: c(0),
            y: c(1),
            z: c(2),
        }
    }
}

/// `C · v` for a constant matrix `C`.
#[inline(always)]
pub(super) fn const_mat_v(c: &[[f64; 3]; 3], v: V3) -> V3 {
    let r = |row: &[f64; 3]| s(row[0]).mul_add(v.x, s(row[1]).mul_add(v.y, s(row[2]) * v.z));
    let [c0, c1, c2] = c;
    V3 {
        x: r(c0),
        y: r(c1),
        z: r(c2),
    }
}

/// `lin − p × ang` for a constant vector `p`, two fused multiply-adds per component.
#[inline(always)]
pub(super) fn sub_const_cross(lin: V3, p: &[f64; 3], ang: V3) -> V3 {
    V3 {
        x: s(p[2]).mul_add(ang.y, s(p[1]).mul_neg_add(ang.z, lin.x)),
        y: s(p[0]).mul_add(ang.z, s(p[2]).mul_neg_add(ang.x, lin.y)),
        z: s(p[1]).mul_add(ang.x, s(p[0]).mul_neg_add(ang.y, lin.z)),
    }
}

/// `π/2` in two parts for the reduction (fdlibm's `pio2_1`, 33 significant bits so that
/// `k · PIO2_HI` is exact for `|k| < 2²⁰`, and `pio2_1t`, the rest).
#[allow(clippy::excessive_precision)] // fdlibm's digits, as published
pub(super) const PIO2_HI: f64 = 1.570_796_326_734_125_614_17e0;

#[allow(clippy::excessive_precision)] // fdlibm's digits, as published
pub(super) const PIO2_LO: f64 = 6.077_100_506_506_192_249_32e-11;

/// Adding and subtracting `1.5 · 2⁵²` rounds a double below 2⁵¹ in size to an integer.
pub(super) const ROUND_TO_INT: f64 = 6_755_399_441_055_744.0;

/// fdlibm's `__kernel_sin` coefficients: `sin r ≈ r + r³ (S1 + r² S2 + … + r¹⁰ S6)` on
/// `|r| ≤ π/4`.
#[allow(clippy::excessive_precision)] // fdlibm's digits, as published
pub(super) const SIN: [f64; 6] = [
    -1.666_666_666_666_663_243_48e-1,
    8.333_333_333_322_489_461_24e-3,
    -1.984_126_982_985_794_931_34e-4,
    2.755_731_370_707_006_767_89e-6,
    -2.505_076_025_340_686_341_95e-8,
    1.589_690_995_211_550_102_21e-10,
];

/// fdlibm's `__kernel_cos` coefficients: `cos r ≈ 1 − r²/2 + r⁴ (C1 + r² C2 + … + r¹⁰ C6)`.
#[allow(clippy::excessive_precision)] // fdlibm's digits, as published
pub(super) const COS: [f64; 6] = [
    4.166_666_666_666_660_190_37e-2,
    -1.388_888_888_887_410_957_49e-3,
    2.480_158_728_947_672_941_78e-5,
    -2.755_731_435_139_066_330_35e-7,
    2.087_572_321_298_174_827_90e-9,
    -1.135_964_755_778_819_482_65e-11,
];

/// The sines and cosines of four angles (rad) in one pass: `x = k·π/2 + r` with `|r| ≤ π/4`
/// (Cody–Waite reduction with fused multiply-adds), fdlibm's minimax polynomials for
/// `sin r` and `cos r`, and the quadrant `k mod 4` choosing which is which and their signs.
/// Within a few units in the last place of libm's for the angles a joint takes (the
/// reduction is exact to about 1e-16 rad for `|x| < 10⁵`); a NaN gives NaN. Replaces
/// [`f64x4::sin_cos`], whose reduction converts to integers one lane at a time on AVX2.
#[inline(always)]
pub(super) fn sin_cos4(x: f64x4) -> (f64x4, f64x4) {
    let k = x.mul_add(s(std::f64::consts::FRAC_2_PI), s(ROUND_TO_INT)) - s(ROUND_TO_INT);
    let r = k.mul_neg_add(s(PIO2_HI), x);
    let r = k.mul_neg_add(s(PIO2_LO), r);
    let z = r * r;
    let horner = |c: &[f64; 6]| {
        let mut p = s(c[5]);
        for &ci in c[..5].iter().rev() {
            p = p.mul_add(z, s(ci));
        }
        p
    };
    let sn = (r * z).mul_add(horner(&SIN), r);
    let cs = (z * z).mul_add(horner(&COS), s(0.5).mul_neg_add(z, s(1.0)));
    // The quadrant, 0..3 (exact: k is an integer).
    let quad = s(4.0).mul_neg_add((k * s(0.25)).floor(), k);
    let (one, two, three) = (
        quad.simd_eq(s(1.0)),
        quad.simd_eq(s(2.0)),
        quad.simd_eq(s(3.0)),
    );
    let odd = one | three;
    let (sin, cos) = (odd.bitselect(cs, sn), odd.bitselect(sn, cs));
    let sin_neg = quad.simd_ge(s(2.0));
    let cos_neg = one | two;
    (sin_neg.bitselect(-sin, sin), cos_neg.bitselect(-cos, cos))
}
