//! The headline contract: the same launch file run in-process and as five OS processes over
//! Zenoh in lockstep gives byte-identical recorder time series, with the hot path on Zenoh
//! or on the shared-memory plane (the default of a local lockstep run).

mod common;
use common::*;

fn identical(file: &str, sets: &[&str]) {
    let tag: String = sets
        .join("-")
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    let dir = scratch(&format!("det-{file}-{tag}"));
    let a = dir.join("inproc");
    let b = dir.join("procs");
    let launch = shipped(file);
    let mut args_a = vec![
        "launch",
        launch.to_str().unwrap(),
        "--in-process",
        "--quiet",
        "--out",
        a.to_str().unwrap(),
    ];
    let mut args_b = vec![
        "launch",
        launch.to_str().unwrap(),
        "--quiet",
        "--json",
        "--out",
        b.to_str().unwrap(),
    ];
    for s in sets {
        args_a.extend(["--set", s]);
        args_b.extend(["--set", s]);
    }
    let oa = railcosim(&args_a);
    assert!(oa.status.success(), "in-process run failed: {}", text(&oa));
    // The shell's info lines (which data plane a node uses) into the node logs.
    let ob = std::process::Command::new(bin())
        .args(&args_b)
        .env("RAILCOSIM_LOG", "warn,railcosim_runtime::shell=info")
        .output()
        .unwrap();
    let doc: serde_json::Value = serde_json::from_slice(&ob.stdout).unwrap_or_default();
    assert!(ob.status.success(), "process run failed: {}", text(&ob));
    let ca = std::fs::read(a.join("timeseries.csv")).unwrap();
    let cb = std::fs::read(b.join("timeseries.csv")).unwrap();
    let rows = ca.iter().filter(|&&c| c == b'\n').count();
    assert!(rows > 1000, "only {rows} rows recorded");
    // The run moved: a non-zero carbody response after the settling time.
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(b.join("summary.json")).unwrap()).unwrap();
    let rms = summary["points"][0]["rms_acc_vertical"].as_f64().unwrap();
    assert!(rms > 1e-4, "no response: rms {rms}");
    assert!(
        ca == cb,
        "time series differ ({} vs {} bytes)",
        ca.len(),
        cb.len()
    );
    // Five processes really ran: one log per node.
    let logs = std::fs::read_dir(b.join("logs")).unwrap().count();
    assert_eq!(logs, 5);
    // They moved their inputs over the shared-memory plane unless told to use Zenoh (the
    // default, "auto", takes the plane for a local lockstep run).
    let plant_log = std::fs::read_to_string(b.join("logs/plant.log")).unwrap();
    let on_plane = !sets.contains(&"run.data_plane=zenoh");
    assert_eq!(
        plant_log.contains("shared-memory data plane:"),
        on_plane,
        "{plant_log}"
    );
    let plane = if on_plane { "shared-memory" } else { "zenoh" };
    assert_eq!(doc["distributed"]["data_plane"], plane, "the run's report");
    // Each node timed its tick loop apart from its whole run (start-up, barrier, finish).
    for (name, n) in doc["distributed"]["nodes"].as_object().unwrap() {
        let (tick_loop, whole) = (n["loop_s"].as_f64().unwrap(), n["wall_s"].as_f64().unwrap());
        assert!(
            tick_loop > 0.0 && tick_loop < whole,
            "{name}: {tick_loop} s of {whole} s"
        );
    }
}

#[test]
fn quarter_bump_in_process_equals_processes() {
    identical(
        "quarter-bump.toml",
        &["run.duration=12", "run.data_plane=zenoh"],
    );
}

#[test]
fn harmonic_in_process_equals_processes() {
    identical("harmonic.toml", &["run.duration=3", "run.data_plane=zenoh"]);
}

#[test]
fn full_vehicle_eq19_in_process_equals_processes() {
    identical(
        "vehicle-eq19.toml",
        &["run.duration=2", "speed_kmh=300", "run.data_plane=zenoh"],
    );
}

#[test]
fn full_vehicle_german_high_in_process_equals_processes() {
    identical(
        "vehicle-german-high.toml",
        &["run.duration=3", "speed_kmh=120", "run.data_plane=zenoh"],
    );
}

#[test]
fn full_vehicle_with_mr_dampers_in_process_equals_processes() {
    identical(
        "vehicle-german-high.toml",
        &[
            "run.duration=2",
            "speed_kmh=180",
            "damper.model=mr",
            "controller.command=0.3",
            "run.data_plane=zenoh",
        ],
    );
}

#[test]
fn quarter_bump_on_the_shared_memory_plane_equals_in_process() {
    identical(
        "quarter-bump.toml",
        &["run.duration=12", "run.data_plane=shared-memory"],
    );
}

#[test]
fn full_vehicle_mr_sa_c_on_the_default_plane_equals_in_process() {
    // The paper's system, four MR dampers under Sa-C through the inverse ANFIS, with the
    // file's own data plane: "auto", the shared-memory plane for a local lockstep run.
    identical("vehicle-mr.toml", &["run.duration=2", "run.baseline=none"]);
}
