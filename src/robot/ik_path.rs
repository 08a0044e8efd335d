//! A joint trajectory the robot can follow through a sequence of flange poses: which of the
//! arm's solutions a Cartesian trajectory is executed on, chosen by the limits, not by the
//! first seed that carries through.
//!
//! A 7-joint arm realises a flange pose on a one-dimensional self-motion manifold per
//! branch (elbow, wrist), so a pose sequence has many joint trajectories, and the one IK
//! finds depends on where it starts and on how it spends the redundancy on the way. Here:
//!
//! - **Start:** the first pose is solved from the caller's seed and from
//!   [`FollowOptions::extra_seeds`] more spread over the joint ranges (the middle of the
//!   ranges, then Halton points), each pulled toward its seed in the null space, so the
//!   starts cover the branches and the self-motion of each.
//! - **Tracking:** each next sample starts from the previous one moved on at its velocity,
//!   plus a self-motion acceleration — toward the middle of a joint's range inside the band
//!   of [`FollowOptions::limit_band`] next to each position limit, minus a damping of the
//!   self-motion velocity, projected into the Jacobian's null space and capped at
//!   [`FollowOptions::null_acceleration`] of the acceleration limits — and is then brought
//!   onto the pose by damped least squares without any null-space term (a minimum-norm
//!   correction of the prediction: the minimum-acceleration solution). The self-motion is a
//!   damped spring: continuous in acceleration, so the jerk stays bounded, and away from
//!   the limits only where a limit is near.
//! - **Choice:** every start that carries through every pose is scored by the highest
//!   fraction of a limit its joint trajectory uses ([`limit_use`]: position from the
//!   middle of the range, velocity, acceleration, jerk, by the finite differences of
//!   [`crate::trajectory`]), and the lowest score wins. It is followable when that score
//!   is at most 1. When no start is, every seed is tracked again with a wider, stiffer
//!   band, and then with the least joint velocity each sample (no self-motion carried
//!   over), before the input is called infeasible; the error names the best found.
//!
//! Joint velocities and accelerations of the result are finite differences of its positions,
//! as [`crate::trajectory::JointTrajectory::new`] makes them.

use nalgebra::{Matrix6, Vector6};

use super::ik::extra_seed;
use super::{Chain, ChainData, IkError, IkOptions, IkSolver, LimitKind};
use crate::spatial::Pose;
use crate::trajectory::{JointTrajectory, first_derivative, second_derivative};

/// Settings of [`follow_poses`], with the defaults of [`FollowOptions::default`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FollowOptions {
    /// First-pose seeds tried after the caller's (default 48): the middle of the ranges,
    /// then Halton points over them.
    pub extra_seeds: usize,
    /// Width of the band next to each position limit in which the self-motion pushes a joint
    /// back toward the middle, as a fraction of the joint's range (default 0.15).
    pub limit_band: f64,
    /// Stiffness of that push (1/s², default 16: a 4 rad/s spring).
    pub null_stiffness: f64,
    /// Damping of the self-motion velocity (1/s, default 8: with the default stiffness, a
    /// critically damped spring); at most `1/dt`, which takes the whole self-motion
    /// velocity out each step.
    pub null_damping: f64,
    /// The largest self-motion acceleration, as a fraction of each joint's acceleration
    /// limit (default 0.1).
    pub null_acceleration: f64,
}

impl Default for FollowOptions {
    fn default() -> Self {
        Self {
            extra_seeds: 48,
            limit_band: 0.15,
            null_stiffness: 16.0,
            null_damping: 8.0,
            null_acceleration: 0.1,
        }
    }
}

/// The highest fraction of a limit a joint trajectory uses, and where: for positions the
/// distance from the middle of the range over half the range (1 at a limit), for
/// velocities, accelerations and jerks the magnitude over the limit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LimitUse {
    /// The fraction (1 = at the limit; above 1, past it).
    pub ratio: f64,
    /// Which limit (for a position, the side it is nearest).
    pub kind: LimitKind,
    /// Joint index, 0-based.
    pub joint: usize,
    /// Sample index.
    pub sample: usize,
    /// The value there (rad, rad/s, rad/s², rad/s³).
    pub value: f64,
    /// The limit (the bound for positions, the magnitude otherwise; same units).
    pub limit: f64,
}

impl std::fmt::Display for LimitUse {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let unit = self.kind.unit();
        let what = match self.kind {
            LimitKind::PositionLow | LimitKind::PositionHigh => "the way to the limit ",
            _ => "the limit ±",
        };
        write!(
            f,
            "{}{} = {:.4} {unit} at sample {}, {:.3} of {what}{} {unit}",
            self.kind.quantity(),
            self.joint + 1,
            self.value,
            self.sample,
            self.ratio,
            self.limit
        )
    }
}

/// A joint trajectory [`follow_poses`] chose.
#[derive(Debug, Clone)]
pub struct Followed {
    /// The joint trajectory (positions from IK; velocities and accelerations by finite
    /// differences).
    pub trajectory: JointTrajectory,
    /// Its highest use of a limit.
    pub worst: LimitUse,
    /// Which first-pose seed it started from: 0 the caller's, `k` the `k`-th extra one.
    pub seed: usize,
    /// How many starts were tried (first-pose seeds, times the ways of spending the
    /// redundancy that were needed).
    pub tried: usize,
    /// How many of them were tracked through every pose.
    pub carried: usize,
    /// How many were dropped part of the way, once they used more of a limit than the
    /// best one tracked through before them.
    pub dropped: usize,
}

/// Why no followable joint trajectory was found.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum FollowError {
    /// Wrong number of seed values, or a non-finite pose or seed.
    #[error("{0}")]
    Input(IkError),
    /// No start carried through every pose: the furthest got to `sample`, where IK failed.
    #[error(
        "no joint trajectory reaches every pose: of {tried} starts the furthest got to sample {sample} ({error})"
    )]
    Unreachable {
        /// The first sample the furthest attempt failed at.
        sample: usize,
        /// IK's error there.
        error: IkError,
        /// Starts tried.
        tried: usize,
    },
    /// Some starts carried through, but every joint trajectory found passes a limit, with
    /// every way of spending the redundancy; `best` is the lowest highest use of a limit
    /// among them.
    #[error(
        "no joint trajectory found through the poses stays within the limits: of {tried} starts (first-pose seeds, each with up to {ways} ways of spending the redundancy) {carried} reached every pose and {dropped} were dropped on the way as worse than one of them, and the best uses {best}", ways = RESOLUTIONS
    )]
    Infeasible {
        /// The best trajectory's highest use of a limit.
        best: LimitUse,
        /// Starts tried: first-pose seeds times the ways of spending the redundancy.
        tried: usize,
        /// Starts tracked through every pose.
        carried: usize,
        /// Starts dropped part of the way, worse than the best one before them.
        dropped: usize,
    },
}

/// The highest fraction of a limit `t` uses ([`LimitUse`]); `None` for an empty trajectory
/// or a chain without finite limits.
pub fn limit_use(chain: &Chain, t: &JointTrajectory) -> Option<LimitUse> {
    let l = chain.limits();
    let jerks = t.jerks();
    let dof = t.dof();
    let mut worst: Option<LimitUse> = None;
    let mut consider = |u: LimitUse| {
        if u.ratio.is_nan() || worst.is_none_or(|w| u.ratio > w.ratio) {
            worst = Some(u);
        }
    };
    for (i, s) in t.samples().enumerate() {
        for j in 0..dof.min(l.len()) {
            let (lo, hi) = (l.q_min[j], l.q_max[j]);
            if (hi - lo).is_finite() {
                let mid = 0.5 * (lo + hi);
                let q = s.q[j];
                consider(LimitUse {
                    ratio: position_ratio(q, lo, hi),
                    kind: if q < mid {
                        LimitKind::PositionLow
                    } else {
                        LimitKind::PositionHigh
                    },
                    joint: j,
                    sample: i,
                    value: q,
                    limit: if q < mid { lo } else { hi },
                });
            }
            let jerk = jerks.get(i * dof + j).copied().unwrap_or(0.0);
            for (kind, value, limit) in [
                (LimitKind::Velocity, s.dq[j], l.dq_max[j]),
                (LimitKind::Acceleration, s.ddq[j], l.ddq_max[j]),
                (LimitKind::Jerk, jerk, l.dddq_max[j]),
            ] {
                if limit.is_finite() {
                    consider(LimitUse {
                        ratio: value.abs() / limit,
                        kind,
                        joint: j,
                        sample: i,
                        value,
                        limit,
                    });
                }
            }
        }
    }
    worst
}

/// The joint trajectory through flange poses `W_T_F` (one per sample, `dt` s apart from
/// `t0`) that uses the least of the robot's limits among those found from `seed` and
/// [`FollowOptions::extra_seeds`] more (module docs); an error when none reaches every pose
/// or none stays within the limits, saying what was tried and the best found.
pub fn follow_poses(
    chain: &Chain,
    poses: &[Pose],
    t0: f64,
    dt: f64,
    seed: &[f64],
    opts: &FollowOptions,
) -> Result<Followed, FollowError> {
    let dof = chain.dof();
    chain
        .check_dof(seed.len())
        .map_err(|e| FollowError::Input(e.into()))?;
    let seeds: Vec<Vec<f64>> = std::iter::once(seed.to_vec())
        .chain((0..opts.extra_seeds).map(|k| extra_seed(chain, k)))
        .collect();
    let mut tracker = Tracker::new(chain);
    let (mut tried, mut carried, mut dropped) = (0, 0, 0);
    let mut best: Option<(JointTrajectory, LimitUse, usize)> = None;
    let mut furthest: Option<(usize, IkError)> = None;
    // The other ways of spending the redundancy are tried only when the first finds nothing
    // followable.
    for (r, resolution) in resolutions(opts).iter().enumerate() {
        if r > 0 && best.as_ref().is_some_and(|(_, b, _)| b.ratio <= 1.0) {
            break;
        }
        for (k, s) in seeds.iter().enumerate() {
            tried += 1;
            let bound = best.as_ref().map_or(f64::INFINITY, |(_, b, _)| b.ratio);
            let q = match tracker.track(chain, poses, s, dt, resolution, bound) {
                Ok(q) => q,
                Err(Stop::Pruned) => {
                    dropped += 1;
                    continue;
                }
                Err(Stop::Failed(i, e)) => {
                    if matches!(e, IkError::NonFinite | IkError::Chain(_)) {
                        return Err(FollowError::Input(e));
                    }
                    if furthest.as_ref().is_none_or(|(b, _)| i > *b) {
                        furthest = Some((i, e));
                    }
                    continue;
                }
            };
            let dq = first_derivative(&q, dof, dt);
            let ddq = second_derivative(&q, dof, dt);
            let Ok(t) = JointTrajectory::new(t0, dt, dof, q, Some(dq), Some(ddq)) else {
                continue;
            };
            let Some(u) = limit_use(chain, &t) else {
                continue;
            };
            carried += 1;
            if best.as_ref().is_none_or(|(_, b, _)| u.ratio < b.ratio) {
                best = Some((t, u, k));
            }
        }
    }
    match best {
        Some((trajectory, worst, seed)) if worst.ratio <= 1.0 => Ok(Followed {
            trajectory,
            worst,
            seed,
            tried,
            carried,
            dropped,
        }),
        Some((_, best, _)) => Err(FollowError::Infeasible {
            best,
            tried,
            carried,
            dropped,
        }),
        None => {
            let (sample, error) = furthest.unwrap_or((
                0,
                IkError::NotReached {
                    iterations: 0,
                    position_error: f64::NAN,
                    rotation_error: f64::NAN,
                },
            ));
            Err(FollowError::Unreachable {
                sample,
                error,
                tried,
            })
        }
    }
}

/// How many ways of spending the redundancy [`follow_poses`] tries at most, each on every
/// first-pose seed.
pub const RESOLUTIONS: usize = 3;

/// The ways of spending the redundancy [`follow_poses`] tries, in order: `opts`; a wider
/// and stiffer band (0.3 of the range, a critically damped 6 rad/s spring, up to 0.2 of the
/// acceleration limits); and the least joint velocity each sample (the self-motion velocity
/// removed every step, uncapped).
fn resolutions(opts: &FollowOptions) -> [FollowOptions; RESOLUTIONS] {
    [
        *opts,
        FollowOptions {
            limit_band: 0.3,
            null_stiffness: 36.0,
            null_damping: 12.0,
            null_acceleration: 0.2,
            ..*opts
        },
        FollowOptions {
            null_stiffness: 0.0,
            null_damping: f64::INFINITY,
            null_acceleration: f64::INFINITY,
            ..*opts
        },
    ]
}

/// The IK of one start along the poses, with its buffers.
struct Tracker {
    /// Solves the first pose, pulled toward the seed in the null space.
    first: IkSolver,
    /// Brings each prediction onto its pose: damped least squares, no null-space term.
    onto: IkSolver,
    data: ChainData,
}

impl Tracker {
    fn new(chain: &Chain) -> Self {
        Self {
            first: IkSolver::new(chain, IkOptions::default()),
            onto: IkSolver::new(
                chain,
                IkOptions {
                    null_gain: 0.0,
                    limit_gain: 0.0,
                    ..IkOptions::default()
                },
            ),
            data: ChainData::new(chain),
        }
    }

    /// Joint positions (row-major, one row per pose) from `seed`, the redundancy spent as
    /// `opts` says; or the first sample that fails and why; or [`Stop::Pruned`] as soon as
    /// the trajectory is sure to use more than `bound` of a limit (positions, and the
    /// velocities and accelerations of interior samples, are then final: [`limit_use`] of
    /// the whole is at least their largest use).
    fn track(
        &mut self,
        chain: &Chain,
        poses: &[Pose],
        seed: &[f64],
        dt: f64,
        opts: &FollowOptions,
        bound: f64,
    ) -> Result<Vec<f64>, Stop> {
        let dof = chain.dof();
        let lim = chain.limits();
        let mut all = Vec::with_capacity(poses.len() * dof);
        let Some(first) = poses.first() else {
            return Ok(all);
        };
        let mut q = vec![0.0; dof];
        self.first
            .solve(chain, first, seed, seed, &mut q)
            .map_err(|e| Stop::Failed(0, e))?;
        if position_use(chain, &q) > bound {
            return Err(Stop::Pruned);
        }
        all.extend_from_slice(&q);
        let (mut prev, mut prev2) = (q.clone(), q.clone());
        let (mut v, mut g, mut pred) = (vec![0.0; dof], vec![0.0; dof], vec![0.0; dof]);
        // At most 1/dt: the whole self-motion velocity taken out in one step.
        let damping = opts.null_damping.min(1.0 / dt);
        for (i, p) in poses.iter().enumerate().skip(1) {
            for k in 0..dof {
                v[k] = (prev[k] - prev2[k]) / dt;
                let (lo, hi) = (lim.q_min[k], lim.q_max[k]);
                let band = if (hi - lo).is_finite() {
                    opts.limit_band * (hi - lo)
                } else {
                    0.0
                };
                let push = if band > 0.0 && prev[k] > hi - band {
                    (hi - band) - prev[k]
                } else if band > 0.0 && prev[k] < lo + band {
                    (lo + band) - prev[k]
                } else {
                    0.0
                };
                g[k] = opts.null_stiffness * push - damping * v[k];
            }
            chain
                .jacobian(&mut self.data, &prev)
                .map_err(|e| Stop::Failed(i, e.into()))?;
            null_project(&self.data.jacobian, &mut g);
            // The same scale for every joint keeps the acceleration in the null space.
            let mut scale: f64 = 1.0;
            for (a, cap) in g.iter().zip(&lim.ddq_max) {
                let cap = opts.null_acceleration * cap;
                if cap.is_finite() && a.abs() > cap {
                    scale = scale.min(cap / a.abs());
                }
            }
            for k in 0..dof {
                pred[k] = prev[k] + v[k] * dt + scale * g[k] * dt * dt;
            }
            self.onto
                .solve(chain, p, &pred, &pred, &mut q)
                .map_err(|e| Stop::Failed(i, e))?;
            // Sample i - 1's central differences, as the finished trajectory has them.
            let mut used = position_use(chain, &q);
            if i >= 2 {
                for k in 0..dof {
                    let vel = (q[k] - prev2[k]) / (2.0 * dt);
                    let acc = (q[k] - 2.0 * prev[k] + prev2[k]) / (dt * dt);
                    used = used
                        .max(vel.abs() / lim.dq_max[k])
                        .max(acc.abs() / lim.ddq_max[k]);
                }
            }
            if used > bound {
                return Err(Stop::Pruned);
            }
            all.extend_from_slice(&q);
            prev2.copy_from_slice(&prev);
            prev.copy_from_slice(&q);
        }
        Ok(all)
    }
}

/// Why [`Tracker::track`] stopped short.
enum Stop {
    /// IK failed at this sample.
    Failed(usize, IkError),
    /// The trajectory would use more of a limit than the bound.
    Pruned,
}

/// The largest use of a position limit in `q`, as [`limit_use`] measures it (0 without
/// finite ranges).
fn position_use(chain: &Chain, q: &[f64]) -> f64 {
    let l = chain.limits();
    q.iter()
        .zip(l.q_min.iter().zip(&l.q_max))
        .filter(|(_, (lo, hi))| (*hi - *lo).is_finite())
        .map(|(&q, (&lo, &hi))| position_ratio(q, lo, hi))
        .fold(0.0, f64::max)
}

/// How far `q` is from the middle of `[lo, hi]`, as a fraction of half the range (1 at a
/// limit).
fn position_ratio(q: f64, lo: f64, hi: f64) -> f64 {
    (q - 0.5 * (lo + hi)).abs() / (0.5 * (hi - lo))
}

/// Replaces `x` by its projection into the null space of the 6 × n Jacobian `j`:
/// `x − Jᵀ (J Jᵀ)⁻¹ J x` (regularised by 1e-9 on the diagonal near a singularity).
fn null_project(j: &nalgebra::Matrix6xX<f64>, x: &mut [f64]) {
    let mut a = Matrix6::<f64>::zeros();
    let mut jx = Vector6::<f64>::zeros();
    for (k, &xk) in x.iter().enumerate().take(j.ncols()) {
        let col = j.column(k);
        for r in 0..6 {
            jx[r] += col[r] * xk;
            for c in 0..6 {
                a[(r, c)] += col[r] * col[c];
            }
        }
    }
    for r in 0..6 {
        a[(r, r)] += 1e-9;
    }
    let Some(chol) = a.cholesky() else {
        return;
    };
    let y = chol.solve(&jx);
    for (k, xk) in x.iter_mut().enumerate().take(j.ncols()) {
        *xk -= j.column(k).dot(&y);
    }
}
