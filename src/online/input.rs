//! One lookahead as the online guard reads it, and the checks every received field passes
//! before it may touch the guard's state.

use crate::robot::{JointLimits, LimitViolation};

/// Joint slots of the online guard and of every shared-memory payload: 7 (the Panda, the
/// FR3). A 6-joint arm uses slots 1–6 and leaves the seventh at exactly 0 in `q`, `dq` and
/// `ddq` (the *unused slot*); a message with anything else there is refused
/// ([`InputFault::UnusedSlot`]) and the guard writes 0 there. [`crate::robot::DOF`].
pub use crate::robot::DOF;

/// One joint vector (rad, rad/s or rad/s², by context), in [`DOF`] slots.
pub type Joints = [f64; DOF];

/// A borrowed lookahead: sample `i` is at `t0_ns + i·dt_ns` (ns, CLOCK_MONOTONIC), with
/// positions `q[i]` (rad), velocities `dq[i]` (rad/s) and accelerations `ddq[i]` (rad/s²).
/// The three slices have the same length, the number of valid samples.
#[derive(Debug, Clone, Copy)]
pub struct LookaheadRef<'a> {
    /// Time of sample 0 (ns).
    pub t0_ns: u64,
    /// Sample spacing (ns).
    pub dt_ns: u64,
    /// Positions (rad).
    pub q: &'a [Joints],
    /// Velocities (rad/s).
    pub dq: &'a [Joints],
    /// Accelerations (rad/s²).
    pub ddq: &'a [Joints],
    /// What the planner says changed since its previous message, if it says
    /// ([`Revision`]); `None` makes the guard compare every cached sample bit for bit.
    pub revision: Option<Revision>,
}

/// A planner's account of what changed, so that the guard need not compare the samples it
/// holds with the new ones (layout version 3's `revision` and `changed_from`).
///
/// The planner numbers its plans: `number` stays the same while the plan only slides on
/// (new samples at the horizon's end), and grows by exactly one each time it changes
/// samples it has already published. With a new number, `changed_from` is the index in
/// this message of the first sample that differs from the previous revision's sample at
/// the same time; the samples before it are the same bit for bit. Every message of a
/// revision carries the same change (re-expressed from its own `t0_ns`), so a message the
/// guard missed does not matter. A planner that restarts must not reuse numbers (start
/// from, say, the CLOCK_MONOTONIC time).
///
/// The guard trusts it only for samples it took from the message just before, on the
/// same time grid, with the number the same or one more; anything else (a gap in the
/// numbers, a restarted or new publisher, a message off the grid) falls back to the
/// bit-for-bit comparison. It also compares the first and the last sample the revision
/// vouches for: if either differs, the account is refused and every sample is compared.
/// The other vouched-for samples are not read: the guard keeps the copies it checked when
/// they arrived, so a value corrupted there does no harm, and is not reported either.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Revision {
    /// The plan's revision number.
    pub number: u64,
    /// With a number one more than the previous message's: the first changed sample's
    /// index in this message (`≥ len`: none changed). Ignored when the number is the same.
    pub changed_from: u32,
}

impl LookaheadRef<'_> {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.q.len()
    }

    /// True when there are no samples.
    pub fn is_empty(&self) -> bool {
        self.q.is_empty()
    }
}

/// Why a received message was rejected. `Copy` and allocation-free, so that the real-time
/// cycle can record it.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum InputFault {
    /// `version` is not the layout version.
    #[error("version is {found}, expected {expected}")]
    Version {
        /// What the message says.
        found: u32,
        /// What this build reads.
        expected: u32,
    },
    /// `len` is larger than the capacity.
    #[error("len is {len}, the capacity is {capacity}")]
    Length {
        /// What the message says.
        len: u64,
        /// The payload's capacity (samples).
        capacity: usize,
    },
    /// Fewer samples than the guard needs (2).
    #[error("len is {0}, at least 2 samples are needed")]
    TooShort(usize),
    /// `dt_ns` is zero.
    #[error("dt_ns is 0")]
    Step,
    /// A value is NaN or infinite.
    #[error("{field}[{sample}][{joint}] is not finite")]
    NotFinite {
        /// `q`, `dq` or `ddq`.
        field: &'static str,
        /// Sample index (0 for a joint state).
        sample: usize,
        /// Joint index (0-based).
        joint: usize,
    },
    /// A value is past a joint limit.
    #[error("sample {sample}: {violation}")]
    Limit {
        /// Sample index (0 for a joint state).
        sample: usize,
        /// Which limit.
        violation: LimitViolation,
    },
    /// `seq` did not increase (same publisher).
    #[error("seq went from {last} to {found}")]
    Sequence {
        /// The last accepted sequence number.
        last: u64,
        /// The rejected one.
        found: u64,
    },
    /// The message's time went backwards (same publisher).
    #[error("time went from {last} ns to {found} ns")]
    Time {
        /// The last accepted time (ns).
        last: u64,
        /// The rejected one (ns).
        found: u64,
    },
    /// `seq` or the time jumped forward by more than is plausible (same publisher). The
    /// message is rejected once; a next one that continues from it is followed.
    #[error("{field} jumped forward from {last} to {found}")]
    Jump {
        /// `seq`, `t_ns` or `t0_ns`.
        field: &'static str,
        /// The last accepted value.
        last: u64,
        /// The rejected one.
        found: u64,
    },
    /// A second publisher sent while the one being followed is alive.
    #[error("a second publisher sends on this service; the first one is followed")]
    Publisher,
    /// A slot past the robot's joints (the seventh, on a 6-joint arm) is not 0.
    #[error(
        "{field}[{sample}][{joint}] is {value}, but the robot has {joints} joints: unused slots must be 0"
    )]
    UnusedSlot {
        /// `q`, `dq` or `ddq`.
        field: &'static str,
        /// Sample index (0 for a joint state).
        sample: usize,
        /// Slot index (0-based).
        joint: usize,
        /// What the slot holds.
        value: f64,
        /// The robot's joints.
        joints: usize,
    },
    /// A one-sample lookahead that moves: one sample is a hold, so its velocity and
    /// acceleration must be zero.
    #[error("a one-sample lookahead is a hold, but {field}[0][{joint}] is not 0")]
    NotAHold {
        /// `dq` or `ddq`.
        field: &'static str,
        /// Joint index (0-based).
        joint: usize,
    },
}

/// Checks one joint vector triple: finite, within the position, velocity and acceleration
/// limits of the `limits.len()` joints, and exactly 0 in the slots past them. `sample` only
/// labels the fault.
pub fn check_joints(
    limits: &JointLimits,
    sample: usize,
    q: &Joints,
    dq: &Joints,
    ddq: &Joints,
) -> Result<(), InputFault> {
    for (field, v) in [("q", q), ("dq", dq), ("ddq", ddq)] {
        if let Some(joint) = v.iter().position(|x| !x.is_finite()) {
            return Err(InputFault::NotFinite {
                field,
                sample,
                joint,
            });
        }
        let joints = limits.len();
        if let Some((joint, &value)) = v.iter().enumerate().skip(joints).find(|(_, x)| **x != 0.0) {
            return Err(InputFault::UnusedSlot {
                field,
                sample,
                joint,
                value,
                joints,
            });
        }
    }
    let violation = limits
        .check_position(q)
        .or_else(|| limits.check_velocity(dq))
        .or_else(|| limits.check_acceleration(ddq));
    match violation {
        Some(violation) => Err(InputFault::Limit { sample, violation }),
        None => Ok(()),
    }
}

/// Checks a lookahead's shape: at least two samples, a positive step, the three slices of
/// the same length.
pub fn check_shape(la: &LookaheadRef<'_>) -> Result<(), InputFault> {
    let n = la.len();
    if n < 2 {
        return Err(InputFault::TooShort(n));
    }
    if la.dt_ns == 0 {
        return Err(InputFault::Step);
    }
    if la.dq.len() != n || la.ddq.len() != n {
        return Err(InputFault::TooShort(n.min(la.dq.len()).min(la.ddq.len())));
    }
    Ok(())
}

/// Checks a lookahead's content: at least two samples, a positive step, every value finite
/// and within the limits. (`len` against the capacity, `version`, sequence and time are the
/// transport's checks, made before the slices exist.)
pub fn check_lookahead(limits: &JointLimits, la: &LookaheadRef<'_>) -> Result<(), InputFault> {
    check_shape(la)?;
    for (i, ((q, dq), ddq)) in la.q.iter().zip(la.dq).zip(la.ddq).enumerate() {
        check_joints(limits, i, q, dq, ddq)?;
    }
    Ok(())
}
