//! The monotonic clock, absolute-time sleeps, termination signals and the optional
//! real-time set-up (memory locking, `SCHED_FIFO`, CPU affinity) of the guard's process.

use std::sync::atomic::{AtomicBool, Ordering};

/// `CLOCK_MONOTONIC` now (ns).
pub fn now_ns() -> u64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid out-pointer; CLOCK_MONOTONIC always exists on Linux.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    (ts.tv_sec as u64)
        .saturating_mul(1_000_000_000)
        .saturating_add(ts.tv_nsec as u64)
}

/// Sleeps until `CLOCK_MONOTONIC` reaches `deadline_ns` (absolute; returns at once when it
/// has passed). Retries when a signal interrupts the sleep unless a stop was requested.
pub fn sleep_until(deadline_ns: u64) {
    let ts = libc::timespec {
        tv_sec: (deadline_ns / 1_000_000_000) as libc::time_t,
        tv_nsec: (deadline_ns % 1_000_000_000) as libc::c_long,
    };
    loop {
        // SAFETY: `ts` is valid; the remaining-time pointer may be null with TIMER_ABSTIME.
        let r = unsafe {
            libc::clock_nanosleep(
                libc::CLOCK_MONOTONIC,
                libc::TIMER_ABSTIME,
                &ts,
                std::ptr::null_mut(),
            )
        };
        if r != libc::EINTR || stop_requested() {
            return;
        }
    }
}

static STOP: AtomicBool = AtomicBool::new(false);

extern "C" fn on_signal(_: libc::c_int) {
    STOP.store(true, Ordering::SeqCst);
}

/// Makes SIGINT and SIGTERM request a stop (see [`stop_requested`]) instead of killing the
/// process, so that the loop can finish its cycle and write its report.
pub fn install_stop_handler() {
    for sig in [libc::SIGINT, libc::SIGTERM] {
        // SAFETY: `on_signal` only stores to an atomic, which is async-signal-safe.
        unsafe {
            libc::signal(sig, on_signal as *const () as libc::sighandler_t);
        }
    }
}

/// Whether SIGINT or SIGTERM arrived.
pub fn stop_requested() -> bool {
    STOP.load(Ordering::SeqCst)
}

/// What real-time set-up to try.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RtRequest {
    /// `mlockall(MCL_CURRENT | MCL_FUTURE)`: no page faults after start-up.
    pub lock_memory: bool,
    /// `SCHED_FIFO` at this priority (1–99).
    pub fifo_priority: Option<i32>,
    /// Pin the process to this CPU.
    pub cpu: Option<usize>,
}

/// What the set-up got: each item `Ok` or the reason it was refused.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct RtReport {
    /// Memory locking, when requested.
    pub lock_memory: Option<Result<(), String>>,
    /// `SCHED_FIFO`, when requested.
    pub fifo: Option<Result<i32, String>>,
    /// CPU affinity, when requested.
    pub cpu: Option<Result<usize, String>>,
}

impl std::fmt::Display for RtReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut parts = Vec::new();
        match &self.lock_memory {
            Some(Ok(())) => parts.push("memory locked".to_string()),
            Some(Err(e)) => parts.push(format!("memory not locked ({e})")),
            None => {}
        }
        match &self.fifo {
            Some(Ok(p)) => parts.push(format!("SCHED_FIFO priority {p}")),
            Some(Err(e)) => parts.push(format!("SCHED_FIFO refused ({e}), running SCHED_OTHER")),
            None => {}
        }
        match &self.cpu {
            Some(Ok(c)) => parts.push(format!("pinned to CPU {c}")),
            Some(Err(e)) => parts.push(format!("not pinned ({e})")),
            None => {}
        }
        if parts.is_empty() {
            write!(
                f,
                "no real-time set-up requested (SCHED_OTHER, memory not locked)"
            )
        } else {
            write!(f, "{}", parts.join(", "))
        }
    }
}

fn last_os_error() -> String {
    std::io::Error::last_os_error().to_string()
}

/// Tries each requested item; what is refused (no permission, no such CPU) is reported and
/// the process goes on without it.
pub fn setup(req: &RtRequest) -> RtReport {
    let mut rep = RtReport::default();
    if req.lock_memory {
        // SAFETY: plain syscall.
        let r = unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) };
        rep.lock_memory = Some(if r == 0 { Ok(()) } else { Err(last_os_error()) });
    }
    if let Some(p) = req.fifo_priority {
        let param = libc::sched_param { sched_priority: p };
        // SAFETY: `param` is valid; pid 0 is this process.
        let r = unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) };
        rep.fifo = Some(if r == 0 { Ok(p) } else { Err(last_os_error()) });
    }
    if let Some(c) = req.cpu {
        rep.cpu = Some(if c >= libc::CPU_SETSIZE as usize {
            Err(format!("CPU {c} is past CPU_SETSIZE"))
        } else {
            // SAFETY: a zeroed cpu_set_t is empty; CPU_SET with c < CPU_SETSIZE is in range.
            let r = unsafe {
                let mut set: libc::cpu_set_t = std::mem::zeroed();
                libc::CPU_SET(c, &mut set);
                libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set)
            };
            if r == 0 { Ok(c) } else { Err(last_os_error()) }
        });
    }
    rep
}
