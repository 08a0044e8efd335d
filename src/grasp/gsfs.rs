//! The grasp spatial force space (GSFS, paper section II-C, eq. 8–9): the set of wrenches
//! the contacts can apply, as an H-representation `A w ≤ b` (unit rows) with equality rows
//! `E w = d` when it is lower-dimensional, on the *scaled* wrench `[n/s; f]` (`s` the
//! torque scale, m; so every component is in N).

use std::time::{Duration, Instant};

use super::contact::{Contact, ScaledWrench};
use super::hull::{HullError, HullRows, Row6, hull};
use crate::spatial::Force;

mod scan;
pub use scan::MarginScan;

/// Options of the grasp spatial force space (a grasp file's `[gsfs]` table).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GsfsOptions {
    /// Sides of the pyramid that approximates each friction cone (≥ 3, default 8).
    pub edges: usize,
    /// Characteristic length (m) torques are divided by before any distance is taken.
    /// Default: half the largest box extent, or else the largest distance of a contact
    /// from the centre of mass.
    pub torque_scale: f64,
}

/// Tolerance (N, scaled-wrench units) for a facet plane to touch the generators and for a
/// generator to lie on the boundary.
pub const FACET_TOLERANCE: f64 = 1e-9;

/// Which kind of set the GSFS is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GsfsKind {
    /// Bounded: all contacts have a finite normal force.
    Polytope,
    /// A polyhedral cone with apex at the origin: all contacts are resting contacts.
    Cone,
}

/// Why a GSFS could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GsfsError {
    /// No contacts.
    #[error("the grasp has no contacts, so it can resist no wrench")]
    NoContacts,
    /// Bounded and unbounded contacts mixed.
    #[error(
        "contacts {bounded} have a finite normal_force and contacts {unbounded} are resting (normal_force = inf); a GSFS mixing both is an unbounded polyhedron, which slipguard does not build: give every contact a finite normal_force or none"
    )]
    Mixed {
        /// Indices of bounded contacts.
        bounded: String,
        /// Indices of unbounded contacts.
        unbounded: String,
    },
    /// Qhull failed.
    #[error(transparent)]
    Hull(#[from] HullError),
    /// A facet from Qhull does not touch the generator set: a precision failure that would
    /// make the polytope wrong, so the build stops.
    #[error(
        "facet {facet} is {gap:e} N away from the generator set (tolerance {FACET_TOLERANCE:e}): Qhull lost precision; try a different torque_scale"
    )]
    Verification {
        /// Facet index.
        facet: usize,
        /// Support-function gap.
        gap: f64,
    },
}

/// Numbers about one build.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BuildStats {
    /// Inequality rows (facets).
    pub facets: usize,
    /// Equality rows.
    pub equalities: usize,
    /// Vertices of the final hull (for a cone: its extreme rays, plus the apex).
    pub vertices: usize,
    /// Dimension of the GSFS's affine hull.
    pub dim: usize,
    /// Wall-clock build time.
    pub build_time: Duration,
}

/// The contacts' generators, scaled: per contact, the pyramid tips (bounded; the origin is
/// implied) or the unit edge directions (unbounded).
#[derive(Debug, Clone, PartialEq)]
pub struct Generators {
    /// Polytope or cone.
    pub kind: GsfsKind,
    /// Per contact, its generators.
    pub sets: Vec<Vec<ScaledWrench>>,
}

fn dot(a: &Row6, b: &Row6) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

impl Generators {
    /// The generators of `contacts` with the options' pyramid edges and torque scale.
    pub fn new(contacts: &[Contact], opts: &GsfsOptions) -> Result<Self, GsfsError> {
        if contacts.is_empty() {
            return Err(GsfsError::NoContacts);
        }
        let list = |pred: fn(&Contact) -> bool| -> String {
            contacts
                .iter()
                .enumerate()
                .filter(|(_, c)| pred(c))
                .map(|(i, _)| i.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        };
        let (b, u) = (list(|c| !c.is_unbounded()), list(Contact::is_unbounded));
        let kind = match (b.is_empty(), u.is_empty()) {
            (false, true) => GsfsKind::Polytope,
            (true, false) => GsfsKind::Cone,
            _ => {
                return Err(GsfsError::Mixed {
                    bounded: b,
                    unbounded: u,
                });
            }
        };
        let sets = contacts
            .iter()
            .map(|c| {
                let g = c.generators(opts.edges, opts.torque_scale);
                match kind {
                    GsfsKind::Polytope => g,
                    GsfsKind::Cone => g
                        .into_iter()
                        .map(|r| {
                            let n = dot(&r, &r).sqrt();
                            r.map(|x| x / n)
                        })
                        .collect(),
                }
            })
            .collect();
        Ok(Self { kind, sets })
    }

    /// The support function `h(a) = max over the GSFS of a·w`: for a polytope
    /// `Σ_i max(0, max_j a·g_ij)`; for a cone 0 if every edge has `a·r ≤ 0`, else `+∞`.
    pub fn support(&self, a: &Row6) -> f64 {
        match self.kind {
            GsfsKind::Polytope => self
                .sets
                .iter()
                .map(|s| s.iter().map(|g| dot(a, g)).fold(0.0, f64::max))
                .sum(),
            GsfsKind::Cone => {
                let m = self
                    .sets
                    .iter()
                    .flatten()
                    .map(|g| dot(a, g))
                    .fold(f64::NEG_INFINITY, f64::max);
                if m <= FACET_TOLERANCE {
                    0.0
                } else {
                    f64::INFINITY
                }
            }
        }
    }

    /// The dimension of the face of the GSFS in direction `a` (the set of its points where
    /// `a·w` is largest): the rank of the touching generators' differences, summed over
    /// contacts (Minkowski faces add). A facet of a 6-D GSFS has dimension 5.
    pub fn face_dimension(&self, a: &Row6) -> usize {
        let mut diffs: Vec<nalgebra::Vector6<f64>> = Vec::new();
        for s in &self.sets {
            let mut touching: Vec<Row6> = Vec::new();
            match self.kind {
                GsfsKind::Polytope => {
                    let h = s.iter().map(|g| dot(a, g)).fold(0.0, f64::max);
                    if h <= FACET_TOLERANCE {
                        touching.push([0.0; 6]);
                    }
                    touching.extend(
                        s.iter()
                            .filter(|g| dot(a, g) >= h - FACET_TOLERANCE)
                            .copied(),
                    );
                }
                GsfsKind::Cone => {
                    // Rays on the face, measured from the apex.
                    touching.push([0.0; 6]);
                    touching.extend(
                        s.iter()
                            .filter(|g| dot(a, g).abs() <= FACET_TOLERANCE)
                            .copied(),
                    );
                }
            }
            if let Some(first) = touching.first().copied() {
                for g in &touching[1..] {
                    diffs.push(nalgebra::Vector6::from_iterator(
                        g.iter().zip(&first).map(|(x, y)| x - y),
                    ));
                }
            }
        }
        if diffs.is_empty() {
            return 0;
        }
        let m = nalgebra::Matrix6xX::from_columns(&diffs);
        m.rank(1e-7)
    }
}

/// The grasp spatial force space as stored and evaluated: structure-of-arrays rows (one
/// array per wrench component) for branch-light, vectorisable loops.
///
/// Built once from the contacts with Qhull ([`Gsfs::build`]), checked against the generators'
/// support function, and then evaluated allocation-free: [`Gsfs::margin`],
/// [`Gsfs::contains`], [`Gsfs::safe_interval`], [`Gsfs::margins`].
///
/// Two kinds:
/// - **Polytope**: every contact's normal force is bounded (fingers). The GSFS is the
///   Minkowski sum of the contacts' pyramids `conv(0, tips)`, computed pairwise (hull of the
///   sum of two hulls' vertices, then the next contact).
/// - **Cone**: every contact is a resting contact (`normal_force = inf`). The GSFS is the
///   polyhedral cone spanned by all pyramid edges: Qhull hulls the origin and the unit edge
///   directions, and the facets through the origin are the cone's facets (`b = 0`). Its
///   margin is evaluated on `w/|w|`, so it is a dimensionless, scale-free measure.
///
/// A grasp that mixes bounded and unbounded contacts is rejected with a clear error (its
/// GSFS is an unbounded polyhedron that is neither).
///
/// # Example
///
/// A 37 g cube resting on a plate (paper Task 1): at rest it needs `m·g` upwards and is
/// inside; pushed sideways by more than its four contacts' friction can hold, it is outside.
///
/// ```
/// use nalgebra::Vector3;
/// use slipguard::grasp::Gsfs;
/// use slipguard::io::parse_grasp;
/// use slipguard::scenario::{Task, scenario};
/// use slipguard::spatial::Force;
///
/// let s = scenario(Task::Task1)?;
/// let grasp = parse_grasp(s.grasp_toml, std::path::Path::new("task1_cube.toml"))?;
/// let (gsfs, stats) = Gsfs::build(&grasp.contacts, &grasp.gsfs)?;
/// assert_eq!(stats.facets, 108);
/// let weight = 0.037 * 9.81; // N
/// let at_rest = Force::new(Vector3::zeros(), Vector3::new(0.0, 0.0, weight));
/// assert!(gsfs.margin(&at_rest) < 0.0);
/// let sliding = Force::new(Vector3::zeros(), Vector3::new(weight, 0.0, weight)); // μ = 0.35
/// assert!(gsfs.margin(&sliding) > 0.0);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Gsfs {
    kind: GsfsKind,
    torque_scale: f64,
    cols: [Vec<f64>; 6],
    b: Vec<f64>,
    /// The same rows, four per block, for [`Gsfs::margins4`] (the last block padded with
    /// rows that never bind: coefficients 0, offset +∞).
    blocks: Vec<RowBlock>,
    /// The same rows, eight per block, for the AVX-512 path of [`Gsfs::margins4`] (padded
    /// the same way); empty, and that path unused, below [`WIDE8_MIN_ROWS`] rows.
    blocks8: Vec<RowBlock8>,
    eq_a: Vec<Row6>,
    eq_b: Vec<f64>,
    vertices: usize,
    /// The largest Euclidean norm of an inequality row's coefficients (1 for unit rows).
    row_norm_max: f64,
    /// The largest finite `|b_k|` (N, scaled-wrench units).
    offset_max: f64,
    /// Which GSFS a [`MarginScan`]'s reference belongs to.
    id: BuildId,
}

/// A number given to each GSFS when it is made (clones keep it: they hold the same rows), so
/// that a [`MarginScan`] used with another GSFS starts afresh instead of trusting rows that
/// are not this one's. Not part of a GSFS's value: two GSFSs with the same rows compare
/// equal whatever their ids.
#[derive(Debug, Clone, Copy)]
struct BuildId(u64);

impl PartialEq for BuildId {
    fn eq(&self, _: &BuildId) -> bool {
        true
    }
}

impl BuildId {
    fn next() -> BuildId {
        static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);
        BuildId(NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed))
    }
}

/// Four rows of the H-representation side by side: `[b, a_0, …, a_5]`, each four rows wide,
/// 32-byte aligned for 4-wide loads.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C, align(32))]
struct RowBlock([[f64; 4]; 7]);

/// The fewest inequality rows for which [`Gsfs::margins4`] takes eight rows per instruction
/// (AVX-512) where the CPU has it. Below, the 4-wide path is faster in the guard's full
/// re-check, because on Intel server cores 512-bit multiply-adds lower the clock for the code
/// around them too: measured on this project's Ice Lake-class Xeon VM (`full_recheck_1024`,
/// four A/B runs each), 108 rows took 101–110 µs 4-wide and 119–184 µs 8-wide, 534 rows
/// 253–423 µs 4-wide and 181–280 µs 8-wide.
const WIDE8_MIN_ROWS: usize = 256;

/// Eight rows of the H-representation side by side, `[b, a_0, …, a_5]`, 64-byte aligned for
/// 8-wide (AVX-512) loads.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C, align(64))]
struct RowBlock8([[f64; 8]; 7]);

/// `N` rows (offsets and coefficients) per block, columns `[b, a_0, …, a_5]`; a block's rows
/// past the end never bind (coefficients 0, offset +∞).
fn row_blocks<const N: usize>(a: &[Row6], b: &[f64]) -> Vec<[[f64; N]; 7]> {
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

impl Gsfs {
    /// Builds the GSFS of `contacts` (scaled by `opts.torque_scale`, `opts.edges` pyramid
    /// sides) with Qhull, verifies every facet against the generators' support function
    /// (|gap| ≤ [`FACET_TOLERANCE`], else an error), and sets each offset to the exact
    /// support value.
    pub fn build(
        contacts: &[Contact],
        opts: &GsfsOptions,
    ) -> Result<(Gsfs, BuildStats), GsfsError> {
        let start = Instant::now();
        let gens = Generators::new(contacts, opts)?;
        let rows = match gens.kind {
            GsfsKind::Polytope => minkowski_hull(&gens.sets)?,
            GsfsKind::Cone => cone_hull(&gens.sets)?,
        };
        let mut a = Vec::with_capacity(rows.a.len());
        let mut b = Vec::with_capacity(rows.a.len());
        for (k, (row, &off)) in rows.a.iter().zip(&rows.b).enumerate() {
            let h = gens.support(row);
            let gap = (h - off).abs();
            if !h.is_finite() || gap > FACET_TOLERANCE * (1.0 + off.abs()) {
                return Err(GsfsError::Verification { facet: k, gap });
            }
            a.push(*row);
            b.push(h);
        }
        // Equality rows: every generator lies in the subspace (the origin is a generator of
        // each contact, so the offsets are 0).
        for (k, e) in rows.eq_a.iter().enumerate() {
            let worst = gens
                .sets
                .iter()
                .flatten()
                .map(|g| dot(e, g).abs())
                .fold(0.0, f64::max);
            if worst > FACET_TOLERANCE {
                return Err(GsfsError::Verification {
                    facet: rows.a.len() + k,
                    gap: worst,
                });
            }
        }
        let eq_b = vec![0.0; rows.eq_a.len()];
        let g = Gsfs::from_rows(
            gens.kind,
            opts.torque_scale,
            &a,
            &b,
            &rows.eq_a,
            &eq_b,
            rows.vertices.len(),
        );
        let stats = BuildStats {
            facets: g.facets(),
            equalities: g.eq_a.len(),
            vertices: rows.vertices.len(),
            dim: rows.dim,
            build_time: start.elapsed(),
        };
        Ok((g, stats))
    }

    /// A GSFS from stored rows (unit-norm inequality rows `a`, offsets `b`, equality rows).
    pub fn from_rows(
        kind: GsfsKind,
        torque_scale: f64,
        a: &[Row6],
        b: &[f64],
        eq_a: &[Row6],
        eq_b: &[f64],
        vertices: usize,
    ) -> Gsfs {
        let cols = std::array::from_fn(|k| a.iter().map(|r| r[k]).collect());
        let blocks = row_blocks::<4>(a, b).into_iter().map(RowBlock).collect();
        let blocks8 = if a.len() >= WIDE8_MIN_ROWS {
            row_blocks::<8>(a, b).into_iter().map(RowBlock8).collect()
        } else {
            Vec::new()
        };
        Gsfs {
            kind,
            torque_scale,
            cols,
            blocks,
            blocks8,
            b: b.to_vec(),
            eq_a: eq_a.to_vec(),
            eq_b: eq_b.to_vec(),
            vertices,
            row_norm_max: a.iter().map(|r| dot(r, r).sqrt()).fold(0.0, f64::max),
            offset_max: b
                .iter()
                .filter(|x| x.is_finite())
                .fold(0.0, |m: f64, x| m.max(x.abs())),
            id: BuildId::next(),
        }
    }

    /// Polytope or cone.
    pub fn kind(&self) -> GsfsKind {
        self.kind
    }

    /// The torque scale `s` (m).
    pub fn torque_scale(&self) -> f64 {
        self.torque_scale
    }

    /// Number of inequality rows (facets).
    pub fn facets(&self) -> usize {
        self.b.len()
    }

    /// Number of hull vertices recorded at build time.
    pub fn vertices(&self) -> usize {
        self.vertices
    }

    /// Inequality row `k` as `(a, b)`, or `None` past the end.
    pub fn row(&self, k: usize) -> Option<(Row6, f64)> {
        let b = *self.b.get(k)?;
        let mut a = [0.0; 6];
        for (x, col) in a.iter_mut().zip(&self.cols) {
            *x = *col.get(k)?;
        }
        Some((a, b))
    }

    /// All inequality rows.
    pub fn rows(&self) -> impl Iterator<Item = (Row6, f64)> + '_ {
        // Straight from the columns, without a bounds check per component. Gathering each
        // row through `row(k)` made safe intervals 13× and LM reorientations 6× slower on
        // the x86-64-v3 build than on the baseline one, with the same instruction counts;
        // most likely a store-forwarding stall (the row built on the stack value by value,
        // read back as a vector).
        let [c0, c1, c2, c3, c4, c5] = &self.cols;
        self.b
            .iter()
            .zip(c0)
            .zip(c1)
            .zip(c2)
            .zip(c3)
            .zip(c4)
            .zip(c5)
            .map(|((((((b, a0), a1), a2), a3), a4), a5)| ([*a0, *a1, *a2, *a3, *a4, *a5], *b))
    }

    /// The equality rows `(E, d)` (empty for a full-dimensional GSFS).
    pub fn equalities(&self) -> (&[Row6], &[f64]) {
        (&self.eq_a, &self.eq_b)
    }

    /// The scaled wrench `[n/s; f]` of a wrench in `B` (N·m, N).
    #[inline]
    pub fn scale(&self, w: &Force) -> ScaledWrench {
        let s = self.torque_scale;
        [
            w.angular.x / s,
            w.angular.y / s,
            w.angular.z / s,
            w.linear.x,
            w.linear.y,
            w.linear.z,
        ]
    }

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
    fn raw_margin(&self, w: &Row6) -> f64 {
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
    fn max_rows4(&self, p: &[Result<Row6, f64>; 4]) -> [f64; 4] {
        let x = p
            .each_ref()
            .map(|x| x.as_ref().copied().unwrap_or([0.0; 6]));
        #[cfg(target_arch = "x86_64")]
        if !self.blocks8.is_empty() && std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU has AVX-512F, checked on the line above.
            return unsafe { avx512::max_affine_fused4(&self.blocks8, &x) };
        }
        self.max_rows4_avx2(&x)
    }

    /// The 4-wide path of [`Gsfs::max_rows4`].
    #[inline]
    fn max_rows4_avx2(&self, x: &[Row6; 4]) -> [f64; 4] {
        let [a, b, c, d] = x;
        let [m0, m1] = max_affine_fused2(&self.blocks, a, b);
        let [m2, m3] = max_affine_fused2(&self.blocks, c, d);
        [m0, m1, m2, m3]
    }

    /// Each wrench's margin from its rows' maximum `m` and the equality rows (or its fixed
    /// margin when it was not prepared).
    #[inline]
    fn finish4(&self, p: [Result<Row6, f64>; 4], m: [f64; 4]) -> [f64; 4] {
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
    fn finish1(&self, x: &Row6, m: f64) -> f64 {
        let mut m = m;
        for (e, d) in self.eq_a.iter().zip(&self.eq_b) {
            m = m.max((dot(e, x) - d).abs());
        }
        m
    }

    /// The scaled (and, for a cone, normalised) wrench the rows act on, or the margin itself
    /// when it is fixed without them (non-finite: `+∞`; a cone's apex: 0).
    #[inline]
    fn prepare(&self, w: &Force) -> Result<Row6, f64> {
        self.normalise(self.scale(w))
    }

    #[inline]
    fn normalise(&self, w: ScaledWrench) -> Result<Row6, f64> {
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

    /// The Ferrari–Canny quality: the radius (scaled-wrench units, N) of the largest ball about
    /// the origin inside the GSFS, `min_k b_k`; negative when the origin is outside, 0 for a
    /// cone or a lower-dimensional GSFS.
    pub fn quality(&self) -> f64 {
        if self.kind == GsfsKind::Cone || !self.eq_a.is_empty() {
            return 0.0;
        }
        self.b.iter().copied().fold(f64::INFINITY, f64::min)
    }
}

/// A cone's wrench on the unit sphere (`Err(0)` at the apex). Never inlined: inlined, the
/// compiler computed its square root and six divisions for every polytope's wrench too and
/// kept the polytope's result (a branch turned into a select); on this project's AMD EPYC
/// (Zen 1) VM those instructions and the stall after them took about 45 % of the profile's
/// samples in a polytope's margins (`full_recheck_1024`, 534 facets).
#[inline(never)]
fn normalise_cone(w: Row6) -> Result<Row6, f64> {
    let n = dot(&w, &w).sqrt();
    if n == 0.0 {
        Err(0.0)
    } else {
        Ok(w.map(|x| x / n))
    }
}

/// [`max_affine`] of two wrenches with fused multiply-adds on 4-wide lanes of facets
/// ([`wide::f64x4`]) over the row blocks: `max_k (a_k·w − b_k)` for `w = x` and `w = y`, each
/// block one chain of six fused multiply-adds per wrench on aligned loads shared by both
/// (twelve splatted components and two running maxima fill the sixteen AVX registers, and
/// the multiply-adds, not the loads, bound the pass). A wrench's value does not depend on
/// the other's. `−∞` for no rows.
#[inline]
fn max_affine_fused2(blocks: &[RowBlock], x: &Row6, y: &Row6) -> [f64; 2] {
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
mod avx512 {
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
    pub(super) unsafe fn max_affine_fused4(blocks: &[RowBlock8], x: &[Row6; 4]) -> [f64; 4] {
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
fn max_affine(cols: &[Vec<f64>; 6], b: &[f64], w: &Row6) -> f64 {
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

/// Pairwise Minkowski sum of `conv(0 ∪ set_i)`, reducing to hull vertices after each step.
fn minkowski_hull(sets: &[Vec<ScaledWrench>]) -> Result<HullRows, GsfsError> {
    let with_origin = |s: &Vec<ScaledWrench>| -> Vec<ScaledWrench> {
        std::iter::once([0.0; 6]).chain(s.iter().copied()).collect()
    };
    let mut acc = with_origin(&sets[0]);
    let mut rows = hull(&acc)?;
    for s in &sets[1..] {
        let verts: Vec<ScaledWrench> = rows.vertices.iter().map(|&i| acc[i]).collect();
        let next = with_origin(s);
        acc = verts
            .iter()
            .flat_map(|v| {
                next.iter()
                    .map(move |g| std::array::from_fn(|k| v[k] + g[k]))
            })
            .collect();
        rows = hull(&acc)?;
    }
    Ok(rows)
}

/// The cone spanned by every edge direction: hull of the origin and the unit directions,
/// keeping the facets through the origin.
fn cone_hull(sets: &[Vec<ScaledWrench>]) -> Result<HullRows, GsfsError> {
    let pts: Vec<ScaledWrench> = std::iter::once([0.0; 6])
        .chain(sets.iter().flatten().copied())
        .collect();
    let mut rows = hull(&pts)?;
    let keep: Vec<usize> = (0..rows.b.len())
        .filter(|&k| rows.b[k].abs() <= FACET_TOLERANCE)
        .collect();
    rows.a = keep.iter().map(|&k| rows.a[k]).collect();
    rows.b = vec![0.0; keep.len()];
    rows.eq_b = vec![0.0; rows.eq_a.len()];
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;
    use slipguard_test_support::Rng;

    /// Every row-maximum kernel gives, bit for bit, the maximum of the rows' values computed
    /// one at a time with the same fused chain, for row counts that fill no block exactly.
    #[test]
    fn row_maximum_kernels_equal_the_fused_chain_row_by_row() {
        let mut rng = Rng::new(7);
        for rows in [1, 5, 8, 37, 108, WIDE8_MIN_ROWS + 3] {
            let a: Vec<Row6> = (0..rows)
                .map(|_| std::array::from_fn(|_| rng.uniform(-1.0, 1.0)))
                .collect();
            let b: Vec<f64> = (0..rows).map(|_| rng.uniform(-1.0, 1.0) + 1.0).collect();
            let g = Gsfs::from_rows(GsfsKind::Polytope, 1.0, &a, &b, &[], &[], 0);
            for _ in 0..50 {
                let x: [Row6; 4] =
                    std::array::from_fn(|_| std::array::from_fn(|_| 3.0 * rng.uniform(-1.0, 1.0)));
                let want = x.map(|x| {
                    a.iter().zip(&b).fold(f64::NEG_INFINITY, |m, (r, bk)| {
                        let v = r[0].mul_add(x[0], -bk);
                        let v = r[1..]
                            .iter()
                            .zip(&x[1..])
                            .fold(v, |v, (c, xj)| c.mul_add(*xj, v));
                        m.max(v)
                    })
                });
                assert_eq!(g.max_rows4_avx2(&x), want, "4-wide, {rows} rows");
                assert_eq!(g.max_rows4(&x.map(Ok)), want, "dispatched, {rows} rows");
                #[cfg(target_arch = "x86_64")]
                if std::arch::is_x86_feature_detected!("avx512f") {
                    let g8 = row_blocks::<8>(&a, &b)
                        .into_iter()
                        .map(RowBlock8)
                        .collect::<Vec<_>>();
                    // SAFETY: the CPU has AVX-512F, checked on the line above.
                    let got = unsafe { avx512::max_affine_fused4(&g8, &x) };
                    assert_eq!(got, want, "8-wide, {rows} rows");
                }
            }
        }
    }
}
