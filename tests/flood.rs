//! Flood defence (docs/cosim-protocol.md §10). First, a lockstep run through a router without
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
//!
//! Then two realtime runs on the embedded router, flooded at 100 kHz, whose per-session
//! limits (`crates/launch/src/rate_limit.rs`) bound what reaches the nodes: made-up
//! controllers' commands without access control, and summary queries with it.

mod common;

use common::*;
use railcosim_launch::rate_limit::{PUTS_PER_TICK, QUERIES_PER_S};
use serde_json::Value;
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

/// A 4 s realtime run of `quarter-bump.toml` over Zenoh on the embedded router (with the
/// run's access control unless `insecure`) while `railcosim flood --attack <attack>` sends
/// 100 000 a second from the start, as the `monitor` identity when there is access control.
/// Returns the run's and the flood's JSON and the run's wall time [s].
fn flooded_realtime_run(name: &str, insecure: bool, attack: &str) -> (Value, Value, f64) {
    let out = scratch(name).join("run");
    let run_id = format!("{name}-{}", std::process::id());
    let file = shipped("quarter-bump.toml");
    let t0 = std::time::Instant::now();
    let mut launch = Command::new(bin());
    launch.args(["launch", file.to_str().unwrap(), "--json", "--quiet"]);
    if insecure {
        launch.arg("--insecure");
    }
    let launch = launch
        .args(["--set", "run.mode=realtime", "--set", "run.duration=4"])
        .args([
            "--set",
            "run.data_plane=zenoh",
            "--set",
            "run.baseline=none",
        ])
        .args(["--run-id", &run_id, "--out", out.to_str().unwrap()])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("starting the run");
    let ready = out.join(if insecure {
        "endpoint"
    } else {
        "access/monitor.json5"
    });
    while !ready.exists() && t0.elapsed().as_secs() < 60 {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let link = if insecure {
        let ep = std::fs::read_to_string(&ready).expect("the run's endpoint file");
        ["--connect".to_owned(), ep.trim().to_owned()]
    } else {
        ["--zenoh-config".to_owned(), ready.display().to_string()]
    };
    let f = railcosim(&[
        "flood",
        &link[0],
        &link[1],
        "--run",
        &run_id,
        "--attack",
        attack,
        "--rate",
        "100000",
        "--seconds",
        "30",
    ]);
    let o = launch.wait_with_output().expect("the run's output");
    let wall_s = t0.elapsed().as_secs_f64();
    assert!(o.status.success(), "the flooded run failed: {}", text(&o));
    assert!(f.status.success(), "the flood failed: {}", text(&f));
    let doc = serde_json::from_slice(&o.stdout).unwrap();
    (doc, serde_json::from_slice(&f.stdout).unwrap(), wall_s)
}

/// A realtime run's embedded router without access control lets through at most
/// [`PUTS_PER_TICK`] puts per tick from one session on the
/// `command` ports (all 32 made-up controllers' keys are one rule), whatever the session
/// sends: the damper and the recorder refuse no more than that, however much was sent.
#[test]
fn a_realtime_router_passes_at_most_four_commands_per_tick_from_a_flooding_session() {
    let (doc, sent, wall_s) = flooded_realtime_run("floodrt", true, "senders");
    let sent = sent["sent"]["senders"].as_u64().unwrap_or(0) as f64;
    // 4 per 1 ms tick, over the whole life of the run (an upper bound on the flood's).
    let passed_max = PUTS_PER_TICK * 1000.0 * wall_s + 1.0;
    assert!(
        sent > 2.0 * passed_max,
        "the flood sent {sent}, too few to show a limit of {passed_max}"
    );
    for node in ["damper", "recorder"] {
        let r = &doc["distributed"]["nodes"][node]["rejected"];
        let refused: u64 = r
            .as_object()
            .unwrap()
            .iter()
            .filter(|(k, _)| k.starts_with("command:"))
            .map(|(_, v)| v.as_u64().unwrap_or(0))
            .sum();
        assert!(refused > 0, "{node} heard none of the flood: {r}");
        assert!(
            (refused as f64) <= passed_max,
            "{node} refused {refused} commands of {sent} sent, more than the router's \
             {passed_max} in {wall_s:.1} s: {r}"
        );
    }
}

/// The embedded router (here with the run's access control, whose `monitor` may query
/// summaries) lets one session query the recorder's summary at most [`QUERIES_PER_S`]
/// times a second: of 100 000 a second, the
/// flood gets no more replies than that (its admin requests the router refuses outright).
#[test]
fn the_router_passes_at_most_a_thousand_summary_queries_a_second_from_a_session() {
    let (doc, flood, wall_s) = flooded_realtime_run("floodq", false, "queries");
    let sent = flood["sent"]["queries"].as_u64().unwrap_or(0) as f64;
    let replies = flood["replies"]["ok"].as_u64().unwrap_or(0)
        + flood["replies"]["err"].as_u64().unwrap_or(0);
    let passed_max = QUERIES_PER_S * wall_s + 1.0;
    assert!(
        sent > 4.0 * passed_max,
        "the flood sent {sent}, too few to show a limit of {passed_max}"
    );
    assert!(replies > 0, "no query got through: {flood}");
    assert!(
        (replies as f64) <= passed_max,
        "{replies} replies to {sent} queries, more than the router's {passed_max} in \
         {wall_s:.1} s: {flood}; recorder {}",
        doc["distributed"]["nodes"]["recorder"]["rejected"]
    );
}
