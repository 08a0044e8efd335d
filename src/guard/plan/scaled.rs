//! The whole trajectory slowed down: the paper's fallback, and the time scaling itself.

use super::*;

/// The paper's fallback: `traj` slowed down uniformly by the smallest factor in steps of
/// 0.05 from 1.05 up to 4 ([`time_scaled`]) that makes every sample safe by `safety`, with
/// that factor; `None` when none does.
pub fn uniform_slowdown(
    predictor: &mut Predictor,
    gsfs: &Gsfs,
    traj: &JointTrajectory,
    safety: f64,
) -> Result<Option<(f64, JointTrajectory)>, GuardError> {
    for step in 1..=60 {
        let factor = 1.0 + 0.05 * step as f64;
        let slowed = time_scaled(traj, factor)?;
        let ms = margin_series(predictor, gsfs, &slowed)?;
        if ms.margins.iter().all(|&x| x <= -safety) {
            return Ok(Some((factor, slowed)));
        }
    }
    Ok(None)
}

/// `traj` slowed down by `factor`: `q_s(t) = q(t / factor)`, resampled at the same step by
/// quintic Hermite interpolation of each joint's position, velocity and acceleration (exact
/// for quintics, C2 across samples). An error, not the unscaled input, when the samples do
/// not make a trajectory (a `factor` that is not finite and ≥ 1 can leave too few).
pub fn time_scaled(
    traj: &JointTrajectory,
    factor: f64,
) -> Result<JointTrajectory, TrajectoryError> {
    let dt = traj.dt();
    let n = ((traj.duration() * factor) / dt).round() as usize + 1;
    let dof = traj.dof();
    let (q, dq, ddq) = (traj.positions(), traj.velocities(), traj.accelerations());
    let last = traj.len() - 1;
    let mut out = Vec::with_capacity(n * dof);
    for i in 0..n {
        let u = (i as f64 * dt / factor) / dt; // original sample coordinate
        let k = (u.floor() as usize).min(last.saturating_sub(1));
        let s = (u - k as f64).clamp(0.0, 1.0);
        for j in 0..dof {
            let at = |i: usize| (q[i * dof + j], dq[i * dof + j], ddq[i * dof + j]);
            out.push(hermite5(at(k), at(k + 1), dt, s).0);
        }
    }
    let dqs = first_derivative(&out, dof, dt);
    let ddqs = first_derivative(&dqs, dof, dt);
    JointTrajectory::new(traj.t0(), dt, dof, out, Some(dqs), Some(ddqs))
}
