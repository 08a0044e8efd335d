//! The robot's limits as Ruckig's per-joint arrays, and the room a move leaves under them.

use super::*;

/// The joint limits as fixed arrays, packed once when the re-timer is made.
#[derive(Debug, Clone, Copy)]
pub(super) struct LimitArrays {
    pub(super) q_min: [f64; DOF],
    pub(super) q_max: [f64; DOF],
    pub(super) dq_max: [f64; DOF],
    pub(super) ddq_max: [f64; DOF],
    pub(super) dddq_max: [f64; DOF],
}

/// The headroom the motion of the flat arrays leaves over samples `from..=to`:
/// `factor·limit − max |x|` per joint for velocity, acceleration and (finite-difference)
/// jerk; an error naming the joint when one has none.
pub(super) fn room_over(
    lim: &LimitArrays,
    factor: f64,
    dt: f64,
    dq: &[f64],
    ddq: &[f64],
    from: usize,
    to: usize,
) -> Result<Room, RetimeError> {
    let (mut vmax, mut amax, mut jmax) = ([0.0f64; DOF], [0.0f64; DOF], [0.0f64; DOF]);
    for i in from..=to {
        for k in 0..DOF {
            vmax[k] = vmax[k].max(dq[i * DOF + k].abs());
            amax[k] = amax[k].max(ddq[i * DOF + k].abs());
            if i > from {
                jmax[k] = jmax[k].max((ddq[i * DOF + k] - ddq[(i - 1) * DOF + k]).abs() / dt);
            }
        }
    }
    let mut room = (
        DataArrayOrVec::<f64, DOF>::new(None, 0.0),
        DataArrayOrVec::<f64, DOF>::new(None, 0.0),
        DataArrayOrVec::<f64, DOF>::new(None, 0.0),
    );
    for k in 0..DOF {
        let r = [
            factor * lim.dq_max[k] - vmax[k],
            factor * lim.ddq_max[k] - amax[k],
            factor * lim.dddq_max[k] - jmax[k],
        ];
        if r.iter().any(|x| *x <= 0.0) {
            return Err(RetimeError::Infeasible {
                duration: (to - from) as f64 * dt,
                reason: Infeasibility::NoHeadroom(k + 1),
            });
        }
        room.0[k] = r[0];
        room.1[k] = r[1];
        room.2[k] = r[2];
    }
    Ok(room)
}

/// `limits` in 7 slots: the slots past a 6-joint chain's joints get limits of ±1 (their
/// motion is zero, and finite limits keep Ruckig's input valid); a missing value is
/// unlimited.
pub(super) fn pack_limits(limits: &JointLimits) -> LimitArrays {
    let d = limits.len();
    let pick = |v: &[f64], missing: f64| -> [f64; DOF] {
        std::array::from_fn(|k| {
            if k >= d {
                missing.signum()
            } else {
                v.get(k).copied().unwrap_or(missing)
            }
        })
    };
    LimitArrays {
        q_min: pick(&limits.q_min, f64::NEG_INFINITY),
        q_max: pick(&limits.q_max, f64::INFINITY),
        dq_max: pick(&limits.dq_max, f64::INFINITY),
        ddq_max: pick(&limits.ddq_max, f64::INFINITY),
        dddq_max: pick(&limits.dddq_max, f64::INFINITY),
    }
}
