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
    use railcosim_recorder::channels::Row;
    use railcosim_recorder::options::Timeseries;
    use railcosim_recorder::tick_files::{TickFileOptions, TickFiles};

    /// Heap kept by the recorder's per-tick files after `flushes` flushes of 10 ticks (1 ms
    /// each, so one MCAP chunk per flush as in a run), rotated every `rotate_s` [bytes].
    fn kept_after(flushes: u64, rotate_s: Option<f64>) -> i64 {
        let dir = tempfile::tempdir().unwrap();
        let start = live();
        let mut f = TickFiles::create(TickFileOptions {
            dir: dir.path().to_path_buf(),
            timeseries: Timeseries::Every,
            csv_rows: Timeseries::Off,
            mcap: true,
            rotate_s,
        })
        .unwrap();
        f.set_dt(1e-3);
        let (mut rows, mut events) = (Vec::with_capacity(10), Vec::new());
        for k in 0..flushes {
            rows.clear();
            rows.extend((10 * k..10 * k + 10).map(|tick| Row {
                tick,
                ..Default::default()
            }));
            f.write(&rows, &mut events, None).unwrap();
        }
        let kept = live() - start;
        drop(f);
        kept
    }

    /// One MCAP file keeps about 330 B of chunk index per flush until it ends (the `mcap`
    /// crate's summary); parts (`rotate_s`, hourly by default past an hour) keep it bounded:
    /// 1000 more flushes in parts of 100 flushes keep under 16 kB more, in one file over
    /// 256 kB more.
    #[test]
    fn mcap_index_is_bounded_by_the_part_not_the_run() {
        let (a, b) = (kept_after(100, Some(1.0)), kept_after(1100, Some(1.0)));
        eprintln!("parts of 1 s: {a} B after 100 flushes, {b} B after 1100");
        assert!(
            b - a < 16 * 1024,
            "parts: {a} B after 100 flushes, {b} B after 1100"
        );
        let (a, b) = (kept_after(100, None), kept_after(1100, None));
        eprintln!("one file: {a} B after 100 flushes, {b} B after 1100");
        assert!(
            b - a > 256 * 1024,
            "one file: {a} B after 100 flushes, {b} B after 1100"
        );
    }
}
