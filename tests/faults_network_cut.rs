//! Network cut: the controller's host loses its link for 2 s in a realtime run across three
//! hosts (network namespaces with their own routers, `launch/hosts/router.json5`: 1 s
//! lease, bounded congestion waits, fast reconnection).
//!
//! What must happen: the damper falls back to fail-safe within its staleness
//! (`failsafe_after_ticks`, 30) rather than after the lease; the controller's liveliness
//! token is seen lost about one lease (1 s) after the cut; the run goes on to its end on
//! every host; the recorder reports the command gap and the fail-safe interval; the
//! controller's commands are accepted again once the link is back (a fail-safe exit before
//! the end); and no tick loop stalls for the lease or Zenoh's 5 s `wait_before_close`
//! (worst release jitter of every node under 1 s). Only mechanisms are asserted, not how
//! many inputs a loaded host delivers late; the measured figures are printed.

mod common;
mod netns;

use common::*;
use netns::Hosts;
use std::time::{Duration, Instant};

const CUT: Duration = Duration::from_secs(2);
/// Damper staleness (launch-file default `failsafe_after_ticks`).
const FAILSAFE_AFTER_TICKS: u64 = railcosim_damper::DEFAULT_FAILSAFE_AFTER_TICKS;

#[test]
fn cut_controller_link_failsafe_and_resume() {
    let dir = scratch("fault-cut");
    let Some(mut hosts) = Hosts::create("f", &dir) else {
        return;
    };
    let file = shipped("harmonic.toml");
    let sets = ["run.duration=12", "run.mode=realtime"];
    let run_id = format!("cut-{}", std::process::id());
    let out: Vec<_> = ["a", "b", "c"].iter().map(|h| dir.join(h)).collect();
    let [a, b, c] = hosts.launch_all(&file, &run_id, &out, [&sets, &sets, &sets]);

    // Cut once the run has recorded about 4 s.
    wait_csv_lines(&out[2], 4000);
    let t_cut = Instant::now();
    hosts.cut(1);
    std::thread::sleep(CUT);
    hosts.restore(1);
    let cut_s = t_cut.elapsed().as_secs_f64();

    for (i, h) in [(a, "A"), (b, "B"), (c, "C")] {
        let (ok, stdout, stderr) = hosts.wait(i, Duration::from_secs(120));
        assert!(ok, "the run must go on through the cut, but host {h}'s launcher failed:\n{stdout}\n{stderr}");
    }
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out[2].join("summary.json")).unwrap()).unwrap();
    let dt = summary["dt"].as_f64().unwrap();
    let tick = |v: &serde_json::Value, k: &str| v[k].as_i64().unwrap();

    // The command gap of the cut: the longest one.
    let gaps = summary["gaps"]["command"].as_array().unwrap();
    let gap = gaps
        .iter()
        .max_by_key(|g| tick(g, "ticks"))
        .expect("no command gap at all");
    let (g0, gn) = (tick(gap, "from_tick"), tick(gap, "ticks"));
    assert!(
        gn as f64 * dt >= 0.75 * CUT.as_secs_f64(),
        "command gap of only {gn} ticks for a {CUT:?} cut"
    );

    // Fail-safe: an interval over the command gap, engaged by one of the damper's two
    // mechanisms (N + 1 = 31 ticks without a fresh command, or the controller's token
    // lost), and left again before the end: the controller's commands are taken again once
    // the link is back. No tick count between the recorder's view of the gap and the
    // damper's view is asserted: in realtime both depend on the host's scheduling.
    let fs = summary["failsafe"].as_array().unwrap();
    let f = fs
        .iter()
        .filter(|f| tick(f, "to_tick") > g0 && tick(f, "from_tick") < g0 + gn)
        .max_by_key(|f| tick(f, "to_tick") - tick(f, "from_tick"))
        .unwrap_or_else(|| panic!("no fail-safe interval over the command gap {gap}: {fs:?}"));
    let (f0, f1) = (tick(f, "from_tick"), tick(f, "to_tick"));
    let enter_ticks = f0 - g0;
    let events = summary["events"].as_array().unwrap();
    let of_damper = |kind: &str| {
        events
            .iter()
            .filter(|e| e["kind"] == kind && e["node"] == "damper")
            .collect::<Vec<_>>()
    };
    let enter = of_damper("fail-safe-enter")
        .into_iter()
        .rfind(|e| tick(e, "tick") <= f0 + 1)
        .unwrap_or_else(|| {
            panic!("no fail-safe-enter event of the damper by tick {f0}: {events:?}")
        });
    let reason = enter["reason"].as_str().unwrap_or_default();
    assert!(
        reason.contains(&format!("for {} ticks", FAILSAFE_AFTER_TICKS + 1))
            || reason.contains("liveliness token disappeared"),
        "fail-safe engaged by neither mechanism: {enter}"
    );
    let end = summary["ticks_recorded"].as_i64().unwrap();
    assert!(
        f1 < end,
        "the fail-safe of the cut lasted to the end: the controller's commands never came back"
    );
    assert!(
        of_damper("fail-safe-exit")
            .iter()
            .any(|e| tick(e, "tick") > f0),
        "no fail-safe-exit event of the damper after the cut: {events:?}"
    );

    // The lease: the controller's token is seen lost about 1 s after the cut (never before
    // the lease; the upper bound is 3x the lease).
    let lost = events
        .iter()
        .find(|e| e["kind"] == "node-lost" && e["lost"] == "controller" && e["node"] == "damper")
        .unwrap_or_else(|| panic!("the damper never reported the controller lost: {events:?}"));
    let detect_s = (tick(lost, "tick") - g0) as f64 * dt;
    assert!(
        (0.8..=3.0).contains(&detect_s),
        "token loss seen {detect_s:.3} s after the cut (lease 1 s)"
    );
    let resume_s = (g0 + gn) as f64 * dt - (g0 as f64 * dt + cut_s);

    // No tick loop stalled: worst release jitter of every node, on every host.
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("launch-C.out")).unwrap()).unwrap();
    let nodes = v["distributed"]["nodes"].as_object().unwrap();
    assert_eq!(nodes.len(), 5, "{nodes:?}");
    let (worst_node, worst) = nodes
        .iter()
        .map(|(n, r)| {
            (
                n.clone(),
                (
                    r["jitter_max_us"].as_u64().unwrap(),
                    r["jitter_max_tick"].as_i64().unwrap_or(-1),
                ),
            )
        })
        .max_by_key(|(_, (j, _))| *j)
        .unwrap();
    for (n, r) in nodes {
        assert_eq!(r["ok"], true, "{n}");
        assert_eq!(r["ticks"], 12000, "{n} did not run to the end");
    }
    // A tick loop blocked on the cut link would stall for the lease (1 s) or Zenoh's 5 s
    // `wait_before_close`; the realtime publishers' `Drop` waits are bounded far below.
    assert!(
        worst.0 < 1_000_000,
        "node {worst_node} stalled {} us at tick {}",
        worst.0,
        worst.1
    );
    let in_cut = (g0..=g0 + gn).contains(&worst.1);
    // Every node's worst stall: a stall shared by the cut-off controller and the nodes of
    // the other hosts at the same ticks is the machine's load, not the cut.
    for (n, r) in nodes {
        eprintln!(
            "  {n}: worst release jitter {} us at tick {}, p99 {} us, {} deadline misses",
            r["jitter_max_us"], r["jitter_max_tick"], r["jitter_p99_us"], r["deadline_misses"]
        );
    }
    eprintln!(
        "network cut of {cut_s:.2} s at tick {g0}: fail-safe after {enter_ticks} ticks ({:.1} ms), \
         controller token lost after {detect_s:.3} s (lease 1000 ms), commands back {resume_s:.3} s after the link, \
         fail-safe for {:.3} s; worst tick-loop stall {} us ({worst_node}, tick {}, {} the cut window)",
        enter_ticks as f64 * dt * 1e3,
        (f1 - f0) as f64 * dt,
        worst.0,
        worst.1,
        if in_cut { "inside" } else { "outside" }
    );
}
