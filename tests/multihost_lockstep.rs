//! Several hosts: plant, track and damper on host A, the controller on host B, the recorder
//! on host C, each host a network namespace with its own router, one launcher
//! per host on the same launch file (`--only`, the same `--run-id`, B and C `--follower`).
//! A lockstep run across them records the same time series, byte for byte, as the
//! in-process run, with `railcosim router` and with the upstream `zenohd` 1.10.2 as the
//! routers (tests/netns/router.rs: zenohd is skipped loudly where it is not installed).

mod common;
mod netns;

use common::*;
use netns::router::{self, RouterBin};
use netns::Hosts;
use std::path::Path;
use std::time::Duration;

#[test]
fn three_hosts_lockstep_equals_in_process() {
    let dir = scratch("multihost-lockstep");
    let file = shipped("quarter-bump.toml");
    let sets = ["run.duration=6"];
    let want = in_process_trace(&file, &sets, &dir);
    let rows = want.iter().filter(|&&b| b == b'\n').count();
    assert_eq!(rows, 6001, "header and ticks 0..5999");
    // One router program after the other (never two runs at once on a shared machine).
    for (bin, tag) in router::all().iter().zip(["m", "z"]) {
        let Some(got) = three_hosts(bin, tag, &dir.join(tag), &file, &sets) else {
            return;
        };
        netns::assert_same_trace(bin, &got, &want);
        eprintln!(
            "multihost ({}): three namespaces, three routers, {rows} rows byte-identical to the in-process run",
            bin.name()
        );
    }
}

/// The lockstep run across three hosts with `bin` as their routers; the recorder's time
/// series, or `None` where namespaces cannot be made.
fn three_hosts(
    bin: &RouterBin,
    tag: &str,
    dir: &Path,
    file: &Path,
    sets: &[&str],
) -> Option<Vec<u8>> {
    std::fs::create_dir_all(dir).unwrap();
    let mut hosts = Hosts::create_on(tag, dir, bin)?;
    let run_id = format!("mh{tag}-{}", std::process::id());
    let out: Vec<_> = ["a", "b", "c"].iter().map(|h| dir.join(h)).collect();
    // Followers first (the start barrier of every launcher waits for all five tokens, so
    // the order of the hosts does not matter); the leader (A) publishes the start.
    let [a, b, c] = hosts.launch_all(file, &run_id, &out, [sets, sets, sets]);
    for (i, h) in [(a, "A"), (b, "B"), (c, "C")] {
        let (ok, stdout, stderr) = hosts.wait(i, Duration::from_secs(120));
        assert!(
            ok,
            "{}: launcher of host {h} failed:\n{stdout}\n{stderr}",
            bin.name()
        );
    }
    // Each host ran only its nodes.
    let logs = |o: &Path| -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(o.join("logs"))
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    };
    assert_eq!(logs(&out[0]), ["damper.log", "plant.log", "track.log"]);
    assert_eq!(logs(&out[1]), ["controller.log"]);
    assert_eq!(logs(&out[2]), ["recorder.log"]);
    // The recorder's launcher sees every node's report, from every host.
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("launch-C.out")).unwrap()).unwrap();
    let nodes = v["distributed"]["nodes"].as_object().unwrap();
    for n in ["track", "plant", "damper", "controller", "recorder"] {
        assert_eq!(nodes[n]["ok"], true, "{}: {n}: {}", bin.name(), nodes[n]);
        assert_eq!(nodes[n]["ticks"], 6000, "{}: {n}", bin.name());
    }
    Some(std::fs::read(out[2].join("timeseries.csv")).unwrap())
}
