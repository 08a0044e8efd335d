//! The GSFS's generators (each contact's wrench vertices or cone rays) and what they answer
//! without the hull: the support function along a row, and the dimension of a face.

use super::*;

pub(super) fn dot(a: &Row6, b: &Row6) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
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
