//! `ride_index_csv`: the success path, column selection, and every error case.

mod common;

use std::fmt::Write as _;
use std::path::PathBuf;

use common::tone;
use railcosim_ride::csv::{read_acceleration_csv, FsSource};
use railcosim_ride::{
    ride_index_csv, ColumnSpec, CsvOptions, RideConfig, RideError, RideIndices, SignalSet,
};

/// A CSV in a folder of its own (one per call, so tests running in parallel never share
/// one), removed with the folder on drop.
struct TempCsv {
    path: PathBuf,
    _dir: tempfile::TempDir,
}

impl AsRef<std::path::Path> for TempCsv {
    fn as_ref(&self) -> &std::path::Path {
        &self.path
    }
}

fn temp_file(name: &str, contents: &str) -> TempCsv {
    let dir = tempfile::Builder::new()
        .prefix("railcosim-ride-tests-")
        .tempdir()
        .expect("temp dir");
    let path = dir.path().join(name);
    std::fs::write(&path, contents).expect("write");
    TempCsv { path, _dir: dir }
}

/// A CSV `t,az_cg,ay_cg,note` at `fs` for `secs` seconds; `edit(row, line)` may alter lines.
fn make_csv(fs: f64, secs: f64, edit: impl Fn(usize, String) -> Option<String>) -> String {
    let n = (fs * secs) as usize;
    let z = tone(0.2, 4.0, fs, n);
    let y = tone(0.1, 1.0, fs, n);
    let mut s = String::from("t,az_cg,ay_cg,note\n");
    for k in 0..n {
        let line = format!("{:.6},{:.9},{:.9},x{}", k as f64 / fs, z[k], y[k], k % 3);
        if let Some(l) = edit(k, line) {
            let _ = writeln!(s, "{l}");
        }
    }
    s
}

fn opts_settle(settle_s: f64) -> CsvOptions {
    CsvOptions {
        settle_s,
        ..CsvOptions::default()
    }
}

#[test]
fn success_auto_columns_and_fs_from_time() {
    let fs = 1000.0;
    let p = temp_file("ok.csv", &make_csv(fs, 12.0, |_, l| Some(l)));
    let rep = ride_index_csv(&p, &opts_settle(5.0)).expect("report");
    assert_eq!(rep.data_rows, 12_000);
    assert_eq!(rep.fs_source, FsSource::TimeColumn);
    assert!((rep.fs_hz - fs).abs() < 1e-6, "{}", rep.fs_hz);
    assert_eq!(rep.columns.vertical, "az_cg");
    assert_eq!(rep.columns.lateral, "ay_cg");
    assert_eq!(rep.columns.time.as_deref(), Some("t"));
    assert_eq!(rep.columns.longitudinal, None);
    // Same numbers as a direct computation on the generated signals.
    let n = 12_000;
    let z: Vec<f64> = tone(0.2, 4.0, fs, n)
        .iter()
        .map(|v| format!("{v:.9}").parse().unwrap_or(f64::NAN))
        .collect();
    let y: Vec<f64> = tone(0.1, 1.0, fs, n)
        .iter()
        .map(|v| format!("{v:.9}").parse().unwrap_or(f64::NAN))
        .collect();
    let direct = RideIndices::compute(
        &SignalSet::new(&z, &y, rep.fs_hz, 5.0),
        &RideConfig::default(),
    )
    .expect("direct");
    assert_eq!(rep.indices, direct);
    // 7 s analysed: one 5-s block, 7 s whole record; vertical RC of 0.2@4 Hz = (20·B)^0.3.
    let wz = rep
        .indices
        .sperling
        .filter
        .vertical
        .ride_comfort
        .whole_record;
    let expected = railcosim_ride::sperling::wz_filter_tone(
        railcosim_ride::SperlingIndex::RideComfort,
        railcosim_ride::Direction::Vertical,
        0.2,
        4.0,
    );
    assert!(
        (wz - expected).abs() / expected < 1e-4,
        "{wz} vs {expected}"
    );
    let text = rep.to_string();
    for needle in [
        "ok.csv",
        "az_cg",
        "Sperling ride comfort",
        "EN 12299 N_MV",
        "ISO 2631-1",
    ] {
        assert!(text.contains(needle), "missing '{needle}' in:\n{text}");
    }
}

#[test]
fn explicit_columns_fs_override_and_other_formats() {
    // Semicolons, comment lines, unit suffixes, quoted names, a longitudinal column.
    let fs = 200.0;
    let n = 2400;
    let z = tone(0.3, 2.0, fs, n);
    let mut s =
        String::from("# exported by test\n\"time [s]\";\"acc_z [m/s^2]\";\"lat (m/s^2)\";\"ax\"\n");
    for (k, zk) in z.iter().enumerate() {
        let _ = writeln!(s, "{};{};{};0", k as f64 / fs, zk, 0.5 * zk);
    }
    let p = temp_file("semi.csv", &s);
    let rep = ride_index_csv(&p, &opts_settle(0.0)).expect("auto");
    assert_eq!(rep.columns.vertical, "acc_z [m/s^2]");
    assert_eq!(rep.columns.lateral, "lat (m/s^2)");
    assert_eq!(rep.columns.longitudinal.as_deref(), Some("ax"));
    assert!((rep.fs_hz - fs).abs() < 1e-9);
    // Bare list: vertical, lateral (swapped on purpose) and --fs: the time column is ignored.
    let opts = CsvOptions {
        fs: Some(100.0),
        columns: ColumnSpec::parse("lat (m/s^2),ACC_Z [M/S^2]").expect("spec"),
        settle_s: 0.0,
        ..CsvOptions::default()
    };
    let rep = ride_index_csv(&p, &opts).expect("explicit");
    assert_eq!(rep.fs_source, FsSource::Given);
    assert_eq!(rep.fs_hz, 100.0);
    assert_eq!(rep.columns.vertical, "lat (m/s^2)");
    assert_eq!(rep.columns.lateral, "acc_z [m/s^2]");
    assert_eq!(rep.columns.time, None);
    // Displacement roles.
    let spec: ColumnSpec = "z=acc_z [m/s^2],y=lat (m/s^2),zd=ax".parse().expect("spec");
    let d = read_acceleration_csv(&p, &spec, None, 0.01).expect("read");
    assert_eq!(d.vertical_disp.as_ref().map(Vec::len), Some(n));
    assert_eq!(d.columns.vertical_disp.as_deref(), Some("ax"));
}

#[test]
fn column_spec_syntax() {
    let s = ColumnSpec::parse("vertical=az_cg, lateral = ay_cg ,time=t_s").expect("keyed");
    assert_eq!(s.vertical.as_deref(), Some("az_cg"));
    assert_eq!(s.lateral.as_deref(), Some("ay_cg"));
    assert_eq!(s.time.as_deref(), Some("t_s"));
    let s = ColumnSpec::parse("a,b,c").expect("bare");
    assert_eq!(
        (
            s.vertical.as_deref(),
            s.lateral.as_deref(),
            s.longitudinal.as_deref()
        ),
        (Some("a"), Some("b"), Some("c"))
    );
    let s = ColumnSpec::parse("lateral=b,a").expect("mixed");
    assert_eq!(
        (s.vertical.as_deref(), s.lateral.as_deref()),
        (Some("a"), Some("b"))
    );
    for bad in [
        "vertical=a,z=b",
        "speed=a",
        "a,b,c,d",
        "vertical=",
        "a,,b",
        "x=a=b",
        "",
    ] {
        match ColumnSpec::parse(bad) {
            Err(RideError::ColumnSpec { spec, reason }) => {
                assert_eq!(spec, bad);
                assert!(!reason.is_empty());
            }
            other => panic!("'{bad}' gave {other:?}"),
        }
    }
}

#[test]
fn missing_file() {
    let dir = tempfile::tempdir().expect("temp dir");
    let p = dir.path().join("no-such-file.csv");
    match ride_index_csv(&p, &CsvOptions::default()) {
        Err(RideError::FileNotFound { path }) => assert_eq!(path, p),
        other => panic!("{other:?}"),
    }
}

#[test]
fn missing_column_names_it_and_lists_available() {
    let p = temp_file("cols.csv", &make_csv(100.0, 12.0, |_, l| Some(l)));
    let opts = CsvOptions {
        columns: ColumnSpec::parse("vertical=az_body,lateral=ay_cg").expect("spec"),
        ..CsvOptions::default()
    };
    let e = ride_index_csv(&p, &opts).expect_err("must fail");
    match &e {
        RideError::MissingColumn { column, available } => {
            assert_eq!(column, "az_body");
            assert_eq!(available, &["t", "az_cg", "ay_cg", "note"]);
        }
        other => panic!("{other:?}"),
    }
    let msg = e.to_string();
    assert!(
        msg.contains("az_body") && msg.contains("t, az_cg, ay_cg, note"),
        "{msg}"
    );
}

#[test]
fn unresolved_and_ambiguous_auto_columns() {
    let p = temp_file("unres.csv", "t,a,b\n0,1,2\n0.01,1,2\n");
    match ride_index_csv(&p, &CsvOptions::default()) {
        Err(RideError::UnresolvedColumn { role, available }) => {
            assert_eq!(role, "vertical");
            assert_eq!(available, ["t", "a", "b"]);
        }
        other => panic!("{other:?}"),
    }
    let p = temp_file("ambig.csv", "t,az_cg,az_bogie,ay\n0,1,2,3\n");
    match ride_index_csv(&p, &CsvOptions::default()) {
        Err(RideError::AmbiguousColumn { role, candidates }) => {
            assert_eq!(role, "vertical");
            assert_eq!(candidates, ["az_cg", "az_bogie"]);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn non_numeric_value_names_line_and_column() {
    // Data row k is on line k + 2 (header = line 1).
    let csv = make_csv(100.0, 12.0, |_, l| Some(l));
    // Replace the az_cg field of row 40 with "abc".
    let csv: String = csv
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if i == 41 {
                let mut f: Vec<&str> = l.split(',').collect();
                f[1] = "abc";
                f.join(",") + "\n"
            } else {
                l.to_string() + "\n"
            }
        })
        .collect();
    let p = temp_file("nonnum.csv", &csv);
    match ride_index_csv(&p, &CsvOptions::default()) {
        Err(RideError::NonNumeric {
            line,
            column,
            value,
        }) => {
            assert_eq!(
                (line, column.as_str(), value.as_str()),
                (42, "az_cg", "abc")
            );
        }
        other => panic!("{other:?}"),
    }
    // NaN is rejected as well; a non-numeric field in an unused column ("note") is fine.
    let csv = make_csv(100.0, 12.0, |k, l| {
        Some(if k == 7 { l.replace(",x", ",NaN") } else { l })
    });
    let p = temp_file("nan-unused.csv", &csv);
    assert!(ride_index_csv(&p, &CsvOptions::default()).is_ok());
    let p = temp_file("nan.csv", "t,az,ay\n0,0,0\n0.01,NaN,0\n");
    match ride_index_csv(&p, &CsvOptions::default()) {
        Err(RideError::NonNumeric {
            line: 3, column, ..
        }) => assert_eq!(column, "az"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn non_uniform_time_names_the_line() {
    // Drop data row 500: the step from row 499 (line 501) to row 501 (now on line 502) is twice
    // the mean step.
    let csv = make_csv(100.0, 12.0, |k, l| if k == 500 { None } else { Some(l) });
    let p = temp_file("gap.csv", &csv);
    match ride_index_csv(&p, &CsvOptions::default()) {
        Err(RideError::NonUniformTime {
            line,
            dt_s,
            nominal_s,
            tolerance_pct,
        }) => {
            assert_eq!(line, 502);
            assert!((dt_s - 0.02).abs() < 1e-9, "{dt_s}");
            assert!((nominal_s - 0.01).abs() < 1e-5, "{nominal_s}");
            assert_eq!(tolerance_pct, 1.0);
        }
        other => panic!("{other:?}"),
    }
    // With --fs the time column is not used, so the same file is accepted.
    let opts = CsvOptions {
        fs: Some(100.0),
        ..CsvOptions::default()
    };
    assert!(ride_index_csv(&p, &opts).is_ok());
    // Decreasing time.
    let p = temp_file("backwards.csv", "t,az,ay\n0,0,0\n0.01,0,0\n0.005,0,0\n");
    assert!(matches!(
        ride_index_csv(&p, &CsvOptions::default()),
        Err(RideError::NonUniformTime { line: 4, .. })
    ));
}

#[test]
fn too_few_samples() {
    // 8 s with the default 5 s settling leaves 3 s < one 5-s block.
    let p = temp_file("short.csv", &make_csv(100.0, 8.0, |_, l| Some(l)));
    match ride_index_csv(&p, &CsvOptions::default()) {
        Err(RideError::TooFewSamples { got, need, reason }) => {
            assert_eq!((got, need), (800, 1000));
            assert!(reason.contains("settling"), "{reason}");
        }
        other => panic!("{other:?}"),
    }
    // One data row: the sample rate cannot be derived.
    let p = temp_file("one.csv", "t,az,ay\n0,0,0\n");
    assert!(matches!(
        ride_index_csv(&p, &CsvOptions::default()),
        Err(RideError::TooFewSamples {
            got: 1,
            need: 2,
            ..
        })
    ));
}

#[test]
fn other_format_errors() {
    let p = temp_file("empty.csv", "# only a comment\n\n");
    assert!(matches!(
        ride_index_csv(&p, &CsvOptions::default()),
        Err(RideError::EmptyFile { .. })
    ));
    let p = temp_file("ragged.csv", "t,az,ay\n0,0,0\n0.01,0\n");
    assert!(matches!(
        ride_index_csv(&p, &CsvOptions::default()),
        Err(RideError::RaggedRow {
            line: 3,
            expected: 3,
            found: 2
        })
    ));
    let p = temp_file("notime.csv", "az,ay\n0,0\n0,0\n");
    match ride_index_csv(&p, &CsvOptions::default()) {
        Err(RideError::NoTimeColumn { available }) => assert_eq!(available, ["az", "ay"]),
        other => panic!("{other:?}"),
    }
    let opts = CsvOptions {
        fs: Some(-5.0),
        ..CsvOptions::default()
    };
    assert!(matches!(
        ride_index_csv(&p, &opts),
        Err(RideError::InvalidParameter { name: "fs", .. })
    ));
}

#[test]
fn header_only_file_says_no_data_rows() {
    // A header (and comments) but no sample: named as such, with or without --fs.
    let p = temp_file("header-only.csv", "# exported\nt,az_cg,ay_cg\n\n");
    for fs in [None, Some(200.0)] {
        let opts = CsvOptions {
            fs,
            ..CsvOptions::default()
        };
        let e = ride_index_csv(&p, &opts).expect_err("must fail");
        assert!(matches!(e, RideError::NoDataRows { .. }), "{e:?}");
        assert!(e.to_string().contains("no data rows"), "{e}");
    }
}

#[test]
fn quoted_delimiters_indented_comments_and_whitespace_runs() {
    // Read by the csv crate: a quoted field may hold the delimiter; an indented comment and a
    // line of spaces are skipped; a file without , ; or tab splits on runs of whitespace.
    let (fs, n) = (100.0, 1000);
    let z = tone(0.2, 4.0, fs, n);
    let mut quoted = String::from("t,az_cg,ay_cg,\"note, with comma\"\n   # indented\n   \n\n");
    let mut spaced = String::from("  t    az_cg   ay_cg\n");
    for (k, zk) in z.iter().enumerate() {
        let t = k as f64 / fs;
        let _ = writeln!(quoted, "{t},{zk},{},\"a, b\"", 0.5 * zk);
        let _ = writeln!(spaced, "   {t}   {zk}  {}", 0.5 * zk);
    }
    for (name, text) in [("quoted.csv", &quoted), ("spaced.txt", &spaced)] {
        let p = temp_file(name, text);
        let d = read_acceleration_csv(&p, &ColumnSpec::default(), None, 0.01).expect(name);
        assert_eq!(d.vertical, z, "{name}");
        assert!((d.fs_hz - fs).abs() < 1e-9, "{name}");
    }
    // Line numbers still count the comment and blank lines: the bad field is on line 7.
    let bad = quoted.replacen("0.02,", "0.02,zz", 1);
    let p = temp_file("bad.csv", &bad);
    match read_acceleration_csv(&p, &ColumnSpec::default(), None, 0.01) {
        Err(RideError::NonNumeric { line, column, .. }) => {
            assert_eq!((line, column.as_str()), (7, "az_cg"))
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_large_file_read_in_parts_gives_the_rows_and_lines_of_one_read() {
    // 120 s at 1 kHz is about 5 MB, read in one part per core; a comment on line 12 shifts
    // every later line by one.
    let comment = |k: usize, l: String| if k == 10 { format!("# note\n{l}") } else { l };
    let csv = make_csv(1000.0, 120.0, |k, l| Some(comment(k, l)));
    let parts = temp_file("large.csv", &csv);
    // A quote anywhere makes the file one part (a quoted field may hold a line break).
    let one = temp_file("large-one.csv", &csv.replacen("note", "\"note\"", 1));
    let read = |p: &TempCsv| read_acceleration_csv(p, &ColumnSpec::default(), None, 0.01);
    let (a, b) = (read(&parts).expect("parts"), read(&one).expect("one part"));
    assert_eq!(a.vertical.len(), 120_000);
    assert_eq!((a.vertical, a.lateral), (b.vertical, b.lateral));
    assert_eq!(a.fs_hz, b.fs_hz);

    // Row 100 000 (line 100 003) late in the file, not a number.
    let bad = make_csv(1000.0, 120.0, |k, l| {
        Some(comment(
            k,
            if k == 100_000 {
                l.replacen(',', ",abc", 1)
            } else {
                l
            },
        ))
    });
    match read(&temp_file("large-bad.csv", &bad)) {
        Err(RideError::NonNumeric { line, column, .. }) => {
            assert_eq!((line, column.as_str()), (100_003, "az_cg"))
        }
        other => panic!("{other:?}"),
    }
    // Row 90 000 dropped: the step ending on line 90 003 is twice the mean.
    let gap = make_csv(1000.0, 120.0, |k, l| (k != 90_000).then(|| comment(k, l)));
    match read(&temp_file("large-gap.csv", &gap)) {
        Err(RideError::NonUniformTime { line, .. }) => assert_eq!(line, 90_003),
        other => panic!("{other:?}"),
    }
}

#[test]
fn crlf_and_lone_cr_line_ends_in_a_large_file_read_as_lf() {
    // The csv crate ends a line at `\n`, `\r\n` or a lone `\r`; so does the reader of files
    // without quotes, in parts. A lone `\r` file has more rows than `\n`s.
    let comment = |k: usize, l: String| if k == 10 { format!("# note\n{l}") } else { l };
    let lf = make_csv(1000.0, 120.0, |k, l| Some(comment(k, l)));
    let read = |name: &str, text: &str| {
        read_acceleration_csv(temp_file(name, text), &ColumnSpec::default(), None, 0.01)
    };
    let want = read("lf.csv", &lf).expect("lf");
    assert_eq!(want.vertical.len(), 120_000);
    for (name, end) in [("crlf.csv", "\r\n"), ("cr.csv", "\r")] {
        let got = read(name, &lf.replace('\n', end)).expect(name);
        assert_eq!(
            (&got.vertical, &got.lateral, got.fs_hz),
            (&want.vertical, &want.lateral, want.fs_hz),
            "{name}"
        );
    }
    // A bad number late in a CRLF file: its line and column (row 100 000 is on line 100 003).
    let bad = lf
        .lines()
        .enumerate()
        .map(|(i, l)| match i {
            100_002 => l.replacen(',', ",1.2.3", 1) + "\r\n",
            _ => l.to_string() + "\r\n",
        })
        .collect::<String>();
    match read("crlf-bad.csv", &bad) {
        Err(RideError::NonNumeric {
            line,
            column,
            value,
        }) => assert_eq!(
            (line, column.as_str()),
            (100_003, "az_cg"),
            "value {value:?}"
        ),
        other => panic!("{other:?}"),
    }
}

#[test]
fn number_fields_take_the_syntax_of_rust_f64_parsing() {
    // Accepted as `str::parse::<f64>` accepts them, to the same value; spaces around a
    // field are dropped.
    for field in [
        "+1.5", "-2", "1e-3", "1E+2", ".5", "5.", " 2.25 ", "0.1", "-0",
    ] {
        let text = format!("t,az,ay\n0,{field},0\n0.01,0,0\n");
        let d = read_acceleration_csv(
            temp_file("num.csv", &text),
            &ColumnSpec::default(),
            None,
            0.01,
        )
        .expect(field);
        let want: f64 = field.trim().parse().expect(field);
        assert_eq!(d.vertical[0].to_bits(), want.to_bits(), "{field:?}");
    }
    // Rejected, naming the line and the column: not numbers, or not finite.
    for field in [
        "1.2.3",
        "--1",
        "1e",
        "0x10",
        "abc",
        "",
        "1 2",
        "inf",
        "-infinity",
        "NaN",
        "1e999",
    ] {
        let text = format!("t,az,ay\n0,0,0\n0.01,{field},0\n");
        match read_acceleration_csv(
            temp_file("bad.csv", &text),
            &ColumnSpec::default(),
            None,
            0.01,
        ) {
            Err(RideError::NonNumeric {
                line,
                column,
                value,
            }) => assert_eq!(
                (line, column.as_str(), value.as_str()),
                (3, "az", field.trim()),
                "{field:?}"
            ),
            other => panic!("{field:?}: {other:?}"),
        }
    }
}
