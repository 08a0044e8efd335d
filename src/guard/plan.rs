//! The correction loop of paper Fig. 3 on a joint trajectory.

use crate::dynamics::GraspedObject;
use crate::grasp::Gsfs;
use crate::guard::correction::{TargetError, first_unsafe, reorientation_target, window_halves};
use crate::guard::reorient::ReorientOptions;
use crate::guard::retime::{DOF, MIN_DOF, RetimeError, RetimeOptions, Retimer, Window};
use crate::guard::slowdown::{LocalSlowdown, Samples, SlowdownOptions};
use crate::margin::MarginSeries;
use crate::predict::Predictor;
use crate::robot::ik::{IkError, IkOptions, IkSolver};
use crate::robot::{Chain, ChainError};
use crate::trajectory::{JointTrajectory, TrajectoryError, first_derivative, hermite5};

mod scaled;
mod series;

pub use scaled::{time_scaled, uniform_slowdown};
use series::*;

/// Settings of the loop.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct GuardOptions {
    /// Reorientation (its `safety` is the loop's target margin).
    pub reorient: ReorientOptions,
    /// Re-timing.
    pub retime: RetimeOptions,
    /// Inverse kinematics.
    pub ik: IkOptions,
    /// Corrections tried per violation before they are undone and it is slowed down locally
    /// instead (0 means the default, [`DEFAULT_ITERATIONS_PER_VIOLATION`]).
    pub max_iterations: usize,
    /// The local slow-down (its factor bound and ramp lengths).
    pub slowdown: SlowdownOptions,
    /// What to do at a violation.
    pub strategy: Strategy,
}

/// Default of [`GuardOptions::max_iterations`]: corrections tried per violation. The
/// paper's tasks need 1–3; a violation that is not clean after 8 is one where each
/// reorientation's re-timing makes the next violation (measured on the generated
/// pick-and-place workload: such runs went on for 25+ corrections of 20–35° and ended
/// unresolved), so they are undone and the stretch is slowed down instead.
pub const DEFAULT_ITERATIONS_PER_VIOLATION: usize = 8;

/// What the loop does at a violation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Strategy {
    /// Reorient where the motion leaves headroom; slow down locally where it does not (no
    /// rotation, IK or window works, or the violation's budget is spent).
    #[default]
    ReorientThenSlow,
    /// The paper's loop: reorientation only; a violation it cannot fix is unresolved, and
    /// the whole original is then slowed down uniformly (duration kept or the fallback).
    ReorientOnly,
    /// Local slow-down at every violation, no reorientation.
    SlowOnly,
}

/// One local slow-down (times in the result's timeline; see
/// [`LocalSlowdown`](crate::guard::LocalSlowdown)).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct LocalSlowdownDone {
    /// Time of the worst sample of the violation it fixes (s).
    pub t: f64,
    /// Its margin before.
    pub margin_before: f64,
    /// First sample of the slowed stretch (s).
    pub start: f64,
    /// Last sample of the slowed stretch (s).
    pub end: f64,
    /// Peak slow-down factor on the plateau.
    pub factor: f64,
    /// Duration added (s).
    pub added: f64,
    /// Length of the ramp into the slowed plateau (s; 0 when the stretch starts at rest).
    pub ramp_in: f64,
    /// Length of the ramp out of it (s; 0 when the stretch ends at rest).
    pub ramp_out: f64,
    /// Why reorientation was not used there.
    pub why: String,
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
    /// The corrected trajectory: same duration unless `slowdowns` (local) is not empty — or
    /// the uniformly slowed original when `slowdown` is set.
    pub trajectory: JointTrajectory,
    /// Corrections in the order they were made.
    pub corrections: Vec<Correction>,
    /// Local slow-downs in the order they were made.
    pub slowdowns: Vec<LocalSlowdownDone>,
    /// Loop iterations (reorientation attempts), over all violations.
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
    /// Margins of the input.
    pub margins_before: MarginSeries,
}

/// Errors that are not "unsafe": the inputs cannot be processed at all.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GuardError {
    /// The chain has neither 6 nor 7 joints.
    #[error("the guard re-times 6- and 7-joint chains; this one has {0}")]
    Dof(usize),
    /// The chain rejected a sample (its joint vectors do not fit the chain).
    #[error("prediction failed: {0}")]
    Predict(#[from] ChainError),
    /// A sample index past the trajectory's end.
    #[error("sample {index} is outside the trajectory ({len} samples)")]
    SampleOutside {
        /// The index asked for.
        index: usize,
        /// Samples the trajectory has.
        len: usize,
    },
    /// The corrected samples do not make a trajectory.
    #[error("the corrected trajectory: {0}")]
    Trajectory(#[from] TrajectoryError),
}

/// What one reorientation step needs besides the trajectory.
struct Step<'a, 'm> {
    chain: &'a Chain,
    object: &'a GraspedObject,
    gsfs: &'a Gsfs,
    opts: &'a GuardOptions,
    predictor: &'a mut Predictor<'m>,
    ik: &'a mut IkSolver,
    retimer: &'a mut Retimer,
    dt: f64,
}

/// Reorients the worst sample `k` of the unsafe run `run_start..=run_end` and re-times a
/// window around the run in place: the window and the target, or why not (in words).
/// Why a run was not corrected by reorientation (what `Unresolved::reason` and
/// `LocalSlowdownDone::why` say).
#[derive(Debug, Clone, thiserror::Error)]
enum NotReoriented {
    /// Corrections there were undone because they did not make it safe.
    #[error("{0} reorientations there did not make it safe (undone)")]
    Undone(usize),
    /// The run's budget of corrections is spent.
    #[error("still unsafe after {0} corrections")]
    Budget(usize),
    /// `--strategy slow-only`.
    #[error("local slow-down only (no reorientation asked for)")]
    SlowOnly,
    /// A sample could not be predicted.
    #[error("prediction failed: {0}")]
    Prediction(ChainError),
    /// No rotation within the largest angle reaches the margin.
    #[error(
        "no reorientation within {max_deg:.0}° reaches margin −{safety} (best {margin:.4} at {angle_deg:.1}°)"
    )]
    NoRotation {
        /// The largest angle tried (degrees).
        max_deg: f64,
        /// The margin asked for.
        safety: f64,
        /// The best margin found.
        margin: f64,
        /// At this angle (degrees).
        angle_deg: f64,
    },
    /// IK found no configuration for the reoriented pose.
    #[error("the reoriented pose is unreachable: {0}")]
    Unreachable(IkError),
    /// No window up to the largest half-width could be re-timed.
    #[error("no jerk-limited window up to ±{max_half_s} s: {last}")]
    NoWindow {
        /// The largest half-width tried (s).
        max_half_s: f64,
        /// Ruckig's (or the window's) last refusal.
        last: RetimeError,
    },
}

fn reorient_and_retime(
    st: &mut Step<'_, '_>,
    (q, dq, ddq): (&mut [f64], &mut [f64], &mut [f64]),
    (run_start, k, run_end): (usize, usize, usize),
) -> Result<(Window, crate::guard::correction::Target), NotReoriented> {
    let d = st.chain.dof();
    let n = q.len() / d;
    let row = |i: usize| i * d..(i + 1) * d;
    let predict = |p: &mut Predictor, i: usize| {
        p.predict(&q[row(i)], &dq[row(i)], &ddq[row(i)])
            .map_err(NotReoriented::Prediction)
    };
    let (prev, cur) = (predict(st.predictor, k - 1)?, predict(st.predictor, k)?);
    let safety = st.opts.reorient.safety;
    let target = match reorientation_target(
        st.gsfs,
        st.chain,
        st.ik,
        &st.object.mount,
        &st.opts.reorient,
        &prev.state.pose,
        &cur.state.pose,
        &cur.wrench,
        &q[row(k)],
    ) {
        Ok(t) => t,
        Err(TargetError::NoRotation { margin, angle }) => {
            return Err(NotReoriented::NoRotation {
                max_deg: st.opts.reorient.max_angle.to_degrees(),
                safety,
                margin,
                angle_deg: angle.to_degrees(),
            });
        }
        Err(TargetError::Unreachable(e)) => return Err(NotReoriented::Unreachable(e)),
    };
    let dt = st.dt;
    let mut last = RetimeError::Shape;
    for half in window_halves(&st.opts.retime) {
        let w = (half / dt).round() as usize;
        let window = Window {
            start: run_start.saturating_sub(w),
            slip: k,
            end: (run_end + w).min(n - 1),
        };
        if window.start < window.slip && window.slip < window.end && window.end < n {
            match st.retimer.retime(q, dq, ddq, window, &target.q[..d]) {
                Ok(()) => return Ok((window, target)),
                Err(e) => last = e,
            }
        }
    }
    Err(NotReoriented::NoWindow {
        max_half_s: st.opts.retime.max_half_window,
        last,
    })
}

/// Moves the times of earlier steps that lie after `after` (s) by `by` (s): a local
/// slow-down shifts every later sample.
fn shift_later(
    corrections: &mut [Correction],
    slowdowns: &mut [LocalSlowdownDone],
    after: f64,
    by: f64,
) {
    let shift = |t: &mut f64| {
        if *t > after + 1e-12 {
            *t += by;
        }
    };
    for c in corrections {
        shift(&mut c.t);
        shift(&mut c.window_start);
        shift(&mut c.window_end);
    }
    for s in slowdowns {
        shift(&mut s.t);
        shift(&mut s.start);
        shift(&mut s.end);
    }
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
    first(&|i| t.sample(i).and_then(|s| l.check_position(s.q)))
        .or_else(|| first(&|i| t.sample(i).and_then(|s| l.check_velocity(s.dq))))
        .or_else(|| first(&|i| t.sample(i).and_then(|s| l.check_acceleration(s.ddq))))
        .or_else(|| {
            first(&|i| {
                let mut j = [0.0; MAX_JOINTS];
                let dof = t.dof().min(MAX_JOINTS);
                t.jerk_at(i, &mut j[..dof])
                    .and_then(|()| l.check_jerk(&j[..dof]))
            })
        })
}

/// The most joints [`first_limit_violation`] checks the jerks of (a serial arm has 6 or 7).
const MAX_JOINTS: usize = 16;

/// Runs the loop on `traj` for `object` held by `chain` with grasp space `gsfs`.
///
/// Cost grows with the work, not with the trajectory: every sample is predicted once at the
/// start and once at the end (the result's margins, from scratch); in between only the
/// samples a correction changed are predicted again, the search for the next unsafe run
/// resumes at the first changed sample (every sample before it is unchanged and was safe),
/// and the iteration budget is per violation.
///
/// Each iteration predicts every sample, takes the first run of samples whose margin is
/// above `−safety`, and corrects its worst sample: [`reorient`](crate::guard::reorient::reorient) finds the rotation of the
/// object about its centre of mass, IK maps the rotated object pose to joints (seeded and
/// pulled toward the current configuration), and [`Retimer`] replaces the window from
/// `half_window` before the run to `half_window` after it by two jerk-limited segments of the
/// original durations (widening the window by 1.5× up to `max_half_window` when Ruckig needs
/// longer). Samples before the first window are never touched.
///
/// When orientation alone cannot make a sample safe (no rotation within `max_angle` reaches
/// `−safety`, IK fails, or no window is feasible), the result is *unresolved*, and the
/// paper's fallback is applied to the original trajectory: slowing it down by the smallest
/// time-scaling factor (in steps of 0.05, up to 4) that makes every sample safe. The
/// duration then grows, and the result says by how much.
pub fn optimize(
    chain: &Chain,
    object: &GraspedObject,
    gsfs: &Gsfs,
    traj: &JointTrajectory,
    opts: &GuardOptions,
) -> Result<GuardResult, GuardError> {
    let dof = chain.dof();
    if !(MIN_DOF..=DOF).contains(&dof) {
        return Err(GuardError::Dof(dof));
    }
    let safety = opts.reorient.safety;
    let budget = if opts.max_iterations == 0 {
        DEFAULT_ITERATIONS_PER_VIOLATION
    } else {
        opts.max_iterations
    };
    let dt = traj.dt();
    let mut predictor = Predictor::new(chain, object);
    let mut ik = IkSolver::new(chain, opts.ik);
    let mut retimer =
        Retimer::new(chain.limits(), dt, opts.retime).map_err(|_| GuardError::Dof(chain.dof()))?;
    let mut slower = LocalSlowdown::new(chain.limits(), dt, opts.slowdown);
    let margins_before = margin_series(&mut predictor, gsfs, traj)?;
    let (mut q, mut dq, mut ddq) = (
        with_slack(traj.positions()),
        with_slack(traj.velocities()),
        with_slack(traj.accelerations()),
    );
    let mut m = with_slack(&margins_before.margins);
    let mut corrections = Vec::new();
    let mut slowdowns = Vec::new();
    let mut unresolved = Vec::new();
    let mut iterations = 0;
    // Samples before `from` are unchanged since they were found safe.
    let mut from = 0;
    // The violation being worked on: its changes end at `cluster_end`; `spent` iterations.
    let (mut cluster_end, mut spent) = (None::<usize>, 0usize);
    // The violation's samples as they were before its first correction, to undo
    // reorientations that do not converge.
    let mut before = Snapshot::default();
    let reach = (opts.retime.max_half_window / dt).ceil() as usize + 1;
    let time = |i: usize| traj.t0() + i as f64 * dt;
    let mut undone = 0;
    while let Some((run_start, k, run_end)) = first_unsafe(|i| m[i], from, m.len(), safety) {
        let n = m.len();
        if cluster_end.is_none_or(|e| run_start > e) {
            spent = 0;
            undone = 0;
            before.start(corrections.len(), dof);
        }
        if spent >= budget && opts.strategy == Strategy::ReorientThenSlow && before.holds() {
            // Reorientation did not converge here: undo it and slow the original down.
            undone = corrections.len() - before.corrections;
            from = from.min(before.restore(&mut q, &mut dq, &mut ddq, &mut m));
            corrections.truncate(before.corrections);
            before.invalidate();
            spent = budget + 1;
            continue;
        }
        let fail = |reason: String| Unresolved {
            t: time(k),
            margin: m[k],
            reason,
        };
        if k == 0 || k + 1 >= n {
            unresolved.push(fail("the first or last sample cannot be re-timed".into()));
            from = run_end + 1;
            cluster_end = None;
            continue;
        }
        iterations += 1;
        spent += 1;
        if spent <= budget && opts.strategy != Strategy::SlowOnly {
            before.cover(
                (&q, &dq, &ddq, &m),
                run_start.saturating_sub(reach),
                (run_end + reach).min(n - 1),
            );
        }
        let attempt = if spent > budget {
            Err(if undone > 0 {
                NotReoriented::Undone(undone)
            } else {
                NotReoriented::Budget(budget)
            })
        } else if opts.strategy == Strategy::SlowOnly {
            Err(NotReoriented::SlowOnly)
        } else {
            reorient_and_retime(
                &mut Step {
                    chain,
                    object,
                    gsfs,
                    opts,
                    predictor: &mut predictor,
                    ik: &mut ik,
                    retimer: &mut retimer,
                    dt,
                },
                (&mut q, &mut dq, &mut ddq),
                (run_start, k, run_end),
            )
        };
        match attempt {
            Ok((w, target)) => {
                corrections.push(Correction {
                    t: time(k),
                    angle_deg: target.angle.to_degrees(),
                    margin_before: target.margin_before,
                    margin_after: target.margin_after,
                    window_start: time(w.start),
                    window_end: time(w.end),
                });
                predict_range(
                    &mut predictor,
                    gsfs,
                    (&q, &dq, &ddq),
                    &mut m,
                    w.start..=w.end,
                )?;
                from = w.start;
                cluster_end = Some(cluster_end.map_or(w.end, |e| e.max(w.end)));
            }
            Err(why) if opts.strategy == Strategy::ReorientOnly => {
                unresolved.push(fail(why.to_string()));
                from = run_end + 1;
                cluster_end = None;
            }
            Err(why) => {
                let margin_before = m[k];
                let samples = Samples {
                    q: &q,
                    dq: &dq,
                    ddq: &ddq,
                    margins: &m,
                };
                before.invalidate();
                match slower.plan(&mut predictor, gsfs, samples, (run_start, run_end), safety) {
                    Ok(st) => {
                        let (nq, ndq, ndd, nm) = slower.stretch_samples();
                        let rows = st.start * dof..(st.end + 1) * dof;
                        splice(&mut q, rows.clone(), nq);
                        splice(&mut dq, rows.clone(), ndq);
                        splice(&mut ddq, rows, ndd);
                        splice(&mut m, st.start..st.end + 1, nm);
                        let added = st.added as f64 * dt;
                        shift_later(&mut corrections, &mut slowdowns, time(st.end), added);
                        slowdowns.push(LocalSlowdownDone {
                            t: time(k),
                            margin_before,
                            start: time(st.start),
                            end: time(st.end + st.added),
                            factor: st.factor,
                            added,
                            ramp_in: st.ramp_in,
                            ramp_out: st.ramp_out,
                            why: why.to_string(),
                        });
                        from = st.start;
                        cluster_end = Some(st.end + st.added);
                    }
                    Err(e) => {
                        unresolved.push(fail(format!("{why}; {e}")));
                        from = run_end + 1;
                        cluster_end = None;
                    }
                }
            }
        }
        if iterations > budget * (margins_before.violations.len() + 1) * 4 {
            // A correction loop that keeps creating violations: stop and say so.
            if let Some((_, k, _)) = first_unsafe(|i| m[i], from, m.len(), safety) {
                unresolved.push(Unresolved {
                    t: time(k),
                    margin: m[k],
                    reason: format!("still unsafe after {iterations} iterations in all"),
                });
            }
            break;
        }
    }
    let mut current = JointTrajectory::new(traj.t0(), dt, dof, q, Some(dq), Some(ddq))?;
    let mut slowdown = None;
    if !unresolved.is_empty() {
        // Last resort: the original, slowed down uniformly.
        if let Some((f, slowed)) = uniform_slowdown(&mut predictor, gsfs, traj, safety)? {
            slowdown = Some(f);
            current = slowed;
        }
    }
    // The result's margins from scratch, not from the spliced bookkeeping.
    let margins = margin_series(&mut predictor, gsfs, &current)?;
    Ok(GuardResult {
        limits_ok: within_limits(chain, &current),
        duration_before: traj.duration(),
        duration_after: current.duration(),
        trajectory: current,
        corrections,
        slowdowns,
        iterations,
        unresolved,
        slowdown,
        margins,
        margins_before,
    })
}
