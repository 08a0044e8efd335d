//! Inverse kinematics of the flange pose: damped least squares on the geometric Jacobian,
//! with a null-space pull toward a rest configuration and a push away from the joint
//! position limits; a joint that a step would take past its limit is locked there and the
//! step solved again without it (so that the others finish the task instead of stalling).
//! Allocation-free after [`IkSolver::new`]. [`joint_trajectory_through`] tries several
//! seeds for a trajectory's first pose.

use nalgebra::{Matrix6, Vector6};

use super::{Chain, ChainData, ChainError};
use crate::spatial::{Pose, rotation_log};

/// Settings of the solver, with the defaults of [`IkOptions::default`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkOptions {
    /// Iteration bound (default 200).
    pub max_iterations: usize,
    /// Damping `λ` of `Jᵀ (J Jᵀ + λ² 1)⁻¹` (default 1e-3; rad, m).
    pub damping: f64,
    /// Position tolerance (m, default 1e-10).
    pub position_tolerance: f64,
    /// Orientation tolerance (rad, default 1e-10).
    pub rotation_tolerance: f64,
    /// Gain of the null-space pull toward the rest configuration per iteration (default 0.2).
    pub null_gain: f64,
    /// Largest joint step per iteration (rad, default 0.2).
    pub max_step: f64,
    /// Distance kept from the joint position limits (rad, default 1e-3).
    pub limit_margin: f64,
    /// Width of the band next to each position limit, as a fraction of the joint's range,
    /// in which the null space pushes the joint back out (default 0.1).
    pub limit_band: f64,
    /// Gain of that push per iteration (default 0: off; [`IkOptions::along_trajectory`]
    /// turns it on).
    pub limit_gain: f64,
}

impl Default for IkOptions {
    fn default() -> Self {
        Self {
            max_iterations: 200,
            damping: 1e-3,
            position_tolerance: 1e-10,
            rotation_tolerance: 1e-10,
            null_gain: 0.2,
            max_step: 0.2,
            limit_margin: 1e-3,
            limit_band: 0.1,
            limit_gain: 0.0,
        }
    }
}

impl IkOptions {
    /// The settings for IK along a trajectory ([`joint_trajectory_through`]): the defaults
    /// with the push out of the limit bands on (gain 0.1), so that the warm-started
    /// solutions keep room to follow the path instead of drifting onto a limit.
    pub fn along_trajectory() -> Self {
        Self {
            limit_gain: 0.1,
            ..Self::default()
        }
    }
}

/// How a solve went.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkReport {
    /// Iterations used.
    pub iterations: usize,
    /// Final position error (m).
    pub position_error: f64,
    /// Final orientation error (rad).
    pub rotation_error: f64,
}

/// Why IK failed.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum IkError {
    /// Wrong number of joint values.
    #[error(transparent)]
    Chain(#[from] ChainError),
    /// The pose was not reached within the iteration bound (unreachable, or only reachable
    /// past a joint limit).
    #[error(
        "pose not reached after {iterations} iterations: position error {position_error:.3e} m, orientation error {rotation_error:.3e} rad"
    )]
    NotReached {
        /// Iterations used.
        iterations: usize,
        /// Remaining position error (m).
        position_error: f64,
        /// Remaining orientation error (rad).
        rotation_error: f64,
    },
    /// A non-finite target or seed.
    #[error("non-finite target pose or seed configuration")]
    NonFinite,
}

/// Inverse kinematics for one chain, with its buffers.
#[derive(Debug, Clone)]
pub struct IkSolver {
    data: ChainData,
    q: Vec<f64>,
    step: Vec<f64>,
    pull: Vec<f64>,
    locked: Vec<bool>,
    opts: IkOptions,
}

impl IkSolver {
    /// A solver for `chain`.
    pub fn new(chain: &Chain, opts: IkOptions) -> Self {
        let n = chain.dof();
        Self {
            data: ChainData::new(chain),
            q: vec![0.0; n],
            step: vec![0.0; n],
            pull: vec![0.0; n],
            locked: vec![false; n],
            opts,
        }
    }

    /// The options.
    pub fn options(&self) -> &IkOptions {
        &self.opts
    }

    /// Finds joint positions (rad) that put the flange at `target` (`W_T_F`), starting at
    /// `seed` and pulled toward `rest` in the null space, within the joint limits; writes them
    /// to `out`. Allocation-free.
    pub fn solve(
        &mut self,
        chain: &Chain,
        target: &Pose,
        seed: &[f64],
        rest: &[f64],
        out: &mut [f64],
    ) -> Result<IkReport, IkError> {
        chain.check_dof(seed.len())?;
        chain.check_dof(rest.len())?;
        chain.check_dof(out.len())?;
        let finite = target
            .translation
            .vector
            .iter()
            .chain(target.rotation.matrix().iter())
            .all(|x| x.is_finite());
        if !finite || !seed.iter().chain(rest).all(|x| x.is_finite()) {
            return Err(IkError::NonFinite);
        }
        let lim = chain.limits();
        self.q.copy_from_slice(seed);
        let lam2 = self.opts.damping * self.opts.damping;
        let (mut pe, mut re) = (f64::INFINITY, f64::INFINITY);
        for it in 0..=self.opts.max_iterations {
            chain.jacobian(&mut self.data, &self.q)?;
            let cur = self.data.tip_pose;
            let dp = target.translation.vector - cur.translation.vector;
            let dr = rotation_log(&(target.rotation * cur.rotation.inverse()));
            pe = dp.norm();
            re = dr.norm();
            if pe <= self.opts.position_tolerance && re <= self.opts.rotation_tolerance {
                out.copy_from_slice(&self.q);
                return Ok(IkReport {
                    iterations: it,
                    position_error: pe,
                    rotation_error: re,
                });
            }
            if it == self.opts.max_iterations {
                break;
            }
            // Null-space pull toward `rest`, and out of the bands next to the limits.
            for (k, ((p, &qr), &qi)) in self.pull.iter_mut().zip(rest).zip(&self.q).enumerate() {
                let (lo, hi) = (
                    lim.q_min.get(k).copied().unwrap_or(f64::NEG_INFINITY),
                    lim.q_max.get(k).copied().unwrap_or(f64::INFINITY),
                );
                let band = if (hi - lo).is_finite() {
                    self.opts.limit_band * (hi - lo)
                } else {
                    0.0
                };
                let push = if qi > hi - band {
                    (hi - band) - qi
                } else if qi < lo + band {
                    (lo + band) - qi
                } else {
                    0.0
                };
                *p = self.opts.null_gain * (qr - qi) + self.opts.limit_gain * push;
            }
            let e = Vector6::new(dr.x, dr.y, dr.z, dp.x, dp.y, dp.z);
            self.locked.fill(false);
            let mut largest = None;
            // At most one re-solve per joint that locks.
            for _ in 0..=self.q.len() {
                let Some(l) = self.step_with_locked(&e, lam2) else {
                    break;
                };
                largest = Some(l);
                let mut newly = false;
                for (k, (&q, &s)) in self.q.iter().zip(&self.step).enumerate() {
                    let (lo, hi) = (
                        lim.q_min.get(k).copied().unwrap_or(f64::NEG_INFINITY)
                            + self.opts.limit_margin,
                        lim.q_max.get(k).copied().unwrap_or(f64::INFINITY) - self.opts.limit_margin,
                    );
                    let out = (q >= hi - 1e-12 && s > 0.0) || (q <= lo + 1e-12 && s < 0.0);
                    if out
                        && let Some(lk) = self.locked.get_mut(k)
                        && !*lk
                    {
                        *lk = true;
                        newly = true;
                    }
                }
                if !newly {
                    break;
                }
            }
            let Some(largest) = largest else {
                break;
            };
            let scale = if largest > self.opts.max_step {
                self.opts.max_step / largest
            } else {
                1.0
            };
            for (((q, s), &lo), &hi) in self
                .q
                .iter_mut()
                .zip(&self.step)
                .zip(&lim.q_min)
                .zip(&lim.q_max)
            {
                // max/min, not clamp: no panic on a degenerate or NaN limit.
                *q = (*q + s * scale)
                    .max(lo + self.opts.limit_margin)
                    .min(hi - self.opts.limit_margin);
            }
        }
        Err(IkError::NotReached {
            iterations: self.opts.max_iterations,
            position_error: pe,
            rotation_error: re,
        })
    }

    /// One damped-least-squares step toward the task error `e` (rotation; translation) with
    /// the null-space pull in `self.pull`, using only the joints not `locked` (a locked
    /// joint's step is 0); writes `self.step` and returns its largest magnitude, `None` when
    /// the system cannot be solved.
    fn step_with_locked(&mut self, e: &Vector6<f64>, lam2: f64) -> Option<f64> {
        let j = &self.data.jacobian;
        let free = |k: usize| !self.locked.get(k).copied().unwrap_or(false);
        let mut a = Matrix6::<f64>::zeros();
        for k in (0..j.ncols()).filter(|&k| free(k)) {
            let col = j.column(k);
            for r in 0..6 {
                for c in 0..6 {
                    a[(r, c)] += col[r] * col[c];
                }
            }
        }
        for r in 0..6 {
            a[(r, r)] += lam2;
        }
        // The null-space projector uses (almost) no damping: a damped one leaks the pull
        // into the task and stalls convergence at ~λ²·|z|.
        let mut a0 = a;
        for r in 0..6 {
            a0[(r, r)] += 1e-12 - lam2;
        }
        let (chol, chol0) = (a.cholesky()?, a0.cholesky()?);
        let y = chol.solve(e);
        let mut jz = Vector6::<f64>::zeros();
        for (k, &z) in self.pull.iter().enumerate() {
            if free(k) {
                for r in 0..6 {
                    jz[r] += j[(r, k)] * z;
                }
            }
        }
        let yz = chol0.solve(&jz);
        let mut largest: f64 = 0.0;
        for (k, (s, &z)) in self.step.iter_mut().zip(&self.pull).enumerate() {
            *s = if free(k) {
                let col = j.column(k);
                col.dot(&y) + z - col.dot(&yz)
            } else {
                0.0
            };
            largest = largest.max(s.abs());
        }
        Some(largest)
    }
}

/// Seeds tried for a trajectory's first pose after the caller's: the middle of every joint's
/// range, then points of a Halton sequence over the ranges (deterministic, spread evenly).
pub const EXTRA_SEEDS: usize = 24;

/// The `i`-th point of the Halton sequence in base `b` (in `[0, 1)`).
pub(crate) fn halton(mut i: usize, b: usize) -> f64 {
    let (mut f, mut r) = (1.0, 0.0);
    while i > 0 {
        f /= b as f64;
        r += f * (i % b) as f64;
        i /= b;
    }
    r
}

/// Seed `k` (0-based) of [`EXTRA_SEEDS`] for `chain`: 0 is the middle of the ranges; then
/// Halton points, kept 5 % inside each range (joints without a finite range: 0).
pub(crate) fn extra_seed(chain: &Chain, k: usize) -> Vec<f64> {
    const BASES: [usize; 8] = [2, 3, 5, 7, 11, 13, 17, 19];
    let lim = chain.limits();
    (0..chain.dof())
        .map(|j| {
            let (lo, hi) = (
                lim.q_min.get(j).copied().unwrap_or(f64::NEG_INFINITY),
                lim.q_max.get(j).copied().unwrap_or(f64::INFINITY),
            );
            if !(hi - lo).is_finite() {
                return 0.0;
            }
            let u = if k == 0 {
                0.5
            } else {
                0.05 + 0.9 * halton(k, BASES[j % BASES.len()])
            };
            lo + u * (hi - lo)
        })
        .collect()
}

/// Joint trajectory through flange poses `W_T_F` (one per sample, `dt` s apart from `t0`):
/// IK at each sample seeded with, and pulled toward, the previous solution; velocities and
/// accelerations are the finite differences of [`crate::trajectory`]. The first pose is
/// solved from `seed` and, when that branch of solutions does not carry through the whole
/// trajectory (a pose unreachable from it, or a joint limit in its way), from the middle
/// of the joint ranges and [`EXTRA_SEEDS`] more spread over them — "unreachable" only when
/// no seed gets through. On failure, the sample index the furthest attempt reached and
/// IK's error there.
///
/// The first branch that carries through is taken whatever limits it uses: the built-in
/// scenarios are defined by it (their joint trajectories are the paper tasks' plans); a
/// Cartesian input is solved by [`crate::robot::follow_poses`], which chooses among
/// branches by the limits.
pub fn joint_trajectory_through(
    chain: &Chain,
    poses: &[Pose],
    t0: f64,
    dt: f64,
    seed: &[f64],
) -> Result<crate::trajectory::JointTrajectory, (usize, IkError)> {
    use crate::trajectory::{JointTrajectory, first_derivative, second_derivative};
    let dof = chain.dof();
    chain.check_dof(seed.len()).map_err(|e| (0, e.into()))?;
    let mut ik = IkSolver::new(chain, IkOptions::along_trajectory());
    let mut best_err: Option<(usize, IkError)> = None;
    let seeds =
        std::iter::once(seed.to_vec()).chain((0..=EXTRA_SEEDS).map(|k| extra_seed(chain, k)));
    for first_seed in seeds {
        match track(chain, &mut ik, poses, &first_seed) {
            Ok(all) => {
                let dq = first_derivative(&all, dof, dt);
                let ddq = second_derivative(&all, dof, dt);
                return JointTrajectory::new(t0, dt, dof, all, Some(dq), Some(ddq)).map_err(|_| {
                    (
                        poses.len(),
                        IkError::NotReached {
                            iterations: 0,
                            position_error: f64::NAN,
                            rotation_error: f64::NAN,
                        },
                    )
                });
            }
            Err((i, e)) => {
                if matches!(e, IkError::NonFinite | IkError::Chain(_)) {
                    return Err((i, e));
                }
                if best_err.as_ref().is_none_or(|(b, _)| i > *b) {
                    best_err = Some((i, e));
                }
            }
        }
    }
    Err(best_err.unwrap_or((
        0,
        IkError::NotReached {
            iterations: 0,
            position_error: f64::NAN,
            rotation_error: f64::NAN,
        },
    )))
}

/// IK along `poses` from `seed`, each sample warm-started at the previous one: the joint
/// positions, or the first sample that fails and why.
fn track(
    chain: &Chain,
    ik: &mut IkSolver,
    poses: &[Pose],
    seed: &[f64],
) -> Result<Vec<f64>, (usize, IkError)> {
    let dof = chain.dof();
    let mut prev = seed.to_vec();
    let mut q = vec![0.0; dof];
    let mut all = Vec::with_capacity(poses.len() * dof);
    for (i, p) in poses.iter().enumerate() {
        ik.solve(chain, p, &prev, &prev, &mut q)
            .map_err(|e| (i, e))?;
        all.extend_from_slice(&q);
        prev.copy_from_slice(&q);
    }
    Ok(all)
}
