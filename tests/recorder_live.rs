//! Live monitoring over Zenoh: a five-process run joined to a router the test owns publishes
//! the windowed ride indices every second, progress and events as JSON (encoding
//! application/json), the final summary at the end, and answers summary queries during the
//! run (snapshot) and, with `recorder.linger_s`, after it (final summary).

mod common;
use common::*;
use std::process::{Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use zenoh::Wait;

#[derive(Default)]
struct Seen {
    indices: Vec<serde_json::Value>,
    progress: Vec<u64>,
    summary: Option<serde_json::Value>,
    encodings: Vec<String>,
}

fn query(s: &zenoh::Session, key: &str) -> Option<(String, serde_json::Value)> {
    let replies = s.get(key).timeout(Duration::from_secs(5)).wait().ok()?;
    while let Ok(r) = replies.recv() {
        if let Ok(sample) = r.result() {
            let v = serde_json::from_slice(&sample.payload().to_bytes()).ok()?;
            return Some((sample.encoding().to_string(), v));
        }
    }
    None
}

#[test]
fn indices_progress_and_summary_are_published_and_queryable() {
    let dir = scratch("rec-live");
    let ep = format!("tcp/127.0.0.1:{}", free_port());
    let mut c = zenoh::Config::default();
    c.insert_json5("mode", "\"router\"").unwrap();
    c.insert_json5("listen/endpoints", &format!("[\"{ep}\"]"))
        .unwrap();
    c.insert_json5("scouting/multicast/enabled", "false")
        .unwrap();
    let router = zenoh::open(c).wait().unwrap();
    let run_id = format!("live-{}", std::process::id());
    let seen = Arc::new(Mutex::new(Seen::default()));
    let base = format!("railcosim/{run_id}/recorder");
    let s2 = seen.clone();
    let _sub = router
        .declare_subscriber(format!("{base}/*"))
        .callback(move |s| {
            let key = s.key_expr().as_str().to_owned();
            let Ok(v) = serde_json::from_slice::<serde_json::Value>(&s.payload().to_bytes()) else {
                return;
            };
            let mut g = s2.lock().unwrap();
            g.encodings.push(s.encoding().to_string());
            if key.ends_with("/indices") {
                g.indices.push(v);
            } else if key.ends_with("/progress") {
                g.progress.push(v["tick"].as_u64().unwrap_or(0));
            } else if key.ends_with("/summary") {
                g.summary = Some(v);
            }
        })
        .wait()
        .unwrap();

    let out = dir.join("run");
    let launch = shipped("vehicle-eq19.toml");
    let mut child = Command::new(bin())
        .args([
            "launch",
            launch.to_str().unwrap(),
            "--quiet",
            "--out",
            out.to_str().unwrap(),
        ])
        .args(["--connect", &ep, "--run-id", &run_id])
        .args(["--set", "run.duration=10", "--set", "recorder.linger_s=3"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();

    // During the run: a summary query answers with the recorder's snapshot.
    let deadline = Instant::now() + Duration::from_secs(60);
    while seen.lock().unwrap().indices.is_empty() {
        assert!(Instant::now() < deadline, "no windowed indices");
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before its first window"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let (enc, snap) =
        query(&router, &format!("{base}/summary")).expect("snapshot reply during the run");
    assert_eq!(enc, "application/json");
    assert_eq!(snap["complete"], false);
    assert!(snap["ticks_recorded"].as_u64().unwrap() >= 7000, "{snap}");
    assert!(
        snap["window"]["points"][0]["sperling_vertical"]["ride_comfort"]
            .as_f64()
            .unwrap()
            > 0.0
    );

    // After the end: the final summary was published, and the recorder still answers
    // queries with it while it lingers.
    while seen.lock().unwrap().summary.is_none() {
        assert!(Instant::now() < deadline, "no final summary");
        std::thread::sleep(Duration::from_millis(20));
    }
    let (_, fin) =
        query(&router, &format!("{base}/summary")).expect("final summary reply while lingering");
    assert_eq!(fin["complete"], true);
    let o = child.wait_with_output().unwrap();
    assert!(o.status.success(), "{}", text(&o));

    let g = seen.lock().unwrap();
    assert!(
        g.encodings.iter().all(|e| e == "application/json"),
        "{:?}",
        g.encodings
    );
    // Windows of 5 s every 1 s once 1.5 s settling plus a window have passed: 7, 8, 9, 10 s.
    let ticks: Vec<u64> = g
        .indices
        .iter()
        .map(|w| w["tick"].as_u64().unwrap())
        .collect();
    assert_eq!(ticks, [6999, 7999, 8999, 9999]);
    let last = g.indices.last().unwrap();
    assert_eq!(last["window_s"], 5.0);
    let names: Vec<&str> = last["points"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["point"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["cg", "front", "rear"]);
    // The live window and the whole-record value agree on this steady periodic response.
    let live = last["points"][0]["sperling_vertical"]["ride_comfort"]
        .as_f64()
        .unwrap();
    let summary = g.summary.as_ref().unwrap();
    let whole = summary["ride"][0]["headline"]["wz_comfort_vertical"]
        .as_f64()
        .unwrap();
    assert!(
        (live / whole - 1.0).abs() < 0.05,
        "live {live} vs whole record {whole}"
    );
    assert!(g.progress.contains(&10_000), "{:?}", g.progress);
    assert_eq!(fin["ride"], summary["ride"]);

    // The run folder's summary has the exact counts of every node's report.
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["counts"]["source"], "node reports");
    assert_eq!(s["nodes"].as_object().unwrap().len(), 5);
    assert_eq!(s["nodes"]["plant"]["ok"], true);
}
