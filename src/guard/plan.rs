//! The correction loop of paper Fig. 3 on a joint trajectory.
//!
//! Each iteration predicts every sample, takes the first run of samples whose margin is
//! above `−safety`, and corrects its worst sample: [`reorient`](crate::guard::reorient::reorient) finds the rotation of the
//! object about its centre of mass, IK maps the rotated object pose to joints (seeded and
//! pulled toward the current configuration), and [`Retimer`] replaces the window from
//! `half_window` before the run to `half_window` after it by two jerk-limited segments of the
//! original durations (widening the window by 1.5× up to `max_half_window` when Ruckig needs
//! longer). Samples before the first window are never touched.
//!
//! When orientation alone cannot make a sample safe (no rotation within `max_angle` reaches
//! `−safety`, IK fails, or no window is feasible), the result is *unresolved*, and the
//! paper's fallback is applied to the original trajectory: slowing it down by the smallest
//! time-scaling factor (in steps of 0.05, up to 4) that makes every sample safe. The
//! duration then grows, and the result says by how much.

use crate::dynamics::GraspedObject;
use crate::grasp::Gsfs;
use crate::guard::reorient::ReorientOptions;
use crate::guard::retime::{DOF, RetimeError, RetimeOptions, Retimer, Window};
use crate::guard::step::{TargetError, first_unsafe, reorientation_target, window_halves};
use crate::margin::{MarginSeries, evaluate};
use crate::predict::{PredictedSeries, Predictor};
use crate::robot::Chain;
use crate::robot::ik::{IkOptions, IkSolver};
use crate::trajectory::{JointTrajectory, first_derivative, hermite5};

/// Settings of the loop.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct GuardOptions {
    /// Reorientation (its `safety` is the loop's target margin).
    pub reorient: ReorientOptions,
    /// Re-timing.
    pub retime: RetimeOptions,
    /// Inverse kinematics.
    pub ik: IkOptions,
    /// Iteration bound of the loop (0 means the default, 30).
    pub max_iterations: usize,
}

/// One correction.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Correction {
    /// Time of the corrected sample (s).
    pub t: f64,
    /// Reorientation from the previous sample (degrees).
    pub angle_deg: f64,
    /// Margin there before.
    pub margin_before: f64,
    /// Margin of the rotated wrench (before re-timing changes the motion around it).
    pub margin_after: f64,
    /// Window start (s).
    pub window_start: f64,
    /// Window end (s).
    pub window_end: f64,
}

/// Why a sample stayed unsafe.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Unresolved {
    /// Time of the sample (s).
    pub t: f64,
    /// Its margin.
    pub margin: f64,
    /// What failed.
    pub reason: String,
}

/// What the loop produced.
#[derive(Debug, Clone)]
pub struct GuardResult {
    /// The corrected trajectory (same duration) — or the slowed one when `slowdown` is set.
    pub trajectory: JointTrajectory,
    /// Corrections in the order they were made.
    pub corrections: Vec<Correction>,
    /// Loop iterations.
    pub iterations: usize,
    /// Duration before (s).
    pub duration_before: f64,
    /// Duration after (s).
    pub duration_after: f64,
    /// Every sample of the result within the position, velocity, acceleration and
    /// (finite-difference) jerk limits.
    pub limits_ok: bool,
    /// What orientation alone could not fix (empty when resolved).
    pub unresolved: Vec<Unresolved>,
    /// The time-scaling factor of the fallback, when it was applied and made the trajectory
    /// safe.
    pub slowdown: Option<f64>,
    /// Margins of the result.
    pub margins: MarginSeries,
    /// Predictions of the result.
    pub predicted: PredictedSeries,
    /// Margins of the input.
    pub margins_before: MarginSeries,
}

/// Errors that are not "unsafe": the inputs cannot be processed at all.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GuardError {
    /// The chain is not a seven-joint chain.
    #[error("the guard re-times 7-joint chains; this one has {0}")]
    Dof(usize),
    /// Prediction failed.
    #[error("prediction failed: {0}")]
    Predict(String),
}

fn predict(
    p: &mut Predictor,
    gsfs: &Gsfs,
    t: &JointTrajectory,
) -> Result<(PredictedSeries, MarginSeries), GuardError> {
    let s = p
        .predict_joint_trajectory(t)
        .map_err(|e| GuardError::Predict(e.to_string()))?;
    let m = evaluate(gsfs, &s);
    Ok((s, m))
}

/// Checks every limit of `t` for `chain` (jerks as finite differences of the accelerations).
pub fn within_limits(chain: &Chain, t: &JointTrajectory) -> bool {
    first_limit_violation(chain, t).is_none()
}

/// The first violation of `chain`'s limits in `t` and the sample where it is: positions
/// first (the most basic limit), then velocities, accelerations and jerks (finite
/// differences of the accelerations), each scanned over the whole trajectory; `None` when
/// `t` is feasible for the robot.
pub fn first_limit_violation(
    chain: &Chain,
    t: &JointTrajectory,
) -> Option<(usize, crate::robot::LimitViolation)> {
    let l = chain.limits();
    let first = |f: &dyn Fn(usize) -> Option<crate::robot::LimitViolation>| {
        (0..t.len()).find_map(|i| f(i).map(|v| (i, v)))
    };
    let jerk = t.jerks();
    let dof = t.dof().max(1);
    first(&|i| t.sample(i).and_then(|s| l.check_position(s.q)))
        .or_else(|| first(&|i| t.sample(i).and_then(|s| l.check_velocity(s.dq))))
        .or_else(|| first(&|i| t.sample(i).and_then(|s| l.check_acceleration(s.ddq))))
        .or_else(|| {
            first(&|i| {
                jerk.get(i * dof..(i + 1) * dof)
                    .and_then(|j| l.check_jerk(j))
            })
        })
}

/// Runs the loop on `traj` for `object` held by `chain` with grasp space `gsfs`.
pub fn optimize(
    chain: &Chain,
    object: &GraspedObject,
    gsfs: &Gsfs,
    traj: &JointTrajectory,
    opts: &GuardOptions,
) -> Result<GuardResult, GuardError> {
    if chain.dof() != DOF {
        return Err(GuardError::Dof(chain.dof()));
    }
    let safety = opts.reorient.safety;
    let max_iter = if opts.max_iterations == 0 {
        30
    } else {
        opts.max_iterations
    };
    let dt = traj.dt();
    let n = traj.len();
    let mut predictor = Predictor::new(chain.clone(), object.clone());
    let mut ik = IkSolver::new(chain, opts.ik);
    let mut retimer =
        Retimer::new(chain.limits(), dt, opts.retime).map_err(|_| GuardError::Dof(chain.dof()))?;
    let (mut q, mut dq, mut ddq) = (
        traj.positions().to_vec(),
        traj.velocities().to_vec(),
        traj.accelerations().to_vec(),
    );
    let build = |q: &[f64], dq: &[f64], ddq: &[f64]| {
        JointTrajectory::new(
            traj.t0(),
            dt,
            DOF,
            q.to_vec(),
            Some(dq.to_vec()),
            Some(ddq.to_vec()),
        )
    };
    let (_, margins_before) = predict(&mut predictor, gsfs, traj)?;
    let mut corrections = Vec::new();
    let mut unresolved = Vec::new();
    let mut iterations = 0;
    let mut current = traj.clone();
    loop {
        let (series, m) = predict(&mut predictor, gsfs, &current)?;
        let Some((run_start, k, run_end)) =
            first_unsafe(|i| m.margins[i], 0, m.margins.len(), safety)
        else {
            break;
        };
        if iterations >= max_iter {
            unresolved.push(Unresolved {
                t: current.time(k),
                margin: m.margins[k],
                reason: format!("still unsafe after {max_iter} iterations"),
            });
            break;
        }
        iterations += 1;
        let fail = |reason: String| Unresolved {
            t: current.time(k),
            margin: m.margins[k],
            reason,
        };
        if k == 0 || k + 1 >= n {
            unresolved.push(fail("the first or last sample cannot be re-timed".into()));
            break;
        }
        let target = match reorientation_target(
            gsfs,
            chain,
            &mut ik,
            &object.mount,
            &opts.reorient,
            &series.samples[k - 1].state.pose,
            &series.samples[k].state.pose,
            &series.samples[k].wrench,
            &q[k * DOF..(k + 1) * DOF],
        ) {
            Ok(t) => t,
            Err(TargetError::NoRotation { margin, angle }) => {
                unresolved.push(fail(format!(
                    "no reorientation within {:.0}° reaches margin −{safety} (best {:.4} at {:.1}°)",
                    opts.reorient.max_angle.to_degrees(),
                    margin,
                    angle.to_degrees()
                )));
                break;
            }
            Err(TargetError::Unreachable(e)) => {
                unresolved.push(fail(format!("the reoriented pose is unreachable: {e}")));
                break;
            }
        };
        let mut done: Result<Window, RetimeError> = Err(RetimeError::Shape);
        for half in window_halves(&opts.retime) {
            let w = (half / dt).round() as usize;
            let window = Window {
                start: run_start.saturating_sub(w),
                slip: k,
                end: (run_end + w).min(n - 1),
            };
            if window.start < window.slip && window.slip < window.end && window.end < n {
                match retimer.retime(&mut q, &mut dq, &mut ddq, window, &target.q) {
                    Ok(()) => {
                        done = Ok(window);
                        break;
                    }
                    Err(e) => done = Err(e),
                }
            }
        }
        match done {
            Ok(w) => {
                corrections.push(Correction {
                    t: current.time(k),
                    angle_deg: target.angle.to_degrees(),
                    margin_before: target.margin_before,
                    margin_after: target.margin_after,
                    window_start: current.time(w.start),
                    window_end: current.time(w.end),
                });
                current = build(&q, &dq, &ddq).map_err(|e| GuardError::Predict(e.to_string()))?;
            }
            Err(e) => {
                unresolved.push(fail(format!(
                    "no jerk-limited window up to ±{} s: {e}",
                    opts.retime.max_half_window
                )));
                break;
            }
        }
    }
    let mut slowdown = None;
    if !unresolved.is_empty() {
        // Fallback: the original, slowed down.
        let mut factor = 1.05;
        while factor <= 4.0 + 1e-9 {
            let slowed = time_scaled(traj, factor);
            let (_, m) = predict(&mut predictor, gsfs, &slowed)?;
            if m.margins.iter().all(|&x| x <= -safety) {
                slowdown = Some(factor);
                current = slowed;
                break;
            }
            factor += 0.05;
        }
    }
    let (predicted, margins) = predict(&mut predictor, gsfs, &current)?;
    Ok(GuardResult {
        limits_ok: within_limits(chain, &current),
        duration_before: traj.duration(),
        duration_after: current.duration(),
        trajectory: current,
        corrections,
        iterations,
        unresolved,
        slowdown,
        margins,
        predicted,
        margins_before,
    })
}

/// `traj` slowed down by `factor`: `q_s(t) = q(t / factor)`, resampled at the same step by
/// quintic Hermite interpolation of each joint's position, velocity and acceleration (exact
/// for quintics, C2 across samples).
pub fn time_scaled(traj: &JointTrajectory, factor: f64) -> JointTrajectory {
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
    // Four or more samples always (the input had them and factor ≥ 1).
    JointTrajectory::new(traj.t0(), dt, dof, out, Some(dqs), Some(ddqs))
        .unwrap_or_else(|_| traj.clone())
}
