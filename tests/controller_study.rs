//! `railcosim study controllers` on a reduced study (two laws, one speed, a few seconds):
//! the ranking and tables are byte-identical in-process and as processes, the ranking is
//! ordered by the mean PRI it prints, and bad input is a clear error.

mod common;
use common::*;

fn study(out: &std::path::Path, in_process: bool) -> serde_json::Value {
    let mut args = vec![
        "study",
        "controllers",
        "--tracks",
        "eq19",
        "--laws",
        "sa-c,sa-low",
        "--speeds",
        "120",
        "--duration",
        "4",
        "--settle",
        "2",
        "--json",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ];
    if in_process {
        args.push("--in-process");
    }
    let o = railcosim(&args);
    assert!(o.status.success(), "study failed: {}", text(&o));
    serde_json::from_slice(&o.stdout).expect("study JSON")
}

#[test]
fn ranking_is_identical_in_process_and_as_processes() {
    let dir = scratch("controllers");
    let (a, b) = (dir.join("procs"), dir.join("inproc"));
    let ja = study(&a, false);
    let jb = study(&b, true);
    assert_eq!(ja["transport"], "processes");
    assert_eq!(jb["transport"], "in-process");
    for f in ["ranking.md", "controllers.csv"] {
        let (x, y) = (
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
        );
        assert!(x == y, "{f} differs between the modes");
    }
    assert_eq!(ja["ranking"], jb["ranking"]);
    assert!(b.join("controllers-eq19.svg").exists());
    assert_eq!(jb["failed"], 0);
    // Two laws ranked, best mean PRI first, each over the three points of one speed.
    let r = jb["ranking"].as_array().unwrap();
    assert_eq!(r.len(), 2);
    let pri = |i: usize| r[i]["mean_pri_acc"].as_f64().unwrap();
    assert!(pri(0) >= pri(1), "{r:?}");
    assert_eq!(r[0]["cells"], 3);
    // The damper peaks are there and physical: some stroke and force, a command in [0, 1]
    // changing by at most 1 per tick.
    for res in jb["results"].as_array().unwrap() {
        let d = &res["damper"];
        assert!(d["stroke_m"].as_f64().unwrap() > 0.0, "{res}");
        assert!(d["force_n"].as_f64().unwrap() > 0.0, "{res}");
        assert!(d["command_rate_per_s"].as_f64().unwrap() <= 1000.0 + 1e-6);
    }
    // No per-tick files are left behind.
    assert!(!b.join("eq19/120kmh/sa-c/timeseries.csv").exists());
    assert!(b.join("eq19/120kmh/sa-c/summary.json").exists());
}

#[test]
fn bad_input_is_a_clear_error() {
    let cases: [(&[&str], &str); 4] = [
        (
            &["study", "controllers", "--laws", "magic", "--in-process"],
            "unknown law \"magic\"",
        ),
        (
            &["study", "controllers", "--speeds=", "--in-process"],
            "--speeds",
        ),
        (
            &["study", "controllers", "--speeds=-60", "--in-process"],
            "--speeds",
        ),
        (
            &["study", "controllers", "--case", "A:", "--in-process"],
            "--laws, not --case",
        ),
    ];
    for (args, want) in cases {
        let o = railcosim(args);
        assert!(!o.status.success(), "{args:?} succeeded");
        let t = text(&o);
        assert!(t.contains(want), "{args:?}: {t}");
    }
}
