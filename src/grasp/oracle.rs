//! An independent oracle for the GSFS with clarabel: linear programs on the generator
//! weights (the pyramid model, the same set the H-representation describes) and
//! second-order-cone programs on the exact friction cones (the set the pyramid
//! approximates). Offline only: every solve allocates.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SecondOrderConeT,
    SolverStatus, SupportedConeT, ZeroConeT,
};

use super::contact::{Contact, ScaledWrench};
use super::gsfs::{Generators, GsfsKind};
use crate::spatial::skew;

/// The answer to a ray question.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Ray {
    /// The line leaves the set at `c + s·d`.
    Finite(f64),
    /// The ray `c + s·d`, `s ≥ 0`, stays in the set.
    Unbounded,
    /// `c` itself is not in the set and no `s` brings the line in.
    Infeasible,
}

/// Why the oracle could not answer.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OracleError {
    /// clarabel rejected the problem.
    #[error("clarabel could not set up the problem: {0}")]
    Setup(String),
    /// clarabel stopped without an answer.
    #[error("clarabel stopped with status {0}")]
    Status(String),
}

/// A linear problem in clarabel's form: minimise `q·x` s.t. `A x + s = b`, `s ∈ K`.
struct Problem {
    n: usize,
    q: Vec<f64>,
    rows: Vec<(usize, usize, f64)>,
    b: Vec<f64>,
    cones: Vec<SupportedConeT<f64>>,
    m: usize,
}

impl Problem {
    fn new(n: usize) -> Self {
        Self {
            n,
            q: vec![0.0; n],
            rows: Vec::new(),
            b: Vec::new(),
            cones: Vec::new(),
            m: 0,
        }
    }

    /// Appends a block of rows `A_block x + s = b_block`, `s ∈ cone`.
    fn block(&mut self, entries: Vec<(usize, usize, f64)>, b: Vec<f64>, cone: SupportedConeT<f64>) {
        let m0 = self.m;
        self.rows.extend(
            entries
                .into_iter()
                .filter(|e| e.2 != 0.0)
                .map(|(r, c, v)| (m0 + r, c, v)),
        );
        self.m += b.len();
        self.b.extend(b);
        self.cones.push(cone);
    }

    fn solve(self) -> Result<(SolverStatus, Vec<f64>), OracleError> {
        let p = CscMatrix::<f64>::zeros((self.n, self.n));
        let (i, rest): (Vec<usize>, Vec<(usize, f64)>) =
            self.rows.iter().map(|&(r, c, v)| (r, (c, v))).unzip();
        let (j, v): (Vec<usize>, Vec<f64>) = rest.into_iter().unzip();
        let a = CscMatrix::new_from_triplets(self.m, self.n, i, j, v);
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .max_iter(200)
            .build()
            .map_err(|e| OracleError::Setup(format!("{e:?}")))?;
        let mut solver = DefaultSolver::new(&p, &self.q, &a, &self.b, &self.cones, settings)
            .map_err(|e| OracleError::Setup(format!("{e:?}")))?;
        solver.solve();
        Ok((solver.solution.status, solver.solution.x.clone()))
    }
}

fn ray_answer(status: SolverStatus, x: &[f64], s_index: usize) -> Result<Ray, OracleError> {
    match status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {
            Ok(Ray::Finite(x.get(s_index).copied().unwrap_or(f64::NAN)))
        }
        SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => Ok(Ray::Unbounded),
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            Ok(Ray::Infeasible)
        }
        other => Err(OracleError::Status(format!("{other:?}"))),
    }
}

/// The pyramid model's oracle: LPs on the generator weights.
#[derive(Debug, Clone)]
pub struct PyramidOracle {
    gens: Generators,
}

impl PyramidOracle {
    /// An oracle for the generator set (the same one the GSFS is built from).
    pub fn new(gens: Generators) -> Self {
        Self { gens }
    }

    fn columns(&self) -> Vec<(usize, ScaledWrench)> {
        self.gens
            .sets
            .iter()
            .enumerate()
            .flat_map(|(i, s)| s.iter().map(move |g| (i, *g)))
            .collect()
    }

    /// Largest `s` with `c + s·d = Σ λ_ij g_ij`, `λ ≥ 0` (and `Σ_j λ_ij ≤ 1` per contact for a
    /// polytope).
    pub fn ray(&self, c: &ScaledWrench, d: &ScaledWrench) -> Result<Ray, OracleError> {
        self.solve(c, Some(d))
    }

    /// Whether the scaled wrench `c` is in the set: the feasibility problem alone (a free
    /// `s` with no constraint would make it dual infeasible whatever the answer).
    fn feasible(&self, c: &ScaledWrench) -> Result<bool, OracleError> {
        Ok(matches!(self.solve(c, None)?, Ray::Finite(_)))
    }

    fn solve(&self, c: &ScaledWrench, d: Option<&ScaledWrench>) -> Result<Ray, OracleError> {
        let cols = self.columns();
        let n = cols.len() + 1;
        let s_idx = cols.len();
        let mut p = Problem::new(n);
        let d = match d {
            Some(d) => {
                p.q[s_idx] = -1.0;
                *d
            }
            None => [0.0; 6],
        };
        let mut eq = Vec::new();
        for (k, (_, g)) in cols.iter().enumerate() {
            eq.extend(g.iter().enumerate().map(|(r, &v)| (r, k, v)));
        }
        eq.extend(d.iter().enumerate().map(|(r, &v)| (r, s_idx, -v)));
        p.block(eq, c.to_vec(), ZeroConeT(6));
        p.block(
            (0..cols.len()).map(|k| (k, k, -1.0)).collect(),
            vec![0.0; cols.len()],
            NonnegativeConeT(cols.len()),
        );
        if self.gens.kind == GsfsKind::Polytope {
            let nc = self.gens.sets.len();
            p.block(
                cols.iter()
                    .enumerate()
                    .map(|(k, (i, _))| (*i, k, 1.0))
                    .collect(),
                vec![1.0; nc],
                NonnegativeConeT(nc),
            );
        }
        let (status, x) = p.solve()?;
        ray_answer(status, &x, s_idx)
    }

    /// Whether the scaled wrench `w` is in the pyramid GSFS.
    pub fn contains(&self, w: &ScaledWrench) -> Result<bool, OracleError> {
        match self.gens.kind {
            GsfsKind::Polytope => Ok(match self.ray(&[0.0; 6], w)? {
                Ray::Finite(s) => s >= 1.0,
                Ray::Unbounded => true,
                Ray::Infeasible => false,
            }),
            GsfsKind::Cone => self.feasible(w),
        }
    }
}

/// The exact friction cones' oracle: SOCPs with one second-order cone per contact
/// (`‖f_t‖ ≤ μ f_n`), the torsion bound `|τ_n| ≤ μ_r f_n` and the normal-force bound
/// `f_n ≤ F`.
///
/// Both answer a *ray* question, which is better conditioned than plain feasibility: the
/// largest `s` with `c + s·d` in the set, over `s` free. With `c = 0`, `d = ŵ` this decides
/// membership (`ŵ` inside iff `s ≥ 1`) for a polytope; for a cone membership is the
/// feasibility of `ŵ` itself. All wrenches are scaled, `[n/s; f]`.
#[derive(Debug, Clone)]
pub struct ExactOracle {
    contacts: Vec<Contact>,
    torque_scale: f64,
}

impl ExactOracle {
    /// An oracle for `contacts` with torque scale `torque_scale` (m).
    pub fn new(contacts: &[Contact], torque_scale: f64) -> Self {
        Self {
            contacts: contacts.to_vec(),
            torque_scale,
        }
    }

    /// Largest `s` with `c + s·d` a wrench the exact cones can apply.
    pub fn ray(&self, c: &ScaledWrench, d: &ScaledWrench) -> Result<Ray, OracleError> {
        self.solve(c, Some(d))
    }

    fn solve(&self, c: &ScaledWrench, d: Option<&ScaledWrench>) -> Result<Ray, OracleError> {
        // Variables per contact: f_n, f_t1, f_t2 (contact frame) and τ (soft fingers only).
        let mut offs = Vec::new();
        let mut n = 0;
        for ct in &self.contacts {
            offs.push(n);
            n += if ct.torsion > 0.0 { 4 } else { 3 };
        }
        let s_idx = n;
        let mut p = Problem::new(n + 1);
        let d = match d {
            Some(d) => {
                p.q[s_idx] = -1.0;
                *d
            }
            None => [0.0; 6],
        };
        let mut eq = Vec::new();
        for (ct, &o) in self.contacts.iter().zip(&offs) {
            let nrm = ct.normal.into_inner();
            let (t1, t2) = ct.tangents();
            let cx = skew(&ct.position);
            for (k, axis) in [nrm, t1, t2].iter().enumerate() {
                let m = cx * axis / self.torque_scale;
                for r in 0..3 {
                    eq.push((r, o + k, m[r]));
                    eq.push((3 + r, o + k, axis[r]));
                }
            }
            if ct.torsion > 0.0 {
                for r in 0..3 {
                    eq.push((r, o + 3, nrm[r] / self.torque_scale));
                }
            }
        }
        eq.extend(d.iter().enumerate().map(|(r, &v)| (r, s_idx, -v)));
        p.block(eq, c.to_vec(), ZeroConeT(6));
        for (ct, &o) in self.contacts.iter().zip(&offs) {
            // (μ f_n, f_t1, f_t2) ∈ SOC: slack = b − A x = (μ f_n, f_t1, f_t2).
            p.block(
                vec![(0, o, -ct.mu), (1, o + 1, -1.0), (2, o + 2, -1.0)],
                vec![0.0; 3],
                SecondOrderConeT(3),
            );
            let mut lin = vec![(0, o, -1.0)]; // f_n ≥ 0
            let mut b = vec![0.0];
            if ct.torsion > 0.0 {
                // τ − μ_r f_n ≤ 0 and −τ − μ_r f_n ≤ 0.
                lin.extend([
                    (1, o + 3, 1.0),
                    (1, o, -ct.torsion),
                    (2, o + 3, -1.0),
                    (2, o, -ct.torsion),
                ]);
                b.extend([0.0, 0.0]);
            }
            if !ct.is_unbounded() {
                let r = b.len();
                lin.push((r, o, 1.0));
                b.push(ct.normal_force);
            }
            let len = b.len();
            p.block(lin, b, NonnegativeConeT(len));
        }
        let (status, x) = p.solve()?;
        ray_answer(status, &x, s_idx)
    }

    /// Whether the scaled wrench `w` is one the exact cones can apply.
    pub fn contains(&self, w: &ScaledWrench) -> Result<bool, OracleError> {
        let bounded = self.contacts.iter().all(|c| !c.is_unbounded());
        if bounded {
            Ok(match self.ray(&[0.0; 6], w)? {
                Ray::Finite(s) => s >= 1.0,
                Ray::Unbounded => true,
                Ray::Infeasible => false,
            })
        } else {
            Ok(matches!(self.solve(w, None)?, Ray::Finite(_)))
        }
    }
}
