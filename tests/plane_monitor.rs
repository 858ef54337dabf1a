//! A monitor sees a run on the shared-memory plane: the nodes of a local lockstep run read
//! their inputs from rings, but every output still goes to Zenoh once some subscriber
//! matches it. A Zenoh session with the run's `monitor` identity subscribes to the plant's
//! state mid-run and receives it, stamped in order by the plant, and the run completes
//! with the same trace as in-process.

mod common;
use common::*;
use std::process::{Command, Stdio};
use std::sync::{Arc, Mutex};
use zenoh::Wait;

#[test]
fn a_monitor_receives_the_outputs_of_a_run_on_the_plane() {
    let dir = scratch("plane-monitor");
    let out = dir.join("run");
    let run_id = format!("planemon-{}", std::process::id());
    let file = shipped("quarter-bump.toml");
    let sets = ["run.duration=120"];
    let mut args = vec![
        "launch".to_string(),
        file.display().to_string(),
        "--quiet".into(),
        "--run-id".into(),
        run_id.clone(),
        "--out".into(),
        out.display().to_string(),
    ];
    for s in sets {
        args.extend(["--set".to_string(), s.to_string()]);
    }
    let child = Command::new(bin())
        .args(&args)
        .env("RAILCOSIM_LOG", "warn,railcosim_runtime::shell=info")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let conf = wait_for("the monitor's config", || {
        let p = out.join("access/monitor.json5");
        (file_len(&p) > 0).then_some(p)
    });
    let session = zenoh::open(zenoh::Config::from_file(&conf).unwrap())
        .wait()
        .unwrap();
    let ticks = Arc::new(Mutex::new(Vec::<(u64, String)>::new()));
    let t2 = ticks.clone();
    let _sub = session
        .declare_subscriber(format!("railcosim/{run_id}/plant/state"))
        .callback(move |s| {
            let h = railcosim_msgs::codec::decode_header(&s.payload().to_bytes()).unwrap();
            t2.lock().unwrap().push((h.tick, h.sender.as_string()));
        })
        .wait()
        .unwrap();
    let o = child.wait_with_output().unwrap();
    drop(_sub);
    let _ = session.close().wait();
    assert!(o.status.success(), "the run failed: {}", text(&o));
    let plant_log = std::fs::read_to_string(out.join("logs/plant.log")).unwrap();
    assert!(
        plant_log.contains("shared-memory data plane:"),
        "the run was not on the plane: {plant_log}"
    );
    let got = ticks.lock().unwrap().clone();
    assert!(
        got.len() > 1000,
        "the monitor received {} states",
        got.len()
    );
    assert!(
        got.iter().all(|(_, s)| s == "plant"),
        "a state not from the plant"
    );
    // Tick 0 goes out again every 20 ms until the start (the start barrier,
    // docs/cosim-protocol.md §6): a monitor that subscribes before it sees tick 0 more
    // than once (seen under load in a full test run), and every later tick once, in order.
    let first = got.iter().position(|(t, _)| *t > 0).unwrap_or(got.len());
    assert!(got[..first].iter().all(|(t, _)| *t == 0));
    assert!(
        got[first..].windows(2).all(|w| w[1].0 > w[0].0),
        "states out of order or repeated"
    );
    // The last few may still be on their way when the launcher, the router, exits.
    let end = got.last().map_or(0, |(t, _)| *t);
    assert!(
        end > 100_000 && end <= 120_000,
        "last state received: tick {end}"
    );
    let reference = in_process_trace(&file, &sets, &dir);
    let trace = std::fs::read(out.join("timeseries.csv")).unwrap();
    assert!(trace == reference, "the monitor changed the run");
}
