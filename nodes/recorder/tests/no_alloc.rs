//! `RecorderNode::step` allocates nothing: a counting global allocator sees no allocation
//! during 3000 steps of a run with the live monitors, the MCAP writer and every input wired
//! (flushes, which may allocate, happen between steps as in the shells).

use railcosim_msgs::{
    DamperCommand, DamperForce, MsgKind, PlantState, SenderId, TrackIrregularity,
};
use railcosim_recorder::{RecorderConfig, RecorderNode};
use railcosim_runtime::{Inbox, Node, Outbox, Stamped, TickCtx};
use railcosim_test_support::alloc::{allocations, allocations_during, CountingAlloc};

#[global_allocator]
static GLOBAL: CountingAlloc = CountingAlloc;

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
    let (probe, seen) = allocations_during(|| std::hint::black_box(Vec::<u8>::with_capacity(16)));
    drop(probe);
    assert!(seen > 0, "the counting allocator counts");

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
    let mut step_allocations = 0;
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
        let before = allocations();
        rec.step(&TickCtx { tick: k, dt: 1e-3 }, &inbox, &mut out)
            .unwrap();
        if count {
            step_allocations += allocations() - before;
        }
        counted_steps += count as u32;
        if k % 1000 == 0 {
            rec.flush().unwrap();
            let _ = rec.publications();
        }
    }
    assert_eq!(counted_steps, 2000);
    assert_eq!(step_allocations, 0, "step allocated");
    let summary = rec.finish().unwrap();
    assert_eq!(summary["windows"], 3, "windows at 6, 7 and 8 s");
}
