//! The correction step both guards take, so that the offline loop ([`super::plan`]) and the
//! online scheduler ([`crate::online`]) agree by construction: the first unsafe run, the
//! reorientation target at its worst sample (paper eq. 10, then IK), and the window
//! half-widths tried. Allocation-free.

use crate::grasp::Gsfs;
use crate::guard::reorient::{ReorientOptions, Reorientation, reorient};
use crate::guard::retime::{DOF, RetimeOptions};
use crate::robot::Chain;
use crate::robot::ik::{IkError, IkSolver};
use crate::spatial::{Force, Pose};

/// The first run of samples at or after `from` (of `len`) whose margin is above `−safety`:
/// `(start, worst, end)` indices, the worst the largest margin (the first of equal ones).
pub fn first_unsafe(
    margin: impl Fn(usize) -> f64,
    from: usize,
    len: usize,
    safety: f64,
) -> Option<(usize, usize, usize)> {
    let start = (from..len).find(|&i| margin(i) > -safety)?;
    let (mut end, mut worst) = (start, start);
    while end + 1 < len && margin(end + 1) > -safety {
        end += 1;
        if margin(end) > margin(worst) {
            worst = end;
        }
    }
    Some((start, worst, end))
}

/// A reorientation of the object at a sample and the joints that realise it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Target {
    /// The joints (rad) that put the object in its reoriented pose: the chain's first
    /// (6 or 7), the rest 0.
    pub q: [f64; DOF],
    /// Angle from the previous sample's orientation to the new one (rad).
    pub angle: f64,
    /// Margin of the wrench before.
    pub margin_before: f64,
    /// Margin of the rotated wrench.
    pub margin_after: f64,
}

/// Why no target was found.
#[derive(Debug, Clone, PartialEq)]
pub enum TargetError {
    /// No rotation within `max_angle` reaches `−safety`: the best one found.
    NoRotation {
        /// Its margin.
        margin: f64,
        /// Its angle (rad).
        angle: f64,
    },
    /// The reoriented pose is not reachable.
    Unreachable(IkError),
}

/// The reorientation target at a sample whose object pose (world, `W_T_B`) is `cur`, the
/// previous sample's `prev`, the predicted wrench on the object `wrench` (in `B`) and the
/// joints `qk` (rad): the rotation of eq. 10 about the object's centre of mass, then the
/// flange pose (`mount` is the object in the flange frame) solved by IK seeded and pulled
/// toward `qk`.
#[allow(clippy::too_many_arguments)]
pub fn reorientation_target(
    gsfs: &Gsfs,
    chain: &Chain,
    ik: &mut IkSolver,
    mount: &Pose,
    opts: &ReorientOptions,
    prev: &Pose,
    cur: &Pose,
    wrench: &Force,
    qk: &[f64],
) -> Result<Target, TargetError> {
    let r = reorient(
        gsfs,
        wrench,
        &(prev.rotation.inverse() * cur.rotation),
        opts,
    );
    joint_target(chain, ik, mount, cur, &r, qk)
}

/// The joints (rad) of reorientation `r` of the object at pose `cur` (world, `W_T_B`),
/// joints `qk`: the flange pose (`mount`: the object in the flange frame) solved by IK seeded
/// and pulled toward `qk` — [`reorientation_target`]'s second half, for a caller that ran the
/// reorientation itself (one start at a time, [`crate::guard::ReorientSearch`]).
pub fn joint_target(
    chain: &Chain,
    ik: &mut IkSolver,
    mount: &Pose,
    cur: &Pose,
    r: &Reorientation,
    qk: &[f64],
) -> Result<Target, TargetError> {
    if !r.success {
        return Err(TargetError::NoRotation {
            margin: r.margin_after,
            angle: r.angle,
        });
    }
    let mut new_b = *cur;
    new_b.rotation = cur.rotation * r.rotation;
    let flange = new_b * mount.inverse();
    let mut q = [0.0; DOF];
    let d = chain.dof().min(DOF);
    ik.solve(chain, &flange, qk, qk, &mut q[..d])
        .map_err(TargetError::Unreachable)?;
    Ok(Target {
        q,
        angle: r.angle,
        margin_before: r.margin_before,
        margin_after: r.margin_after,
    })
}

/// The half-widths of the windows tried around a run (s): `half_window`, widened by 1.5×,
/// up to `max_half_window`.
pub fn window_halves(opts: &RetimeOptions) -> impl Iterator<Item = f64> {
    let max = opts.max_half_window + 1e-12;
    std::iter::successors(Some(opts.half_window), |h| Some(h * 1.5)).take_while(move |h| *h <= max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_unsafe_finds_the_run_and_its_worst_sample() {
        let m = [-0.5, -0.005, 0.02, 0.01, -0.3, 0.5];
        assert_eq!(first_unsafe(|i| m[i], 0, m.len(), 0.01), Some((1, 2, 3)));
        assert_eq!(first_unsafe(|i| m[i], 4, m.len(), 0.01), Some((5, 5, 5)));
        assert_eq!(first_unsafe(|i| m[i], 0, 1, 0.01), None);
    }

    #[test]
    fn window_halves_widen_by_half_up_to_the_maximum() {
        let h: Vec<f64> = window_halves(&RetimeOptions::default()).collect();
        assert_eq!(h.len(), 6); // 0.25 … 1.898
        assert!((h[1] - 0.375).abs() < 1e-12);
        assert!(h.iter().all(|&x| x <= 2.0));
    }
}
