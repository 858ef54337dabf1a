//! kill -9 of the controller, the recorder and the track generator in a realtime run (the
//! lockstep cases of the plant, track and damper are in node_loss.rs). What happens is
//! defined (docs/several-hosts.md, "Faults"):
//!
//! - controller, `--respawn controller`: the damper sees the token vanish at once and goes
//!   fail-safe; the launcher starts a new controller process, which asks for t0 and joins
//!   at the current tick; its commands are accepted and the fail-safe ends; the run
//!   completes;
//! - controller without `--respawn`: the run ends with an error naming it;
//! - recorder: the run ends with an error naming it; `timeseries.csv` holds whole rows up
//!   to the last one written, ticks consecutive from 0;
//! - track: the run ends with an error naming it.
//!
//! `--respawn` is refused for lockstep runs and for nodes other than controllers.

mod common;

use common::*;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// Realtime runs share two cores: one at a time.
static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

/// Starts a harmonic run of `secs` in `mode` with `extra` launcher arguments.
fn start_in(name: &str, mode: &str, secs: u32, extra: &[&str]) -> (PathBuf, Child) {
    let dir = scratch(name);
    let out = dir.join("run");
    let mut args = vec![
        "launch".to_string(),
        shipped("harmonic.toml").display().to_string(),
        "--set".into(),
        format!("run.duration={secs}"),
        "--set".into(),
        format!("run.mode={mode}"),
        "--json".into(),
        "--quiet".into(),
        "--out".into(),
        out.display().to_string(),
    ];
    args.extend(extra.iter().map(|s| s.to_string()));
    let child = Command::new(bin())
        .args(&args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    (out, child)
}

/// Starts a realtime harmonic run of `secs` with `extra` launcher arguments.
fn start(name: &str, secs: u32, extra: &[&str]) -> (PathBuf, Child) {
    start_in(name, "realtime", secs, extra)
}

#[test]
fn killed_controller_is_respawned_and_resumes() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let (out, child) = start("kill-controller-respawn", 8, &["--respawn", "controller"]);
    wait_csv_lines(&out, 3000);
    let old = pid_of(&out, "controller");
    signal(old, "-9");
    let o = child.wait_with_output().unwrap();
    assert!(
        o.status.success(),
        "the run must survive a respawned controller: {}",
        text(&o)
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let respawns = v["distributed"]["respawns"].as_array().unwrap();
    assert_eq!(respawns.len(), 1, "{respawns:?}");
    assert_eq!(respawns[0]["node"], "controller");
    assert_eq!(respawns[0]["reason"], "killed by signal 9");
    assert_ne!(respawns[0]["pid"].as_u64().unwrap(), old);
    let ctrl = &v["distributed"]["nodes"]["controller"];
    assert_eq!(ctrl["ok"], true);
    assert_eq!(ctrl["ticks"], 8000, "the new controller ran to the end");
    // A realtime launch puts every node's realtime figures beside the host's steal time.
    let rt = v["distributed"]["realtime"].as_object().unwrap();
    let nodes = v["distributed"]["nodes"].as_object().unwrap();
    assert_eq!(
        rt.keys().collect::<Vec<_>>(),
        nodes.keys().collect::<Vec<_>>()
    );
    for (n, r) in rt {
        assert_eq!(r["ticks"], nodes[n]["ticks"], "{n}");
        assert_eq!(r["deadline_misses"], nodes[n]["deadline_misses"], "{n}");
    }
    let steal = &v["distributed"]["host_steal_ms"];
    assert!(steal.is_null() || steal.as_f64().unwrap() >= 0.0, "{steal}");
    let joined = ctrl["joined_at"]
        .as_i64()
        .expect("the new controller joined mid-run");

    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    let events = s["events"].as_array().unwrap();
    let tick = |e: &serde_json::Value| e["tick"].as_i64().unwrap();
    let lost = events
        .iter()
        .find(|e| e["kind"] == "node-lost" && e["lost"] == "controller" && e["node"] == "damper")
        .unwrap_or_else(|| panic!("the damper did not see the controller go: {events:?}"));
    let lost_at = tick(lost);
    assert!(joined > lost_at, "joined at {joined}, lost at {lost_at}");
    // The command gap of the kill ends where the new process's commands arrive.
    let gaps = s["gaps"]["command"].as_array().unwrap();
    let gap = gaps
        .iter()
        .find(|g| {
            let a = g["from_tick"].as_i64().unwrap();
            a <= lost_at + 1 && a + g["ticks"].as_i64().unwrap() >= lost_at
        })
        .unwrap_or_else(|| panic!("no command gap around tick {lost_at}: {gaps:?}"));
    let g0 = gap["from_tick"].as_i64().unwrap();
    let g1 = g0 + gap["ticks"].as_i64().unwrap();
    // Fail-safe during the gap, and not for long after the new controller's commands: the
    // interval the new controller ends is the last one to open before it joined. Under load
    // the dying controller's commands can come late, so the watchdog may engage and a late
    // (still fresh) command end it just before the loss is seen: that earlier interval is
    // the damper's rule at work, not the loss.
    let fs = s["failsafe"].as_array().unwrap();
    let f = fs
        .iter()
        .filter(|f| {
            f["from_tick"].as_i64().unwrap() <= joined.min(g1)
                && f["to_tick"].as_i64().unwrap() >= lost_at
        })
        .max_by_key(|f| f["from_tick"].as_i64().unwrap())
        .unwrap_or_else(|| panic!("no fail-safe interval over the loss at {lost_at}: {fs:?}"));
    let (f0, f1) = (
        f["from_tick"].as_i64().unwrap(),
        f["to_tick"].as_i64().unwrap(),
    );
    // At once on the loss; or, after a late command, by the watchdog: a dead controller's
    // command is fresh for at most N ticks past its stamp and the watchdog engages N + 1
    // ticks after the last fresh one (2 (N + 1) ticks; the bound keeps 3x that for the
    // damper's own lag).
    let n = railcosim_damper::DEFAULT_FAILSAFE_AFTER_TICKS as i64;
    assert!(
        f0 <= lost_at + 6 * (n + 1),
        "fail-safe from {f0}, the token was lost at {lost_at}: {fs:?}"
    );
    assert!(
        f1 >= joined - 10 && f1 <= g1 + 300,
        "fail-safe until {f1}: joined {joined}, commands back at {g1}, lost at {lost_at}; \
         fail-safe {fs:?}; command gaps {gaps:?}; damper events {:?}",
        events
            .iter()
            .filter(|e| e["node"] == "damper")
            .collect::<Vec<_>>()
    );
    let exit_after_join = events
        .iter()
        .any(|e| e["kind"] == "fail-safe-exit" && e["node"] == "damper" && tick(e) >= joined);
    assert!(
        exit_after_join,
        "the damper never left fail-safe for the new controller: joined {joined}, lost at \
         {lost_at}, commands back at {g1}; fail-safe {fs:?}; events dropped {}; damper events {:?}",
        s["events_dropped"],
        events
            .iter()
            .filter(|e| e["node"] == "damper" && tick(e) >= lost_at - 50)
            .collect::<Vec<_>>()
    );
    // The recorder's record of the active controller (the damper's done report can trail
    // the process exit under load, so the launcher's copy of it is not relied on here).
    let active = s["active_controllers"]
        .as_array()
        .expect("active controllers");
    assert_eq!(
        active.last().and_then(|a| a[0].as_str()),
        Some("controller"),
        "{active:?}"
    );
    eprintln!(
        "kill -9 controller: commands stopped at tick {g0}, token loss seen at {lost_at} ({} ms), fail-safe {f0}..{f1}, \
         new process joined at tick {joined} ({} ms after the loss), commands back at {g1}",
        lost_at - g0,
        joined - lost_at
    );
}

fn killed_is_named(name: &str, victim: &str, extra: &[&str]) -> (PathBuf, String, Duration) {
    killed_is_named_in(name, "realtime", victim, extra)
}

fn killed_is_named_in(
    name: &str,
    mode: &str,
    victim: &str,
    extra: &[&str],
) -> (PathBuf, String, Duration) {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let (out, child) = start_in(name, mode, if mode == "realtime" { 30 } else { 600 }, extra);
    wait_csv_lines(&out, 3000);
    let pid = pid_of(&out, victim);
    let t = Instant::now();
    signal(pid, "-9");
    let o = child.wait_with_output().unwrap();
    let took = t.elapsed();
    let msg = text(&o);
    assert!(
        !o.status.success(),
        "the run must fail when the {victim} is lost: {msg}"
    );
    assert!(
        msg.contains(&format!("node '{victim}'")) && msg.contains("signal 9"),
        "error does not name {victim}: {msg}"
    );
    assert!(
        !msg.contains("were killed"),
        "every other node must end on the stop request: {msg}"
    );
    assert!(took < STOP_BOUND, "{victim}: the run took {took:?} to end");
    eprintln!("kill -9 {victim} ({mode}): run ended {took:?} after the signal, naming it");
    (out, msg, took)
}

// A controller killed without `--respawn` is survivable (the damper stays in fail-safe and
// the run completes): tests/failsafe.rs covers it in lockstep and realtime.

#[test]
fn killed_track_is_named_in_realtime() {
    killed_is_named("kill-track-rt", "track", &[]);
}

#[test]
fn killed_recorder_is_named_and_its_file_is_whole() {
    let (out, _, _) = killed_is_named("kill-recorder", "recorder", &[]);
    let text = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    assert!(text.ends_with('\n'), "the file ends in the middle of a row");
    let mut rows = text.lines();
    let cols = rows.next().unwrap().split(',').count();
    let mut n = 0u64;
    for (i, r) in rows.enumerate() {
        let f: Vec<&str> = r.split(',').collect();
        assert_eq!(
            f.len(),
            cols,
            "row {i} has {} of {cols} columns: {r}",
            f.len()
        );
        assert_eq!(
            f[0].parse::<u64>().ok(),
            Some(i as u64),
            "row {i} is tick {}",
            f[0]
        );
        for v in &f[1..] {
            assert!(
                v.parse::<f64>().is_ok()
                    || v.chars()
                        .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_'),
                "row {i}: {v:?}"
            );
        }
        n += 1;
    }
    assert!(
        n >= 3000,
        "only {n} rows readable, 3000 were there before the kill"
    );
    eprintln!(
        "kill -9 recorder: timeseries.csv readable to tick {}, {cols} columns per row",
        n - 1
    );
}

#[test]
fn respawn_needs_realtime_and_a_controller() {
    let out = scratch("respawn-refused");
    let harmonic = shipped("harmonic.toml");
    // Launches harmonic.toml into `out/<run>` with `sets` and `--respawn node`; it must fail
    // naming `reason`.
    let refused = |run: &str, sets: &[&str], node: &str, reason: &str| {
        let folder = out.join(run);
        let mut args = vec!["launch", harmonic.to_str().unwrap()];
        for s in sets {
            args.extend(["--set", s]);
        }
        args.extend([
            "--respawn",
            node,
            "--quiet",
            "--out",
            folder.to_str().unwrap(),
        ]);
        let o = railcosim(&args);
        assert!(!o.status.success(), "{run}");
        assert!(text(&o).contains(reason), "{run}: {}", text(&o));
        // Nothing was started.
        assert!(!folder.join("pids.json").exists(), "{run}");
    };
    refused("lockstep", &[], "controller", "realtime");
    refused(
        "plant",
        &["run.mode=realtime"],
        "plant",
        "only controller nodes",
    );
    // A respawned node joins over Zenoh: the shared-memory plane is refused with it.
    let plane = ["run.mode=realtime", "run.data_plane=shared-memory"];
    refused(
        "plane",
        &plane,
        "controller",
        "a respawned node joins the running run over Zenoh",
    );
}
