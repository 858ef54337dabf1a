//! Broken launch files: each case is refused before anything is spawned, with an error that
//! names the file, the node and the key.

mod common;
use common::*;
use railcosim_launch::LaunchPlan;

const GOOD: &str = r#"
[run]
duration = 1.0
speed_kmh = 60.0
[nodes.track]
kind = "track"
[nodes.plant]
kind = "plant"
inputs = { irregularity = "track/irregularity", force = "damper/force" }
[nodes.damper]
kind = "damper"
inputs = { state = "plant/state" }
[nodes.recorder]
kind = "recorder"
inputs = { state = "plant/state" }
"#;

fn err(text: &str) -> railcosim_launch::LaunchError {
    LaunchPlan::from_text("broken.toml", text, &[]).expect_err("must be refused")
}

#[test]
fn the_good_file_is_accepted() {
    let p = LaunchPlan::from_text("good.toml", GOOD, &[]).unwrap();
    assert_eq!(p.nodes.len(), 4);
}

#[test]
fn unknown_node_kind() {
    let e = err(&GOOD.replace("kind = \"damper\"", "kind = \"dampr\""));
    assert_eq!(e.node.as_deref(), Some("damper"));
    assert_eq!(e.key.as_deref(), Some("kind"));
    assert!(e.message.contains("unknown node kind \"dampr\""), "{e}");
    assert!(
        e.to_string()
            .starts_with("broken.toml: node 'damper': key 'kind'"),
        "{e}"
    );
}

#[test]
fn unknown_keys_in_run_node_and_config() {
    let e = err(&GOOD.replace("speed_kmh = 60.0", "speed_kmh = 60.0\nspeeed = 1"));
    assert_eq!(e.key.as_deref(), Some("run.speeed"), "{e}");
    assert!(e.message.contains("unknown field `speeed`"), "{e}");
    let e = err(&GOOD.replace("kind = \"track\"", "kind = \"track\"\ncolour = 1"));
    assert_eq!(e.node.as_deref(), Some("track"));
    assert!(e.message.contains("unknown field `colour`"), "{e}");
    let e = err(&GOOD.replace(
        "kind = \"track\"",
        "kind = \"track\"\n[nodes.track.config]\nprofile = \"eq19\"\namplitud = 0.01",
    ));
    assert_eq!(e.node.as_deref(), Some("track"));
    assert!(e.message.contains("unknown field `amplitud`"), "{e}");
}

#[test]
fn missing_input() {
    let e = err(&GOOD.replace(
        "inputs = { state = \"plant/state\" }\n[nodes.recorder]",
        "[nodes.recorder]",
    ));
    assert_eq!(e.node.as_deref(), Some("damper"));
    assert_eq!(e.key.as_deref(), Some("inputs.state"));
    assert!(e.message.contains("missing input"), "{e}");
}

#[test]
fn dangling_inputs() {
    let e = err(&GOOD.replace("force = \"damper/force\"", "force = \"dampers/force\""));
    assert_eq!(e.node.as_deref(), Some("plant"));
    assert_eq!(e.key.as_deref(), Some("inputs.force"));
    assert!(e.message.contains("there is no node 'dampers'"), "{e}");
    let e = err(&GOOD.replace("force = \"damper/force\"", "force = \"damper/forces\""));
    assert!(e.message.contains("has no output 'forces'"), "{e}");
    let e = err(&GOOD.replace("force = \"damper/force\"", "force = \"damper\""));
    assert!(e.message.contains("not of the form node/port"), "{e}");
    let e = err(&GOOD.replace(
        "inputs = { state = \"plant/state\" }\n[nodes.recorder]",
        "inputs = { state = \"plant/state\", torque = \"plant/state\" }\n[nodes.recorder]",
    ));
    assert!(e.message.contains("no input port 'torque'"), "{e}");
}

#[test]
fn type_mismatches() {
    let e = err(&GOOD.replace("force = \"damper/force\"", "force = \"track/irregularity\""));
    assert_eq!(e.key.as_deref(), Some("inputs.force"));
    assert!(e.message.contains("type mismatch"), "{e}");
    let e = err(&GOOD.replace("duration = 1.0", "duration = \"long\""));
    assert_eq!(e.key.as_deref(), Some("run.duration"), "{e}");
    assert!(e.message.contains("invalid type"), "{e}");
    let e = err(&GOOD.replace(
        "kind = \"track\"",
        "kind = \"track\"\n[nodes.track.config]\nprofile = \"eq19\"\namplitude = \"big\"",
    ));
    assert_eq!(e.node.as_deref(), Some("track"));
    assert_eq!(e.key.as_deref(), Some("config.amplitude"), "{e}");
}

#[test]
fn bad_values_and_syntax() {
    let e = err(&GOOD.replace("duration = 1.0", "duration = -1.0"));
    assert_eq!(e.key.as_deref(), Some("run.duration"));
    let e = err("[run\nduration = 1");
    assert!(e.message.contains("not valid TOML"), "{e}");
    let e = LaunchPlan::from_text("f.toml", GOOD, &["nonsense".into()]).unwrap_err();
    assert!(e.message.contains("expected key=value"), "{e}");
}

#[test]
fn overrides_reach_the_plan() {
    let p = LaunchPlan::from_text(
        "f.toml",
        GOOD,
        &["speed_kmh=120".into(), "run.duration=2".into()],
    )
    .unwrap();
    assert_eq!(p.launch.run.speed_kmh, 120.0);
    assert_eq!(p.clock().end_tick, 2000);
}

#[test]
fn the_binary_refuses_before_spawning() {
    let dir = scratch("launch-errors");
    let f = dir.join("broken.toml");
    std::fs::write(
        &f,
        GOOD.replace("force = \"damper/force\"", "force = \"dampers/force\""),
    )
    .unwrap();
    let out = dir.join("out");
    let o = railcosim(&[
        "launch",
        f.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let t = text(&o);
    assert!(
        t.contains("broken.toml: node 'plant': key 'inputs.force'"),
        "{t}"
    );
    assert!(!out.join("logs").exists(), "nothing may be spawned");
}

#[test]
fn a_crafted_run_id_is_refused_before_anything_starts() {
    let dir = scratch("launch-run-id");
    let out = dir.join("out");
    let good = shipped("quarter-bump.toml");
    // Refused by the argument parser (exit status 2), the error naming the run id.
    let refused = |args: &[&str]| {
        let o = railcosim(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o));
        text(&o)
    };
    let (file, folder) = (good.to_str().unwrap(), out.to_str().unwrap());
    for bad in ["x/**", "*", "a$*", "r?x"] {
        let t = refused(&["launch", file, "--run-id", bad, "--out", folder]);
        assert!(t.contains(&format!("run id {bad:?}")), "{t}");
        assert!(!out.exists(), "{bad}: nothing may be written or spawned");
        let t = refused(&[
            "node", "plant", "--name", "plant", "--launch", file, "--run-id", bad, "--out", folder,
        ]);
        assert!(t.contains("only [A-Za-z0-9_.-]"), "{t}");
    }
}

#[test]
fn the_shared_memory_plane_is_refused_where_it_cannot_carry_the_run() {
    let plane = "run.data_plane=shared-memory".to_string();
    let ok = LaunchPlan::from_text("f.toml", GOOD, std::slice::from_ref(&plane)).unwrap();
    // One ring per port read, its readers in the plan's node order (by name); the track
    // reads the plant's state as its pacing source.
    let rings: Vec<(String, Vec<String>)> = ok
        .plane_rings()
        .into_iter()
        .map(|r| (r.file_name(), r.readers))
        .collect();
    let names = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    assert_eq!(
        rings,
        [
            (
                "plant.state.ring".to_string(),
                names(&["damper", "recorder", "track"])
            ),
            ("damper.force.ring".to_string(), names(&["plant"])),
            ("track.irregularity.ring".to_string(), names(&["plant"])),
        ]
    );
    // Realtime runs on the plane too; the track is paced by the wall clock there, so it
    // reads no ring.
    let rt = ["run.mode=realtime".to_string(), plane.clone()];
    let p = LaunchPlan::from_text("f.toml", GOOD, &rt).unwrap();
    let rings: Vec<(String, Vec<String>)> = p
        .plane_rings()
        .into_iter()
        .map(|r| (r.file_name(), r.readers))
        .collect();
    assert_eq!(
        rings[0],
        (
            "plant.state.ring".to_string(),
            names(&["damper", "recorder"])
        )
    );
    let shadow = shipped("quarter-bump-mr-shadow.toml");
    let e = LaunchPlan::load(&shadow, std::slice::from_ref(&plane)).unwrap_err();
    assert_eq!(e.key.as_deref(), Some("run.data_plane"), "{e}");
    assert!(
        e.message.contains("controller, shadow publish commands"),
        "{e}"
    );
    // A foreign controller named for a live swap must be heard on Zenoh.
    let foreign = format!("{GOOD}\n[access]\ncontrollers = [\"pyctl\"]\n");
    let e = LaunchPlan::from_text("f.toml", &foreign, std::slice::from_ref(&plane)).unwrap_err();
    assert!(e.message.contains("[access] controllers (pyctl)"), "{e}");
    // "auto" (the default) takes the plane for a local run, lockstep or realtime.
    let auto = LaunchPlan::from_text("f.toml", GOOD, &[]).unwrap();
    assert!(auto.on_plane(true), "a local lockstep run");
    assert!(!auto.on_plane(false), "nodes on other hosts");
    let with_foreign = LaunchPlan::from_text("f.toml", &foreign, &[]).unwrap();
    assert!(!with_foreign.on_plane(true), "a foreign controller");
    let shadow_auto = LaunchPlan::load(&shadow, &[]).unwrap();
    assert!(!shadow_auto.on_plane(true), "a shadow controller");
    let rt_auto = LaunchPlan::from_text("f.toml", GOOD, &["run.mode=realtime".into()]).unwrap();
    assert!(rt_auto.on_plane(true), "a local realtime run");
    assert!(!rt_auto.on_plane(false), "realtime over several hosts");
    // Asked for explicitly, the plane is the launcher's to refuse off this host.
    assert!(ok.on_plane(false));
}
