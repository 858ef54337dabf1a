//! A global allocator that counts, per thread, the allocation calls and the live heap bytes
//! with their peak, so a test can show that a `step` allocates nothing, or that memory does
//! not grow with the ticks, without timing anything.
//!
//! Every call is forwarded unchanged to [`System`]; the bookkeeping is three thread-local
//! counters, const-initialised, so reading or updating them never allocates. Counting per
//! thread keeps the test harness's other threads (and a node's background threads, such as
//! the recorder's writer) out of the figures.
//!
//! Each test binary installs it with its own line:
//!
//! ```ignore
//! use railcosim_test_support::alloc::{allocations, CountingAlloc};
//!
//! #[global_allocator]
//! static GLOBAL: CountingAlloc = CountingAlloc;
//!
//! let before = allocations();
//! node.step(&ctx, &inbox, &mut out)?;
//! assert_eq!(allocations() - before, 0, "step allocated");
//! ```

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

/// The counting allocator; install it with `#[global_allocator]`.
pub struct CountingAlloc;

thread_local! {
    static CALLS: Cell<u64> = const { Cell::new(0) };
    static LIVE: Cell<i64> = const { Cell::new(0) };
    static PEAK: Cell<i64> = const { Cell::new(0) };
}

/// Counts one call that hands out memory and moves the live bytes by `bytes`.
fn allocated(bytes: i64) {
    // `try_with`: during thread teardown the counters may be gone; then nothing is counted.
    let _ = CALLS.try_with(|c| c.set(c.get() + 1));
    moved(bytes);
}

/// Moves this thread's live bytes by `bytes` and raises the peak.
fn moved(bytes: i64) {
    let _ = LIVE.try_with(|l| {
        let now = l.get() + bytes;
        l.set(now);
        let _ = PEAK.try_with(|p| p.set(p.get().max(now)));
    });
}

// SAFETY: every call is forwarded unchanged to `System`; only thread-local counters, which
// never allocate, are updated.
unsafe impl GlobalAlloc for CountingAlloc {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        allocated(layout.size() as i64);
        // SAFETY: the caller's contract is passed on unchanged.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        moved(-(layout.size() as i64));
        // SAFETY: as above.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        allocated(layout.size() as i64);
        // SAFETY: as above.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        allocated(new_size as i64 - layout.size() as i64);
        // SAFETY: as above.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

/// Calls that handed out memory on this thread so far (`alloc`, `alloc_zeroed`, `realloc`)
/// [-]; only meaningful where [`CountingAlloc`] is the global allocator.
pub fn allocations() -> u64 {
    CALLS.with(Cell::get)
}

/// Runs `f` and returns its result with the allocation calls it made on this thread [-].
pub fn allocations_during<T>(f: impl FnOnce() -> T) -> (T, u64) {
    let before = allocations();
    let v = f();
    (v, allocations() - before)
}

/// Live heap bytes of this thread now [bytes] (allocated here minus freed here, so a value
/// freed by another thread stays counted).
pub fn live_bytes() -> i64 {
    LIVE.with(Cell::get)
}

/// Runs `f` and returns its result with the peak of this thread's live heap during it,
/// above the live bytes at its start [bytes].
pub fn peak_during<T>(f: impl FnOnce() -> T) -> (T, i64) {
    let start = live_bytes();
    PEAK.with(|p| p.set(start));
    let v = f();
    (v, PEAK.with(Cell::get) - start)
}
