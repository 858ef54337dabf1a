//! `railcosim anfis benchmark` and `railcosim anfis identify-damper` from the command line.

mod common;
use common::*;

#[test]
fn three_input_benchmark_reproduces_jang() {
    let o = railcosim(&["anfis", "benchmark", "three-input", "--json"]);
    assert!(o.status.success(), "{}", text(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let b = &v["benchmark"];
    // Jang 1993: APE 0.043 % / 1.066 % (k0 = 0.1, 200 epochs), within 2 %.
    let (trn, chk) = (
        b["ape_trn"].as_f64().unwrap(),
        b["ape_chk"].as_f64().unwrap(),
    );
    assert!((trn / 0.043 - 1.0).abs() < 0.02, "APE_trn {trn}");
    assert!((chk / 1.066 - 1.0).abs() < 0.02, "APE_chk {chk}");
    assert_eq!(
        (b["rules"].as_u64(), b["epochs"].as_u64()),
        (Some(8), Some(200))
    );
    assert!(b["train_seconds"].as_f64().unwrap() > 0.0);
    assert!(v["eval_ns_27_rules_median"].as_f64().unwrap() > 0.0);
    assert!(v["sa_c_inverse_command_ns"]["median_ns"].as_f64().unwrap() > 0.0);
    let o = railcosim(&["anfis", "benchmark", "narendra"]);
    assert!(
        !o.status.success() && text(&o).contains("narendra"),
        "{}",
        text(&o)
    );
}

#[test]
fn identify_damper_writes_a_loadable_inverse_model() {
    let dir = scratch("identify");
    let inv = dir.join("inverse.json");
    let fwd = dir.join("forward.json");
    let o = railcosim(&[
        "anfis",
        "identify-damper",
        "--epochs",
        "3",
        "--rail-only",
        "--json",
        "--out",
        inv.to_str().unwrap(),
        "--forward-out",
        fwd.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let r = &v[0];
    assert_eq!(
        (
            r["samples"].as_u64(),
            r["trn_samples"].as_u64(),
            r["chk_samples"].as_u64()
        ),
        (Some(50_000), Some(25_000), Some(25_000))
    );
    assert_eq!(r["rules"], 27);
    let n = &r["forward_norms"];
    for k in ["e_t", "e_x", "e_xdot"] {
        let e = n[k].as_f64().unwrap();
        assert!(e > 0.0 && e < 0.5, "{k} = {e} after 3 epochs");
    }
    let m = railcosim_anfis::Anfis::load_expecting(&inv, 3).unwrap();
    assert_eq!(m.n_rules(), 27);
    assert!(railcosim_anfis::Anfis::load_expecting(&fwd, 3).is_ok());
    // The model file is usable by Sa-C in a launch file.
    let out = dir.join("run");
    let o = railcosim(&[
        "launch",
        shipped("quarter-bump-mr.toml").to_str().unwrap(),
        "--in-process",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
        "--set",
        "run.duration=6",
        "--set",
        &format!("controller.model=\"{}\"", inv.display()),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    // A malformed model file is a clear error naming the file.
    std::fs::write(&inv, "{\"format\": \"railcosim-anfis\", \"version\": 7}").unwrap();
    let o = railcosim(&[
        "launch",
        shipped("quarter-bump-mr.toml").to_str().unwrap(),
        "--in-process",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
        "--set",
        &format!("controller.model=\"{}\"", inv.display()),
    ]);
    assert!(
        !o.status.success() && text(&o).contains("inverse.json"),
        "{}",
        text(&o)
    );
}
