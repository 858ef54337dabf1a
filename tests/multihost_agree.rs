//! Several hosts that do not agree on the launch file refuse to start: host B's launcher
//! runs the same file with another seed (`--set run.seed=2`). Every launcher's start barrier
//! compares the other launchers' manifests with its own (src/agreement.rs), so the run ends
//! before its start with an error naming both hashes and the first differing key, and
//! nothing is recorded. A launcher that finds the difference keeps serving its manifest for
//! `agreement::LINGER` and publishes the stop, so launchers started at the same moment do
//! not wait for one that is gone (CI once saw host C wait 60 s for the tokens: B had found
//! the difference and exited between two of C's asks).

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
        errors.push(stderr);
    }
    // Each launcher found the difference itself or got the stop of one that did: either way
    // its error names both hashes, B's controller and the first differing key with both
    // values (their order depends on which launcher found it).
    for (h, e) in ["A", "B", "C"].iter().zip(&errors) {
        assert!(
            e.contains("launch files differ between hosts"),
            "host {h}: {e}"
        );
        assert!(e.contains("[\"controller\"]"), "host {h}: {e}");
        assert!(
            e.contains("run.seed = 1 here, 2 there") || e.contains("run.seed = 2 here, 1 there"),
            "host {h}: {e}"
        );
        assert_eq!(hashes(e).len(), 2, "host {h}, two different hashes: {e}");
    }
    // The run never started: the recorder wrote no tick (it records tick 0 on the start).
    let csv = std::fs::read_to_string(out[2].join("timeseries.csv")).unwrap_or_default();
    assert!(
        csv.lines().count() <= 1,
        "rows recorded: {}",
        csv.lines().count()
    );
}
