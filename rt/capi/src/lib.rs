//! `libslipguard_robot`: the robot side of slipguard's shared-memory services for C and C++
//! robot loops (and Python, through ctypes), declared in `rt/include/slipguard.h`. It is
//! `slipguard_rt::robot_side` — the same code `slipguard sim` runs — behind a C ABI: the
//! library owns the robot's plan, publishes the joint state and the lookahead over
//! iceoryx2, reads the guard's `Corrected` and `Status`, and returns the setpoint to
//! command every tick: the guard's when it is live and valid, the plan's otherwise, and a
//! jerk-limited Ruckig blend between the two — never a step.
//!
//! Every function catches panics (none are expected) and reports them as an error code.
//! After [`slipguard_robot_open`] the only allocations are iceoryx2's own, 48 bytes per
//! publish (two per tick), freed on send; the setpoint selection allocates nothing.

#![warn(missing_docs)]

use std::ffi::{CStr, c_char};
use std::panic::{AssertUnwindSafe, catch_unwind};

use slipguard::online::{FollowOptions, FollowStats, Joints, SetpointSource};
use slipguard_rt::messages::{DOF, H, Status};
use slipguard_rt::robot_side::{RobotNode, RobotOptions, RobotSide, RobotStats};

/// Success.
pub const SLIPGUARD_ROBOT_OK: i32 = 0;
/// A null pointer or an argument out of range.
pub const SLIPGUARD_ROBOT_BAD_ARGUMENT: i32 = -1;
/// Shared memory could not be set up.
pub const SLIPGUARD_ROBOT_IPC: i32 = -2;
/// A panic was caught (a bug).
pub const SLIPGUARD_ROBOT_PANIC: i32 = -3;

/// An open robot side (opaque to C).
pub struct SlipguardRobot {
    node: RobotNode,
}

/// Settings of [`slipguard_robot_open`] (`slipguard_robot_options` in C); zero fields take
/// the defaults.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct SlipguardRobotOptions {
    /// Plan samples per lookahead sample (default 1).
    pub lookahead_step: u32,
    /// Lookahead samples sent (2 ..= 1024, default 1024).
    pub horizon: u32,
    /// Ticks without a fresh valid `Corrected` after which the guard is silent (default 20).
    pub silent_ticks: u64,
}

/// One tick's setpoint (`slipguard_setpoint` in C): positions (rad), velocities (rad/s),
/// accelerations (rad/s²), where it came from (0 guard, 1 plan, 2 blend toward the guard,
/// 3 blend toward the plan), whether the guard modified it, and whether the guard counts
/// as silent.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct SlipguardSetpoint {
    /// Positions (rad).
    pub q: [f64; DOF],
    /// Velocities (rad/s).
    pub dq: [f64; DOF],
    /// Accelerations (rad/s²).
    pub ddq: [f64; DOF],
    /// 0 guard, 1 plan, 2 blend toward the guard, 3 blend toward the plan.
    pub source: u32,
    /// 1 when the guard modified it.
    pub modified: u32,
    /// 1 when the guard counts as silent.
    pub guard_silent: u32,
    /// Padding, 0.
    pub _pad: u32,
}

/// What the robot side did so far (`slipguard_robot_stats` in C): the library's own
/// `#[repr(C)]` statistics.
pub type SlipguardRobotStats = RobotStats;

// The header's `slipguard_robot_stats`: thirteen `uint64_t`.
const _: () = assert!(std::mem::size_of::<RobotStats>() == 13 * 8);

/// What the setpoint selector did so far (`slipguard_follow_stats` in C): how the robot
/// side's setpoints were made, beyond [`SlipguardRobotStats`]; the core's `#[repr(C)]`
/// follower statistics.
pub type SlipguardFollowStats = FollowStats;

// The header's `slipguard_follow_stats`: eleven `uint64_t`.
const _: () = assert!(std::mem::size_of::<SlipguardFollowStats>() == 11 * 8);

fn guarded(f: impl FnOnce() -> i32) -> i32 {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or(SLIPGUARD_ROBOT_PANIC)
}

/// Writes `msg` into the caller's buffer (NUL-terminated, truncated).
fn write_err(err: *mut c_char, len: usize, msg: &str) {
    if err.is_null() || len == 0 {
        return;
    }
    let n = msg.len().min(len - 1);
    // SAFETY: the caller gives a buffer of `len` bytes.
    unsafe {
        std::ptr::copy_nonoverlapping(msg.as_ptr().cast::<c_char>(), err, n);
        *err.add(n) = 0;
    }
}

/// Opens the robot side of the services under `prefix` as node `node_name` for the plan
/// `q`, `dq`, `ddq` (each `n × 7` doubles, row-major, one row per tick of `dt_ns`; rad,
/// rad/s, rad/s²) on a Panda. `opts` may be null (defaults). Returns the handle, or null
/// with a message in `err` (`err_len` bytes).
///
/// # Safety
/// `prefix` and `node_name` are NUL-terminated strings; `q`, `dq`, `ddq` point to
/// `7·n` doubles each; `err` is null or points to `err_len` bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn slipguard_robot_open(
    prefix: *const c_char,
    node_name: *const c_char,
    q: *const f64,
    dq: *const f64,
    ddq: *const f64,
    n: usize,
    dt_ns: u64,
    opts: *const SlipguardRobotOptions,
    err: *mut c_char,
    err_len: usize,
) -> *mut SlipguardRobot {
    // SAFETY: the caller's contract, forwarded; a null robot name means the Panda.
    unsafe {
        slipguard_robot_open_on(
            std::ptr::null(),
            prefix,
            node_name,
            q,
            dq,
            ddq,
            n,
            dt_ns,
            opts,
            err,
            err_len,
        )
    }
}

/// [`slipguard_robot_open`] on the robot named by `robot`: a built-in one (`"panda"` or
/// `"fr3"`; null: the Panda) or a grasp file's path (its robot and `[limits]`, e.g. a
/// 6-joint UR5e from a URDF), whose joint limits the robot side checks the guard's
/// `Corrected` against and keeps its blends within. A 6-joint robot's plan still has 7
/// doubles per sample, the seventh 0 (as in every payload). An unknown name, an unreadable
/// grasp file or a seventh slot that is not 0 returns null with a message in `err`.
///
/// # Safety
/// As [`slipguard_robot_open`]; `robot` is null or a NUL-terminated string.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn slipguard_robot_open_on(
    robot: *const c_char,
    prefix: *const c_char,
    node_name: *const c_char,
    q: *const f64,
    dq: *const f64,
    ddq: *const f64,
    n: usize,
    dt_ns: u64,
    opts: *const SlipguardRobotOptions,
    err: *mut c_char,
    err_len: usize,
) -> *mut SlipguardRobot {
    let r = catch_unwind(AssertUnwindSafe(
        || -> Result<*mut SlipguardRobot, String> {
            if prefix.is_null()
                || node_name.is_null()
                || q.is_null()
                || dq.is_null()
                || ddq.is_null()
            {
                return Err("a null pointer argument".into());
            }
            let robot_name = if robot.is_null() {
                "panda"
            } else {
                // SAFETY: NUL-terminated per the contract.
                unsafe { CStr::from_ptr(robot) }
                    .to_str()
                    .map_err(|_| "robot is not UTF-8".to_string())?
            };
            let chain = slipguard::io::robot_chain(robot_name).map_err(|e| e.to_string())?;
            // SAFETY: NUL-terminated per the contract.
            let prefix = unsafe { CStr::from_ptr(prefix) }
                .to_str()
                .map_err(|_| "prefix is not UTF-8".to_string())?;
            // SAFETY: as above.
            let name = unsafe { CStr::from_ptr(node_name) }
                .to_str()
                .map_err(|_| "node_name is not UTF-8".to_string())?;
            let rows = |p: *const f64| -> Vec<Joints> {
                // SAFETY: `7·n` doubles per the contract.
                let s = unsafe { std::slice::from_raw_parts(p, n * DOF) };
                s.chunks_exact(DOF)
                    .map(|c| std::array::from_fn(|k| c[k]))
                    .collect()
            };
            let o = if opts.is_null() {
                SlipguardRobotOptions {
                    lookahead_step: 0,
                    horizon: 0,
                    silent_ticks: 0,
                }
            } else {
                // SAFETY: non-null, points to the options.
                unsafe { *opts }
            };
            let d = RobotOptions::default();
            let ro = RobotOptions {
                lookahead_step: if o.lookahead_step == 0 {
                    d.lookahead_step
                } else {
                    o.lookahead_step as usize
                },
                horizon: if o.horizon == 0 {
                    d.horizon
                } else {
                    (o.horizon as usize).min(H + 1)
                },
                follow: FollowOptions {
                    silent_ticks: if o.silent_ticks == 0 {
                        d.follow.silent_ticks
                    } else {
                        o.silent_ticks
                    },
                    ..d.follow
                },
                ..d
            };
            let side = RobotSide::new(rows(q), rows(dq), rows(ddq), dt_ns, chain.limits(), ro)
                .map_err(|e| e.to_string())?;
            let node = RobotNode::open(side, prefix, name).map_err(|e| e.to_string())?;
            Ok(Box::into_raw(Box::new(SlipguardRobot { node })))
        },
    ));
    match r {
        Ok(Ok(p)) => p,
        Ok(Err(m)) => {
            write_err(err, err_len, &m);
            std::ptr::null_mut()
        }
        Err(_) => {
            write_err(err, err_len, "panic while opening (a bug)");
            std::ptr::null_mut()
        }
    }
}

/// Closes the robot side (null is ignored).
///
/// # Safety
/// `robot` is null or a handle from [`slipguard_robot_open`], not used afterwards.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn slipguard_robot_close(robot: *mut SlipguardRobot) {
    if !robot.is_null() {
        // SAFETY: from Box::into_raw in `slipguard_robot_open`.
        let _ = catch_unwind(AssertUnwindSafe(|| drop(unsafe { Box::from_raw(robot) })));
    }
}

/// Sets when the plan's first sample is due (ns, CLOCK_MONOTONIC). Set it before the first
/// [`slipguard_robot_tick`]: until then the plan is due at 0, long past, so a tick commands
/// the plan's last pose, and a start set afterwards makes the robot blend back across the
/// whole plan.
///
/// # Safety
/// `robot` is a handle from [`slipguard_robot_open`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn slipguard_robot_set_plan_start(
    robot: *mut SlipguardRobot,
    t_plan_ns: u64,
) -> i32 {
    guarded(|| {
        // SAFETY: a live handle per the contract.
        let Some(r) = (unsafe { robot.as_mut() }) else {
            return SLIPGUARD_ROBOT_BAD_ARGUMENT;
        };
        r.node.side.set_plan_start(t_plan_ns);
        SLIPGUARD_ROBOT_OK
    })
}

/// Whether a guard status has arrived: 1 yes, 0 not yet, negative on error.
///
/// # Safety
/// `robot` is a handle from [`slipguard_robot_open`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn slipguard_robot_guard_seen(robot: *mut SlipguardRobot) -> i32 {
    guarded(|| {
        // SAFETY: a live handle per the contract.
        let Some(r) = (unsafe { robot.as_mut() }) else {
            return SLIPGUARD_ROBOT_BAD_ARGUMENT;
        };
        i32::from(r.node.guard_seen())
    })
}

/// One tick at the robot's time `t_ns` (ns: a libfranka loop passes its start on
/// CLOCK_MONOTONIC plus the sum of `readOnce`'s Durations; 2 ms or more after the last tick
/// means lost commands, which the control box extrapolated): reads the guard, writes the setpoint
/// to command into `out`, publishes the joint state (that setpoint) and the lookahead.
///
/// # Safety
/// `robot` is a handle from [`slipguard_robot_open`]; `out` points to a setpoint.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn slipguard_robot_tick(
    robot: *mut SlipguardRobot,
    t_ns: u64,
    out: *mut SlipguardSetpoint,
) -> i32 {
    guarded(|| {
        // SAFETY: live handle and output per the contract.
        let (Some(r), Some(out)) = (unsafe { robot.as_mut() }, unsafe { out.as_mut() }) else {
            return SLIPGUARD_ROBOT_BAD_ARGUMENT;
        };
        let sp = r.node.tick(t_ns);
        *out = SlipguardSetpoint {
            q: sp.q,
            dq: sp.dq,
            ddq: sp.ddq,
            source: match sp.source {
                SetpointSource::Guard => 0,
                SetpointSource::Plan => 1,
                SetpointSource::BlendToGuard => 2,
                SetpointSource::BlendToPlan => 3,
            },
            modified: u32::from(sp.modified),
            guard_silent: u32::from(sp.guard_silent),
            _pad: 0,
        };
        SLIPGUARD_ROBOT_OK
    })
}

/// The setpoint the last [`slipguard_robot_tick`] returned was not sent: it was already
/// late (the robot's next state was out: a libfranka loop that is a tick behind), and the
/// control box drops a late command and extrapolates that tick at frozen acceleration. The
/// next tick continues from the box's extrapolation. Returns 0 (`SLIPGUARD_ROBOT_OK`).
///
/// # Safety
/// `robot` is a handle from [`slipguard_robot_open`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn slipguard_robot_not_sent(robot: *mut SlipguardRobot) -> i32 {
    guarded(|| {
        // SAFETY: a live handle per the contract.
        let Some(r) = (unsafe { robot.as_mut() }) else {
            return SLIPGUARD_ROBOT_BAD_ARGUMENT;
        };
        r.node.side.not_sent();
        SLIPGUARD_ROBOT_OK
    })
}

/// 1 when the plan's last sample has been executed by the robot's time `t_ns`, else 0.
///
/// # Safety
/// `robot` is a handle from [`slipguard_robot_open`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn slipguard_robot_done(robot: *const SlipguardRobot, t_ns: u64) -> i32 {
    guarded(|| {
        // SAFETY: a live handle per the contract.
        let Some(r) = (unsafe { robot.as_ref() }) else {
            return SLIPGUARD_ROBOT_BAD_ARGUMENT;
        };
        i32::from(r.node.side.done(t_ns))
    })
}

/// Writes what the robot side did so far into `out`.
///
/// # Safety
/// `robot` is a handle from [`slipguard_robot_open`]; `out` points to the stats.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn slipguard_robot_get_stats(
    robot: *const SlipguardRobot,
    out: *mut SlipguardRobotStats,
) -> i32 {
    guarded(|| {
        // SAFETY: live handle and output per the contract.
        let (Some(r), Some(out)) = (unsafe { robot.as_ref() }, unsafe { out.as_mut() }) else {
            return SLIPGUARD_ROBOT_BAD_ARGUMENT;
        };
        *out = r.node.side.stats();
        SLIPGUARD_ROBOT_OK
    })
}

/// Copies what the setpoint selector did so far into `out` (blends rebased on the control
/// box's history, blend failures, repeated ticks: more than [`slipguard_robot_get_stats`]).
///
/// # Safety
/// `robot` is a handle from [`slipguard_robot_open`]; `out` points to the stats.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn slipguard_robot_get_follow_stats(
    robot: *const SlipguardRobot,
    out: *mut SlipguardFollowStats,
) -> i32 {
    guarded(|| {
        // SAFETY: live handle and output per the contract.
        let (Some(r), Some(out)) = (unsafe { robot.as_ref() }, unsafe { out.as_mut() }) else {
            return SLIPGUARD_ROBOT_BAD_ARGUMENT;
        };
        *out = r.node.side.follow_stats();
        SLIPGUARD_ROBOT_OK
    })
}

/// Copies the guard's last status into `out`: 1 when there is one, 0 when none arrived yet.
///
/// # Safety
/// `robot` is a handle from [`slipguard_robot_open`]; `out` points to a status.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn slipguard_robot_last_status(
    robot: *const SlipguardRobot,
    out: *mut Status,
) -> i32 {
    guarded(|| {
        // SAFETY: live handle and output per the contract.
        let (Some(r), Some(out)) = (unsafe { robot.as_ref() }, unsafe { out.as_mut() }) else {
            return SLIPGUARD_ROBOT_BAD_ARGUMENT;
        };
        match r.node.last_status {
            Some(s) => {
                *out = s;
                1
            }
            None => 0,
        }
    })
}

/// The time now (ns, CLOCK_MONOTONIC), the clock of every message.
#[unsafe(no_mangle)]
pub extern "C" fn slipguard_now_ns() -> u64 {
    slipguard_rt::realtime::now_ns()
}

/// Sleeps until `t_ns` (ns, CLOCK_MONOTONIC, absolute).
#[unsafe(no_mangle)]
pub extern "C" fn slipguard_sleep_until(t_ns: u64) {
    slipguard_rt::realtime::sleep_until(t_ns);
}
