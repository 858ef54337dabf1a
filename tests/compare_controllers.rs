//! `railcosim compare-controllers`: the paper's §3 comparison on the 2-DOF model with the MR
//! damper, both bump cases. The paper's Table 3 values are held back, so the test checks what
//! the physics fixes: the response direction of each case, and that every semi-active law of
//! the paper (PI, PID, fuzzy, ANFIS Sa-C) settles the carbody faster and with less rms
//! acceleration than the passive suspension, using a larger control force.

mod common;
use common::*;

#[test]
fn paper_controllers_on_both_bump_cases() {
    let o = railcosim(&["compare-controllers", "--json"]);
    assert!(o.status.success(), "{}", text(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(v["definitions"]
        .as_str()
        .unwrap()
        .contains("first local extremum"));
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 10);
    for case in ["0.1 Hz", "1 Hz"] {
        let get = |c: &str| {
            rows.iter()
                .find(|r| r["case"] == case && r["controller"] == c)
                .unwrap_or_else(|| panic!("{case} {c}"))
        };
        let passive = get("passive");
        for r in rows.iter().filter(|r| r["case"] == case) {
            let m = &r["metrics"];
            for k in ["rise_s", "settling_s", "overshoot_pct", "p1"] {
                assert!(m[k].as_f64().unwrap().is_finite(), "{r}");
            }
            // The 0.1 Hz event is a dip (carbody first moves down), the 1 Hz one a bump.
            assert_eq!(m["p1"].as_f64().unwrap() > 0.0, case == "1 Hz", "{r}");
        }
        for c in ["pi", "pid", "fuzzy", "anfis (sa-c)"] {
            let r = get(c);
            let (s, sp) = (
                r["metrics"]["settling_s"].as_f64().unwrap(),
                passive["metrics"]["settling_s"].as_f64().unwrap(),
            );
            assert!(s < 0.8 * sp, "{case} {c}: settling {s} s vs passive {sp} s");
            let (a, ap) = (
                r["rms_acc"].as_f64().unwrap(),
                passive["rms_acc"].as_f64().unwrap(),
            );
            assert!(a < ap, "{case} {c}: rms acc {a} vs passive {ap}");
            assert!(
                r["max_force_n"].as_f64().unwrap() > passive["max_force_n"].as_f64().unwrap(),
                "{case} {c}"
            );
        }
    }
    // The human-readable table prints the definitions beside it.
    let o = railcosim(&["compare-controllers"]);
    let t = text(&o);
    assert!(
        o.status.success()
            && t.contains("settling")
            && t.contains("anfis (sa-c)")
            && t.contains("opposite-sign excursion"),
        "{t}"
    );
}
