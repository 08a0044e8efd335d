//! Convex hulls of 6-D point sets with Qhull, including lower-dimensional sets.
//!
//! Qhull needs a full-dimensional input. A set whose affine hull has dimension `r < 6`
//! (two point contacts span only 5-D) is hulled in that affine hull: an eigen-decomposition
//! of the points' covariance gives an orthonormal basis `U_r` of the hull's directions and
//! the complement `U_⊥`; Qhull hulls the coordinates `U_rᵀ (p − c)`, each facet `α·y ≤ β`
//! lifts to `(U_r α)·x ≤ β + (U_r α)·c` (still unit-norm), and the complement becomes
//! equality rows `U_⊥ᵀ x = U_⊥ᵀ c`. Qhull runs with its default merged facets ('C-0', 'Qx'
//! in 5-D and up), never joggled ('QJ' multiplies facets and is wrong on flat inputs), and
//! duplicate planes are merged.

use nalgebra::Matrix6xX;
use qhull::Qh;

/// A 6-D point or row.
pub type Row6 = [f64; 6];

/// Relative size of a covariance eigen-direction (as a length) below which the point set
/// is taken to be flat in that direction.
const FLAT_TOLERANCE: f64 = 1e-9;
/// Two unit rows are the same plane when they differ by at most this, component-wise.
const SAME_PLANE: f64 = 1e-9;

/// The H-representation of a hull: `a x ≤ b` (unit rows) and `eq_a x = eq_b`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct HullRows {
    /// Inequality rows (unit norm).
    pub a: Vec<Row6>,
    /// Inequality offsets.
    pub b: Vec<f64>,
    /// Equality rows (unit norm, orthogonal), present when the set is lower-dimensional.
    pub eq_a: Vec<Row6>,
    /// Equality offsets.
    pub eq_b: Vec<f64>,
    /// Indices of the input points that are vertices of the hull.
    pub vertices: Vec<usize>,
    /// Dimension of the affine hull (0–6).
    pub dim: usize,
}

/// Why a hull could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum HullError {
    /// No points.
    #[error("no points to hull")]
    Empty,
    /// A coordinate is not finite.
    #[error("point {0} has a non-finite coordinate")]
    NonFinite(usize),
    /// Qhull failed.
    #[error("Qhull failed in {dim}-D on {points} points: {message}")]
    Qhull {
        /// Dimension hulled.
        dim: usize,
        /// Number of points.
        points: usize,
        /// Qhull's message.
        message: String,
    },
}

fn dot(a: &Row6, b: &Row6) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Hulls a 6-D point set (of any affine dimension).
pub fn hull(points: &[Row6]) -> Result<HullRows, HullError> {
    if points.is_empty() {
        return Err(HullError::Empty);
    }
    if let Some(i) = points.iter().position(|p| p.iter().any(|x| !x.is_finite())) {
        return Err(HullError::NonFinite(i));
    }
    let n = points.len() as f64;
    let mut c = [0.0; 6];
    for p in points {
        for k in 0..6 {
            c[k] += p[k] / n;
        }
    }
    // Singular vectors of the centred points (6 × n) are accurate to ε·σ_max, unlike the
    // square roots of the covariance's eigenvalues (√ε relative): the rank decision needs it.
    let d = Matrix6xX::from_iterator(
        points.len(),
        points.iter().flat_map(|p| (0..6).map(move |k| p[k] - c[k])),
    );
    let svd = d.svd(true, false);
    let Some(u) = svd.u else {
        return Err(HullError::Qhull {
            dim: 6,
            points: points.len(),
            message: "SVD of the point set failed".into(),
        });
    };
    let mut order: Vec<usize> = (0..svd.singular_values.len()).collect();
    order.sort_by(|&i, &j| svd.singular_values[j].total_cmp(&svd.singular_values[i]));
    let top = order.first().map_or(0.0, |&i| svd.singular_values[i]);
    let scale =
        top.max(c.iter().fold(0.0f64, |m, x| m.max(x.abs())) * (points.len() as f64).sqrt());
    let rank = order
        .iter()
        .filter(|&&i| svd.singular_values[i] > FLAT_TOLERANCE * scale.max(f64::MIN_POSITIVE))
        .count();
    // Complete the basis: U from a 6 × n SVD has min(6, n) columns; Gram–Schmidt the axes
    // against it for the rest.
    let mut basis: Vec<Row6> = order
        .iter()
        .map(|&i| {
            let v = u.column(i);
            [v[0], v[1], v[2], v[3], v[4], v[5]]
        })
        .collect();
    for axis in 0..6 {
        if basis.len() == 6 {
            break;
        }
        let mut e = [0.0; 6];
        e[axis] = 1.0;
        for q in &basis {
            let p = dot(q, &e);
            for k in 0..6 {
                e[k] -= p * q[k];
            }
        }
        let n = dot(&e, &e).sqrt();
        if n > 1e-6 {
            basis.push(e.map(|x| x / n));
        }
    }
    let (span, perp) = basis.split_at(rank);
    let mut rows = HullRows {
        dim: rank,
        ..Default::default()
    };
    for u in perp {
        rows.eq_a.push(*u);
        rows.eq_b.push(dot(u, &c));
    }
    let coords: Vec<f64> = points
        .iter()
        .flat_map(|p| {
            let d: Row6 = std::array::from_fn(|k| p[k] - c[k]);
            span.iter().map(move |u| dot(u, &d))
        })
        .collect();
    let lift = |alpha: &[f64], beta: f64| -> (Row6, f64) {
        let mut a = [0.0; 6];
        for (u, &al) in span.iter().zip(alpha) {
            for k in 0..6 {
                a[k] += u[k] * al;
            }
        }
        let norm = dot(&a, &a).sqrt();
        let a = a.map(|x| x / norm);
        (a, beta / norm + dot(&a, &c))
    };
    match rank {
        0 => rows.vertices.push(0),
        1 => {
            let (mut lo, mut hi) = (0usize, 0usize);
            for (i, &y) in coords.iter().enumerate() {
                if y < coords[lo] {
                    lo = i;
                }
                if y > coords[hi] {
                    hi = i;
                }
            }
            let (a, b) = lift(&[1.0], coords[hi]);
            rows.a.push(a);
            rows.b.push(b);
            let (a, b) = lift(&[-1.0], -coords[lo]);
            rows.a.push(a);
            rows.b.push(b);
            rows.vertices = vec![lo, hi];
        }
        r => {
            let qh = Qh::builder()
                .capture_stderr(true)
                .build_managed(r, coords)
                .map_err(|e| HullError::Qhull {
                    dim: r,
                    points: points.len(),
                    message: e.to_string(),
                })?;
            for f in qh.facets() {
                let Some(normal) = f.normal() else { continue };
                if f.upper_delaunay() || f.flipped() {
                    continue;
                }
                // Qhull: normal·y + offset ≤ 0 inside.
                let (a, b) = lift(normal, -f.offset());
                push_unique(&mut rows, a, b);
            }
            rows.vertices = qh.vertices().filter_map(|v| v.index(&qh)).collect();
            rows.vertices.sort_unstable();
        }
    }
    Ok(rows)
}

fn push_unique(rows: &mut HullRows, a: Row6, b: f64) {
    let dup = rows.a.iter().zip(&rows.b).any(|(r, &rb)| {
        (rb - b).abs() <= SAME_PLANE * b.abs().max(1.0)
            && r.iter().zip(&a).all(|(x, y)| (x - y).abs() <= SAME_PLANE)
    });
    if !dup {
        rows.a.push(a);
        rows.b.push(b);
    }
}
