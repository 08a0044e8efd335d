//! Inverse kinematics of the flange pose: damped least squares on the geometric Jacobian,
//! with a null-space pull toward a rest configuration and the joint position limits
//! respected. Allocation-free after [`IkSolver::new`].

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
            let j = &self.data.jacobian;
            let e = Vector6::new(dr.x, dr.y, dr.z, dp.x, dp.y, dp.z);
            let mut a = Matrix6::<f64>::zeros();
            for r in 0..6 {
                for c in 0..6 {
                    a[(r, c)] = j.row(r).dot(&j.row(c));
                }
                a[(r, r)] += lam2;
            }
            // The null-space projector uses (almost) no damping: a damped one leaks the pull
            // into the task and stalls convergence at ~λ²·|z|.
            let mut a0 = a;
            for r in 0..6 {
                a0[(r, r)] += 1e-12 - lam2;
            }
            let (Some(chol), Some(chol0)) = (a.cholesky(), a0.cholesky()) else {
                break;
            };
            let y = chol.solve(&e);
            // Null-space pull: z − Jᵀ A⁻¹ J z.
            for ((p, &qr), &qi) in self.pull.iter_mut().zip(rest).zip(&self.q) {
                *p = self.opts.null_gain * (qr - qi);
            }
            let mut jz = Vector6::<f64>::zeros();
            for (k, &z) in self.pull.iter().enumerate() {
                for r in 0..6 {
                    jz[r] += j[(r, k)] * z;
                }
            }
            let yz = chol0.solve(&jz);
            let mut largest: f64 = 0.0;
            for (k, (s, &z)) in self.step.iter_mut().zip(&self.pull).enumerate() {
                let col = j.column(k);
                *s = col.dot(&y) + z - col.dot(&yz);
                largest = largest.max(s.abs());
            }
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
}

/// Joint trajectory through flange poses `W_T_F` (one per sample, `dt` s apart from `t0`):
/// IK at each sample seeded with, and pulled toward, the previous solution (the first with
/// `seed`); velocities and accelerations are the finite differences of
/// [`crate::trajectory`]. On failure, the sample index and IK's error.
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
    let mut ik = IkSolver::new(chain, IkOptions::default());
    let mut prev = seed.to_vec();
    let mut q = vec![0.0; dof];
    let mut all = Vec::with_capacity(poses.len() * dof);
    for (i, p) in poses.iter().enumerate() {
        ik.solve(chain, p, &prev, &prev, &mut q)
            .map_err(|e| (i, e))?;
        all.extend_from_slice(&q);
        prev.copy_from_slice(&q);
    }
    let dq = first_derivative(&all, dof, dt);
    let ddq = second_derivative(&all, dof, dt);
    JointTrajectory::new(t0, dt, dof, all, Some(dq), Some(ddq)).map_err(|_| {
        (
            poses.len(),
            IkError::NotReached {
                iterations: 0,
                position_error: f64::NAN,
                rotation_error: f64::NAN,
            },
        )
    })
}
