//! Test-only global allocator that tracks the live heap bytes of the calling thread and
//! their peak, so a test can show that a run's memory does not grow with its ticks without
//! timing anything. Every allocation goes to [`System`]; the bookkeeping is two
//! thread-local counters (const-initialised, so reading them allocates nothing).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Probe;

thread_local! {
    static LIVE: Cell<i64> = const { Cell::new(0) };
    static PEAK: Cell<i64> = const { Cell::new(0) };
}

fn add(bytes: i64) {
    // `try_with`: during thread teardown the counters may be gone; then nothing is counted.
    let _ = LIVE.try_with(|l| {
        let now = l.get() + bytes;
        l.set(now);
        let _ = PEAK.try_with(|p| p.set(p.get().max(now)));
    });
}

// SAFETY: every call is forwarded unchanged to `System`; only counters are updated.
unsafe impl GlobalAlloc for Probe {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        add(layout.size() as i64);
        System.alloc(layout)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        add(-(layout.size() as i64));
        System.dealloc(ptr, layout)
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        add(layout.size() as i64);
        System.alloc_zeroed(layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        add(new_size as i64 - layout.size() as i64);
        System.realloc(ptr, layout, new_size)
    }
}

#[global_allocator]
static PROBE: Probe = Probe;

/// Runs `f` and returns its result with the peak of this thread's live heap during it,
/// above the live bytes at its start [bytes].
pub fn peak_during<T>(f: impl FnOnce() -> T) -> (T, i64) {
    let start = LIVE.with(Cell::get);
    PEAK.with(|p| p.set(start));
    let v = f();
    (v, PEAK.with(Cell::get) - start)
}

/// Live heap bytes of this thread now [bytes].
pub fn live() -> i64 {
    LIVE.with(Cell::get)
}

#[cfg(test)]
mod tests {
    use super::live;
    use railcosim_recorder::mcap::McapWriter;
    use railcosim_recorder::topics::CHANNELS;

    /// Heap kept by an open MCAP writer after `flushes` recorder flushes of 1000 ticks (1 ms
    /// each) of two channels, each flush calling `flush_if_spanned` [bytes].
    fn kept_after(flushes: u64) -> i64 {
        let dir = tempfile::tempdir().unwrap();
        let start = live();
        let mut w = McapWriter::create(&dir.path().join("x.mcap"), "probe", &CHANNELS).unwrap();
        let msg = [0u8; 64];
        for k in 0..flushes * 1000 {
            for ch in 1..=2 {
                w.message(ch, k * 1_000_000, &msg).unwrap();
            }
            if k % 1000 == 999 {
                w.flush_if_spanned((k + 1) * 1_000_000).unwrap();
            }
        }
        let kept = live() - start;
        drop(w);
        kept
    }

    /// The MCAP writer's in-memory index grows by one chunk index per 10 s: 1000 more
    /// flushes (1000 s) keep under 64 kB more (100 chunks of about 330 B). One chunk per
    /// flush, as before, kept 331 kB more.
    #[test]
    fn mcap_index_grows_per_chunk_not_per_flush() {
        let a = kept_after(100);
        let b = kept_after(1100);
        eprintln!("mcap writer kept {a} B after 100 s, {b} B after 1100 s");
        assert!(b - a < 64 * 1024, "{a} B after 100 s, {b} B after 1100 s");
    }
}
