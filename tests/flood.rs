//! Flood defence (docs/cosim-protocol.md §10): a lockstep run through a router without
//! access control, the worst case for it, while `railcosim flood` sends from the start to
//! the end of the run, each from a thread of its own:
//! - the plant's states again, in its name on its key, with stamps already taken;
//! - states in another sender's name on the plant's key;
//! - states stamped past the run's end;
//! - commands from 32 made-up controllers on keys of their own;
//! - summary queries to the recorder and admin requests to the damper.
//!
//! The run's time series is byte-identical to the in-process run, every refusal is counted
//! under its reason at each node that subscribes to the key (and no more often than the
//! flood sent), and the queries were answered.

mod common;

use common::*;
use std::process::{Command, Stdio};

/// Messages a second per attack: 2 kHz each, 10 kHz in all, beside a lockstep run that
/// steps about 3 000 ticks a second on a 2-core machine (the figure at 100 kHz is measured
/// by hand: README, "Security: what is protected by default").
const RATE: &str = "2000";

fn count(doc: &serde_json::Value, node: &str, key: &str) -> u64 {
    doc["distributed"]["nodes"][node]["rejected"][key]
        .as_u64()
        .unwrap_or(0)
}

#[test]
fn a_flooded_lockstep_run_is_unchanged_and_every_refusal_is_counted() {
    let dir = scratch("flood");
    let ep = format!("tcp/127.0.0.1:{}", free_port());
    let _router = start_router(&ep, false);
    let run_id = format!("flood-{}", std::process::id());
    let flood = Command::new(bin())
        .args(["flood", "--connect", &ep, "--run", &run_id, "--rate", RATE])
        .args(["--attack", "repeats,foreign,past-end,senders,queries"])
        .args(["--seconds", "300"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("starting the flood");

    let file = shipped("quarter-bump.toml");
    let out = dir.join("run");
    let o = railcosim(&[
        "launch",
        file.to_str().unwrap(),
        "--set",
        "run.duration=6",
        "--connect",
        &ep,
        "--run-id",
        &run_id,
        "--json",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    let f = flood.wait_with_output().expect("the flood's output");
    assert!(o.status.success(), "the flooded run failed: {}", text(&o));
    assert!(f.status.success(), "the flood failed: {}", text(&f));
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let sent: serde_json::Value = serde_json::from_slice(&f.stdout).unwrap();
    let sent_of = |a: &str| sent["sent"][a].as_u64().unwrap_or(0);
    for a in ["repeats", "foreign", "past-end", "senders", "queries"] {
        assert!(sent_of(a) > 100, "the flood sent only {sent} ({a})");
    }

    // Every subscriber of the plant's state refused each kind of bad state, counted.
    for node in ["damper", "controller", "recorder"] {
        for (reason, attack) in [
            ("state:stamp-replayed", "repeats"),
            ("state:sender-key-mismatch", "foreign"),
            ("state:stamp-past-end", "past-end"),
        ] {
            let n = count(&doc, node, reason);
            assert!(
                n > 0 && n <= sent_of(attack),
                "{node}: {n} {reason} for {} sent: {}",
                sent_of(attack),
                doc["distributed"]["nodes"][node]["rejected"]
            );
        }
    }
    // The command ports hear 8 senders at most: the controller and 7 of the 32.
    for node in ["damper", "recorder"] {
        let n = count(&doc, node, "command:too-many-senders");
        assert!(
            n > 0 && n <= sent_of("senders"),
            "{node}: {}",
            doc["distributed"]["nodes"][node]["rejected"]
        );
    }
    assert!(
        sent["replies"]["ok"].as_u64().unwrap_or(0) > 0,
        "no query was answered: {sent}"
    );

    let want = in_process_trace(&file, &["run.duration=6"], &dir);
    assert!(
        std::fs::read(out.join("timeseries.csv")).unwrap() == want,
        "the flood changed the run's time series"
    );
    eprintln!(
        "flood: sent {}; damper refused {}; trace unchanged",
        sent["sent"], doc["distributed"]["nodes"]["damper"]["rejected"]
    );
}
