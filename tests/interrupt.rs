//! Ctrl-C (SIGINT to the launcher) stops every node cleanly: the launcher reports the
//! interruption, no node process outlives it, and the recorder's files are complete up to
//! the tick where it stopped (summary.json written).

mod common;
use common::*;
use std::process::{Command, Stdio};
use std::time::Instant;

fn alive(pid: u64) -> bool {
    // Not a zombie and still there.
    std::fs::read_to_string(format!("/proc/{pid}/stat"))
        .map(|s| !s.contains(") Z "))
        .unwrap_or(false)
}

#[test]
fn sigint_stops_every_node() {
    let dir = scratch("sigint");
    let out = dir.join("run");
    let child = Command::new(bin())
        .args([
            "launch",
            shipped("quarter-bump.toml").to_str().unwrap(),
            "--quiet",
            "--out",
            out.to_str().unwrap(),
        ])
        .args(["--set", "run.duration=600"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_csv_bytes(&out, 200_000);
    let nodes = pids(&out);
    let t = Instant::now();
    signal(u64::from(child.id()), "-INT");
    let o = child.wait_with_output().unwrap();
    let took = t.elapsed();
    assert!(!o.status.success(), "an interrupted run is not a success");
    assert!(text(&o).contains("interrupted"), "{}", text(&o));
    assert!(
        !text(&o).contains("were killed"),
        "every node must end on the stop request: {}",
        text(&o)
    );
    assert!(took < STOP_BOUND, "took {took:?}");
    for (name, pid) in nodes.as_object().unwrap() {
        assert!(
            !alive(pid.as_u64().unwrap()),
            "node {name} outlived the launcher"
        );
    }
    // The recorder stopped cleanly: its summary exists and covers what was recorded.
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    let ticks = s["ticks_recorded"].as_u64().unwrap();
    let rows = std::fs::read_to_string(out.join("timeseries.csv"))
        .unwrap()
        .lines()
        .count() as u64
        - 1;
    assert!(
        ticks >= 1000 && rows == ticks,
        "{rows} CSV rows for {ticks} recorded ticks"
    );
}
