//! `railcosim study paper` on a reduced study (one speed, short records, stand-in cases):
//! the process and the in-process runs give byte-identical tables, PRI follows from the
//! tabulated values, a case that cannot be built is reported as failed while the study
//! goes on, and the outputs (Markdown, CSV, JSON, SVG, one run folder per case) are there.

mod common;
use common::*;

/// PSS as shipped; an MR damper at a constant 0.25 A (0.0833 of 3 A, the paper's Sa-L
/// current) standing in for Sa-L; a strategy that does not exist.
const CASES: [&str; 3] = [
    "PSS:",
    "MR-0.25A:damper.model=mr;controller.command=0.0833",
    "Broken:controller.strategy=no-such-law",
];

fn study(out: &std::path::Path, in_process: bool, extra: &[&str]) -> serde_json::Value {
    let mut args = vec![
        "study",
        "paper",
        "--track",
        "eq19",
        "--speeds",
        "120",
        "--duration",
        "7",
        "--settle",
        "2",
        "--json",
        "--quiet",
    ];
    for c in CASES {
        args.extend(["--case", c]);
    }
    args.extend(["--out", out.to_str().unwrap()]);
    if in_process {
        args.push("--in-process");
    }
    args.extend(extra.iter().copied());
    let o = railcosim(&args);
    assert!(o.status.success(), "study failed: {}", text(&o));
    serde_json::from_slice(&o.stdout).expect("study JSON")
}

fn num(cell: &str) -> f64 {
    cell.trim()
        .parse()
        .unwrap_or_else(|_| panic!("not a number: {cell:?}"))
}

#[test]
fn processes_and_in_process_give_identical_tables() {
    let dir = scratch("study");
    let (a, b) = (dir.join("procs"), dir.join("inproc"));
    let ja = study(&a, false, &[]);
    let jb = study(&b, true, &["--keep-timeseries"]);
    assert_eq!(ja["transport"], "processes");
    assert_eq!(jb["transport"], "in-process");
    for f in ["tables.md", "tables.csv"] {
        let (x, y) = (
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
        );
        assert!(x == y, "{f} differs between the modes");
    }
    for f in [
        "study.json",
        "study-eq19.svg",
        "eq19/120kmh/PSS/timeseries.csv",
        "eq19/120kmh/MR-0.25A/summary.json",
    ] {
        assert!(b.join(f).exists(), "{f} missing");
    }
    // Without --keep-timeseries a case keeps its summary and plots and no per-tick file;
    // with it, the recorder's per-tick files as the launch file has them.
    let case = a.join("eq19/120kmh/PSS");
    for f in [
        "summary.json",
        "acceleration.svg",
        "displacement.svg",
        "psd.svg",
    ] {
        assert!(
            case.join(f).exists(),
            "{f} missing without --keep-timeseries"
        );
    }
    for f in ["timeseries.csv", "run.mcap"] {
        assert!(!case.join(f).exists(), "{f} kept without --keep-timeseries");
        assert!(b.join("eq19/120kmh/PSS").join(f).exists(), "{f} not kept");
    }
    // The plots' thinned data stay too: the study's Figs. 16-17 are drawn from them.
    assert!(case.join("acceleration.csv").exists() && case.join("psd.csv").exists());
    assert_eq!(ja["keep_timeseries"], false);
    assert_eq!(jb["keep_timeseries"], true);
    assert_eq!(jb["failed"], 1);
    let results = jb["results"].as_array().unwrap();
    assert_eq!(results.len(), 3);
    let broken = results.iter().find(|r| r["case"] == "Broken").unwrap();
    assert!(
        broken["error"].as_str().unwrap().contains("no-such-law"),
        "{broken}"
    );

    // Table 4 row at 120 km/h: | 120 | PSS | MR | failed | PRI MR | PRI Broken |
    let md = std::fs::read_to_string(b.join("tables.md")).unwrap();
    assert!(
        md.contains("record analysed") && md.contains("settling time 2 s"),
        "settings documented"
    );
    let t4 = md.split("### Table 4").nth(1).unwrap();
    let row: Vec<&str> = t4
        .lines()
        .find(|l| l.starts_with("| 120 |"))
        .unwrap()
        .split('|')
        .collect();
    let (pss, mr) = (num(row[2]), num(row[3]));
    assert_eq!(row[4].trim(), "failed");
    let pri = num(row[5]);
    assert!(
        (pri - (pss - mr) / pss * 100.0).abs() < 0.01 + 100.0 * 5e-5 / pss,
        "PRI {pri} from {pss} and {mr}"
    );
    assert_eq!(row[6].trim(), "-");
    // The stand-in really ran the MR damper: a different response from the passive one.
    assert!(
        (pss - mr).abs() > 1e-4,
        "MR case identical to PSS: {pss} vs {mr}"
    );
    // The tables hold every paper quantity plus ISO 2631 and N_MV; the symmetric Eq. 19
    // track excites nothing lateral, so no lateral tables.
    for t in [
        "Table 5: rms vertical displacement",
        "Table 6: ride quality",
        "Table 7: ride comfort",
        "ISO 2631-1 weighted rms a_w, vertical (Wk)",
        "EN 12299 mean comfort N_MV",
    ] {
        assert!(md.contains(t), "no table {t}");
    }
    assert!(!md.contains("lateral acceleration"));
    assert!(md.contains("Failed runs on eq19") && md.contains("120 km/h, Broken"));

    // CSV: the same numbers as the JSON results, at full precision.
    let csv = std::fs::read_to_string(b.join("tables.csv")).unwrap();
    let line = csv
        .lines()
        .find(|l| l.starts_with("eq19,120,PSS,ok,cg,rms_acc_vertical,"))
        .unwrap();
    let v: f64 = line.split(',').nth(7).unwrap().parse().unwrap();
    let pss_json = results.iter().find(|r| r["case"] == "PSS").unwrap()["points"][0]
        ["rms_acc_vertical"]
        .as_f64()
        .unwrap();
    assert_eq!(v, pss_json);
    assert!((v - pss).abs() < 5e-5, "Markdown rounds the CSV value");
}

/// `study paper` on two speeds and two strategies (PSS and Sa-C), short records, with
/// `envs` in its environment.
fn small_study(out: &std::path::Path, extra: &[&str], envs: &[(&str, &str)]) -> serde_json::Value {
    let mut args = vec![
        "study",
        "paper",
        "--in-process",
        "--track",
        "eq19",
        "--speeds",
        "120,240",
        "--duration",
        "6",
        "--settle",
        "1",
        "--json",
        "--quiet",
        "--case",
        "PSS:",
        "--case",
        "Sa-C:damper.model=mr;controller.strategy=sa-c",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend(extra.iter().copied());
    let o = std::process::Command::new(bin())
        .args(&args)
        .envs(envs.iter().copied())
        .output()
        .expect("running railcosim");
    assert!(o.status.success(), "study failed: {}", text(&o));
    serde_json::from_slice(&o.stdout).expect("study JSON")
}

#[test]
fn parallel_cases_give_the_tables_of_the_sequential_run() {
    let dir = scratch("study-jobs");
    let (a, b, c) = (dir.join("seq"), dir.join("par"), dir.join("par-env"));
    // One thread from the environment, two from --jobs, two from the environment.
    let ja = small_study(&a, &[], &[("RAYON_NUM_THREADS", "1")]);
    let jb = small_study(&b, &["--jobs", "2"], &[("RAYON_NUM_THREADS", "1")]);
    let jc = small_study(&c, &[], &[("RAYON_NUM_THREADS", "2")]);
    assert_eq!(ja["jobs"], 1);
    assert_eq!(jb["jobs"], 2);
    assert_eq!(jc["jobs"], 2);
    assert_eq!(ja["results"].as_array().unwrap().len(), 4);
    assert_eq!(ja["failed"], 0);
    for f in ["tables.md", "tables.csv"] {
        let x = std::fs::read(a.join(f)).unwrap();
        for d in [&b, &c] {
            assert!(
                x == std::fs::read(d.join(f)).unwrap(),
                "{f} differs between 1 and 2 threads"
            );
        }
    }
    // Every case keeps its plots; only the drawn speed (240 km/h, Figs. 16-17) keeps the
    // plots' points as CSV, and the figures are drawn from them.
    for case in ["PSS", "Sa-C"] {
        let (drawn, other) = (
            a.join("eq19/240kmh").join(case),
            a.join("eq19/120kmh").join(case),
        );
        for f in ["acceleration.svg", "psd.svg", "summary.json"] {
            assert!(
                drawn.join(f).exists() && other.join(f).exists(),
                "{case} {f}"
            );
        }
        for f in ["acceleration.csv", "displacement.csv", "psd.csv"] {
            assert!(drawn.join(f).exists(), "{case} 240 km/h {f} missing");
            assert!(!other.join(f).exists(), "{case} 120 km/h {f} kept");
        }
    }
    let fig16 = std::fs::read_to_string(a.join("fig16-eq19-240kmh.csv")).unwrap();
    for case in ["PSS", "Sa-C"] {
        assert!(fig16.contains(case), "Fig. 16 lacks {case}");
    }
    // Sa-C really ran: its rms acceleration differs from PSS at each speed.
    let md = std::fs::read_to_string(a.join("tables.md")).unwrap();
    let t4 = md.split("### Table 4").nth(1).unwrap();
    for v in ["| 120 |", "| 240 |"] {
        let row: Vec<&str> = t4
            .lines()
            .find(|l| l.starts_with(v))
            .unwrap()
            .split('|')
            .collect();
        assert!(
            (num(row[2]) - num(row[3])).abs() > 1e-4,
            "Sa-C equals PSS at {v}"
        );
    }
}

#[test]
fn bad_study_arguments_are_refused_before_any_run() {
    let dir = scratch("study-bad");
    for (args, needle) in [
        (vec!["--case", "nolabel"], "LABEL:"),
        (vec!["--speeds=0,60"], "--speeds"),
        (vec!["--point", "roof"], "--point"),
        (vec!["--set", "ghost.x=1"], "no node 'ghost'"),
        (vec!["--track", "/nonexistent/file.toml"], "cannot read"),
    ] {
        let mut a = vec![
            "study",
            "paper",
            "--in-process",
            "--quiet",
            "--out",
            dir.to_str().unwrap(),
        ];
        a.extend(args.iter().copied());
        let o = railcosim(&a);
        assert!(!o.status.success(), "{args:?} accepted");
        assert!(text(&o).contains(needle), "{args:?}: {}", text(&o));
    }
}
