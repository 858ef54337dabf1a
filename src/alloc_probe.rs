//! Test-only: the workspace's counting allocator (`railcosim-test-support`) as this
//! binary's global allocator, so a test can show that a run's memory does not grow with its
//! ticks without timing anything.

use railcosim_test_support::alloc::CountingAlloc;
pub use railcosim_test_support::alloc::{live_bytes as live, peak_during};

#[global_allocator]
static PROBE: CountingAlloc = CountingAlloc;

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
