//! The recorder's per-tick files of a run longer than an hour come in hourly parts unless
//! `recorder.rotate_s` says otherwise (`railcosim_recorder::options::AUTO_ROTATE_S`: the MCAP
//! chunk index the `mcap` crate keeps in memory stays bounded); a run of up to an hour writes
//! one `timeseries.csv` and one `run.mcap`.

use railcosim_launch::kinds::NodeKind;
use railcosim_launch::{build_node, BuildContext, LaunchPlan};
use std::path::Path;

/// The files the recorder of `vehicle-eq19.toml` creates when it is built for a run of
/// `duration` [s] with `sets`, sorted.
fn recorder_files(duration: f64, sets: &[&str]) -> Vec<String> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../launch/vehicle-eq19.toml");
    let text = std::fs::read_to_string(path).expect("shipped launch file");
    let mut all = vec![format!("run.duration={duration}")];
    all.extend(sets.iter().map(|s| s.to_string()));
    let plan = LaunchPlan::from_text("parts.toml", &text, &all).expect("plan");
    let dir = tempfile::tempdir().unwrap();
    let ctx = BuildContext {
        out_dir: dir.path().to_path_buf(),
        meta: serde_json::Value::Null,
    };
    let recorder = plan
        .nodes
        .iter()
        .find(|n| n.kind == NodeKind::Recorder)
        .expect("a recorder");
    drop(build_node(&plan, recorder, &ctx).expect("recorder built"));
    let mut names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".csv") || n.ends_with(".mcap"))
        .collect();
    names.sort();
    names
}

#[test]
fn runs_past_an_hour_are_written_in_parts() {
    assert_eq!(recorder_files(3600.0, &[]), ["run.mcap", "timeseries.csv"]);
    assert_eq!(
        recorder_files(3600.5, &[]),
        ["run-00000.mcap", "timeseries-00000.csv"]
    );
    // An explicit part length wins, also one as long as the run.
    assert_eq!(
        recorder_files(60.0, &["recorder.rotate_s=10"]),
        ["run-00000.mcap", "timeseries-00000.csv"]
    );
    assert_eq!(
        recorder_files(28_800.0, &["recorder.rotate_s=28800"]),
        ["run-00000.mcap", "timeseries-00000.csv"]
    );
}
