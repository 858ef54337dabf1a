//! Run length limits: every `run.duration` x `run.dt` is either refused by the launch-file
//! validation with an error naming both values and the limit, or its nodes are built and
//! do one tick of work without a panic and without an allocation sized to the run (the
//! recorder once reserved 96 bytes per tick of the whole run up front, so `duration = 1e7`
//! aborted with a 960 GB allocation and `dt = 1e-9, duration = 1e9` panicked on capacity
//! overflow).

use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};
use railcosim_launch::plan::{DT_MAX_S, DT_MIN_S, DURATION_MAX_S, TICKS_MAX};
use railcosim_launch::{build_node, BuildContext, LaunchPlan};
use railcosim_runtime::{Inbox, Outbox, TickCtx};
use std::path::Path;

fn eq19() -> String {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../launch/vehicle-eq19.toml");
    std::fs::read_to_string(p).expect("shipped launch file")
}

fn plan(text: &str, dt: f64, duration: f64) -> Result<LaunchPlan, railcosim_launch::LaunchError> {
    let sets = [
        format!("run.dt={dt:e}"),
        format!("run.duration={duration:e}"),
    ];
    LaunchPlan::from_text("limits.toml", text, &sets)
}

/// Builds every node of `plan` and runs its init and one step.
fn one_tick(plan: &LaunchPlan, dir: &Path) {
    let ctx = BuildContext {
        out_dir: dir.to_path_buf(),
        meta: serde_json::Value::Null,
    };
    let dt = plan.launch.run.dt;
    for n in &plan.nodes {
        let Ok(mut node) = build_node(plan, n, &ctx) else {
            continue; // a typed configuration error is an answer too
        };
        let mut out = Outbox::default();
        if node.init(&TickCtx { tick: 0, dt }, &mut out).is_ok() {
            let _ = node.step(&TickCtx { tick: 1, dt }, &Inbox::default(), &mut out);
        }
    }
}

#[test]
fn the_reported_abort_and_panic_are_launch_errors() {
    let text = eq19();
    for (dt, duration, key) in [(1e-3, 1e7, "duration"), (1e-9, 1e9, "dt")] {
        let e = plan(&text, dt, duration).expect_err("refused").to_string();
        assert!(e.contains(&format!("run.{key}")), "{e}");
        assert!(
            e.contains(&format!("{dt}")) && e.contains(&format!("{duration}")),
            "{e}"
        );
    }
    // Past the tick limit at a short tick: the message gives the limit and the longest run.
    let e = plan(&text, 1e-5, 50_000.0).unwrap_err().to_string();
    assert!(e.contains("4294967296") && e.contains("42950 s"), "{e}");
    // The limits themselves are accepted.
    assert!(plan(&text, 1e-3, DURATION_MAX_S).is_ok());
    assert!(plan(&text, DT_MAX_S, 1.0).is_ok());
    assert!(plan(&text, 1e-3, 1e-4)
        .unwrap_err()
        .to_string()
        .contains("one tick"));
}

#[test]
fn every_accepted_duration_and_dt_builds_and_steps_without_panic() {
    let text = eq19();
    let dir = tempfile::tempdir().expect("scratch folder");
    let log_dt = (DT_MIN_S.log10() - 0.5)..(DT_MAX_S.log10() + 0.5);
    let log_dur = -6.0..(DURATION_MAX_S.log10() + 1.0);
    let mut runner = TestRunner::new(Config {
        cases: 48,
        ..Config::default()
    });
    runner
        .run(&(log_dt, log_dur), |(ldt, ldur)| {
            let (dt, duration) = (10f64.powf(ldt), 10f64.powf(ldur));
            match plan(&text, dt, duration) {
                Ok(p) => {
                    prop_assert!((DT_MIN_S..=DT_MAX_S).contains(&dt));
                    prop_assert!(p.clock().end_tick >= 1 && p.clock().end_tick <= TICKS_MAX);
                    one_tick(&p, dir.path());
                }
                Err(e) => {
                    let m = e.to_string();
                    prop_assert!(m.contains("run.dt") || m.contains("run.duration"), "{}", m);
                }
            }
            Ok(())
        })
        .expect("no panic, every refusal names the key");
}

#[test]
fn a_settling_time_not_shorter_than_the_run_is_refused_naming_both() {
    let text = eq19();
    for (key, set) in [
        ("run.settle_s", "run.settle_s=30"),
        ("nodes.recorder.config.settle_s", "recorder.settle_s=40"),
    ] {
        let sets = ["run.duration=30".to_owned(), set.to_owned()];
        let e = LaunchPlan::from_text("settle.toml", &text, &sets)
            .expect_err("empty statistics window refused")
            .to_string();
        assert!(e.contains(key), "{e}");
        assert!(e.contains("run.duration = 30 s"), "{e}");
        assert!(e.contains(&set[set.len() - 2..]), "{e}");
    }
    let ok = ["run.duration=30".to_owned(), "run.settle_s=29.9".to_owned()];
    assert!(LaunchPlan::from_text("settle.toml", &text, &ok).is_ok());
}

#[test]
fn the_catch_up_window_must_stay_below_the_recorders_lag() {
    let text = eq19();
    let with =
        |v: &str| LaunchPlan::from_text("limits.toml", &text, &[format!("run.catch_up_s={v}")]);
    let default = LaunchPlan::from_text("limits.toml", &text, &[]).expect("shipped file");
    assert_eq!(
        default.launch.run.catch_up_s,
        railcosim_runtime::schedule::CONTROL_CATCH_UP_S
    );
    assert_eq!(
        with("0")
            .expect("0 sheds every late tick")
            .launch
            .run
            .catch_up_s,
        0.0
    );
    for bad in ["0.05", "1", "-0.001", "nan"] {
        let e = with(bad).expect_err(bad).to_string();
        assert!(
            e.contains("run.catch_up_s") && e.contains("below the recorder's lag"),
            "{bad}: {e}"
        );
    }
}
