//! `railcosim tune`: a tuned law beats its own default gains on the held-out seed (short
//! runs, a small iteration budget), the tuning is deterministic given the seeds, the
//! fragment it writes is a controller config that builds, and bad input is a clear error.

mod common;
use common::*;
use railcosim_controller::StrategyConfig;

fn tune(out: &std::path::Path, law: &str, extra: &[&str]) -> serde_json::Value {
    let mut args = vec![
        "tune",
        law,
        "--track",
        "german-high",
        "--speeds",
        "120",
        "--duration",
        "6",
        "--settle",
        "2",
        "--seed",
        "1",
        "--eval-seed",
        "2",
        "--json",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend(extra.iter().copied());
    let o = railcosim(&args);
    assert!(o.status.success(), "tune failed: {}", text(&o));
    serde_json::from_slice(&o.stdout).expect("tune JSON")
}

/// The `[nodes.controller.config]` table of a fragment, as the controller reads it.
fn fragment_config(dir: &std::path::Path) -> StrategyConfig {
    let text = std::fs::read_to_string(dir.join("tuned.toml")).unwrap();
    let doc: toml::Table = toml::from_str(&text).expect("fragment is TOML");
    let cfg = doc["nodes"]["controller"]["config"].clone();
    cfg.try_into().expect("fragment is a controller config")
}

#[test]
fn tuned_sa_c_beats_its_default_gains_on_the_held_out_seed() {
    let dir = scratch("tune");
    let (a, b) = (dir.join("a"), dir.join("b"));
    let ja = tune(&a, "sa-c", &["--iterations", "5", "--jobs", "1"]);
    let r = &ja["results"][0];
    let j = |k: &str| r[k]["objective"].as_f64().unwrap() + r[k]["penalty"].as_f64().unwrap();
    assert!(j("tuning_seed") <= j("tuning_seed_default"), "{r}");
    assert!(j("held_out_tuned") < j("held_out_default"), "{r}");
    assert!(r["held_out_pri_vs_default"].as_f64().unwrap() > 0.0);
    assert_ne!(r["tuned"], r["default"]);
    // Deterministic given the seeds (another thread count changes nothing).
    let jb = tune(&b, "sa-c", &["--iterations", "5", "--jobs", "2"]);
    assert_eq!(ja["results"][0]["tuned"], jb["results"][0]["tuned"]);
    assert_eq!(
        std::fs::read(a.join("tuned.toml")).unwrap(),
        std::fs::read(b.join("tuned.toml")).unwrap()
    );
    let cfg = fragment_config(&a);
    assert_eq!(cfg.name(), "sa-c");
    cfg.build().expect("the tuned sa-c builds");
}

#[test]
fn clipped_optimal_is_tuned_through_its_lqr_weights() {
    let dir = scratch("tune-lqr");
    let j = tune(&dir, "clipped-optimal", &["--iterations", "1"]);
    let keys = j["results"][0]["keys"].as_array().unwrap();
    assert_eq!(keys.len(), 4);
    assert!(keys.iter().all(|k| k.as_str().unwrap().starts_with("lqr.")));
    let cfg = fragment_config(&dir);
    let StrategyConfig::ClippedOptimal(railcosim_controller::clipped_optimal::Params {
        desired,
        ..
    }) = &cfg
    else {
        panic!("{cfg:?}")
    };
    assert_eq!(
        serde_json::to_value(desired).unwrap(),
        serde_json::json!("lqr")
    );
    cfg.build().expect("the tuned clipped-optimal builds");
}

#[test]
fn bad_input_is_a_clear_error() {
    let cases: [(&[&str], &str); 5] = [
        (&["tune", "magic"], "unknown law \"magic\""),
        (
            &["tune", "sa-c", "--objective", "comfort"],
            "unknown objective \"comfort\"",
        ),
        (&["tune", "sa-c", "--speeds="], "--speeds"),
        (
            &["tune", "sa-c", "--eval-seed", "1"],
            "--eval-seed must differ",
        ),
        (
            &[
                "tune",
                "sa-c",
                "--objective",
                "weighted",
                "--weights",
                "jerk=1",
            ],
            "unknown quantity",
        ),
    ];
    for (args, want) in cases {
        let o = railcosim(args);
        assert!(!o.status.success(), "{args:?} succeeded");
        let t = text(&o);
        assert!(t.contains(want), "{args:?}: {t}");
    }
}
