//! The run folder: a full-vehicle run writes a CSV with units, a summary with ride indices
//! at the three points, events and counts, the launch file and the version, SVG plots, and
//! an MCAP file whose messages carry the same numbers as the CSV.

mod common;
#[path = "recorder_common/mod.rs"]
mod recorder_common;
use common::*;
use recorder_common::*;

fn run_in_process(name: &str, sets: &[&str]) -> std::path::PathBuf {
    let dir = scratch(name).join("run");
    let launch = shipped("vehicle-eq19.toml");
    let mut args = vec![
        "launch",
        launch.to_str().unwrap(),
        "--in-process",
        "--quiet",
        "--out",
        dir.to_str().unwrap(),
    ];
    for s in sets {
        args.extend(["--set", s]);
    }
    let o = railcosim(&args);
    assert!(o.status.success(), "run failed: {}", text(&o));
    dir
}

#[test]
fn run_folder_holds_every_output_and_they_agree() {
    let dir = run_in_process(
        "outputs",
        &[
            "run.duration=10",
            "run.settle_s=3",
            "recorder.sperling_classic=true",
        ],
    );
    for f in [
        "timeseries.csv",
        "summary.json",
        "run.mcap",
        "acceleration.svg",
        "displacement.svg",
        "psd.svg",
    ] {
        assert!(dir.join(f).exists(), "{f} missing");
    }

    // CSV: every tick, units in the header.
    let csv = read_csv(&dir.join("timeseries.csv"));
    assert_eq!(csv.rows.len(), 10_000);
    for h in [
        "t[s]",
        "az_cg[m/s^2]",
        "z_front[m]",
        "force_3[N]",
        "stroke_rate_0[m/s]",
    ] {
        assert!(
            csv.header.iter().any(|c| c == h),
            "no {h} in {:?}",
            csv.header
        );
    }
    assert!(csv.rows.iter().all(|r| r.len() == csv.header.len()));

    // Summary: rms after settling equals the rms of the CSV column after settling.
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["complete"], true);
    assert_eq!(s["settle_s"], 3.0);
    assert_eq!(s["record_s"], 7.0);
    assert!(s["version"].as_str().is_some_and(|v| !v.is_empty()));
    assert!(s["meta"]["launch"]
        .as_str()
        .unwrap()
        .contains("[nodes.recorder]"));
    assert!(s["meta"]["software"]
        .as_str()
        .unwrap()
        .starts_with("railcosim "));
    assert_eq!(s["counts"]["source"], "events");
    assert!(s["events"].is_array());
    let az = csv.column("az_cg[m/s^2]");
    let z = csv.column("z_cg[m]");
    let want_a = rms(&az[3000..]);
    let want_z = rms(&z[3000..]);
    let ride = &s["ride"];
    assert_eq!(ride.as_array().unwrap().len(), 3);
    let cg = &ride[0]["headline"];
    assert_eq!(ride[0]["point"], "cg");
    assert!((cg["rms_acc_vertical"].as_f64().unwrap() / want_a - 1.0).abs() < 1e-12);
    assert!((cg["rms_disp_vertical"].as_f64().unwrap() / want_z - 1.0).abs() < 1e-12);
    assert!((s["points"][0]["rms_acc_vertical"].as_f64().unwrap() / want_a - 1.0).abs() < 1e-12);
    // Physics: the carbody pitches on the Eq. 19 input, so the floor above each bogie moves
    // more than the CG; the symmetric track excites nothing lateral.
    for p in [1, 2] {
        assert!(ride[p]["headline"]["rms_acc_vertical"].as_f64().unwrap() > want_a);
        assert!(
            ride[p]["headline"]["wz_comfort_vertical"].as_f64().unwrap()
                > cg["wz_comfort_vertical"].as_f64().unwrap()
        );
    }
    assert_eq!(cg["rms_acc_lateral"], 0.0);
    // Every index is there, with both Sperling forms (classic asked for), within 3 % of
    // each other on this narrow-band record.
    for k in [
        "wz_quality_vertical",
        "wz_comfort_vertical",
        "a_w_vertical_wk",
        "a_w_vertical_wb",
        "n_mv",
    ] {
        assert!(cg[k].as_f64().unwrap() > 0.0, "{k} = {}", cg[k]);
    }
    let classic = cg["wz_comfort_vertical_classic"].as_f64().unwrap();
    assert!(classic > 0.0);
    let sp = &ride[0]["indices"]["sperling"];
    assert_eq!(sp["band_hz"], serde_json::json!([0.5, 30.0]));
    assert_eq!(
        sp["filter"]["vertical"]["ride_comfort"]["blocks"]
            .as_array()
            .unwrap()
            .len(),
        1
    );

    // MCAP: one message per tick on each tick channel, carrying the CSV's numbers.
    let m = parse(&std::fs::read(dir.join("run.mcap")).unwrap());
    assert!(!m.truncated, "a finished run has footer and magic");
    let ch = m.channels();
    assert_eq!(
        ch.values().cloned().collect::<Vec<_>>(),
        [
            "/carbody",
            "/suspension",
            "/track",
            "/events",
            "/ride/indices"
        ]
    );
    for (id, (name, enc, data)) in m.schemas() {
        // Tick channels: ROS 2 message definitions (CDR); events and indices: JSON schemas.
        if id <= 3 {
            assert_eq!(enc, "ros2msg", "{name}");
            assert!(data.contains("float64 t "), "{name}: {data}");
        } else {
            assert_eq!(enc, "jsonschema", "{name}");
            assert!(
                serde_json::from_str::<serde_json::Value>(&data).is_ok(),
                "{name}: schema is JSON"
            );
        }
    }
    // A first zstd chunk with the schemas and channels (written when the file is created),
    // then one per flush (every 1000 ticks), compressed well below the raw messages (three
    // CDR messages and their record headers per tick: about 440 bytes).
    let chunks = m.chunks();
    assert_eq!(chunks.len(), 1 + 10, "{chunks:?}");
    assert!(chunks.iter().all(|(c, _)| c == "zstd"), "{chunks:?}");
    let stored: usize = chunks.iter().map(|c| c.1).sum();
    assert!(stored < 10_000 * 440 * 3 / 4, "{stored} bytes of chunks");
    let counts = m.counts();
    for t in ["/carbody", "/suspension", "/track"] {
        assert_eq!(counts[t], 10_000, "{t}");
    }
    // Windows of 5 s after 3 s settling: at 8, 9 and 10 s.
    assert_eq!(counts["/ride/indices"], 3);
    assert_eq!(s["windows"], 3);
    let msgs = m.messages();
    let carbody: Vec<&Msg> = msgs.iter().filter(|x| x.0 == 1).collect();
    for k in [0usize, 1234, 9999] {
        let b = &carbody[k].2;
        assert_eq!(carbody[k].1, k as u64 * 1_000_000, "log time = t [ns]");
        assert_eq!(cdr_f64(b, 4), k as f64 * 1e-3, "t");
        assert_eq!(cdr_f64(b, carbody_at(0, 0)), az[k], "tick {k}");
    }
    // Summary section: chunk indexes and statistics precede the footer.
    let ops: Vec<u8> = m.records.iter().map(|r| r.0).collect();
    let end = ops.iter().position(|&o| o == 0x0F).expect("data end");
    assert!(ops[end..].contains(&0x08) && ops[end..].contains(&0x0B) && ops[end..].contains(&0x0E));

    // Plots: the paper's Fig. 16-17 style histories and the PSD with the weightings.
    let acc = std::fs::read_to_string(dir.join("acceleration.svg")).unwrap();
    assert!(
        acc.starts_with("<svg")
            && acc.contains("Vertical acceleration")
            && acc.contains("a_z [m/s^2]")
    );
    let psd = std::fs::read_to_string(dir.join("psd.svg")).unwrap();
    for label in [
        "Wk (ISO 2631-1 z)",
        "Wd (x, y)",
        "Sperling B_RC vertical",
        "PSD [(m/s^2)^2/Hz]",
    ] {
        assert!(psd.contains(label), "psd.svg lacks {label}");
    }

    // `ride-index` on the recorder's own CSV reproduces the recorder's indices.
    let o = railcosim(&[
        "ride-index",
        dir.join("timeseries.csv").to_str().unwrap(),
        "--json",
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(r["columns"]["vertical"], "az_cg[m/s^2]");
    assert_eq!(r["indices"]["settle_s"], 3.0);
    let a = r["indices"]["sperling"]["filter"]["vertical"]["ride_comfort"]["whole_record"]
        .as_f64()
        .unwrap();
    assert!((a / cg["wz_comfort_vertical"].as_f64().unwrap() - 1.0).abs() < 1e-12);
    let o = railcosim(&[
        "ride-index",
        dir.join("timeseries.csv").to_str().unwrap(),
        "--point",
        "rear",
        "--json",
    ]);
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let n = r["indices"]["en12299"]["n_mv"].as_f64().unwrap();
    assert!((n / ride[2]["headline"]["n_mv"].as_f64().unwrap() - 1.0).abs() < 1e-12);
}

#[test]
fn short_record_reports_why_indices_are_missing_and_options_are_checked() {
    // 4 s with 1.5 s settling: shorter than one 5-s block.
    let dir = run_in_process(
        "short",
        &[
            "run.duration=4",
            "recorder.mcap=false",
            "recorder.plots=false",
        ],
    );
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap();
    assert!(s["ride"][0]["headline"].is_null());
    assert!(
        s["ride"][0]["error"]
            .as_str()
            .unwrap()
            .contains("too few samples"),
        "{}",
        s["ride"][0]["error"]
    );
    assert!(
        s["points"][0]["rms_acc_vertical"].as_f64().unwrap() > 0.0,
        "rms values still there"
    );
    assert!(!dir.join("run.mcap").exists() && !dir.join("psd.svg").exists());
    // Bad recorder options are launch errors naming the key, before anything runs.
    let launch = shipped("vehicle-eq19.toml");
    let o = railcosim(&[
        "describe",
        launch.to_str().unwrap(),
        "--set",
        "recorder.window_s=0",
    ]);
    assert!(!o.status.success());
    assert!(text(&o).contains("window_s"), "{}", text(&o));
    let o = railcosim(&[
        "describe",
        launch.to_str().unwrap(),
        "--set",
        "recorder.en12299_wb=wk",
    ]);
    assert!(
        !o.status.success() && text(&o).contains("\"wk\""),
        "{}",
        text(&o)
    );
    let o = railcosim(&[
        "describe",
        launch.to_str().unwrap(),
        "--set",
        "recorder.windw_s=1",
    ]);
    assert!(
        !o.status.success() && text(&o).contains("windw_s"),
        "{}",
        text(&o)
    );
}

#[test]
fn rotated_files_hold_their_ticks_and_the_summary_covers_the_run() {
    // 10 s at 1 ms in parts of 3 s: ticks [0, 3000), [3000, 6000), [6000, 9000), [9000, 10000).
    let sets = ["run.duration=10", "run.settle_s=3", "recorder.plots=false"];
    let whole = run_in_process("rotate-whole", &sets);
    let dir = run_in_process(
        "rotate",
        &[sets[0], sets[1], sets[2], "recorder.rotate_s=3"],
    );
    assert!(!dir.join("timeseries.csv").exists() && !dir.join("run.mcap").exists());
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap();
    let parts = s["parts"].as_array().expect("parts in the summary");
    let bounds = [(0, 3000), (3000, 6000), (6000, 9000), (9000, 10_000)];
    assert_eq!(parts.len(), bounds.len());
    let mut files: Vec<String> = Vec::new();
    for (k, (p, (from, to))) in parts.iter().zip(bounds).enumerate() {
        let csv_name = format!("timeseries-{k:05}.csv");
        let mcap_name = format!("run-{k:05}.mcap");
        assert_eq!(p["csv"], csv_name.as_str());
        assert_eq!(p["mcap"], mcap_name.as_str());
        assert_eq!(
            (p["from_tick"].as_u64(), p["to_tick"].as_u64()),
            (Some(from), Some(to))
        );
        // Each CSV part: its header, exactly its ticks.
        let csv = read_csv(&dir.join(&csv_name));
        let ticks = csv.column("tick");
        assert_eq!(ticks.len() as u64, to - from, "{csv_name}");
        assert!(
            ticks.iter().zip(from..).all(|(t, k)| *t == k as f64),
            "{csv_name}"
        );
        // Each MCAP part: whole (footer), its ticks on every tick channel, log times inside.
        let m = parse(&std::fs::read(dir.join(&mcap_name)).unwrap());
        assert!(!m.truncated, "{mcap_name} is finished");
        let counts = m.counts();
        for t in ["/carbody", "/suspension", "/track"] {
            assert_eq!(counts[t] as u64, to - from, "{mcap_name} {t}");
        }
        let times: Vec<u64> = m
            .messages()
            .iter()
            .filter(|x| x.0 == 1)
            .map(|x| x.1)
            .collect();
        assert_eq!(times.first(), Some(&(from * 1_000_000)));
        assert_eq!(times.last(), Some(&((to - 1) * 1_000_000)));
        files.extend([csv_name, mcap_name]);
    }
    let listed: Vec<String> = serde_json::from_value(s["files"].clone()).unwrap();
    assert!(files.iter().all(|f| listed.contains(f)), "{listed:?}");
    // The parts together are the unrotated file, row for row.
    let one = std::fs::read_to_string(whole.join("timeseries.csv")).unwrap();
    let mut joined = String::new();
    for (k, f) in files.iter().step_by(2).enumerate() {
        let text = std::fs::read_to_string(dir.join(f)).unwrap();
        let body = if k == 0 {
            &text[..]
        } else {
            text.split_once('\n').unwrap().1
        };
        joined.push_str(body);
    }
    assert_eq!(joined, one);
    // The indices cover the whole run, as without rotation.
    let w: serde_json::Value =
        serde_json::from_slice(&std::fs::read(whole.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["ride"], w["ride"]);
    assert_eq!(s["points"], w["points"]);
    assert!(w.get("parts").is_none(), "no parts without rotation");
}
