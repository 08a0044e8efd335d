//! The grasp spatial force space (GSFS, paper section II-C, eq. 8–9): the set of wrenches
//! the contacts can apply, as an H-representation `A w ≤ b` (unit rows) with equality rows
//! `E w = d` when it is lower-dimensional, on the *scaled* wrench `[n/s; f]` (`s` the
//! torque scale, m; so every component is in N).

use std::time::{Duration, Instant};

use super::contact::{Contact, ScaledWrench};
use super::hull::{HullError, HullRows, Row6, hull};
use crate::spatial::Force;

mod generators;
mod kernels;
mod margin;
mod scan;

pub use generators::Generators;
use generators::dot;
use kernels::*;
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
mod tests;
