//! The margin API: how far a wrench is inside the GSFS (one, four at a time, a slice, smooth),
//! membership, and the safe interval of one component.

use super::*;

impl Gsfs {
    /// The margin of a wrench `w` (in `B`, N·m and N): `max_k (a_k·ŵ − b_k)` on the scaled
    /// wrench `ŵ`, and `|e_j·ŵ − d_j|` for equality rows. ≤ 0 inside, where it is minus the
    /// distance to the nearest facet plane (N); > 0 outside. For a cone it is evaluated on
    /// `ŵ/|ŵ|` (dimensionless; 0 for `ŵ = 0`). A non-finite wrench has margin `+∞` (treated as
    /// a violation); a GSFS with no rows at all (a cone that is the whole space) gives `−∞`.
    /// Allocation-free.
    #[inline]
    pub fn margin(&self, w: &Force) -> f64 {
        self.margin_scaled(&self.scale(w))
    }

    /// [`Gsfs::margin`] of an already scaled wrench.
    #[inline]
    pub fn margin_scaled(&self, w: &ScaledWrench) -> f64 {
        match self.normalise(*w) {
            Ok(x) => self.raw_margin(&x),
            Err(m) => m,
        }
    }

    #[inline]
    pub(super) fn raw_margin(&self, w: &Row6) -> f64 {
        let mut m = max_affine(&self.cols, &self.b, w);
        for (e, d) in self.eq_a.iter().zip(&self.eq_b) {
            m = m.max((dot(e, w) - d).abs());
        }
        m
    }

    /// A smooth upper bound of the margin: `τ ln Σ_k exp((a_k·ŵ − b_k)/τ)` over the rows (and
    /// `±(e_j·ŵ − d_j)` for equality rows), with `ŵ` as in [`Gsfs::margin`]. It exceeds the
    /// margin by at most `τ ln(rows)`, is differentiable everywhere, and so gives a
    /// gradient-based optimiser a useful slope at a corner of the polytope where the hard
    /// maximum switches facets. Allocation-free.
    pub fn smooth_margin(&self, w: &Force, tau: f64) -> f64 {
        let x = match self.prepare(w) {
            Ok(x) => x,
            Err(m) => return m,
        };
        let hard = self.raw_margin(&x);
        if !hard.is_finite() || tau <= 0.0 {
            return hard;
        }
        // Terms below e^-40 of the largest (which is 1) change the sum by less than one part
        // in 10^15 even all together, and are skipped: most facets are far from the maximum.
        let mut sum = 0.0;
        let term = |v: f64| {
            let z = (v - hard) / tau;
            if z > -40.0 { z.exp() } else { 0.0 }
        };
        for (a, b) in self.rows() {
            sum += term(dot(&a, &x) - b);
        }
        for (e, d) in self.eq_a.iter().zip(&self.eq_b) {
            let v = dot(e, &x) - d;
            sum += term(v) + term(-v);
        }
        hard + tau * sum.ln()
    }

    /// True when `w` is inside or on the boundary: `margin(w) ≤ tol` (N, or dimensionless for
    /// a cone). Allocation-free.
    #[inline]
    pub fn contains(&self, w: &Force, tol: f64) -> bool {
        self.margin(w) <= tol
    }

    /// Margins of a batch of wrenches (a horizon), written into `out`; returns how many were
    /// written (the shorter of the two lengths). Same values as [`Gsfs::margin`] per wrench,
    /// computed four wrenches at a time so that each row is loaded once per block and the
    /// four products are independent (vectorisable). Allocation-free.
    pub fn margins(&self, ws: &[Force], out: &mut [f64]) -> usize {
        let n = ws.len().min(out.len());
        let (ws, out) = (&ws[..n], &mut out[..n]);
        let (w4, wt) = ws.as_chunks::<4>();
        let (o4, ot) = out.as_chunks_mut::<4>();
        for (w, o) in w4.iter().zip(o4.iter_mut()) {
            let mut scaled = [[0.0; 6]; 4];
            let mut special = [None; 4];
            for l in 0..4 {
                match self.prepare(&w[l]) {
                    Ok(x) => scaled[l] = x,
                    Err(m) => special[l] = Some(m),
                }
            }
            let mut m = [f64::NEG_INFINITY; 4];
            for ([a0, a1, a2, a3, a4, a5], b) in self.rows() {
                for l in 0..4 {
                    let x = &scaled[l];
                    let v =
                        a0 * x[0] + a1 * x[1] + a2 * x[2] + a3 * x[3] + a4 * x[4] + a5 * x[5] - b;
                    m[l] = if v > m[l] { v } else { m[l] };
                }
            }
            for l in 0..4 {
                let mut v = m[l];
                for (e, d) in self.eq_a.iter().zip(&self.eq_b) {
                    v = v.max((dot(e, &scaled[l]) - d).abs());
                }
                o[l] = special[l].unwrap_or(v);
            }
        }
        for (w, o) in wt.iter().zip(ot.iter_mut()) {
            *o = self.margin(w);
        }
        n
    }

    /// Margins of four wrenches, for the batched prediction path: [`Gsfs::margin`] with the
    /// rows' products as 4-wide fused multiply-adds (four facets per instruction, each
    /// coefficient block used straight from memory), or 8-wide where the CPU has AVX-512
    /// and the GSFS has at least 256 facets (the same values bit for bit). The values agree with
    /// [`Gsfs::margin`] to rounding (a fused multiply-add rounds once where `margin` rounds
    /// twice); each wrench's margin is its own. Allocation-free.
    pub fn margins4(&self, ws: &[Force; 4]) -> [f64; 4] {
        let p = ws.each_ref().map(|w| self.prepare(w));
        let m = self.max_rows4(&p);
        self.finish4(p, m)
    }

    /// `max_k (a_k·x − b_k)` over the inequality rows of four prepared wrenches (for one that
    /// is not, the value is computed for a zero wrench and not used): eight rows per
    /// instruction for a GSFS of at least [`WIDE8_MIN_ROWS`] rows where the CPU has AVX-512
    /// (checked at run time; the standard library caches the answer), else four with two
    /// wrenches per pass. Both compute each
    /// row's value with the same chain of fused multiply-adds, so the maxima are the same.
    #[inline]
    pub(super) fn max_rows4(&self, p: &[Result<Row6, f64>; 4]) -> [f64; 4] {
        let x = p
            .each_ref()
            .map(|x| x.as_ref().copied().unwrap_or([0.0; 6]));
        #[cfg(target_arch = "x86_64")]
        if !self.blocks8.is_empty() && std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU has AVX-512F, checked on the line above.
            return unsafe { kernels::avx512::max_affine_fused4(&self.blocks8, &x) };
        }
        self.max_rows4_avx2(&x)
    }

    /// The 4-wide path of [`Gsfs::max_rows4`].
    #[inline]
    pub(super) fn max_rows4_avx2(&self, x: &[Row6; 4]) -> [f64; 4] {
        let [a, b, c, d] = x;
        let [m0, m1] = max_affine_fused2(&self.blocks, a, b);
        let [m2, m3] = max_affine_fused2(&self.blocks, c, d);
        [m0, m1, m2, m3]
    }

    /// Each wrench's margin from its rows' maximum `m` and the equality rows (or its fixed
    /// margin when it was not prepared).
    #[inline]
    pub(super) fn finish4(&self, p: [Result<Row6, f64>; 4], m: [f64; 4]) -> [f64; 4] {
        let mut out = [0.0; 4];
        for ((o, p), m) in out.iter_mut().zip(p).zip(m) {
            *o = match p {
                Ok(x) => self.finish1(&x, m),
                Err(m) => m,
            };
        }
        out
    }

    /// A prepared wrench's margin from its rows' maximum `m` and the equality rows.
    #[inline]
    pub(super) fn finish1(&self, x: &Row6, m: f64) -> f64 {
        let mut m = m;
        for (e, d) in self.eq_a.iter().zip(&self.eq_b) {
            m = m.max((dot(e, x) - d).abs());
        }
        m
    }

    /// The scaled (and, for a cone, normalised) wrench the rows act on, or the margin itself
    /// when it is fixed without them (non-finite: `+∞`; a cone's apex: 0).
    #[inline]
    pub(super) fn prepare(&self, w: &Force) -> Result<Row6, f64> {
        self.normalise(self.scale(w))
    }

    #[inline]
    pub(super) fn normalise(&self, w: ScaledWrench) -> Result<Row6, f64> {
        if !w.iter().all(|x| x.is_finite()) {
            return Err(f64::INFINITY);
        }
        match self.kind {
            GsfsKind::Polytope => Ok(w),
            GsfsKind::Cone => normalise_cone(w),
        }
    }

    /// The safe interval of component `axis` (0–2 moments n_x..n_z in N·m, 3–5 forces f_x..f_z
    /// in N) at `w` (paper Fig. 6): the values that component may take, the others held, for
    /// the wrench to stay in the GSFS — the line through `w` along that axis intersected with
    /// the GSFS. `None` when the line misses it (or `axis > 5`); ends may be infinite for a
    /// cone. Allocation-free.
    pub fn safe_interval(&self, w: &Force, axis: usize) -> Option<(f64, f64)> {
        if axis > 5 {
            return None;
        }
        let ws = self.scale(w);
        if !ws.iter().all(|x| x.is_finite()) {
            return None;
        }
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
        for (a, b) in self.rows() {
            let s = a[axis];
            let r = b - dot(&a, &ws);
            if s > 1e-12 {
                hi = hi.min(r / s);
            } else if s < -1e-12 {
                lo = lo.max(r / s);
            } else if r < -FACET_TOLERANCE {
                return None;
            }
        }
        for (e, d) in self.eq_a.iter().zip(&self.eq_b) {
            let s = e[axis];
            let r = d - dot(e, &ws);
            if s.abs() > 1e-12 {
                let t = r / s;
                lo = lo.max(t - FACET_TOLERANCE);
                hi = hi.min(t + FACET_TOLERANCE);
            } else if r.abs() > FACET_TOLERANCE {
                return None;
            }
        }
        if lo > hi {
            return None;
        }
        let unit = if axis < 3 { self.torque_scale } else { 1.0 };
        Some(((ws[axis] + lo) * unit, (ws[axis] + hi) * unit))
    }
}
