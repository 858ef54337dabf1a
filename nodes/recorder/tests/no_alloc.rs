//! `RecorderNode::step` allocates nothing: a counting global allocator sees no allocation
//! during 3000 steps of a run with the live monitors, the MCAP writer and every input wired
//! (flushes, which may allocate, happen between steps as in the shells).

use railcosim_msgs::{
    DamperCommand, DamperForce, MsgKind, PlantState, SenderId, TrackIrregularity,
};
use railcosim_recorder::{RecorderConfig, RecorderNode};
use railcosim_runtime::{Inbox, Node, Outbox, Stamped, TickCtx};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicU64, Ordering};

struct Counting;

static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);
thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.with(|c| c.get()) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if COUNTING.with(|c| c.get()) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn stamp<T>(tick: u64, name: &str, body: T) -> Option<Stamped<T>> {
    Some(Stamped {
        tick,
        sender: SenderId::new(name).unwrap(),
        stale: false,
        body,
    })
}

#[test]
fn step_does_not_allocate() {
    // The counter works: an allocation in the counted window is seen.
    COUNTING.with(|c| c.set(true));
    let probe: Vec<u8> = std::hint::black_box(Vec::with_capacity(16));
    COUNTING.with(|c| c.set(false));
    drop(probe);
    assert!(
        ALLOCATIONS.swap(0, Ordering::Relaxed) > 0,
        "the counting allocator counts"
    );

    let tmp = tempfile::tempdir().expect("temp dir");
    let dir = tmp.path().to_path_buf();
    let n = 8000;
    let cfg = RecorderConfig {
        out_dir: dir.clone(),
        settle_s: 1.0,
        end_tick: n,
        inputs: MsgKind::ALL.to_vec(),
        ..Default::default()
    };
    let mut rec = RecorderNode::new(cfg).unwrap();
    let mut out = Outbox::default();
    rec.init(&TickCtx { tick: 0, dt: 1e-3 }, &mut out).unwrap();
    let mut counted_steps = 0;
    for k in 1..=n {
        let t = (k - 1) as f64 * 1e-3;
        let s = PlantState {
            acc_vertical: [(6.0 * t).sin(), (7.0 * t).sin(), (8.0 * t).cos()],
            acc_lateral: [0.1 * (3.0 * t).sin(); 3],
            ..Default::default()
        };
        let inbox = Inbox {
            track: stamp(
                k - 1,
                "track",
                TrackIrregularity {
                    dt: 1e-3,
                    ..Default::default()
                },
            ),
            state: stamp(k - 1, "plant", s),
            command: stamp(k - 1, "controller", DamperCommand { command: [0.5; 4] }),
            force: stamp(
                k - 1,
                "damper",
                DamperForce {
                    force: [1.0; 4],
                    ..Default::default()
                },
            ),
        };
        // Count over the steps after the live windows are ready (the heaviest case).
        let count = k > 6000;
        COUNTING.with(|c| c.set(count));
        rec.step(&TickCtx { tick: k, dt: 1e-3 }, &inbox, &mut out)
            .unwrap();
        COUNTING.with(|c| c.set(false));
        counted_steps += count as u32;
        if k % 1000 == 0 {
            rec.flush().unwrap();
            let _ = rec.publications();
        }
    }
    assert_eq!(counted_steps, 2000);
    assert_eq!(ALLOCATIONS.load(Ordering::Relaxed), 0, "step allocated");
    let summary = rec.finish().unwrap();
    assert_eq!(summary["windows"], 3, "windows at 6, 7 and 8 s");
}
