//! Several hosts that do not agree on the launch file refuse to start: host B's launcher
//! runs the same file with another seed (`--set run.seed=2`). Every launcher's start barrier
//! compares the other launchers' manifests with its own (src/agreement.rs), so the run ends
//! before its start with an error naming both hashes and the first differing key, and
//! nothing is recorded.

mod common;
mod netns;

use common::*;
use netns::Hosts;
use std::time::Duration;

/// The distinct 64-digit hex words of `text` (the SHA-256 hashes it names).
fn hashes(text: &str) -> Vec<String> {
    let mut v: Vec<String> = text
        .split(|c: char| !c.is_ascii_hexdigit())
        .filter(|w| w.len() == 64)
        .map(str::to_owned)
        .collect();
    v.sort();
    v.dedup();
    v
}

#[test]
fn hosts_with_different_launch_files_refuse_to_start() {
    let dir = scratch("multihost-agree");
    let Some(mut hosts) = Hosts::create("g", &dir) else {
        return;
    };
    let file = shipped("quarter-bump.toml");
    let run_id = format!("mh-agree-{}", std::process::id());
    let out: Vec<_> = ["a", "b", "c"].iter().map(|h| dir.join(h)).collect();
    let same = ["run.duration=6"];
    let other = ["run.duration=6", "run.seed=2"];
    let [a, b, c] = hosts.launch_all(&file, &run_id, &out, [&same, &other, &same]);
    let mut errors = Vec::new();
    for (i, h) in [(a, "A"), (b, "B"), (c, "C")] {
        let (ok, stdout, stderr) = hosts.wait(i, Duration::from_secs(120));
        assert!(
            !ok,
            "launcher of host {h} ran a disagreeing run:\n{stdout}\n{stderr}"
        );
        assert!(
            stderr.contains("run.seed"),
            "host {h} does not name the key:\n{stderr}"
        );
        errors.push(stderr);
    }
    // The leader names both hashes, B's nodes and both values of the first differing key.
    let a_err = &errors[0];
    assert!(
        a_err.contains("launch files differ between hosts"),
        "{a_err}"
    );
    assert!(a_err.contains("[\"controller\"]"), "{a_err}");
    assert!(a_err.contains("run.seed = 1 here, 2 there"), "{a_err}");
    assert_eq!(hashes(a_err).len(), 2, "two different hashes: {a_err}");
    // The run never started: the recorder wrote no tick (it records tick 0 on the start).
    let csv = std::fs::read_to_string(out[2].join("timeseries.csv")).unwrap_or_default();
    assert!(
        csv.lines().count() <= 1,
        "rows recorded: {}",
        csv.lines().count()
    );
}
