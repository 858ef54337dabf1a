//! What the recorder hands the Zenoh shell after each flush: the live window (`indices`,
//! once settling plus a window have passed) and the gaps and fail-safe intervals that closed
//! (`events`); and what a summary query sees during the run (`snapshot`).

use railcosim_msgs::force::STATUS_FAILSAFE;
use railcosim_msgs::{DamperForce, MsgKind, PlantState, SenderId};
use railcosim_recorder::{RecorderConfig, RecorderNode, RecorderOptions};
use railcosim_runtime::{Inbox, Node, Outbox, Stamped, TickCtx};

fn stamp<T>(tick: u64, name: &str, body: T) -> Option<Stamped<T>> {
    Some(Stamped {
        tick,
        sender: SenderId::new(name).unwrap(),
        stale: false,
        body,
    })
}

#[test]
fn flush_publishes_windows_and_closed_intervals() {
    let tmp = tempfile::tempdir().expect("temp dir");
    let dir = tmp.path().to_path_buf();
    let options = RecorderOptions {
        window_s: 1.0,
        mcap: false,
        plots: false,
        ..Default::default()
    };
    let cfg = RecorderConfig {
        out_dir: dir.clone(),
        settle_s: 0.5,
        end_tick: 3000,
        inputs: vec![MsgKind::State, MsgKind::Force],
        options,
        ..Default::default()
    };
    let mut rec = RecorderNode::new(cfg).unwrap();
    let mut out = Outbox::default();
    rec.init(&TickCtx { tick: 0, dt: 1e-3 }, &mut out).unwrap();
    let mut published = Vec::new();
    for k in 1..=3000u64 {
        let tick = k - 1;
        let state = PlantState {
            acc_vertical: [0.3 * (tick as f64 * 0.01).sin(); 3],
            ..Default::default()
        };
        // Force missing over ticks 100..120; fail-safe over ticks 200..250.
        let status = if (200..250).contains(&tick) {
            STATUS_FAILSAFE
        } else {
            0
        };
        let force = (!(100..120).contains(&tick)).then_some(()).and(stamp(
            tick,
            "damper",
            DamperForce {
                status,
                ..Default::default()
            },
        ));
        let inbox = Inbox {
            state: stamp(tick, "plant", state),
            force,
            ..Default::default()
        };
        rec.step(&TickCtx { tick: k, dt: 1e-3 }, &inbox, &mut out)
            .unwrap();
        if k % 1000 == 0 {
            rec.flush().unwrap();
            published.push((k, rec.publications()));
        }
        if k == 1500 {
            let snap = rec.snapshot();
            assert_eq!(snap["complete"], false);
            assert_eq!(snap["ticks_recorded"], 1500);
            assert_eq!(snap["failsafe"][0]["from_tick"], 200);
        }
    }
    // First flush: no window yet (0.5 s + 1 s > 1 s), the gap and the interval closed.
    let (_, first) = &published[0];
    assert!(first.iter().all(|(s, _)| *s != "indices"));
    let events = &first
        .iter()
        .find(|(s, _)| *s == "events")
        .expect("events")
        .1;
    let kinds: Vec<&str> = events
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["kind"].as_str().unwrap())
        .collect();
    assert_eq!(kinds, ["gap", "fail-safe-interval"]);
    assert_eq!(events[0]["port"], "force");
    assert_eq!(
        (events[0]["from_tick"].as_u64(), events[0]["ticks"].as_u64()),
        (Some(100), Some(20))
    );
    assert_eq!(
        (
            events[1]["from_tick"].as_u64(),
            events[1]["to_tick"].as_u64()
        ),
        (Some(200), Some(250))
    );
    // Later flushes: one window each, nothing else new.
    for (k, p) in &published[1..] {
        assert_eq!(p.len(), 1, "at {k}: {p:?}");
        let (suffix, w) = &p[0];
        assert_eq!(*suffix, "indices");
        assert_eq!(w["tick"].as_u64(), Some(k - 1));
        assert_eq!(w["window_s"], 1.0);
        assert!(w["points"][0]["rms_vertical"].as_f64().unwrap() > 0.0);
    }
    let s = rec.finish().unwrap();
    assert_eq!(s["windows"], 2);
    assert_eq!(s["failsafe_ticks"], 50);
    assert_eq!(
        rec.snapshot(),
        s,
        "after the end a query sees the final summary"
    );
}
