//! The headline contract: the same launch file run in-process and as five OS processes over
//! Zenoh in lockstep gives byte-identical recorder time series.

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
        "--out",
        b.to_str().unwrap(),
    ];
    for s in sets {
        args_a.extend(["--set", s]);
        args_b.extend(["--set", s]);
    }
    let oa = railcosim(&args_a);
    assert!(oa.status.success(), "in-process run failed: {}", text(&oa));
    let ob = railcosim(&args_b);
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
}

#[test]
fn quarter_bump_in_process_equals_processes() {
    identical("quarter-bump.toml", &["run.duration=12"]);
}

#[test]
fn harmonic_in_process_equals_processes() {
    identical("harmonic.toml", &["run.duration=3"]);
}

#[test]
fn full_vehicle_eq19_in_process_equals_processes() {
    identical("vehicle-eq19.toml", &["run.duration=2", "speed_kmh=300"]);
}

#[test]
fn full_vehicle_german_high_in_process_equals_processes() {
    identical(
        "vehicle-german-high.toml",
        &["run.duration=3", "speed_kmh=120"],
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
        ],
    );
}
