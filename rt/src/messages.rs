//! Shared-memory payloads of the robot protocol (`docs/protocol.md`): `#[repr(C)]`,
//! fixed-size, native-endian (little-endian on every supported machine), `version` first.
//! Times are `CLOCK_MONOTONIC` nanoseconds of the robot's machine; joint values are rad,
//! rad/s, rad/s². `rt/include/slipguard.h` (C) and `rt/python/slipguard_msgs.py` (ctypes)
//! hold the same layout; `rt/tests/layout.rs` checks all three against each other.

use std::mem::{offset_of, size_of};

use iceoryx2::prelude::ZeroCopySend;

/// Layout version of every payload.
pub const VERSION: u32 = 4;
/// Joint slots of every payload: 7, the Panda's and the FR3's joints. A 6-joint arm (a UR5e
/// from a URDF) uses slots 1–6 and leaves the seventh at exactly 0 in every `q`, `dq` and
/// `ddq`; the guard refuses a message with anything else there (status `BAD_INPUT`) and
/// writes 0 there in `Corrected`.
pub const DOF: usize = slipguard::online::DOF;
/// Lookahead capacity (samples).
pub const H: usize = slipguard::online::CAPACITY;

/// The iceoryx2 type names of the payloads, in the order JointState, Lookahead, Corrected,
/// Status.
pub const TYPE_NAMES: [&str; 4] = [
    "slipguard::JointState",
    "slipguard::Lookahead",
    "slipguard::Corrected",
    "slipguard::Status",
];

/// Guard states (`Status::state`, `Corrected::state`).
pub mod state {
    /// The horizon is clean.
    pub const OK: u32 = 0;
    /// Upcoming setpoints were corrected.
    pub const CORRECTED: u32 = 1;
    /// A violation could not be corrected.
    pub const UNRESOLVED: u32 = 2;
    /// No fresh lookahead or joint state.
    pub const STALE_INPUT: u32 = 3;
    /// The last input was rejected.
    pub const BAD_INPUT: u32 = 4;
}

/// `Corrected::flags` bits (the core's).
pub use slipguard::online::flags;

/// `slipguard::JointState`, robot → guard, every cycle (192 bytes).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("slipguard::JointState")]
pub struct JointState {
    /// Layout version ([`VERSION`]).
    pub version: u32,
    /// Padding, 0.
    pub _pad: u32,
    /// Sequence number, increasing.
    pub seq: u64,
    /// When the state was measured (ns, CLOCK_MONOTONIC).
    pub t_ns: u64,
    /// Joint positions (rad).
    pub q: [f64; DOF],
    /// Joint velocities (rad/s).
    pub dq: [f64; DOF],
    /// Joint accelerations (rad/s²).
    pub ddq: [f64; DOF],
}

/// `slipguard::Lookahead`, planner/robot → guard: sample `i` is at `t0_ns + i·dt_ns`,
/// `i < len ≤ H`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("slipguard::Lookahead")]
pub struct Lookahead {
    /// Layout version ([`VERSION`]).
    pub version: u32,
    /// Valid samples (≤ [`H`]).
    pub len: u32,
    /// Sequence number, increasing.
    pub seq: u64,
    /// Time of sample 0 (ns, CLOCK_MONOTONIC).
    pub t0_ns: u64,
    /// Sample spacing (ns).
    pub dt_ns: u64,
    /// The plan's revision number (layout version 3), or 0: not given, and the guard
    /// compares every sample it holds with the new one. The same while the plan only
    /// slides on; one more each time samples already published change; never reused by a
    /// restarted planner. See [`slipguard::online::Revision`].
    pub revision: u64,
    /// With a `revision` one more than the previous message's: the index in this message of
    /// the first sample that differs from the previous revision's at the same time (the
    /// samples before it are the same bit for bit; `≥ len`: none differs). Ignored
    /// otherwise (layout version 3).
    pub changed_from: u32,
    /// Padding, 0.
    pub _pad: u32,
    /// Positions (rad).
    pub q: [[f64; DOF]; H],
    /// Velocities (rad/s).
    pub dq: [[f64; DOF]; H],
    /// Accelerations (rad/s²).
    pub ddq: [[f64; DOF]; H],
}

/// `slipguard::Corrected`, guard → robot, after every cycle that saw a lookahead.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("slipguard::Corrected")]
pub struct Corrected {
    /// Layout version ([`VERSION`]).
    pub version: u32,
    /// Valid samples (≤ [`H`]).
    pub len: u32,
    /// Sequence number of this message.
    pub seq: u64,
    /// `seq` of the lookahead it corrects.
    pub source_seq: u64,
    /// Wall time of sample 0 (ns): the robot executes sample `i` at `t0_ns + i·dt_ns`.
    pub t0_ns: u64,
    /// Sample spacing (ns).
    pub dt_ns: u64,
    /// Guard state, as in [`Status::state`] ([`state`]).
    pub state: u32,
    /// Padding, 0.
    pub _pad: u32,
    /// How far the robot runs behind the plan clock at `t0_ns` because the guard slowed the
    /// plan down (ns, ≥ 0; 0 until a slow-down): the planner sends its lookahead from plan
    /// time `now − lag_ns` on (layout version 2).
    pub lag_ns: i64,
    /// Positions (rad).
    pub q: [[f64; DOF]; H],
    /// Velocities (rad/s).
    pub dq: [[f64; DOF]; H],
    /// Accelerations (rad/s²).
    pub ddq: [[f64; DOF]; H],
    /// Per sample: [`flags`] bits.
    pub flags: [u8; H],
}

/// `slipguard::Status`, guard → anyone, every cycle (120 bytes).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("slipguard::Status")]
pub struct Status {
    /// Layout version ([`VERSION`]).
    pub version: u32,
    /// Guard state ([`state`]).
    pub state: u32,
    /// Sequence number.
    pub seq: u64,
    /// Cycles run.
    pub cycle: u64,
    /// When this status was written (ns, CLOCK_MONOTONIC).
    pub t_ns: u64,
    /// Duration of the last cycle (ns).
    pub last_cycle_ns: u64,
    /// Longest cycle so far (ns).
    pub max_cycle_ns: u64,
    /// Cycles that overran their period.
    pub overruns: u64,
    /// Margin of the least safe upcoming sample: the horizon's worst (largest) margin,
    /// `max_t margin(t)`, NaN in a cycle that did not evaluate one. The name is the ABI's
    /// (C and Python read it so); in the Rust API it is `worst_margin`.
    pub min_margin: f64,
    /// Time of the first predicted violation (ns), −1 when there is none.
    pub first_violation_ns: i64,
    /// Corrections made so far.
    pub corrections: u64,
    /// Inputs rejected so far.
    pub rejected_inputs: u64,
    /// How far the robot runs behind the plan clock now because the guard slowed the plan
    /// down (ns, ≥ 0), as in [`Corrected::lag_ns`] (layout version 2).
    pub lag_ns: i64,
    /// Contract breaches (layout version 4): robot ticks without a joint state so far —
    /// accepted joint states whose time advanced by more ticks (of the lookahead's `dt_ns`)
    /// than their `seq` did. A lost Franka command (a 2 ms `Duration`) counts.
    pub skipped_ticks: u64,
    /// Contract breaches (layout version 4): accepted lookaheads off the
    /// robot's clock: the last sample (at `t0_ns + i·dt_ns + lag_ns`) more than a tick before
    /// the robot's tick,
    /// or sample 0 moved on to more than
    /// [`crate::cycle::OFF_CLOCK_TICKS`] (20) ticks past the robot's next tick.
    pub off_clock_lookaheads: u64,
    /// Contract breaches (layout version 4): accepted joint states whose setpoint differs
    /// (more than [`crate::cycle::OFF_STREAM_TOL`] rad on a joint) from the sample the guard
    /// had published for that tick: the robot executed something else (its plan, a blend,
    /// an extrapolation).
    pub off_stream_ticks: u64,
}

/// One field's name and byte offset, for layout checks.
pub type Field = (&'static str, usize);

macro_rules! fields {
    ($t:ty; $($f:ident),*) => { &[$((stringify!($f), offset_of!($t, $f))),*] };
}

/// Every payload: (type name, size in bytes, fields with their offsets).
pub fn layouts() -> [(&'static str, usize, &'static [Field]); 4] {
    [
        (
            "JointState",
            size_of::<JointState>(),
            fields!(JointState; version, _pad, seq, t_ns, q, dq, ddq),
        ),
        (
            "Lookahead",
            size_of::<Lookahead>(),
            fields!(Lookahead; version, len, seq, t0_ns, dt_ns, revision, changed_from, _pad, q, dq, ddq),
        ),
        (
            "Corrected",
            size_of::<Corrected>(),
            fields!(Corrected; version, len, seq, source_seq, t0_ns, dt_ns, state, _pad, lag_ns, q, dq, ddq, flags),
        ),
        (
            "Status",
            size_of::<Status>(),
            fields!(Status; version, state, seq, cycle, t_ns, last_cycle_ns, max_cycle_ns, overruns, min_margin, first_violation_ns, corrections, rejected_inputs, lag_ns, skipped_ticks, off_clock_lookaheads, off_stream_ticks),
        ),
    ]
}

const _: () = assert!(size_of::<JointState>() == 192);
const _: () = assert!(offset_of!(JointState, q) == 24);
const _: () = assert!(size_of::<Lookahead>() == 48 + 3 * H * DOF * 8);
const _: () = assert!(offset_of!(Lookahead, q) == 48);
const _: () = assert!(size_of::<Corrected>() == 56 + 3 * H * DOF * 8 + H);
const _: () = assert!(offset_of!(Corrected, flags) == 56 + 3 * H * DOF * 8);
const _: () = assert!(size_of::<Status>() == 120);
const _: () = assert!(offset_of!(Status, min_margin) == 56);
