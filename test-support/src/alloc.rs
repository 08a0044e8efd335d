//! A counting global allocator for the allocation tests. It counts the allocations (and
//! their bytes) that the current thread makes while [`counted`] runs — the test harness's
//! own threads allocate at any time and are not counted — and tracks the live heap bytes of
//! the whole process and their peak.
//!
//! A test binary installs it with
//! `#[global_allocator] static GLOBAL: CountingAlloc = CountingAlloc;`.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

/// The system allocator, counting (see the module documentation).
#[derive(Debug, Clone, Copy, Default)]
pub struct CountingAlloc;

static ALLOCS: AtomicUsize = AtomicUsize::new(0);
static BYTES: AtomicUsize = AtomicUsize::new(0);
static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
}

fn grew(n: usize) {
    if COUNTING.with(Cell::get) {
        ALLOCS.fetch_add(1, Ordering::SeqCst);
        BYTES.fetch_add(n, Ordering::SeqCst);
    }
    let now = LIVE.fetch_add(n, Ordering::Relaxed) + n;
    PEAK.fetch_max(now, Ordering::Relaxed);
}

// SAFETY: every call is forwarded unchanged to the system allocator; the bookkeeping only
// touches atomics and a thread-local flag, and allocates nothing.
unsafe impl GlobalAlloc for CountingAlloc {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        grew(l.size());
        // SAFETY: the caller's contract for `alloc`, passed on.
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        LIVE.fetch_sub(l.size(), Ordering::Relaxed);
        // SAFETY: the caller's contract for `dealloc`, passed on.
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        // Old and new blocks may both be live while the data is copied.
        grew(n);
        // SAFETY: the caller's contract for `realloc`, passed on.
        let r = unsafe { System.realloc(p, l, n) };
        LIVE.fetch_sub(l.size(), Ordering::Relaxed);
        r
    }
}

/// Runs `f` with counting on for this thread; its result, and the allocations
/// (reallocations included) and bytes it asked for on this thread. Counts
/// only when [`CountingAlloc`] is the global allocator (else always zero, so a test must
/// install it — the allocation tests also check that a deliberate allocation is counted).
pub fn counted<R>(f: impl FnOnce() -> R) -> (R, usize, usize) {
    let (a0, b0) = (ALLOCS.load(Ordering::SeqCst), BYTES.load(Ordering::SeqCst));
    COUNTING.with(|c| c.set(true));
    let r = f();
    COUNTING.with(|c| c.set(false));
    (
        r,
        ALLOCS.load(Ordering::SeqCst) - a0,
        BYTES.load(Ordering::SeqCst) - b0,
    )
}

/// Heap bytes live in the whole process now.
pub fn live_bytes() -> usize {
    LIVE.load(Ordering::Relaxed)
}

/// The most heap bytes live at once since the last [`reset_peak`].
pub fn peak_bytes() -> usize {
    PEAK.load(Ordering::Relaxed)
}

/// Restarts the peak from the bytes live now.
pub fn reset_peak() {
    PEAK.store(LIVE.load(Ordering::Relaxed), Ordering::Relaxed);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[global_allocator]
    static GLOBAL: CountingAlloc = CountingAlloc;

    /// A deliberate allocation is counted, with its bytes, and one on another thread is not.
    #[test]
    fn counts_this_threads_allocations_only() {
        let (v, allocs, bytes) = counted(|| Vec::<u8>::with_capacity(100));
        assert_eq!((allocs, bytes), (1, 100));
        let ((), allocs, _) = counted(|| {
            std::thread::scope(|s| {
                s.spawn(|| drop(std::hint::black_box(vec![0u8; 64])));
            })
        });
        // Spawning allocates on this thread; the spawned thread's vector is not counted.
        assert!(allocs >= 1);
        let ((), allocs, _) = counted(|| ());
        assert_eq!(allocs, 0);
        drop(v);
    }

    #[test]
    fn tracks_the_live_peak() {
        reset_peak();
        let base = peak_bytes();
        let v = std::hint::black_box(vec![0u8; 1 << 20]);
        assert!(peak_bytes() >= base + (1 << 20));
        drop(v);
        assert!(live_bytes() < peak_bytes());
    }
}
