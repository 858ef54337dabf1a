//! Bad input on a node's input topic: a malformed payload and a wrong schema version,
//! published by a foreign Zenoh session into a running five-process run, are rejected and
//! counted, and the run goes on to completion with the same trace.

mod common;
use common::*;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use zenoh::Wait;

#[test]
fn malformed_and_wrong_schema_are_rejected_and_counted() {
    let dir = scratch("bad-input");
    let port = free_port();
    let ep = format!("tcp/127.0.0.1:{port}");
    // Our own router: the run joins it with --connect, the saboteur publishes through it.
    let mut c = zenoh::Config::default();
    c.insert_json5("mode", "\"router\"").unwrap();
    c.insert_json5("listen/endpoints", &format!("[\"{ep}\"]"))
        .unwrap();
    c.insert_json5("scouting/multicast/enabled", "false")
        .unwrap();
    let router = zenoh::open(c).wait().unwrap();

    let stop = Arc::new(AtomicBool::new(false));
    let s2 = stop.clone();
    let run_id = format!("badinput-{}", std::process::id());
    let key = format!("railcosim/{run_id}/plant/state");
    let r2 = router.clone();
    let saboteur = std::thread::spawn(move || {
        let mut good_len_wrong_schema = vec![0u8; 324];
        good_len_wrong_schema[0] = 99; // schema version 99
        good_len_wrong_schema[2] = 2; // kind: plant state
        while !s2.load(Ordering::SeqCst) {
            let _ = r2.put(&key, vec![1u8, 2, 3]).wait();
            let _ = r2.put(&key, good_len_wrong_schema.clone()).wait();
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
    });
    let out = dir.join("run");
    let o = railcosim(&[
        "launch",
        shipped("quarter-bump.toml").to_str().unwrap(),
        "--set",
        "run.duration=10",
        "--connect",
        &ep,
        "--run-id",
        &run_id,
        "--json",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    stop.store(true, Ordering::SeqCst);
    saboteur.join().unwrap();
    assert!(o.status.success(), "run failed: {}", text(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let nodes = &v["distributed"]["nodes"];
    for n in ["damper", "controller", "recorder"] {
        let rej = &nodes[n]["rejected"];
        let short = rej["state:too-short"].as_u64().unwrap_or(0);
        let schema = rej["state:schema-version"].as_u64().unwrap_or(0);
        assert!(short > 0 && schema > 0, "{n} counted {rej}");
    }
    // The run itself is unaffected: same trace as in-process.
    let ref_dir = dir.join("ref");
    let r = railcosim(&[
        "launch",
        shipped("quarter-bump.toml").to_str().unwrap(),
        "--set",
        "run.duration=10",
        "--in-process",
        "--quiet",
        "--out",
        ref_dir.to_str().unwrap(),
    ]);
    assert!(r.status.success());
    assert_eq!(
        std::fs::read(out.join("timeseries.csv")).unwrap(),
        std::fs::read(ref_dir.join("timeseries.csv")).unwrap()
    );
    // And the rejections were published as events that the recorder kept.
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    let events = summary["events"].as_array().unwrap();
    assert!(
        events
            .iter()
            .any(|e| e["kind"] == "rejected" && e["reason"] == "schema-version"),
        "{events:?}"
    );
}
