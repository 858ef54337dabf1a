//! `railcosim ride-index` on acceleration CSVs: the spec's test vectors through the whole
//! command (file, columns, time base, JSON), and clear errors for bad files.

mod common;
use common::*;
use std::f64::consts::PI;
use std::path::PathBuf;

/// Writes `t,az,ay` rows at `fs` for `secs` seconds.
fn tone_csv(
    name: &str,
    fs: f64,
    secs: f64,
    az: impl Fn(f64) -> f64,
    ay: impl Fn(f64) -> f64,
) -> PathBuf {
    let path = scratch(name).join("accel.csv");
    let n = (fs * secs).round() as usize;
    let mut s = String::from("# synthetic test record\nt,az,ay\n");
    for k in 0..n {
        let t = k as f64 / fs;
        s.push_str(&format!("{t},{},{}\n", az(t), ay(t)));
    }
    std::fs::write(&path, s).unwrap();
    path
}

fn json_of(args: &[&str]) -> serde_json::Value {
    let o = railcosim(args);
    assert!(o.status.success(), "ride-index failed: {}", text(&o));
    serde_json::from_slice(&o.stdout).expect("JSON output")
}

fn wz(v: &serde_json::Value, form: &str, dir: &str, index: &str) -> f64 {
    v["indices"]["sperling"][form][dir][index]["whole_record"]
        .as_f64()
        .unwrap()
}

fn close(got: f64, want: f64, rel: f64, what: &str) {
    assert!(
        (got / want - 1.0).abs() < rel,
        "{what}: got {got}, want {want} (within {} %)",
        rel * 100.0
    );
}

#[test]
fn single_and_two_tone_vectors_of_spec_section_3() {
    let sine = |a: f64, f: f64| move |t: f64| a * (2.0 * PI * f * t).sin();
    // docs/ride-indices.md §3.1 (0.1 % as the issue asks): filter and classic forms, vertical RC at 1 Hz,
    // lateral RC at 5 Hz, RQ at 1 Hz; 65 s at 1 kHz with 5 s settling, integer cycles.
    let p = tone_csv("ri-single", 1000.0, 65.0, sine(0.1, 1.0), sine(0.1, 5.0));
    let f = p.to_str().unwrap();
    let v = json_of(&["ride-index", f, "--classic", "--json"]);
    assert_eq!(v["fs_source"], "TimeColumn");
    close(
        v["fs_hz"].as_f64().unwrap(),
        1000.0,
        1e-9,
        "fs from the time column",
    );
    close(
        wz(&v, "filter", "vertical", "ride_comfort"),
        1.6100,
        1e-3,
        "RC vertical filter 0.1@1",
    );
    close(
        wz(&v, "classic", "vertical", "ride_comfort"),
        1.5977,
        1e-3,
        "RC vertical classic 0.1@1",
    );
    close(
        wz(&v, "classic", "vertical", "ride_quality"),
        1.7878,
        1e-3,
        "RQ classic 0.1@1",
    );
    close(
        wz(&v, "filter", "vertical", "ride_quality"),
        1.8378,
        1e-3,
        "RQ filter 0.1@1",
    );
    close(
        wz(&v, "filter", "lateral", "ride_comfort"),
        2.0048,
        1e-3,
        "RC lateral filter 0.1@5",
    );
    close(
        wz(&v, "classic", "lateral", "ride_comfort"),
        2.0536,
        1e-3,
        "RC lateral classic 0.1@5",
    );
    // ISO 2631-1: Wd at 5 Hz, 0.1 m/s^2 peak: 0.1 * 0.4091 / sqrt 2.
    close(
        v["indices"]["iso2631"]["lateral_wd"]["a_w_rms"]
            .as_f64()
            .unwrap(),
        0.1 * 0.4091 / 2f64.sqrt(),
        1e-3,
        "a_w Wd 5 Hz",
    );
    close(
        v["indices"]["rms"]["vertical_acc"].as_f64().unwrap(),
        0.1 / 2f64.sqrt(),
        1e-6,
        "rms",
    );

    // Two tones on z: 0.1 @ 1 Hz + 0.1 @ 5 Hz, energy total 1.96396 (filter form).
    let p = tone_csv(
        "ri-two",
        1000.0,
        65.0,
        |t| sine(0.1, 1.0)(t) + sine(0.1, 5.0)(t),
        |_| 0.0,
    );
    let v = json_of(&["ride-index", p.to_str().unwrap(), "--json"]);
    close(
        wz(&v, "filter", "vertical", "ride_comfort"),
        1.96396,
        1e-3,
        "two-tone energy total",
    );
    // The human table names the indices.
    let o = railcosim(&["ride-index", p.to_str().unwrap()]);
    let t = text(&o);
    assert!(
        o.status.success() && t.contains("Sperling ride comfort Wz") && t.contains("EN 12299 N_MV"),
        "{t}"
    );
}

#[test]
fn n_mv_vector_with_both_wb_sets() {
    // docs/ride-indices.md §3.3: y 0.1 @ 1 Hz, z 0.2 @ 4 Hz, 5 min at 200 Hz: N_MV 0.8187 (EN Wb), 0.8679
    // (ISO Wb). Explicit columns and --fs (time column ignored).
    let path = scratch("ri-nmv").join("floor.csv");
    let fs = 200.0;
    let mut s = String::from("time;lat;vert\n");
    for k in 0..(305.0 * fs) as usize {
        let t = k as f64 / fs;
        s.push_str(&format!(
            "{t};{};{}\n",
            0.1 * (2.0 * PI * t).sin(),
            0.2 * (8.0 * PI * t).sin()
        ));
    }
    std::fs::write(&path, s).unwrap();
    let f = path.to_str().unwrap();
    let cols = "vertical=vert,lateral=lat";
    let en = json_of(&[
        "ride-index",
        f,
        "--columns",
        cols,
        "--fs",
        "200",
        "--weighting",
        "fft",
        "--json",
    ]);
    assert_eq!(en["fs_source"], "Given");
    close(
        en["indices"]["en12299"]["n_mv"].as_f64().unwrap(),
        0.8187,
        2e-3,
        "N_MV, EN Wb",
    );
    assert_eq!(en["indices"]["en12299"]["full_section"], true);
    let iso = json_of(&[
        "ride-index",
        f,
        "--columns",
        cols,
        "--fs",
        "200",
        "--en12299-wb",
        "iso8041",
        "--weighting",
        "fft",
        "--json",
    ]);
    close(
        iso["indices"]["en12299"]["n_mv"].as_f64().unwrap(),
        0.8679,
        2e-3,
        "N_MV, ISO Wb",
    );
}

fn fails_with(args: &[&str], needles: &[&str]) {
    let o = railcosim(args);
    let t = text(&o);
    assert!(!o.status.success(), "should fail: {args:?}");
    for n in needles {
        assert!(t.contains(n), "error does not say {n:?}: {t}");
    }
    assert!(!t.contains("panicked"), "{t}");
}

#[test]
fn bad_files_get_clear_errors() {
    let dir = scratch("ri-bad");
    let w = |name: &str, body: &str| {
        let p = dir.join(name);
        std::fs::write(&p, body).unwrap();
        p.display().to_string()
    };
    let rows = |edit: &dyn Fn(usize, f64) -> String| -> String {
        let mut s = String::from("t,az,ay\n");
        for k in 0..8000 {
            s.push_str(&edit(k, k as f64 * 1e-3));
        }
        s
    };
    let good = |k: usize, t: f64| format!("{t},{},0\n", (k as f64 * 0.01).sin());
    let missing = w("missing.csv", &rows(&good));
    fails_with(
        &[
            "ride-index",
            &missing,
            "--columns",
            "vertical=acc_z,lateral=ay",
        ],
        &["'acc_z' not found", "t, az, ay"],
    );
    let text_cell = w(
        "text.csv",
        &rows(&|k, t| {
            if k == 4321 {
                format!("{t},oops,0\n")
            } else {
                good(k, t)
            }
        }),
    );
    fails_with(
        &["ride-index", &text_cell],
        &["line 4323", "'az'", "'oops'"],
    );
    let jump = w(
        "jump.csv",
        &rows(&|k, t| good(k, if k >= 5000 { t + 0.01 } else { t })),
    );
    fails_with(&["ride-index", &jump], &["line 5002", "non-uniform"]);
    let short = w("short.csv", "t,az,ay\n0,1,0\n0.001,1,0\n");
    fails_with(&["ride-index", &short], &["too few samples"]);
    fails_with(
        &["ride-index", &dir.join("nope.csv").display().to_string()],
        &["not found"],
    );
    fails_with(
        &["ride-index", &missing, "--en12299-wb", "wk"],
        &["--en12299-wb", "\"wk\""],
    );
}
