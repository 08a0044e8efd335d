//! Shared-memory payloads of the robot protocol (`docs/protocol.md`): `#[repr(C)]`,
//! fixed-size, native-endian (little-endian on every supported machine), `version` first.
//! Times are `CLOCK_MONOTONIC` nanoseconds of the robot's machine; joint values are rad,
//! rad/s, rad/s². `rt/include/slipguard.h` (C) and `rt/python/slipguard_msgs.py` (ctypes)
//! hold the same layout; `rt/tests/layout.rs` checks all three against each other.

use std::mem::{offset_of, size_of};

use iceoryx2::prelude::ZeroCopySend;

/// Layout version of every payload.
pub const VERSION: u32 = 5;
/// Joint slots of every payload: 7, the Panda's and the FR3's joints. A 6-joint arm (a UR5e
/// from a URDF) uses slots 1–6 and leaves the seventh at exactly 0 in every `q`, `dq` and
/// `ddq`; the guard refuses a message with anything else there (status `BAD_INPUT`) and
/// writes 0 there in `Corrected`.
pub const DOF: usize = slipguard::online::DOF;
/// Lookahead capacity (samples).
pub const H: usize = slipguard::online::CAPACITY;

/// Contacts a [`Grasp`] message can carry.
pub const MAX_CONTACTS: usize = 16;

/// The iceoryx2 type names of the payloads, in the order JointState, Lookahead, Corrected,
/// Status, Grasp, FrictionEstimate.
pub const TYPE_NAMES: [&str; 6] = [
    "slipguard::JointState",
    "slipguard::Lookahead",
    "slipguard::Corrected",
    "slipguard::Status",
    "slipguard::Grasp",
    "slipguard::FrictionEstimate",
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

/// `slipguard::Status`, guard → anyone, every cycle (152 bytes).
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
    /// The grasp in force (layout version 5): the `revision` of the last [`Grasp`] message
    /// swapped in, 0 for the grasp file the sidecar started with.
    pub grasp_revision: u64,
    /// How long building that grasp took off the cycle (ns: checking the message, the
    /// GSFS's convex hull, the model), 0 for the grasp file (layout version 5).
    pub grasp_build_ns: u64,
    /// [`Grasp`] and [`FrictionEstimate`] messages refused so far (layout version 5): the
    /// sidecar kept the grasp it had (its statistics say why).
    pub grasp_refused: u64,
    /// [`FrictionEstimate`]s that lowered the friction of the grasp in force (layout version
    /// 5; 0 after each new [`Grasp`]).
    pub friction_estimates: u64,
}

/// `slipguard::FrictionEstimate`, a friction estimator → guard (280 bytes, layout version
/// 5): what it learned of the friction of the grasp in force, per contact — a force-torque
/// estimator's fit or a tactile slip detector's bound (docs/protocol.md, "Grasp changes").
/// The guard lowers each contact's `mu` range bottom to `mu − 2·sigma` where that is lower
/// (never raises it), builds the lowered grasp off its cycle and swaps it in as it does a
/// [`Grasp`].
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("slipguard::FrictionEstimate")]
pub struct FrictionEstimate {
    /// Layout version ([`VERSION`]).
    pub version: u32,
    /// Contacts the estimate covers: the grasp's contact count.
    pub n_contacts: u32,
    /// Sequence number, increasing.
    pub seq: u64,
    /// The [`Status::grasp_revision`] of the grasp it is about (an estimate for another grasp
    /// is refused).
    pub grasp_revision: u64,
    /// Per contact: the estimated friction coefficient μ̂ and its standard deviation σ ≥ 0
    /// (NaN in `mu`: nothing learned of that contact).
    pub mu: [f64; MAX_CONTACTS],
    /// See `mu`.
    pub sigma: [f64; MAX_CONTACTS],
}

/// One contact of a [`Grasp`] message, in the object frame `B` (the grasp file's
/// `[[contact]]`, docs/protocol.md "Grasp changes").
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
pub struct GraspContact {
    /// Contact point in `B` (m).
    pub position: [f64; 3],
    /// Unit normal in `B`, pointing into the object (norm within 1e-3 of 1).
    pub normal: [f64; 3],
    /// Coulomb friction coefficient as a range `[lo, hi]`, `0 < lo ≤ hi` (equal for an
    /// exact value): the guard keeps every sample safe for every μ in it (it uses `lo`).
    pub mu: [f64; 2],
    /// Torsional coefficient μ_r as a range `[lo, hi]` (m, `0 ≤ lo ≤ hi`; `[0, 0]`: a point
    /// contact).
    pub torsion: [f64; 2],
    /// Largest normal force (N, > 0; `+∞`: a resting contact, an unbounded cone).
    pub normal_force: f64,
}

/// `slipguard::Grasp`, anyone → guard, when the grasp changes (1 552 bytes, layout version
/// 5): the object and its contacts, replacing the grasp file's. The robot and the GSFS's
/// pyramid edges stay the sidecar's. The sidecar builds the new grasp space off its cycle,
/// swaps it in between two cycles, and reports it in [`Status::grasp_revision`]; a message
/// it refuses leaves the grasp in force as it was.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("slipguard::Grasp")]
pub struct Grasp {
    /// Layout version ([`VERSION`]).
    pub version: u32,
    /// Contacts given (1 to [`MAX_CONTACTS`]); the rest of `contacts` is ignored.
    pub n_contacts: u32,
    /// Sequence number, increasing.
    pub seq: u64,
    /// The grasp's revision (> 0, larger than every revision sent before): what
    /// [`Status::grasp_revision`] reports once it is in force.
    pub revision: u64,
    /// Object mass (kg, > 0).
    pub mass: f64,
    /// Object inertia about its centre of mass in `B` (kg·m²): `[ixx, iyy, izz, ixy, ixz,
    /// iyz]`, positive definite and physically realisable (triangle inequalities).
    pub inertia: [f64; 6],
    /// `F_T_B`'s translation: the object frame's origin (its centre of mass) in the flange
    /// frame (m).
    pub mount_translation: [f64; 3],
    /// `F_T_B`'s rotation, a unit quaternion `[w, x, y, z]` (norm within 1e-3 of 1).
    pub mount_rotation: [f64; 4],
    /// The torque scale of the GSFS (m, > 0; 0: keep the sidecar's).
    pub torque_scale: f64,
    /// The contacts; the first `n_contacts` are used.
    pub contacts: [GraspContact; MAX_CONTACTS],
}

/// One field's name and byte offset, for layout checks.
pub type Field = (&'static str, usize);

macro_rules! fields {
    ($t:ty; $($f:ident),*) => { &[$((stringify!($f), offset_of!($t, $f))),*] };
}

/// Every payload: (type name, size in bytes, fields with their offsets).
pub fn layouts() -> [(&'static str, usize, &'static [Field]); 7] {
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
            fields!(Status; version, state, seq, cycle, t_ns, last_cycle_ns, max_cycle_ns, overruns, min_margin, first_violation_ns, corrections, rejected_inputs, lag_ns, skipped_ticks, off_clock_lookaheads, off_stream_ticks, grasp_revision, grasp_build_ns, grasp_refused, friction_estimates),
        ),
        (
            "GraspContact",
            size_of::<GraspContact>(),
            fields!(GraspContact; position, normal, mu, torsion, normal_force),
        ),
        (
            "Grasp",
            size_of::<Grasp>(),
            fields!(Grasp; version, n_contacts, seq, revision, mass, inertia, mount_translation, mount_rotation, torque_scale, contacts),
        ),
        (
            "FrictionEstimate",
            size_of::<FrictionEstimate>(),
            fields!(FrictionEstimate; version, n_contacts, seq, grasp_revision, mu, sigma),
        ),
    ]
}

const _: () = assert!(size_of::<JointState>() == 192);
const _: () = assert!(offset_of!(JointState, q) == 24);
const _: () = assert!(size_of::<Lookahead>() == 48 + 3 * H * DOF * 8);
const _: () = assert!(offset_of!(Lookahead, q) == 48);
const _: () = assert!(size_of::<Corrected>() == 56 + 3 * H * DOF * 8 + H);
const _: () = assert!(offset_of!(Corrected, flags) == 56 + 3 * H * DOF * 8);
const _: () = assert!(size_of::<Status>() == 152);
const _: () = assert!(size_of::<FrictionEstimate>() == 24 + 16 * MAX_CONTACTS);
const _: () = assert!(size_of::<GraspContact>() == 88);
const _: () = assert!(size_of::<Grasp>() == 144 + 88 * MAX_CONTACTS);
const _: () = assert!(offset_of!(Grasp, contacts) == 144);
const _: () = assert!(offset_of!(Status, min_margin) == 56);
