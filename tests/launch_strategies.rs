//! Every control law runs on the full vehicle from the shipped launch file
//! `launch/vehicle-mr.toml` (in-process, short runs), applies commands of the shape the law
//! defines, and the paper's semi-active modes order as the paper reports: on the file's
//! German low-interference track at 120 km/h the floor vertical acceleration falls from the
//! passive suspension (PSS: the paper's passive damper on the same track) to Sa-L, Sa-H and
//! Sa-C.

mod common;
use common::*;
use railcosim_controller::STRATEGY_NAMES;
use std::path::Path;

fn run(file: &str, out: &Path, sets: &[String]) -> serde_json::Value {
    let mut args = vec![
        "launch".to_string(),
        shipped(file).display().to_string(),
        "--in-process".into(),
        "--quiet".into(),
        "--json".into(),
        "--out".into(),
        out.display().to_string(),
        // The passive baseline the file names is tested in tests/launch_baseline.rs.
        "--set".into(),
        "run.baseline=none".into(),
    ];
    for s in sets {
        args.push("--set".into());
        args.push(s.clone());
    }
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    let o = railcosim(&refs);
    assert!(o.status.success(), "{file} {sets:?}: {}", text(&o));
    serde_json::from_slice(&o.stdout).unwrap()
}

/// Applied commands of every corner, every row after tick 0 (the damper's initial output,
/// before any command, carries its fail-safe level).
fn applied(out: &Path) -> Vec<f64> {
    let text = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let cols: Vec<usize> = (0..4)
        .map(|c| {
            header
                .iter()
                .position(|h| *h == format!("applied_{c}[-]"))
                .unwrap()
        })
        .collect();
    lines
        .skip(1)
        .flat_map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            cols.iter()
                .map(|&i| f[i].parse::<f64>().unwrap())
                .collect::<Vec<_>>()
        })
        .collect()
}

#[test]
fn every_strategy_runs_on_the_full_vehicle() {
    let dir = scratch("strategies");
    // Every law the controller knows: a new law is run here without editing this file.
    for s in STRATEGY_NAMES {
        let out = dir.join(s);
        let v = run(
            "vehicle-mr.toml",
            &out,
            &[
                "run.duration=2".into(),
                format!("controller.strategy=\"{s}\""),
            ],
        );
        let rec = &v["recorder"];
        assert_eq!(rec["failsafe_ticks"], 0, "{s}");
        assert_eq!(rec["ticks_recorded"], 2000, "{s}");
        let a = applied(&out);
        assert!(
            a.iter().all(|c| (0.0..=1.0).contains(c)),
            "{s}: command out of [0, 1]"
        );
        let distinct = |set: &[f64]| a.iter().all(|c| set.contains(c));
        let has = |x: f64| a.contains(&x);
        let between = a.iter().filter(|&&c| c > 0.0 && c < 1.0).count();
        match s {
            "passive" => assert!(distinct(&[0.0]), "{s}"),
            "sa-low" => assert!(distinct(&[0.25 / 3.0]), "{s}"),
            "sa-high" => assert!(
                distinct(&[1.0 / 3.0, 0.25 / 3.0]) && has(1.0 / 3.0) && has(0.25 / 3.0),
                "{s}"
            ),
            // Two-level laws switch, and both levels occur.
            "skyhook-onoff" | "clipped-optimal" => {
                assert!(distinct(&[0.0, 1.0]) && has(0.0) && has(1.0), "{s}")
            }
            // Continuous laws use intermediate levels and also switch the field off.
            _ => assert!(
                between > 100 && has(0.0),
                "{s}: {between} intermediate commands"
            ),
        }
    }
}

#[test]
fn paper_semi_active_modes_beat_passive_in_order() {
    let dir = scratch("paper-order");
    let sets = |s: &[&str]| s.iter().map(|x| x.to_string()).collect::<Vec<_>>();
    let floor = |v: &serde_json::Value| -> [f64; 2] {
        let p = &v["recorder"]["points"];
        [
            p[1]["rms_acc_vertical"].as_f64().unwrap(),
            p[2]["rms_acc_vertical"].as_f64().unwrap(),
        ]
    };
    let pss = floor(&run(
        "vehicle-mr.toml",
        &dir.join("pss"),
        &sets(&[
            "run.duration=8",
            "damper.model=\"passive\"",
            "controller.strategy=\"passive\"",
        ]),
    ));
    let mut last = pss;
    for s in ["sa-low", "sa-high", "sa-c"] {
        let now = floor(&run(
            "vehicle-mr.toml",
            &dir.join(s),
            &sets(&["run.duration=8", &format!("controller.strategy=\"{s}\"")]),
        ));
        for p in 0..2 {
            assert!(
                now[p] < last[p],
                "{s}: floor point {} rms acc {} not below {}",
                p + 1,
                now[p],
                last[p]
            );
        }
        last = now;
    }
    // Sa-C cuts the floor acceleration by a clear margin, not by rounding.
    assert!(
        last[0] < 0.85 * pss[0] && last[1] < 0.85 * pss[1],
        "Sa-C {last:?} vs PSS {pss:?}"
    );
}

#[test]
fn shipped_mr_launch_files_run_in_process() {
    let dir = scratch("mr-files");
    // The vehicle file over its whole 20 s with its own strategy (Sa-C).
    let v = run("vehicle-mr.toml", &dir.join("vehicle"), &[]);
    assert_eq!(v["recorder"]["ticks_recorded"], 20_000);
    assert_eq!(v["recorder"]["failsafe_ticks"], 0);
    let v = run(
        "quarter-bump-mr.toml",
        &dir.join("bump"),
        &["run.duration=7".into()],
    );
    assert_eq!(v["recorder"]["failsafe_ticks"], 0);
    let out = dir.join("shadow");
    let mut args = vec![
        "launch",
        "--in-process",
        "--quiet",
        "--json",
        "--set",
        "run.duration=7",
    ];
    let file = shipped("quarter-bump-mr-shadow.toml");
    let out_s = out.display().to_string();
    args.extend([
        file.to_str().unwrap(),
        "--out",
        &out_s,
        "--swap",
        "6000:damper/active-controller={\"controller\":\"shadow\"}",
    ]);
    let o = railcosim(&args);
    assert!(o.status.success(), "{}", text(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(
        v["recorder"]["active_controllers"],
        serde_json::json!([["controller", 0], ["shadow", 6000]])
    );
    // A bad --swap is a clear error.
    for (bad, why) in [
        ("x:damper/active-controller={}", "tick"),
        ("10:ghost/strategy={}", "no node 'ghost'"),
        ("10:damper/active-controller={nope", "not JSON"),
        ("99999999:damper/active-controller={}", "outside the run"),
    ] {
        let o = railcosim(&[
            "launch",
            file.to_str().unwrap(),
            "--in-process",
            "--quiet",
            "--out",
            &out_s,
            "--swap",
            bad,
        ]);
        assert!(
            !o.status.success() && text(&o).contains(why),
            "{bad}: {}",
            text(&o)
        );
    }
    let o = railcosim(&[
        "launch",
        file.to_str().unwrap(),
        "--quiet",
        "--out",
        &out_s,
        "--swap",
        "10:damper/active-controller={}",
    ]);
    assert!(
        !o.status.success() && text(&o).contains("--in-process"),
        "{}",
        text(&o)
    );
}
