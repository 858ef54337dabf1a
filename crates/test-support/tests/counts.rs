//! The allocator counts what it should: calls and bytes on this thread, nothing from
//! another thread.

use railcosim_test_support::alloc::{allocations_during, live_bytes, peak_during, CountingAlloc};
use std::hint::black_box;

#[global_allocator]
static GLOBAL: CountingAlloc = CountingAlloc;

#[test]
fn calls_are_counted_on_this_thread_only() {
    let (v, n) = allocations_during(|| black_box(Vec::<u8>::with_capacity(64)));
    assert_eq!(n, 1);
    let (_, none) = allocations_during(|| black_box(v.len() + 1));
    assert_eq!(none, 0, "reading a Vec allocates nothing");
    // A megabyte kept by another thread is that thread's, not this one's.
    let live = live_bytes();
    let kept = std::thread::spawn(|| Box::leak(vec![0u8; 1 << 20].into_boxed_slice()).len())
        .join()
        .unwrap();
    assert_eq!(kept, 1 << 20);
    assert!(
        live_bytes() - live < 1 << 20,
        "another thread's bytes were counted here"
    );
    drop(v);
}

#[test]
fn live_bytes_and_peak_follow_the_heap() {
    let start = live_bytes();
    let (kept, peak) = peak_during(|| {
        let big = black_box(vec![1u8; 10_000]);
        drop(big);
        black_box(vec![2u8; 3_000])
    });
    assert!(peak >= 10_000, "the 10 kB vector is the peak: {peak}");
    assert_eq!(live_bytes() - start, 3_000, "the 3 kB vector is still live");
    drop(kept);
    assert_eq!(live_bytes(), start);
}
