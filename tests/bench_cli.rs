//! `railcosim bench --in-process-only`: the fast-mode figures alone (in-process rate, model
//! step costs, each node's share of a tick) and nothing that needs other processes. Only
//! what the figures are and how they relate is checked, never how fast this machine is.

mod common;
use common::*;

#[test]
fn in_process_only_reports_every_node_and_no_process_figures() {
    let dir = scratch("bench");
    let file = shipped("vehicle-mr.toml");
    let o = railcosim(&[
        "bench",
        "--in-process-only",
        "--file",
        file.to_str().unwrap(),
        "--duration",
        "0.5",
        "--runs",
        "2",
        "--out",
        dir.to_str().unwrap(),
        "--json",
    ]);
    assert!(o.status.success(), "bench failed: {}", text(&o));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).expect("bench JSON");
    assert!(
        j["transport"].is_null(),
        "transport measured: {}",
        j["transport"]
    );
    let f = &j["files"][0];
    assert_eq!(f["in_process_ticks_per_s"].as_array().unwrap().len(), 2);
    assert!(f["in_process_ticks_per_s_median"].as_f64().unwrap() > 0.0);
    assert!(f["processes_ticks_per_s"].as_array().unwrap().is_empty());
    assert!(f["realtime_1khz"].is_null());
    assert!(j["plant_23dof_ns_per_tick"].as_f64().unwrap() > 0.0);
    assert!(j["mr_dampers_x4_ns_per_tick"].as_f64().unwrap() > 0.0);

    let c = &j["components"];
    assert_eq!(c["ticks"], 500);
    let nodes = c["nodes"].as_array().unwrap();
    let kinds: Vec<&str> = nodes.iter().map(|n| n["kind"].as_str().unwrap()).collect();
    assert_eq!(
        kinds,
        ["controller", "damper", "plant", "recorder", "track"],
        "every node of vehicle-mr.toml, in plan order (by name)"
    );
    for n in nodes {
        assert!(n["step_ns"].as_f64().unwrap() > 0.0, "{n}");
    }
    // The sum is what it says: every step and flush plus the other threads' CPU time.
    let sum: f64 = nodes
        .iter()
        .map(|n| n["step_ns"].as_f64().unwrap() + n["flush_ns"].as_f64().unwrap())
        .sum::<f64>()
        + c["off_thread_ns"].as_f64().unwrap();
    let reported = c["sum_ns"].as_f64().unwrap();
    assert!(
        (sum - reported).abs() <= 1e-9 * reported,
        "{sum} vs {reported}"
    );
    let (ns, rate) = (
        c["pipeline_ns"].as_f64().unwrap(),
        c["pipeline_ticks_per_s"].as_f64().unwrap(),
    );
    assert!(
        (ns * rate - 1e9).abs() <= 1e-6 * 1e9,
        "{ns} ns/tick vs {rate} ticks/s"
    );
    // --out keeps the runs' files: the timed in-process runs and the breakdown's two.
    for d in [
        "f0/inproc-0",
        "f0/inproc-1",
        "components/plain",
        "components/timed",
    ] {
        assert!(dir.join(d).join("summary.json").exists(), "{d} not kept");
    }
}

/// The transport section: both plane ping-pongs (waiting as lockstep nodes do, and
/// sleeping at once) complete their round trips, each lockstep rate on the plane is put
/// against both, and the host's timer wake-up is timed for every release.
#[test]
fn the_transport_section_times_both_plane_ping_pongs() {
    let dir = scratch("bench-transport");
    let file = shipped("vehicle-eq19.toml");
    let o = railcosim(&[
        "bench",
        "--file",
        file.to_str().unwrap(),
        "--duration",
        "0.2",
        "--runs",
        "1",
        "--realtime",
        "0",
        "--stream",
        "0.2",
        "--pings",
        "300",
        "--out",
        dir.to_str().unwrap(),
        "--json",
    ]);
    assert!(o.status.success(), "bench failed: {}", text(&o));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).expect("bench JSON");
    let t = &j["transport"];
    for key in ["hop", "plane_hop", "plane_hop_sleeping"] {
        let h = &t[key];
        let (hops, trips) = (h["hops_per_s"].as_f64(), h["round_trips_per_s"].as_f64());
        let (hops, trips) = (hops.unwrap(), trips.unwrap());
        assert!(hops.is_finite() && hops > 0.0, "{key}: {h}");
        assert!(
            (hops - 2.0 * trips).abs() <= 1e-9 * hops,
            "{key}: two hops a round trip"
        );
    }
    // The host's timer floor: every release of the 0.2 s stream was slept to and timed,
    // and its percentiles are ordered.
    let w = &t["timer_wakeup"];
    assert_eq!(w["received"], 200, "{w}");
    assert_eq!(w["lost"], 0, "{w}");
    let q: Vec<u64> = ["p50_us", "p99_us", "p999_us", "max_us"]
        .iter()
        .map(|k| w[*k].as_u64().unwrap())
        .collect();
    assert!(q.windows(2).all(|p| p[0] <= p[1]), "{w}");
    let f = &j["files"][0];
    let pp = f["plane_processes_ticks_per_s_median"].as_f64().unwrap();
    for (ratio, hop) in [
        ("plane_processes_over_plane_hop_bound", "plane_hop"),
        (
            "plane_processes_over_sleeping_hop_bound",
            "plane_hop_sleeping",
        ),
    ] {
        let want = pp / t[hop]["hops_per_s"].as_f64().unwrap();
        let got = f[ratio].as_f64().unwrap();
        assert!(
            (got - want).abs() <= 1e-12 * want,
            "{ratio}: {got} against {want}"
        );
    }
    // Each way ran again with its models frozen (the file's own transport limit), and its
    // rate is put against that one.
    for (rate, frozen, ratio) in [
        (
            "processes_ticks_per_s_median",
            "frozen_processes_ticks_per_s_median",
            "processes_over_frozen",
        ),
        (
            "plane_processes_ticks_per_s_median",
            "plane_frozen_processes_ticks_per_s_median",
            "plane_processes_over_plane_frozen",
        ),
    ] {
        let (r, fr) = (f[rate].as_f64().unwrap(), f[frozen].as_f64().unwrap());
        assert!(fr.is_finite() && fr > 0.0, "{frozen}: {f}");
        let got = f[ratio].as_f64().unwrap();
        assert!((got - r / fr).abs() <= 1e-12 * got, "{ratio}: {got}");
    }
}
