//! The margin kernels: the H-representation's rows in aligned blocks, and the row maxima
//! over them — scalar, 4-wide (AVX2/FMA by autovectorisation) and 8-wide (AVX-512).

use super::*;

/// Four rows of the H-representation side by side: `[b, a_0, …, a_5]`, each four rows wide,
/// 32-byte aligned for 4-wide loads.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C, align(32))]
pub(super) struct RowBlock(pub(super) [[f64; 4]; 7]);

/// The fewest inequality rows for which [`Gsfs::margins4`] takes eight rows per instruction
/// (AVX-512) where the CPU has it. Below, the 4-wide path is faster in the guard's full
/// re-check, because on Intel server cores 512-bit multiply-adds lower the clock for the code
/// around them too: measured on this project's Ice Lake-class Xeon VM (`full_recheck_1024`,
/// four A/B runs each), 108 rows took 101–110 µs 4-wide and 119–184 µs 8-wide, 534 rows
/// 253–423 µs 4-wide and 181–280 µs 8-wide.
pub(super) const WIDE8_MIN_ROWS: usize = 256;

/// Eight rows of the H-representation side by side, `[b, a_0, …, a_5]`, 64-byte aligned for
/// 8-wide (AVX-512) loads.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C, align(64))]
pub(super) struct RowBlock8(pub(super) [[f64; 8]; 7]);

/// `N` rows (offsets and coefficients) per block, columns `[b, a_0, …, a_5]`; a block's rows
/// past the end never bind (coefficients 0, offset +∞).
pub(super) fn row_blocks<const N: usize>(a: &[Row6], b: &[f64]) -> Vec<[[f64; N]; 7]> {
    a.chunks(N)
        .zip(b.chunks(N))
        .map(|(rows, offs)| {
            let mut blk = [[0.0; N]; 7];
            blk[0] = [f64::INFINITY; N];
            for (l, (row, off)) in rows.iter().zip(offs).enumerate() {
                for (c, v) in blk.iter_mut().zip(std::iter::once(off).chain(row)) {
                    if let Some(x) = c.get_mut(l) {
                        *x = *v;
                    }
                }
            }
            blk
        })
        .collect()
}

/// [`max_affine`] of two wrenches with fused multiply-adds on 4-wide lanes of facets
/// ([`wide::f64x4`]) over the row blocks: `max_k (a_k·w − b_k)` for `w = x` and `w = y`, each
/// block one chain of six fused multiply-adds per wrench on aligned loads shared by both
/// (twelve splatted components and two running maxima fill the sixteen AVX registers, and
/// the multiply-adds, not the loads, bound the pass). A wrench's value does not depend on
/// the other's. `−∞` for no rows.
#[inline]
pub(super) fn max_affine_fused2(blocks: &[RowBlock], x: &Row6, y: &Row6) -> [f64; 2] {
    use wide::f64x4;
    let [x0, x1, x2, x3, x4, x5] = x.map(f64x4::splat);
    let [y0, y1, y2, y3, y4, y5] = y.map(f64x4::splat);
    let (mut mx, mut my) = (
        f64x4::splat(f64::NEG_INFINITY),
        f64x4::splat(f64::NEG_INFINITY),
    );
    for RowBlock([b, a0, a1, a2, a3, a4, a5]) in blocks {
        let (b, a0, a1, a2, a3, a4, a5) = (
            f64x4::new(*b),
            f64x4::new(*a0),
            f64x4::new(*a1),
            f64x4::new(*a2),
            f64x4::new(*a3),
            f64x4::new(*a4),
            f64x4::new(*a5),
        );
        let vx = a0.mul_sub(x0, b);
        let vy = a0.mul_sub(y0, b);
        let vx = a1.mul_add(x1, vx);
        let vy = a1.mul_add(y1, vy);
        let vx = a2.mul_add(x2, vx);
        let vy = a2.mul_add(y2, vy);
        let vx = a3.mul_add(x3, vx);
        let vy = a3.mul_add(y3, vy);
        let vx = a4.mul_add(x4, vx);
        let vy = a4.mul_add(y4, vy);
        mx = mx.fast_max(a5.mul_add(x5, vx));
        my = my.fast_max(a5.mul_add(y5, vy));
    }
    let lane_max = |v: f64x4| {
        let [l0, l1, l2, l3] = v.to_array();
        l0.max(l1).max(l2.max(l3))
    };
    [lane_max(mx), lane_max(my)]
}

/// The AVX-512 kernel of [`Gsfs::margins4`], compiled for AVX-512F whatever the build's
/// target and called only where the CPU has it.
#[cfg(target_arch = "x86_64")]
pub(super) mod avx512 {
    use super::{Row6, RowBlock8};
    use std::arch::x86_64::{
        __m512d, _mm512_fmadd_pd, _mm512_fmsub_pd, _mm512_load_pd, _mm512_max_pd,
        _mm512_reduce_max_pd, _mm512_set1_pd,
    };

    /// `max_k (a_k·x − b_k)` of four wrenches over eight rows per instruction: per row the
    /// same chain as [`super::max_affine_fused2`] (`a_0 x_0 − b`, then `+ a_j x_j` fused), so
    /// each row's value is the same bit for bit, and the running maximum takes the row's value
    /// as the AVX2 path does. Four wrenches per pass: 24 broadcast components, four maxima and
    /// four chains fill the 32 registers, and each block is loaded once for all four.
    ///
    /// # Safety
    /// The CPU must support AVX-512F.
    #[target_feature(enable = "avx512f")]
    pub(in crate::grasp::gsfs) unsafe fn max_affine_fused4(
        blocks: &[RowBlock8],
        x: &[Row6; 4],
    ) -> [f64; 4] {
        let splat = |w: &Row6| w.map(|c| _mm512_set1_pd(c));
        let xs = x.each_ref().map(splat);
        let mut m = [_mm512_set1_pd(f64::NEG_INFINITY); 4];
        for blk in blocks {
            // SAFETY: each column is eight f64 in a 64-byte-aligned block (`RowBlock8` is
            // `repr(C, align(64))` and a column is 64 bytes), as the aligned load needs.
            let col: [__m512d; 7] = blk
                .0
                .each_ref()
                .map(|c| unsafe { _mm512_load_pd(c.as_ptr()) });
            let [b, a0, a1, a2, a3, a4, a5] = col;
            for (mw, xw) in m.iter_mut().zip(&xs) {
                let [x0, x1, x2, x3, x4, x5] = *xw;
                let v = _mm512_fmsub_pd(a0, x0, b);
                let v = _mm512_fmadd_pd(a1, x1, v);
                let v = _mm512_fmadd_pd(a2, x2, v);
                let v = _mm512_fmadd_pd(a3, x3, v);
                let v = _mm512_fmadd_pd(a4, x4, v);
                *mw = _mm512_max_pd(*mw, _mm512_fmadd_pd(a5, x5, v));
            }
        }
        m.map(|v| _mm512_reduce_max_pd(v))
    }
}

/// `max_k (Σ_j cols[j][k]·w[j] − b[k])` over rows in structure-of-arrays form, in blocks of
/// four independent lanes (no loop-carried dependency, so the compiler can vectorise), with
/// no indexing that could panic. `−∞` for no rows.
#[inline]
pub(super) fn max_affine(cols: &[Vec<f64>; 6], b: &[f64], w: &Row6) -> f64 {
    let [c0, c1, c2, c3, c4, c5] = cols;
    let (b4, bt) = b.as_chunks::<4>();
    let blocks = b4
        .iter()
        .zip(c0.as_chunks::<4>().0)
        .zip(c1.as_chunks::<4>().0)
        .zip(c2.as_chunks::<4>().0)
        .zip(c3.as_chunks::<4>().0)
        .zip(c4.as_chunks::<4>().0)
        .zip(c5.as_chunks::<4>().0);
    let mut lanes = [f64::NEG_INFINITY; 4];
    for ((((((bb, a0), a1), a2), a3), a4), a5) in blocks {
        for l in 0..4 {
            let v = a0[l] * w[0]
                + a1[l] * w[1]
                + a2[l] * w[2]
                + a3[l] * w[3]
                + a4[l] * w[4]
                + a5[l] * w[5]
                - bb[l];
            lanes[l] = if v > lanes[l] { v } else { lanes[l] };
        }
    }
    let mut m = lanes[0].max(lanes[1]).max(lanes[2].max(lanes[3]));
    let tail = bt.len();
    let tails = [c0, c1, c2, c3, c4, c5].map(|c| &c[c.len().saturating_sub(tail)..]);
    for (i, &bi) in bt.iter().enumerate() {
        let mut v = -bi;
        for (t, wj) in tails.iter().zip(w) {
            v += t.get(i).copied().unwrap_or(0.0) * wj;
        }
        m = m.max(v);
    }
    m
}

/// A cone's wrench on the unit sphere (`Err(0)` at the apex). Never inlined: inlined, the
/// compiler computed its square root and six divisions for every polytope's wrench too and
/// kept the polytope's result (a branch turned into a select); on this project's AMD EPYC
/// (Zen 1) VM those instructions and the stall after them took about 45 % of the profile's
/// samples in a polytope's margins (`full_recheck_1024`, 534 facets).
#[inline(never)]
pub(super) fn normalise_cone(w: Row6) -> Result<Row6, f64> {
    let n = dot(&w, &w).sqrt();
    if n == 0.0 {
        Err(0.0)
    } else {
        Ok(w.map(|x| x / n))
    }
}
