//! The planning-time check that a controller's command map and a damper's agree
//! (docs/damper-and-control.md §1.3): a file whose maps differ is refused, naming both
//! nodes and both maps; every shipped launch file, and the ones whose maps agree, plan.

use railcosim_launch::plan::NodeConfig;
use railcosim_launch::{LaunchError, LaunchPlan};
use std::path::{Path, PathBuf};

fn launch_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../launch")
}

fn plan(file: &str, sets: &[&str]) -> Result<LaunchPlan, LaunchError> {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    LaunchPlan::load(&launch_dir().join(file), &sets)
}

#[test]
fn a_controller_map_that_differs_from_the_damper_map_is_refused_naming_both() {
    let e = plan(
        "quarter-bump-mr.toml",
        &["controller.strategy=sa-low", "damper.command_map.i_max=2.0"],
    )
    .expect_err("maps differ");
    assert_eq!(e.node.as_deref(), Some("controller"), "{e}");
    assert_eq!(e.key.as_deref(), Some("config.command_map"), "{e}");
    let m = &e.message;
    assert!(
        m.contains("controller 'controller'") && m.contains("damper 'damper'"),
        "{m}"
    );
    assert!(
        m.contains("v_max = 2.25 V, i_max = 3 A") && m.contains("v_max = 2.25 V, i_max = 2 A"),
        "{m}"
    );
    // The controller's side differing is caught as well, and v_max counts.
    let e = plan(
        "vehicle-mr.toml",
        &[
            "controller.strategy=sa-high",
            "controller.command_map.v_max=3.0",
        ],
    )
    .expect_err("maps differ");
    assert!(e.message.contains("v_max = 3 V, i_max = 3 A"), "{e}");
    assert!(e.message.contains("v_max = 2.25 V, i_max = 3 A"), "{e}");
}

#[test]
fn a_second_controller_that_could_be_swapped_in_is_checked_too() {
    // The shadow is not wired to the damper but can be made active by a live swap.
    let e = plan(
        "quarter-bump-mr-shadow.toml",
        &["shadow.command_map.i_max=2.0"],
    )
    .expect_err("shadow's map differs");
    assert_eq!(e.node.as_deref(), Some("shadow"), "{e}");
    assert!(
        e.message.contains("i_max = 2 A") && e.message.contains("i_max = 3 A"),
        "{e}"
    );
}

#[test]
fn agreeing_maps_and_pairs_without_a_map_are_accepted() {
    // The same non-default map on both sides.
    let p = plan(
        "quarter-bump-mr.toml",
        &[
            "controller.strategy=sa-low",
            "controller.command_map.i_max=2.0",
            "damper.command_map.i_max=2.0",
        ],
    );
    assert!(p.is_ok(), "{:?}", p.err());
    // A law without a map (sa-c computes its command through the inverse model).
    let p = plan("quarter-bump-mr.toml", &["damper.command_map.i_max=2.0"]);
    assert!(p.is_ok(), "{:?}", p.err());
    // A passive damper: no command changes its force.
    let p = plan(
        "vehicle-eq19.toml",
        &[
            "controller.strategy=sa-low",
            "controller.command_map.i_max=2.0",
        ],
    );
    assert!(p.is_ok(), "{:?}", p.err());
}

#[test]
fn every_shipped_launch_file_plans_with_every_map_using_law() {
    let mut files: Vec<PathBuf> = std::fs::read_dir(launch_dir())
        .expect("launch folder")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 7, "shipped launch files: {files:?}");
    let mut with_mr = 0;
    for f in &files {
        let p = LaunchPlan::load(f, &[]);
        let Ok(p) = p else {
            panic!("{}: {:?}", f.display(), p.err());
        };
        let mr = p.nodes.iter().any(|n| match &n.config {
            NodeConfig::Damper(d) => d.model.command_map().is_some(),
            _ => false,
        });
        if !mr {
            continue;
        }
        with_mr += 1;
        // With an MR damper, the laws that carry a map, in place of the file's own.
        for law in ["sa-low", "sa-high", "skyhook-onoff"] {
            let p = LaunchPlan::load(f, &[format!("controller.strategy={law}")]);
            assert!(p.is_ok(), "{} with {law}: {:?}", f.display(), p.err());
        }
    }
    assert!(with_mr >= 3, "files with an MR damper: {with_mr}");
}
