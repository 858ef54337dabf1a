//! `[run] baseline = "passive"` (docs/ride-indices.md §4): the shipped main job
//! `launch/vehicle-mr.toml` (four MR dampers, Sa-C) runs as five processes, then the passive
//! suspension in-process on the same track and seed; its figures equal those of a separate
//! passive run, and the PRI in `summary.json` follows from the two summaries.

mod common;
use common::*;
use std::path::Path;

/// Short runs: 1.5 s fade-in settling at 120 km/h, then 6.5 s of record (one 5-s block).
const DURATION: &str = "run.duration=8";

fn launch(out: &Path, extra: &[&str]) -> std::process::Output {
    let file = shipped("vehicle-mr.toml").display().to_string();
    let out = out.display().to_string();
    let mut args = vec!["launch", &file, "--quiet", "--out", &out, "--set", DURATION];
    args.extend_from_slice(extra);
    railcosim(&args)
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap()
}

fn headline(s: &serde_json::Value, point: usize, index: &str) -> f64 {
    s["ride"][point]["headline"][index].as_f64().unwrap()
}

#[test]
fn passive_baseline_equals_a_separate_passive_run_and_gives_the_pri() {
    let dir = scratch("baseline");
    let mr = dir.join("mr");
    let o = launch(&mr, &[]);
    assert!(o.status.success(), "{}", text(&o));
    let printed = String::from_utf8_lossy(&o.stdout);
    assert!(
        printed.contains("mr/sa-c against the passive baseline"),
        "{printed}"
    );
    assert!(printed.contains("PRI [%]"), "{printed}");

    let sep = dir.join("passive");
    let o = launch(
        &sep,
        &[
            "--in-process",
            "--set",
            "damper.model=passive",
            "--set",
            "controller.strategy=passive",
            "--set",
            "run.baseline=none",
        ],
    );
    assert!(o.status.success(), "{}", text(&o));

    let run = summary(&mr);
    let base = summary(&mr.join("baseline-passive"));
    let passive = summary(&sep);
    // The baseline's figures are the separate passive run's, exactly.
    assert_eq!(base["ride"], passive["ride"]);
    assert_eq!(base["points"], passive["points"]);
    assert!(passive.get("baseline").is_none());

    let cmp = &run["baseline"];
    assert_eq!(cmp["baseline"], "passive");
    assert_eq!(cmp["run"], "mr/sa-c");
    let rows = cmp["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 3 * 5);
    let points = ["cg", "front", "rear"];
    for row in rows {
        let p = points.iter().position(|n| *n == row["point"]).unwrap();
        let key = row["index"].as_str().unwrap();
        let r = headline(&run, p, key);
        let b = headline(&passive, p, key);
        assert_eq!(row["run"].as_f64().unwrap(), r, "{row}");
        assert_eq!(row["baseline"].as_f64().unwrap(), b, "{row}");
        let pri = row["pri"].as_f64().unwrap();
        assert_eq!(pri, (b - r) / b * 100.0, "{row}");
        assert_eq!(pri > 0.0, r < b, "{row}");
    }
    // The MR dampers under Sa-C lower the floor acceleration above both bogies.
    for row in rows
        .iter()
        .filter(|r| r["index"] == "rms_acc_vertical" && r["point"] != "cg")
    {
        assert!(row["pri"].as_f64().unwrap() > 0.0, "{row}");
    }
    // The launcher's merged node reports survive the typed rewrite of summary.json.
    assert!(run["nodes"]["plant"]["ok"].as_bool().unwrap(), "{run}");
}

#[test]
fn a_bad_baseline_is_an_error_naming_it() {
    let dir = scratch("baseline-bad");
    let o = launch(&dir, &["--in-process", "--set", "run.baseline=pasive"]);
    assert!(!o.status.success());
    let t = text(&o);
    assert!(t.contains("run.baseline") && t.contains("pasive"), "{t}");
    assert!(t.contains("passive"), "{t}");
}
