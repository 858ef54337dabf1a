//! A killed plant, track or damper process ends a lockstep run with an error that names it
//! and its signal: the launcher, their parent, learns of the death from the exit status
//! (not from the liveliness token), stops the other nodes, and every one of them ends by
//! itself, none needing to be killed after the stop grace. A stopped (hung) node trips the
//! lockstep watchdog, which names it too.
//!
//! Duration bounds here come from mechanisms, with a margin of 3x: the launcher's stop
//! grace (2 s) for a kill, and the watchdog (`run.watchdog_s`) for a hang.

mod common;
use common::*;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn kill_and_check(victim: &str, sig: &str, sets: &[&str], within: Duration, expect: &[&str]) {
    let dir = scratch(&format!("loss-{victim}-{sig}"));
    let out = dir.join("run");
    let mut args = vec![
        "launch".to_string(),
        shipped("quarter-bump.toml").display().to_string(),
        "--quiet".into(),
        "--out".into(),
        out.display().to_string(),
        "--set".into(),
        "run.duration=600".into(),
    ];
    for s in sets {
        args.push("--set".into());
        args.push((*s).into());
    }
    let child = Command::new(bin())
        .args(&args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let pid = pid_of(&out, victim);
    // Stepping: the recorder has flushed a block.
    wait_csv_bytes(&out, 10_000);
    let t = Instant::now();
    signal(pid, sig);
    let o = child.wait_with_output().unwrap();
    let took = t.elapsed();
    let msg = text(&o);
    // Stopped processes must not outlive the test.
    let _ = Command::new("kill").args(["-9", &pid.to_string()]).status();
    assert!(
        !o.status.success(),
        "the run must fail when {victim} is lost: {msg}"
    );
    for e in expect {
        assert!(msg.contains(e), "error does not name {e:?}: {msg}");
    }
    // Only a stopped (SIGSTOP) victim may need the kill after the stop grace.
    if let Some(line) = msg.lines().find(|l| l.contains("were killed")) {
        assert!(
            sig == "-STOP" && line.starts_with(&format!("nodes [\"{victim}\"] ")),
            "every node but a hung victim must end on the stop request: {msg}"
        );
    }
    assert!(took < within, "{victim}: took {took:?} to end the run");
    eprintln!("{victim} ({sig}): run ended {took:?} after the signal");
}

#[test]
fn killed_plant_is_named() {
    kill_and_check(
        "plant",
        "-9",
        &["run.data_plane=zenoh"],
        STOP_BOUND,
        &["node 'plant'", "signal 9"],
    );
}

#[test]
fn killed_track_is_named() {
    kill_and_check(
        "track",
        "-9",
        &["run.data_plane=zenoh"],
        STOP_BOUND,
        &["node 'track'", "signal 9"],
    );
}

#[test]
fn killed_damper_is_named() {
    kill_and_check(
        "damper",
        "-9",
        &["run.data_plane=zenoh"],
        STOP_BOUND,
        &["node 'damper'", "signal 9"],
    );
}

#[test]
fn hung_track_trips_the_watchdog() {
    // SIGSTOP: the process lives but never answers; the plant's watchdog names it.
    kill_and_check(
        "track",
        "-STOP",
        &["run.watchdog_s=1", "run.data_plane=zenoh"],
        // Watchdog 1 s + the launcher's wait for the blamed node's report 2.5 s + the stop
        // grace 2 s (the stopped track is killed): 5.5 s, times 3.
        Duration::from_secs(17),
        &["node 'track' stopped answering", "lockstep watchdog"],
    );
}

#[test]
fn killed_damper_on_the_shared_memory_plane_is_named() {
    kill_and_check(
        "damper",
        "-9",
        &["run.data_plane=shared-memory"],
        STOP_BOUND,
        &["node 'damper'", "signal 9"],
    );
}

#[test]
fn killed_recorder_on_the_shared_memory_plane_is_named_and_no_writer_hangs() {
    // Nothing waits for the recorder's inputs but its rings: the writers fill them and
    // wait, and the launcher's stop request must end that wait (no node killed).
    kill_and_check(
        "recorder",
        "-9",
        &["run.data_plane=shared-memory"],
        STOP_BOUND,
        &["node 'recorder'", "signal 9"],
    );
}

#[test]
fn hung_track_on_the_shared_memory_plane_trips_the_watchdog() {
    kill_and_check(
        "track",
        "-STOP",
        &["run.watchdog_s=1", "run.data_plane=shared-memory"],
        // As hung_track_trips_the_watchdog.
        Duration::from_secs(17),
        &["node 'track' stopped answering", "lockstep watchdog"],
    );
}
