//! Access control: a `railcosim router` with `launch/acl/router.json5` (user/password
//! authentication, default deny, one identity per node) carries a lockstep run whose
//! launcher and nodes log in with `launch/acl/users.txt`. Meanwhile:
//!
//! - a rogue session with the valid `monitor` identity subscribes (allowed: it receives the
//!   controller's commands), queries the recorder's summary (allowed), and tries what a
//!   monitor may not: spoofed commands in the controller's name on the command topic,
//!   wrong-schema payloads on the command and state topics, and an admin request that
//!   would make it the damper's active controller;
//! - a session with the `plant` identity publishes undecodable bytes on the state topic,
//!   which the plant may do (the control: they arrive and are counted), and wrong-schema
//!   payloads on the command topic, which it may not;
//! - a wrong password, an unknown user and no credentials at all cannot connect.
//!
//! Zero of the forbidden messages arrive (no rejection counted for them, no controller
//! swap), and the run's time series is byte-identical to the in-process run.

mod common;

use common::*;
use railcosim_msgs::codec::encode_to_vec;
use railcosim_msgs::{DamperCommand, Envelope, SenderId};
use std::process::Command;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Duration;
use zenoh::Wait;

fn client(ep: &str, user: Option<(&str, &str)>) -> zenoh::Result<zenoh::Session> {
    let mut c = zenoh::Config::default();
    c.insert_json5("mode", "\"client\"")?;
    c.insert_json5("connect/endpoints", &format!("[\"{ep}\"]"))?;
    c.insert_json5("scouting/multicast/enabled", "false")?;
    if let Some((u, p)) = user {
        c.insert_json5("transport/auth/usrpwd/user", &format!("{u:?}"))?;
        c.insert_json5("transport/auth/usrpwd/password", &format!("{p:?}"))?;
    }
    zenoh::open(c).wait()
}

/// What one run with the rogue and the control publishing gave.
struct Outcome {
    /// The launcher's `--json` document.
    doc: serde_json::Value,
    /// Whether the time series equals the in-process run's.
    same_trace: bool,
    /// The controller's commands the monitor received.
    seen: u64,
    /// Replies to the monitor's summary queries.
    summary_replies: u64,
    /// Replies to the monitor's admin requests.
    admin_replies: u64,
}

/// A 6 s lockstep run through a router with (`acl`) or without access control, while the
/// rogue monitor and the plant-identity control publish. Without access control the rogue
/// does not send its admin request (it would take the damper's commands over, and the
/// lockstep run would wait for commands nobody sends).
fn run_with_rogue(name: &str, acl: bool) -> Outcome {
    let dir = scratch(name);
    let port = free_port();
    let ep = format!("tcp/127.0.0.1:{port}");
    let _router = start_router(&ep, acl);

    let run_id = format!("acl-{}", std::process::id());
    let key = |k: &str| format!("railcosim/{run_id}/{k}");
    let monitor =
        client(&ep, acl.then_some(("monitor", "example-monitor-pw"))).expect("monitor login");
    let plant_id = client(&ep, acl.then_some(("plant", "example-plant-pw"))).expect("plant login");

    // The rogue monitor.
    let seen = Arc::new(AtomicU64::new(0));
    let last_tick = Arc::new(AtomicU64::new(0));
    let (s2, t2) = (seen.clone(), last_tick.clone());
    let _sub = monitor
        .declare_subscriber(key("controller/command"))
        .callback(move |s| {
            // The controller's own commands (this session also hears its spoofs: full
            // field, and its wrong-schema bytes, which do not decode).
            if let Ok(env) = railcosim_msgs::decode::<DamperCommand>(&s.payload().to_bytes()) {
                if env.body.command != [1.0; 4] {
                    s2.fetch_add(1, Ordering::SeqCst);
                    t2.fetch_max(env.header.tick, Ordering::SeqCst);
                }
            }
        })
        .wait()
        .unwrap();
    let stop = Arc::new(AtomicBool::new(false));
    let summary_replies = Arc::new(AtomicU64::new(0));
    let admin_replies = Arc::new(AtomicU64::new(0));
    let rogue = {
        let (stop, last_tick, summary_replies, admin_replies) = (
            stop.clone(),
            last_tick.clone(),
            summary_replies.clone(),
            admin_replies.clone(),
        );
        let (cmd_key, state_key) = (key("controller/command"), key("plant/state"));
        let (summary_key, admin_key) = (
            key("recorder/summary"),
            key("damper/admin/active-controller"),
        );
        let monitor = monitor.clone();
        std::thread::spawn(move || {
            let controller = SenderId::new("controller").unwrap();
            let mut wrong_schema = vec![0u8; railcosim_msgs::encoded_len::<DamperCommand>()];
            wrong_schema[0] = 99;
            wrong_schema[2] = 3;
            let mut i = 0u64;
            while !stop.load(Ordering::SeqCst) {
                // Commands in the controller's name for the next ticks, full field: queued
                // before the real ones, they would be the ones a damper takes.
                let t = last_tick.load(Ordering::SeqCst);
                for k in t + 2..t + 4 {
                    let spoof = Envelope::new(k, controller, DamperCommand { command: [1.0; 4] });
                    let _ = monitor.put(&cmd_key, encode_to_vec(&spoof)).wait();
                }
                let _ = monitor.put(&cmd_key, wrong_schema.clone()).wait();
                let _ = monitor.put(&state_key, wrong_schema.clone()).wait();
                if i % 200 == 50 {
                    let count = |key: &str, body: Option<&str>, n: &AtomicU64| {
                        let mut g = monitor.get(key).timeout(Duration::from_millis(1500));
                        if let Some(b) = body {
                            g = g.payload(b.to_owned());
                        }
                        if let Ok(r) = g.wait() {
                            while let Ok(reply) = r.recv() {
                                if reply.result().is_ok() {
                                    n.fetch_add(1, Ordering::SeqCst);
                                }
                            }
                        }
                    };
                    count(&summary_key, None, &summary_replies);
                    if acl {
                        count(
                            &admin_key,
                            Some(r#"{"controller": "monitor"}"#),
                            &admin_replies,
                        );
                    }
                }
                i += 1;
                std::thread::sleep(Duration::from_millis(2));
            }
        })
    };
    // The plant identity: may publish states (garbage here, the control), not commands.
    let control = {
        let stop = stop.clone();
        let (cmd_key, state_key) = (key("controller/command"), key("plant/state"));
        std::thread::spawn(move || {
            let mut wrong_schema = vec![0u8; railcosim_msgs::encoded_len::<DamperCommand>()];
            wrong_schema[0] = 99;
            wrong_schema[2] = 3;
            while !stop.load(Ordering::SeqCst) {
                let _ = plant_id.put(&state_key, vec![1u8, 2, 3]).wait();
                let _ = plant_id.put(&cmd_key, wrong_schema.clone()).wait();
                std::thread::sleep(Duration::from_millis(20));
            }
        })
    };

    let out = dir.join("run");
    let file = shipped("quarter-bump.toml");
    let creds = repo().join("launch/acl/users.txt");
    let mut args = vec![
        "launch".to_string(),
        file.display().to_string(),
        "--set".into(),
        "run.duration=6".into(),
        "--connect".into(),
        ep.clone(),
        "--run-id".into(),
        run_id.clone(),
        "--json".into(),
        "--quiet".into(),
        "--out".into(),
        out.display().to_string(),
    ];
    if acl {
        args.extend(["--credentials".into(), creds.display().to_string()]);
    }
    let o = Command::new(bin())
        .args(&args)
        .output()
        .expect("running railcosim");
    stop.store(true, Ordering::SeqCst);
    rogue.join().unwrap();
    control.join().unwrap();
    assert!(
        o.status.success(),
        "the run failed (access control {acl}): {}",
        text(&o)
    );
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();

    let want = in_process_trace(&file, &["run.duration=6"], &dir);
    let same_trace = std::fs::read(out.join("timeseries.csv")).unwrap() == want;
    Outcome {
        doc,
        same_trace,
        seen: seen.load(Ordering::SeqCst),
        summary_replies: summary_replies.load(Ordering::SeqCst),
        admin_replies: admin_replies.load(Ordering::SeqCst),
    }
}

fn rejected(o: &Outcome, node: &str, key: &str) -> u64 {
    o.doc["distributed"]["nodes"][node]["rejected"][key]
        .as_u64()
        .unwrap_or(0)
}

#[test]
fn wrong_or_missing_credentials_cannot_connect() {
    let ep = format!("tcp/127.0.0.1:{}", free_port());
    let _router = start_router(&ep, true);
    assert!(
        client(&ep, Some(("monitor", "not-the-password"))).is_err(),
        "a wrong password connected"
    );
    assert!(
        client(&ep, Some(("intruder", "x"))).is_err(),
        "an unknown user connected"
    );
    assert!(
        client(&ep, None).is_err(),
        "a session without credentials connected"
    );
    assert!(
        client(&ep, Some(("monitor", "example-monitor-pw"))).is_ok(),
        "the monitor cannot log in"
    );
}

#[test]
fn only_the_right_identities_publish() {
    let o = run_with_rogue("acl-rogue", true);
    let v = &o.doc;
    let nodes = &v["distributed"]["nodes"];
    for n in ["damper", "controller", "recorder"] {
        let rej = &nodes[n]["rejected"];
        let get = |k: &str| rejected(&o, n, k);
        // The control: the plant identity's garbage states arrive and are counted.
        assert!(
            get("state:too-short") > 0,
            "{n}: the plant identity's states did not arrive: {rej}"
        );
        // Nothing forbidden arrives: no wrong-schema state (monitor), no wrong-schema
        // command (monitor, plant).
        assert_eq!(
            get("state:schema-version"),
            0,
            "{n}: a monitor's state got through: {rej}"
        );
        assert_eq!(
            get("command:schema-version"),
            0,
            "{n}: a forbidden command got through: {rej}"
        );
    }
    let damper = &nodes["damper"]["summary"];
    assert_eq!(
        damper["controller_swaps"], 0,
        "the monitor's admin request was applied: {damper}"
    );
    assert_eq!(damper["active_controller"], "controller");
    assert_eq!(
        o.admin_replies, 0,
        "the damper answered a monitor's admin request"
    );
    // What a monitor may do, it did.
    assert!(
        o.seen > 5000,
        "the monitor received only {} of the controller's 6001 commands",
        o.seen
    );
    assert!(
        o.summary_replies > 0,
        "the monitor could not read the summary"
    );
    // Zero spoofed commands applied: the same trace as the in-process run.
    assert!(o.same_trace, "the rogue's commands changed the run");
    eprintln!(
        "acl: monitor received {} commands and {} summary replies; 0 forbidden messages delivered, \
         0 admin replies, trace unchanged",
        o.seen, o.summary_replies
    );
}

#[test]
fn without_access_control_the_same_rogue_gets_through() {
    // The same router without the ACL config: the rogue's payloads arrive and its spoofed
    // commands change the run. This is what the access-control test rules out.
    let o = run_with_rogue("acl-open", false);
    for n in ["damper", "recorder"] {
        assert!(
            rejected(&o, n, "command:schema-version") > 0,
            "{n}: {}",
            o.doc["distributed"]["nodes"][n]["rejected"]
        );
    }
    assert!(rejected(&o, "damper", "state:schema-version") > 0);
    assert!(
        !o.same_trace,
        "spoofed commands were not applied even without access control"
    );
    eprintln!("acl: without access control the rogue's payloads arrive and its spoofed commands change the trace");
}
