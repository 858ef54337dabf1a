//! Live controller swap with real processes over Zenoh, both kinds (docs/cosim-protocol.md §6):
//!
//! (a) the running controller's strategy is changed by the query
//!     `railcosim/<run>/controller/admin/strategy` naming the law and the tick K;
//! (b) a shadow controller process (another id) is made active by the damper's query
//!     `railcosim/<run>/damper/admin/active-controller` at tick K.
//!
//! Each reply carries the effective tick; the recorder's CSV shows that from tick K on, every
//! command applied is the new law's answer to the plant state of the tick before (no missed
//! or held tick, no fail-safe), before K the old law's; and the lockstep run is byte-identical
//! to the in-process run with the same swap scheduled by `--swap`.

mod common;
use common::*;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};
use zenoh::Wait;

/// Swap tick (t = 6 s: inside the 5-10 s dip, where the laws disagree).
const K: u64 = 6000;
const DURATION: &str = "run.duration=8";

struct Csv {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Csv {
    fn read(path: &Path) -> Self {
        let text = std::fs::read_to_string(path).unwrap();
        let mut lines = text.lines();
        let header = lines
            .next()
            .unwrap()
            .split(',')
            .map(str::to_owned)
            .collect();
        let rows = lines
            .map(|l| l.split(',').map(str::to_owned).collect())
            .collect();
        Self { header, rows }
    }
    fn col(&self, name: &str) -> usize {
        self.header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name}"))
    }
    fn f(&self, row: usize, name: &str) -> f64 {
        self.rows[row][self.col(name)].parse().unwrap()
    }
    fn s(&self, row: usize, name: &str) -> &str {
        &self.rows[row][self.col(name)]
    }
}

/// Skyhook on-off (levels `high`, `low`) of corner `c` from the state recorded in `row`.
fn onoff(csv: &Csv, row: usize, c: usize, high: f64, low: f64) -> f64 {
    let v = csv.f(row, &format!("body_v_{c}[m/s]")) * csv.f(row, &format!("stroke_rate_{c}[m/s]"));
    if v > 0.0 {
        high
    } else {
        low
    }
}

fn router(port: u16) -> zenoh::Session {
    let mut c = zenoh::Config::default();
    c.insert_json5("mode", "\"router\"").unwrap();
    c.insert_json5("listen/endpoints", &format!("[\"tcp/127.0.0.1:{port}\"]"))
        .unwrap();
    c.insert_json5("scouting/multicast/enabled", "false")
        .unwrap();
    zenoh::open(c).wait().unwrap()
}

fn spawn_run(file: &str, sets: &[&str], port: u16, run_id: &str, out: &Path) -> Child {
    let mut args = vec![
        "launch".to_string(),
        shipped(file).display().to_string(),
        "--connect".into(),
        format!("tcp/127.0.0.1:{port}"),
        "--run-id".into(),
        run_id.into(),
        "--json".into(),
        "--quiet".into(),
        "--out".into(),
        out.display().to_string(),
    ];
    for s in sets {
        args.push("--set".into());
        args.push((*s).into());
    }
    Command::new(bin())
        .args(&args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// Waits for a node's liveliness token: its admin queryable is declared before it.
fn wait_alive(s: &zenoh::Session, run_id: &str, node: &str) {
    let key = format!("railcosim/{run_id}/alive/{node}");
    let deadline = Instant::now() + Duration::from_secs(60);
    loop {
        let replies = s
            .liveliness()
            .get(&key)
            .timeout(Duration::from_millis(500))
            .wait()
            .unwrap();
        if replies
            .recv_timeout(Duration::from_millis(600))
            .ok()
            .flatten()
            .is_some()
        {
            return;
        }
        assert!(Instant::now() < deadline, "node {node} never came up");
    }
}

/// Sends an admin query and returns a handle yielding the JSON reply.
fn admin(
    s: &zenoh::Session,
    key: String,
    body: serde_json::Value,
) -> std::thread::JoinHandle<serde_json::Value> {
    let replies = s
        .get(&key)
        .payload(body.to_string())
        .timeout(Duration::from_secs(120))
        .wait()
        .unwrap();
    std::thread::spawn(move || {
        let r = replies.recv().expect("no reply to the admin query");
        let sample = r.result().expect("admin query answered with an error");
        serde_json::from_slice(&sample.payload().to_bytes()).unwrap()
    })
}

fn finish(child: Child) -> serde_json::Value {
    let o = child.wait_with_output().unwrap();
    assert!(o.status.success(), "run failed: {}", text(&o));
    serde_json::from_slice(&o.stdout).unwrap()
}

fn in_process(file: &str, sets: &[&str], swap: &str, out: &Path) {
    let mut args = vec![
        "launch",
        file,
        "--in-process",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
        "--swap",
        swap,
    ];
    for s in sets {
        args.extend(["--set", s]);
    }
    let o = railcosim(&args);
    assert!(o.status.success(), "in-process run failed: {}", text(&o));
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap()
}

fn no_gaps_no_failsafe(s: &serde_json::Value) {
    assert_eq!(s["failsafe_ticks"], 0, "{s}");
    for (port, gaps) in s["gaps"].as_object().unwrap() {
        assert!(
            gaps.as_array().unwrap().is_empty(),
            "gaps on {port}: {gaps}"
        );
    }
}

#[test]
fn strategy_swap_by_query_is_exact_at_the_stated_tick() {
    let dir = scratch("swap-strategy");
    let port = free_port();
    let z = router(port);
    let run_id = format!("swapstrat-{}", std::process::id());
    let sets = [
        DURATION,
        "controller.strategy=\"passive\"",
        "controller.command=0.3",
    ];
    let out = dir.join("procs");
    let child = spawn_run("quarter-bump-mr.toml", &sets, port, &run_id, &out);
    wait_alive(&z, &run_id, "controller");
    let reply = admin(
        &z,
        format!("railcosim/{run_id}/controller/admin/strategy"),
        serde_json::json!({"strategy": "skyhook-onoff", "at_tick": K}),
    );
    let v = finish(child);
    let reply = reply.join().unwrap();
    assert_eq!(reply["ok"], true, "{reply}");
    assert_eq!(reply["effective_tick"], K, "{reply}");
    assert_eq!(
        (reply["from"].as_str(), reply["to"].as_str()),
        (Some("passive"), Some("skyhook-onoff"))
    );
    assert_eq!(v["distributed"]["run_id"], run_id.as_str());

    let csv = Csv::read(&out.join("timeseries.csv"));
    assert_eq!(csv.rows.len(), 8000, "one row per tick 0..7999");
    let k = K as usize;
    let mut switched = 0;
    for r in 1..csv.rows.len() {
        assert_eq!(csv.f(r, "tick") as usize, r);
        for c in 0..4 {
            let cmd = csv.f(r, &format!("command_{c}[-]"));
            let expect = if r < k {
                0.3
            } else {
                onoff(&csv, r - 1, c, 1.0, 0.0)
            };
            assert_eq!(cmd, expect, "row {r} corner {c}");
            // Every command is applied at the next tick: none missed, none held.
            assert_eq!(
                csv.f(r, &format!("applied_{c}[-]")),
                csv.f(r - 1, &format!("command_{c}[-]")),
                "row {r}"
            );
        }
        if r >= k && (0..4).any(|c| csv.f(r, &format!("command_{c}[-]")) == 1.0) {
            switched += 1;
        }
    }
    assert!(
        switched > 100,
        "the new law never asked for the high level ({switched} rows)"
    );
    let s = summary(&out);
    no_gaps_no_failsafe(&s);
    let swap = s["events"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["kind"] == "strategy-swap")
        .expect("swap event");
    assert_eq!(
        (swap["tick"].as_u64(), swap["to"].as_str()),
        (Some(K), Some("skyhook-onoff"))
    );

    // The in-process run with the swap scheduled at the same tick gives the same bytes.
    let ip = dir.join("inproc");
    let swap = format!("{K}:controller/strategy={{\"strategy\":\"skyhook-onoff\"}}");
    in_process(
        shipped("quarter-bump-mr.toml").to_str().unwrap(),
        &sets,
        &swap,
        &ip,
    );
    assert!(
        std::fs::read(out.join("timeseries.csv")).unwrap()
            == std::fs::read(ip.join("timeseries.csv")).unwrap(),
        "process and in-process time series differ"
    );
}

#[test]
fn shadow_controller_made_active_through_the_damper_query() {
    let dir = scratch("swap-shadow");
    let port = free_port();
    let z = router(port);
    let run_id = format!("swapshadow-{}", std::process::id());
    // Levels the Sa-C controller never produces, so a held Sa-C command cannot pass for the
    // shadow's at the swap tick.
    let sets = [DURATION, "shadow.high=0.7", "shadow.low=0.2"];
    let out = dir.join("procs");
    let child = spawn_run("quarter-bump-mr-shadow.toml", &sets, port, &run_id, &out);
    wait_alive(&z, &run_id, "damper");
    let reply = admin(
        &z,
        format!("railcosim/{run_id}/damper/admin/active-controller"),
        serde_json::json!({"controller": "shadow", "at_tick": K}),
    );
    let v = finish(child);
    let reply = reply.join().unwrap();
    assert_eq!(reply["ok"], true, "{reply}");
    assert_eq!(reply["effective_tick"], K, "{reply}");
    assert_eq!(reply["previous"], "controller");
    assert_eq!(
        v["distributed"]["nodes"]["damper"]["summary"]["controller_swaps"],
        1
    );
    // Six processes: the shadow is a node of its own.
    assert_eq!(std::fs::read_dir(out.join("logs")).unwrap().count(), 6);

    let csv = Csv::read(&out.join("timeseries.csv"));
    let k = K as usize;
    let mut differs = 0;
    for r in 2..csv.rows.len() {
        let active = csv.s(r, "active_controller");
        assert_eq!(
            active,
            if r < k { "controller" } else { "shadow" },
            "row {r}"
        );
        for c in 0..4 {
            let applied = csv.f(r, &format!("applied_{c}[-]"));
            if r < k {
                // The Sa-C controller's command of the tick before.
                assert_eq!(
                    applied,
                    csv.f(r - 1, &format!("command_{c}[-]")),
                    "row {r} corner {c}"
                );
            } else {
                // The shadow's on-off skyhook answer to the state two ticks before (its command
                // stamped r-1 was computed from the state stamped r-2).
                assert_eq!(
                    applied,
                    onoff(&csv, r - 2, c, 0.7, 0.2),
                    "row {r} corner {c}"
                );
                differs += usize::from(applied != csv.f(r - 1, &format!("command_{c}[-]")));
            }
        }
    }
    assert!(
        differs > 100,
        "after the swap the damper must follow the shadow, not the wired controller"
    );
    let s = summary(&out);
    no_gaps_no_failsafe(&s);
    assert_eq!(
        s["active_controllers"],
        serde_json::json!([["controller", 0], ["shadow", K]])
    );

    let ip = dir.join("inproc");
    let swap = format!("{K}:damper/active-controller={{\"controller\":\"shadow\"}}");
    in_process(
        shipped("quarter-bump-mr-shadow.toml").to_str().unwrap(),
        &sets,
        &swap,
        &ip,
    );
    assert!(
        std::fs::read(out.join("timeseries.csv")).unwrap()
            == std::fs::read(ip.join("timeseries.csv")).unwrap(),
        "process and in-process time series differ"
    );
}
