//! Exact margins of a horizon's wrenches with most of the GSFS's rows skipped
//! ([`MarginScan`], [`Gsfs::margins4_scan`]).

use super::{Gsfs, GsfsKind, Row6, RowBlock};
use crate::spatial::Force;

/// Row blocks (four rows each) kept as candidates. Measured in `full_recheck_1024` on this
/// project's AMD EPYC VM: 2, 3 and 4 blocks had 2.3, 2.1 and 1.6 % of the wrenches of Task
/// 1's corrected motion evaluated in full; 2 and 3 were equally fast, 4 slower.
const CANDIDATE_BLOCKS: usize = 2;

/// Rows kept as candidates: the largest values at the reference.
const CANDIDATES: usize = 4 * CANDIDATE_BLOCKS;

/// The slack of the skip test, relative to the magnitudes involved (N): a million times the
/// rounding error of a six-term fused chain, so the test never trusts a bound that rounding
/// could break, and still far below any difference between rows that matters.
const SLACK: f64 = 1e-10;

/// The state of an exact margin scan along a sequence of wrenches.
///
/// Consecutive samples of a trajectory need nearly the same wrench, and the rows that come
/// nearest to it change rarely. A scan keeps, from one wrench it evaluated in full (the
/// reference `x_r`), the eight rows with the largest values there and the largest value `ρ`
/// among all the others. For rows `a_k` of norm at most `A`,
/// `a_k·x − b_k ≤ (a_k·x_r − b_k) + A·‖x − x_r‖`, so no other row can exceed
/// `ρ + A·‖x − x_r‖` at a wrench `x` (all in the scaled wrench space, normalised for a cone).
/// Where the eight rows' maximum is above that bound, with a slack of 1e-10 of the
/// magnitudes involved (a million times the rounding of either side), it is the maximum over
/// all rows; otherwise `x` is evaluated in full and becomes the reference. Each row's value
/// is computed with the same chain of fused multiply-adds as [`Gsfs::margins4`]'s, so the
/// margins are the same bit for bit; only the work differs.
///
/// Kept by the caller (one per
/// sequence: the guard keeps one for its outputs and one for its inputs) and passed to
/// [`Gsfs::margins4_scan`]. Made by [`Gsfs::margin_scan`], which allocates its one buffer (a
/// value per row); using it allocates nothing. A scan used with a GSFS other than the one it
/// was made for starts afresh (or, where its buffer is too short, falls back to
/// [`Gsfs::margins4`]), so the margins are right whatever it is given.
#[derive(Debug, Clone)]
pub struct MarginScan {
    /// The id of the GSFS the reference belongs to; 0 before the first full evaluation.
    gsfs: u64,
    /// The candidates' rows, in the layout of [`Gsfs::margins4`]'s blocks.
    cand: [RowBlock; CANDIDATE_BLOCKS],
    /// Their indices among the GSFS's rows (`usize::MAX` for a slot with no row).
    cand_rows: [usize; CANDIDATES],
    /// The reference wrench (scaled, and normalised for a cone), as the rows act on it.
    reference: Row6,
    /// The largest value at the reference of a row that is not a candidate; `−∞` when every
    /// row is one, `+∞` when there is no reference yet.
    rest: f64,
    /// The reference's 1-norm.
    reference_l1: f64,
    /// Scratch: every row's value at a wrench evaluated in full (padding rows included; the
    /// last candidates' rows are marked `−∞` once they are in the new list).
    values: Vec<f64>,
    /// Wrenches scanned, and of those evaluated in full.
    scanned: u64,
    full: u64,
}

impl MarginScan {
    /// Wrenches this scan has given a margin for (prepared ones: non-finite wrenches and a
    /// cone's apex have fixed margins and are not counted).
    pub fn scanned(&self) -> u64 {
        self.scanned
    }

    /// Of those, the wrenches evaluated over every row (each became the reference).
    pub fn full_evaluations(&self) -> u64 {
        self.full
    }

    /// Forgets the reference: the next wrench is evaluated in full. The counters stay.
    pub fn reset(&mut self) {
        self.gsfs = 0;
        self.rest = f64::INFINITY;
    }
}

impl Gsfs {
    /// A new [`MarginScan`] for this GSFS, with no reference yet. Allocates one buffer (8
    /// bytes per row); call at start-up.
    pub fn margin_scan(&self) -> MarginScan {
        MarginScan {
            gsfs: 0,
            cand: [RowBlock([[0.0; 4]; 7]); CANDIDATE_BLOCKS],
            cand_rows: [usize::MAX; CANDIDATES],
            reference: [0.0; 6],
            reference_l1: 0.0,
            rest: f64::INFINITY,
            values: vec![f64::NEG_INFINITY; 4 * self.blocks.len()],
            scanned: 0,
            full: 0,
        }
    }

    /// The margins of four wrenches (N, or dimensionless for a cone; frames as
    /// [`Gsfs::margin`]), the same bit for bit as [`Gsfs::margins4`], with the rows that
    /// cannot bind skipped: for wrenches that follow one another along a trajectory most
    /// cost eight rows instead of all of them (the bound is in [`MarginScan`]'s description). The
    /// wrenches are scanned in order and each may become `scan`'s reference. Allocation-free.
    pub fn margins4_scan(&self, ws: &[Force; 4], scan: &mut MarginScan) -> [f64; 4] {
        if scan.values.len() < 4 * self.blocks.len() {
            return self.margins4(ws);
        }
        if scan.gsfs != self.id.0 {
            scan.gsfs = self.id.0;
            scan.rest = f64::INFINITY;
        }
        // `Gsfs::prepare` spelled out, one loop per kind: through its `Result` (built in
        // memory, read back in wider loads) the wrench stalled store forwarding, and with one
        // loop for both kinds a polytope would pay for a cone's square root and divisions.
        let mut out = [0.0; 4];
        match self.kind {
            GsfsKind::Polytope => {
                for (o, w) in out.iter_mut().zip(ws) {
                    let x = self.scale(w);
                    *o = if x.iter().all(|v| v.is_finite()) {
                        let m = self.max_rows_scan(&x, scan);
                        self.finish1(&x, m)
                    } else {
                        f64::INFINITY
                    };
                }
            }
            GsfsKind::Cone => {
                // The four wrenches' divisions and square roots side by side, not a chain
                // of their latencies per wrench.
                let (xs, norm) = self.normalise4(ws);
                for ((o, x), n) in out.iter_mut().zip(&xs).zip(norm) {
                    // The apex first: its normalised values are 0/0. A zero norm means a
                    // finite wrench, so the order of the two tests is `prepare`'s.
                    *o = if n == 0.0 {
                        0.0
                    } else if !x.iter().all(|v| v.is_finite()) {
                        f64::INFINITY
                    } else {
                        let m = self.max_rows_scan(x, scan);
                        self.finish1(x, m)
                    };
                }
            }
        }
        out
    }

    /// The four wrenches as [`Gsfs::prepare`] gives them for a cone, computed lane by lane
    /// (one wrench per lane): scaled ([`Gsfs::scale`]) and divided by their norm; with each
    /// scaled wrench's norm. Division and square root are correctly rounded in every lane and
    /// the squares are summed in `dot`'s order, so each wrench is the scalar preparation bit
    /// for bit. For a non-finite wrench or the apex the values are not used (their margins
    /// are fixed). Away from the apex a normalised wrench is finite exactly when the scaled
    /// one is: a finite scaled wrench divided by its (non-zero, possibly overflowed) norm
    /// stays finite, and a non-finite one makes the norm non-finite and the quotient NaN.
    #[inline]
    fn normalise4(&self, ws: &[Force; 4]) -> ([Row6; 4], [f64; 4]) {
        use wide::f64x4;
        let [w0, w1, w2, w3] = ws;
        let lanes = |f: fn(&Force) -> f64| f64x4::new([f(w0), f(w1), f(w2), f(w3)]);
        let s = f64x4::splat(self.torque_scale);
        let x = [
            lanes(|w| w.angular.x) / s,
            lanes(|w| w.angular.y) / s,
            lanes(|w| w.angular.z) / s,
            lanes(|w| w.linear.x),
            lanes(|w| w.linear.y),
            lanes(|w| w.linear.z),
        ];
        let [x0, x1, x2, x3, x4, x5] = x;
        let norm = (x0 * x0 + x1 * x1 + x2 * x2 + x3 * x3 + x4 * x4 + x5 * x5).sqrt();
        let c = x.map(|v| (v / norm).to_array());
        let row = |l: usize| -> Row6 { std::array::from_fn(|j| c[j][l]) };
        ([row(0), row(1), row(2), row(3)], norm.to_array())
    }

    /// `max_k (a_k·x − b_k)` of a prepared wrench through `scan`.
    #[inline]
    fn max_rows_scan(&self, x: &Row6, scan: &mut MarginScan) -> f64 {
        scan.scanned += 1;
        let best = max_affine_fused1(&scan.cand, x);
        if self.candidates_bind(x, best, scan) {
            best
        } else {
            self.evaluate_in_full(x, scan)
        }
    }

    /// True when no row outside the candidates can reach `best` at `x`: the bound in the
    /// module's description, `ρ + A·‖x − x_r‖ < best`, with [`SLACK`] times a bound of the
    /// magnitudes (1-norms, which are at least the Euclidean ones), compared squared.
    #[inline]
    fn candidates_bind(&self, x: &Row6, best: f64, scan: &MarginScan) -> bool {
        if scan.rest == f64::NEG_INFINITY {
            return true;
        }
        let (mut d2, mut l1) = (0.0, 0.0);
        for (xj, rj) in x.iter().zip(&scan.reference) {
            let d = xj - rj;
            d2 += d * d;
            l1 += xj.abs();
        }
        let a = self.row_norm_max;
        let scale = a * (l1 + scan.reference_l1) + self.offset_max + best.abs();
        let gap = best - scan.rest - SLACK * scale;
        gap > 0.0 && a * a * d2 < gap * gap
    }

    /// Every row's value at `x`, with the same fused chain as [`Gsfs::margins4`]; `x` becomes
    /// the reference, with its [`CANDIDATES`] largest rows as candidates. Returns the maximum.
    fn evaluate_in_full(&self, x: &Row6, scan: &mut MarginScan) -> f64 {
        use wide::f64x4;
        scan.full += 1;
        let xs = splat6(x);
        for (RowBlock([b, a0, a1, a2, a3, a4, a5]), out) in
            self.blocks.iter().zip(scan.values.as_chunks_mut::<4>().0)
        {
            let v = f64x4::new(*a0).mul_sub(xs[0], f64x4::new(*b));
            let v = f64x4::new(*a1).mul_add(xs[1], v);
            let v = f64x4::new(*a2).mul_add(xs[2], v);
            let v = f64x4::new(*a3).mul_add(xs[3], v);
            let v = f64x4::new(*a4).mul_add(xs[4], v);
            *out = f64x4::new(*a5).mul_add(xs[5], v).to_array();
        }
        // The CANDIDATES + 1 largest values, in descending order, and their rows. The last
        // reference's candidates go in first: they are most likely still among the largest,
        // so the list's last place is soon high and few of the other rows displace anything
        // (a row in the list is marked in the scratch values so that it goes in once).
        let mut top = [(f64::NEG_INFINITY, usize::MAX); CANDIDATES + 1];
        for &k in &scan.cand_rows {
            if let Some(v) = scan.values.get_mut(k) {
                insert_sorted(&mut top, (*v, k));
                *v = f64::NEG_INFINITY;
            }
        }
        for (k, &v) in scan.values.iter().enumerate() {
            insert_sorted(&mut top, (v, k));
        }
        for (slot, &(_, k)) in top.iter().take(CANDIDATES).enumerate() {
            if let Some(r) = scan.cand_rows.get_mut(slot) {
                *r = k;
            }
            let Some(blk) = scan.cand.get_mut(slot / 4) else {
                continue;
            };
            let src = self.blocks.get(k / 4);
            for (c, col) in blk.0.iter_mut().enumerate() {
                // No row (fewer rows than candidates): one that never binds.
                let none = if c == 0 { f64::INFINITY } else { 0.0 };
                let v = src.and_then(|s| s.0.get(c)).and_then(|s| s.get(k % 4));
                if let Some(x) = col.get_mut(slot % 4) {
                    *x = v.copied().unwrap_or(none);
                }
            }
        }
        scan.reference = *x;
        scan.reference_l1 = x.iter().map(|v| v.abs()).sum();
        scan.rest = top[CANDIDATES].0;
        top[0].0
    }
}

/// Puts `item` (a row's value and index) into the descending list `top` when its value is
/// above the last one's, which then falls off. From the bottom up, since a row that gets in
/// mostly gets in near the bottom; after the entries of equal value already there.
#[inline]
fn insert_sorted(top: &mut [(f64, usize); CANDIDATES + 1], item: (f64, usize)) {
    let mut pos = CANDIDATES;
    if top.get(pos).is_none_or(|last| item.0 <= last.0) {
        return;
    }
    // Each entry above that `item` beats moves one place down.
    while let Some(p) = pos.checked_sub(1) {
        match top.get(p) {
            Some(&above) if above.0 < item.0 => {
                if let Some(t) = top.get_mut(pos) {
                    *t = above;
                }
                pos = p;
            }
            _ => break,
        }
    }
    if let Some(t) = top.get_mut(pos) {
        *t = item;
    }
}

/// `max_k (a_k·x − b_k)` over the rows of `blocks` with the fused chain of
/// [`Gsfs::margins4`]'s kernels (so each row's value is theirs bit for bit). `−∞` for none.
#[inline]
fn max_affine_fused1(blocks: &[RowBlock], x: &Row6) -> f64 {
    use wide::f64x4;
    let xs = x.map(f64x4::splat);
    let mut m = f64x4::splat(f64::NEG_INFINITY);
    for RowBlock([b, a0, a1, a2, a3, a4, a5]) in blocks {
        let v = f64x4::new(*a0).mul_sub(xs[0], f64x4::new(*b));
        let v = f64x4::new(*a1).mul_add(xs[1], v);
        let v = f64x4::new(*a2).mul_add(xs[2], v);
        let v = f64x4::new(*a3).mul_add(xs[3], v);
        let v = f64x4::new(*a4).mul_add(xs[4], v);
        m = m.fast_max(f64x4::new(*a5).mul_add(xs[5], v));
    }
    let [l0, l1, l2, l3] = m.to_array();
    l0.max(l1).max(l2.max(l3))
}

/// The six components of `x`, each in all four lanes (written out: `x.map(f64x4::splat)` was
/// compiled as a call).
#[inline(always)]
fn splat6(x: &Row6) -> [wide::f64x4; 6] {
    use wide::f64x4;
    [
        f64x4::splat(x[0]),
        f64x4::splat(x[1]),
        f64x4::splat(x[2]),
        f64x4::splat(x[3]),
        f64x4::splat(x[4]),
        f64x4::splat(x[5]),
    ]
}

#[cfg(test)]
mod tests {
    use super::super::dot;
    use super::*;
    use nalgebra::Vector3;
    use slipguard_test_support::Rng;

    /// A polytope (or cone) of `rows` random unit rows, the origin inside (offsets 0.5–1.5,
    /// or 0 for a cone).
    fn random_gsfs(rows: usize, kind: GsfsKind, rng: &mut Rng) -> Gsfs {
        let a: Vec<Row6> = (0..rows)
            .map(|_| {
                let r: Row6 = std::array::from_fn(|_| rng.uniform(-1.0, 1.0));
                let n = dot(&r, &r).sqrt();
                r.map(|x| x / n)
            })
            .collect();
        let b: Vec<f64> = match kind {
            GsfsKind::Polytope => (0..rows)
                .map(|_| 1.0 + 0.5 * rng.uniform(-1.0, 1.0))
                .collect(),
            GsfsKind::Cone => vec![0.0; rows],
        };
        Gsfs::from_rows(kind, 0.05, &a, &b, &[], &[], 0)
    }

    fn force(x: &[f64; 6]) -> Force {
        Force::new(
            Vector3::new(x[0], x[1], x[2]),
            Vector3::new(x[3], x[4], x[5]),
        )
    }

    /// Along random walks (small steps, so most wrenches skip rows), with jumps, non-finite
    /// wrenches and a cone's apex among them, for row counts below, at and above the
    /// candidates' number: the scanned margins are [`Gsfs::margins4`]'s bit for bit, and on
    /// the walks most wrenches are not evaluated in full.
    #[test]
    fn scanned_margins_equal_the_full_margins_bit_for_bit() {
        let mut rng = Rng::new(11);
        for kind in [GsfsKind::Polytope, GsfsKind::Cone] {
            for rows in [1, 5, 8, 9, 37, 108, 300] {
                let g = random_gsfs(rows, kind, &mut rng);
                let mut scan = g.margin_scan();
                let mut x = [0.0; 6];
                for i in 0..4000 {
                    let ws: [Force; 4] = std::array::from_fn(|_| {
                        for v in &mut x {
                            *v += 0.002 * rng.uniform(-1.0, 1.0);
                        }
                        force(&x)
                    });
                    let mut ws = ws;
                    if i % 97 == 13 {
                        // A jump to somewhere else entirely.
                        x = std::array::from_fn(|_| 2.0 * rng.uniform(-1.0, 1.0));
                        ws[2] = force(&x);
                    }
                    if i % 131 == 7 {
                        ws[1] = force(&[f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0]);
                        ws[3] = force(&[0.0; 6]);
                    }
                    let want = g.margins4(&ws);
                    let got = g.margins4_scan(&ws, &mut scan);
                    for (w, m) in want.iter().zip(got) {
                        assert!(
                            w.to_bits() == m.to_bits() || (w.is_nan() && m.is_nan()),
                            "{kind:?}, {rows} rows, pass {i}: {m} against {w}"
                        );
                    }
                }
                let frac = scan.full_evaluations() as f64 / scan.scanned() as f64;
                assert!(scan.scanned() > 15_000, "{}", scan.scanned());
                if rows > CANDIDATES && kind == GsfsKind::Polytope {
                    assert!(frac < 0.5, "{rows} rows: {frac} evaluated in full");
                }
            }
        }
    }

    /// A scan made for one GSFS and used with another: the right margins, from a fresh
    /// reference (or, with a buffer too short for the other's rows, without the scan).
    #[test]
    fn a_scan_used_with_another_gsfs_gives_that_gsfs_margins() {
        let mut rng = Rng::new(3);
        let small = random_gsfs(20, GsfsKind::Polytope, &mut rng);
        let big = random_gsfs(200, GsfsKind::Polytope, &mut rng);
        let other = random_gsfs(20, GsfsKind::Polytope, &mut rng);
        let mut scan = small.margin_scan();
        let ws: [Force; 4] = std::array::from_fn(|l| force(&[0.1 * l as f64; 6]));
        for g in [&small, &other, &big, &small, &other] {
            for _ in 0..3 {
                assert_eq!(g.margins4_scan(&ws, &mut scan), g.margins4(&ws));
            }
        }
        // A clone holds the same rows: it keeps the reference.
        let clone = small.clone();
        assert_eq!(clone.margins4_scan(&ws, &mut scan), small.margins4(&ws));
        scan.reset();
        assert_eq!(small.margins4_scan(&ws, &mut scan), small.margins4(&ws));
    }
}
