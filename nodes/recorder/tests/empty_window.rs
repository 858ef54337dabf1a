//! A run no longer than its settling time: the recorder's statistics cover no sample, and
//! its summary says so, naming the settling time and the recorded duration, instead of
//! presenting zeros as figures (the launch file refuses such a settling time when it is
//! given explicitly; this is the derived default on a short run).

use railcosim_msgs::{MsgKind, PlantState, SenderId};
use railcosim_recorder::{RecorderConfig, RecorderNode};
use railcosim_runtime::{Inbox, Node, Outbox, Stamped, TickCtx};

fn run(settle_s: f64, ticks: u64) -> serde_json::Value {
    let tmp = tempfile::tempdir().expect("temp dir");
    let cfg = RecorderConfig {
        out_dir: tmp.path().to_path_buf(),
        settle_s,
        end_tick: ticks,
        inputs: vec![MsgKind::State],
        ..Default::default()
    };
    let mut rec = RecorderNode::new(cfg).expect("recorder");
    let mut out = Outbox::default();
    rec.init(&TickCtx { tick: 0, dt: 1e-3 }, &mut out)
        .expect("init");
    for k in 1..=ticks {
        let s = PlantState {
            acc_vertical: [0.2; 3],
            ..Default::default()
        };
        let inbox = Inbox {
            state: Some(Stamped {
                tick: k - 1,
                sender: SenderId::new("plant").expect("id"),
                stale: false,
                body: s,
            }),
            ..Default::default()
        };
        rec.step(&TickCtx { tick: k, dt: 1e-3 }, &inbox, &mut out)
            .expect("step");
    }
    rec.finish().expect("summary")
}

#[test]
fn statistics_over_an_empty_window_are_an_error_naming_both_values() {
    let s = run(2.5, 2000);
    let e = s["points_error"].as_str().expect("points_error");
    assert!(e.contains("settle_s = 2.5 s") && e.contains("2 s"), "{e}");
    // One tick past the settling time: figures, no error.
    let s = run(2.0, 2001);
    assert!(s.get("points_error").is_none(), "{s}");
    assert!((s["points"][0]["rms_acc_vertical"].as_f64().unwrap() - 0.2).abs() < 1e-12);
}
