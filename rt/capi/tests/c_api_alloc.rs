//! The C API's per-tick path allocates nothing of its own: `slipguard_robot_tick`,
//! `slipguard_robot_not_sent`, `slipguard_robot_get_stats` and `slipguard_robot_last_status`,
//! called as a 1 kHz robot loop calls them while a real `slipguard sidecar` corrects Task 1,
//! counted by a counting global allocator (this thread only). The only allocations are
//! iceoryx2's own, one of 48 bytes per publish (`rt/tests/ipc_alloc.rs` measures it): the
//! joint state and the lookahead every tick, and the executed horizon every
//! `EXECUTING_EVERY_TICKS` ticks. Opening and closing the handle allocate, before and after.

mod common;

use std::ffi::CString;

use common::{sidecar, tmp};
use slipguard::io::write_text;
use slipguard::scenario::{Task, scenario};
use slipguard_robot::{
    SLIPGUARD_ROBOT_OK, SlipguardRobotStats, SlipguardSetpoint, slipguard_now_ns,
    slipguard_robot_close, slipguard_robot_get_stats, slipguard_robot_guard_seen,
    slipguard_robot_last_status, slipguard_robot_not_sent, slipguard_robot_open,
    slipguard_robot_set_plan_start, slipguard_robot_tick, slipguard_sleep_until,
};
use slipguard_rt::messages::Status;
use slipguard_rt::robot_side::EXECUTING_EVERY_TICKS;
use slipguard_test_support::{CountingAlloc, counted};

#[global_allocator]
static GLOBAL: CountingAlloc = CountingAlloc;

/// iceoryx2 0.10's allocation per publish (bytes), as `rt/tests/ipc_alloc.rs` measures it.
const PUBLISH_BYTES: usize = 48;

/// Ticks of start-up, whose allocations (iceoryx2 connecting ports) are counted apart.
const WARM: usize = 400;

#[test]
fn the_c_api_tick_path_allocates_only_iceoryx2s_publishes() {
    let (_, a, _) = counted(|| std::hint::black_box(vec![1u8; 16]));
    assert_eq!(a, 1, "the counting allocator counts");
    let s = scenario(Task::Task1).unwrap();
    let grasp = tmp("alloc_grasp.toml");
    write_text(&grasp, s.grasp_toml).unwrap();
    let prefix = format!("slipguard_capi_alloc_{}", std::process::id());
    let _car = sidecar(&prefix, &grasp);
    let t = &s.trajectory;
    let (q, dq, ddq) = (t.positions(), t.velocities(), t.accelerations());
    let n = q.len() / 7;
    let (p, node) = (
        CString::new(prefix.clone()).unwrap(),
        CString::new("alloc_robot").unwrap(),
    );
    let mut err = [0 as std::ffi::c_char; 256];
    // SAFETY: NUL-terminated strings, 7·n doubles each, an error buffer of its length.
    let robot = unsafe {
        slipguard_robot_open(
            p.as_ptr(),
            node.as_ptr(),
            q.as_ptr(),
            dq.as_ptr(),
            ddq.as_ptr(),
            n,
            1_000_000,
            std::ptr::null(),
            err.as_mut_ptr(),
            err.len(),
        )
    };
    assert!(!robot.is_null(), "open failed");
    let mut sp = SlipguardSetpoint {
        q: [0.0; 7],
        dq: [0.0; 7],
        ddq: [0.0; 7],
        source: 0,
        modified: 0,
        guard_silent: 0,
        _pad: 0,
    };
    // Wait for the guard (at most 5 s) as `rt/examples/c/robot_loop.c` does, then hold the
    // first pose 300 ms and play the plan.
    let mut tick = slipguard_now_ns();
    let mut seen = false;
    for _ in 0..5000 {
        // SAFETY: a live handle.
        seen = unsafe { slipguard_robot_guard_seen(robot) } == 1;
        if seen {
            break;
        }
        tick += 1_000_000;
        slipguard_sleep_until(tick);
    }
    assert!(seen, "the sidecar never answered");
    // SAFETY: a live handle.
    unsafe { slipguard_robot_set_plan_start(robot, tick + 301_000_000) };
    let mut stats: SlipguardRobotStats = unsafe { std::mem::zeroed() };
    // SAFETY: `Status` is plain data, all zeros a valid value.
    let mut status: Status = unsafe { std::mem::zeroed() };
    let ticks = n + 300;
    let (mut worst_tick, mut allocs, mut bytes) = ((0usize, 0usize), 0usize, 0usize);
    let mut first = (0usize, 0usize);
    for k in 0..ticks {
        tick += 1_000_000;
        slipguard_sleep_until(tick);
        let (rc, a, b) = counted(|| {
            // SAFETY: a live handle and outputs to write, as a robot loop calls them.
            unsafe {
                let rc = slipguard_robot_tick(robot, tick, &mut sp);
                if k % 37 == 36 {
                    slipguard_robot_not_sent(robot);
                }
                slipguard_robot_get_stats(robot, &mut stats);
                slipguard_robot_last_status(robot, &mut status);
                rc
            }
        });
        assert_eq!(rc, SLIPGUARD_ROBOT_OK, "tick {k}");
        // The first ticks connect the robot's ports to the guard's as they appear and make
        // each port's first loan, which iceoryx2 allocates for (77 times in one tick once in
        // CI, 22 at tick 309 once here): start-up, counted apart. From tick WARM on (past
        // the 300 ms hold and the first executed-horizon publishes; Task 1's correction runs
        // from about tick 800) every allocation must be a publish's.
        if k < WARM {
            first = (first.0 + a, first.1 + b);
            continue;
        }
        allocs += a;
        bytes += b;
        worst_tick = worst_tick.max((a, k));
    }
    // SAFETY: the handle from open, closed once.
    unsafe { slipguard_robot_close(robot) };
    let counted_ticks = ticks - WARM;
    let publishes = 2 * counted_ticks + counted_ticks / EXECUTING_EVERY_TICKS as usize + 1;
    println!(
        "{ticks} ticks through the C API: {allocs} allocations, {bytes} bytes (at most {publishes} publishes of {PUBLISH_BYTES} bytes); most in one tick {} (tick {}); the first {WARM} ticks {} allocations, {} bytes; {} corrected taken, {} modified",
        worst_tick.0, worst_tick.1, first.0, first.1, stats.corrected_taken, stats.modified
    );
    assert!(
        stats.modified > 0,
        "the guard corrected the plan: {stats:?}"
    );
    assert_eq!(stats.corrected_refused, 0, "{stats:?}");
    assert!(
        allocs <= publishes,
        "{allocs} allocations for at most {publishes} publishes"
    );
    assert_eq!(
        bytes,
        allocs * PUBLISH_BYTES,
        "every allocation is a publish's ({PUBLISH_BYTES} bytes)"
    );
    assert!(worst_tick.0 <= 3, "a tick allocated {} times", worst_tick.0);
}
