//! A recorder process killed with SIGKILL mid-run leaves `timeseries.csv` and `run.mcap`
//! readable up to the last flushed tick: whole CSV rows in blocks of 1000 ticks (the last
//! line may be cut by the kill), and MCAP chunks, one per flush, with valid CRCs carrying
//! the same ticks.

mod common;
#[path = "recorder_common/mod.rs"]
mod recorder_common;
use common::*;
use recorder_common::*;
use std::process::{Command, Stdio};

/// Starts a five-process run of `vehicle-eq19.toml` (600 s, lockstep) into `out` with `sets`;
/// returns the launcher and the recorder's pid.
fn start_run(out: &std::path::Path, sets: &[&str]) -> (std::process::Child, u64) {
    let launch = shipped("vehicle-eq19.toml");
    let mut args = vec![
        "launch",
        launch.to_str().unwrap(),
        "--quiet",
        "--out",
        out.to_str().unwrap(),
        "--set",
        "run.duration=600",
    ];
    for s in sets {
        args.extend(["--set", s]);
    }
    let child = Command::new(bin())
        .args(&args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    (child, pid_of(out, "recorder"))
}

#[test]
fn killed_recorder_leaves_readable_files() {
    let dir = scratch("rec-kill");
    let out = dir.join("run");
    let (child, pid) = start_run(&out, &[]);
    // At least seven flushes (7000 ticks) in both files: 7000 rows below the header.
    wait_csv_lines(&out, 7001);
    signal(pid, "-9");
    let o = child.wait_with_output().unwrap();
    let msg = text(&o);
    assert!(
        !o.status.success(),
        "the run must fail when the recorder is killed: {msg}"
    );
    assert!(
        msg.contains("node 'recorder'") && msg.contains("signal 9"),
        "{msg}"
    );

    // CSV: whole rows, ticks 0.. consecutive, at least the seven flushes seen (a cut last
    // row, see `Csv::without_cut_line`, is dropped as a reader must).
    let csv = read_csv(&out.join("timeseries.csv")).without_cut_line();
    let n = csv.rows.len();
    assert!(n >= 7000, "{n} rows");
    assert!(
        csv.rows.iter().all(|r| r.len() == csv.header.len()),
        "ragged row"
    );
    let ticks = csv.column("tick");
    assert!(ticks.iter().enumerate().all(|(k, t)| *t == k as f64));
    assert!(
        !out.join("summary.json").exists(),
        "a killed recorder wrote no summary"
    );

    // MCAP: no footer, but every complete chunk reads (CRC checked) and holds the CSV's ticks
    // in whole flushes, at most the killed flush behind the CSV (each flush writes the CSV,
    // then the MCAP chunk: the kill may fall between the two, or cut either).
    let m = parse(&std::fs::read(out.join("run.mcap")).unwrap());
    assert!(m.truncated);
    let counts = m.counts();
    let carbody = counts["/carbody"];
    assert!(
        carbody >= 6000 && carbody % 1000 == 0 && carbody <= n && n - carbody <= 1000,
        "{carbody} MCAP ticks vs {n} CSV rows"
    );
    assert_eq!(counts["/suspension"], carbody);
    let az = csv.column("az_front[m/s^2]");
    let msgs = m.messages();
    let last = msgs.iter().rfind(|x| x.0 == 1).unwrap();
    assert_eq!(cdr_f64(&last.2, carbody_at(1, 0)), az[carbody - 1]);

    // The CSV up to its last newline (a cut row dropped) is a valid ride-index input.
    let text_csv = std::fs::read(out.join("timeseries.csv")).unwrap();
    let whole = text_csv
        .iter()
        .rposition(|&b| b == b'\n')
        .map_or(0, |i| i + 1);
    let whole_csv = dir.join("whole-rows.csv");
    std::fs::write(&whole_csv, &text_csv[..whole]).unwrap();
    let o = railcosim(&[
        "ride-index",
        whole_csv.to_str().unwrap(),
        "--settle",
        "1",
        "--json",
    ]);
    assert!(o.status.success(), "{}", text(&o));
}

#[test]
fn killed_recorder_with_rotation_leaves_whole_parts_and_a_readable_last_one() {
    let dir = scratch("rec-kill-rotate");
    let out = dir.join("run");
    let (child, pid) = start_run(&out, &["recorder.rotate_s=2"]);
    // Kill once the fourth part (ticks 6000..8000) has begun.
    wait_for("the fourth part", || {
        out.join("timeseries-00003.csv").exists().then_some(())
    });
    signal(pid, "-9");
    let _ = child.wait_with_output();
    let mut last = 0;
    while out.join(format!("timeseries-{:05}.csv", last + 1)).exists() {
        last += 1;
    }
    assert!(last >= 3, "parts 0..={last}");
    for k in 0..=last {
        let raw = read_csv(&out.join(format!("timeseries-{k:05}.csv")));
        let cut = raw.partial_last_line;
        assert!(!cut || k == last, "part {k}: a cut row in a closed part");
        let csv = raw.without_cut_line();
        let ticks = csv.column("tick");
        let m = parse(&std::fs::read(out.join(format!("run-{k:05}.mcap"))).unwrap());
        let carbody = m.messages().iter().filter(|x| x.0 == 1).count();
        if k < last {
            // Closed parts: exactly their 2000 ticks, the MCAP file finished.
            assert_eq!(ticks.len(), 2000, "part {k}");
            assert!(ticks.iter().zip(2000 * k..).all(|(t, i)| *t == i as f64));
            assert!(!m.truncated, "part {k} has its footer");
            assert_eq!(carbody, 2000, "part {k}");
        } else {
            // The open part: whole flushes of 1000 ticks (or a flush cut by the kill), no
            // footer, its MCAP chunks at most the killed flush behind the CSV.
            assert!(
                (cut || ticks.len() % 1000 == 0) && ticks.len() <= 2000,
                "{}",
                ticks.len()
            );
            assert!(ticks.iter().zip(2000 * k..).all(|(t, i)| *t == i as f64));
            assert!(m.truncated, "the killed part has no footer");
            assert!(
                carbody % 1000 == 0 && carbody <= ticks.len() && ticks.len() - carbody <= 1000,
                "{carbody} MCAP ticks vs {} CSV ticks",
                ticks.len()
            );
        }
    }
}
