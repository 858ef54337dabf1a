//! Launch files: the TOML description of a run (timing, mode, seed, speed) and of its
//! nodes with their `node/port` wiring and a config table per node.
//!
//! [`LaunchPlan::load`] reads a file, applies `--set key=value` overrides, and validates
//! everything before anything is spawned: unknown node kind, unknown key, missing or
//! dangling input, type mismatch — each a [`LaunchError`] naming the file, the node and the
//! key. The same plan builds the node models for the in-process run and for each node
//! process of the distributed run ([`build::build_node`]).

pub mod acl;
pub mod baseline;
pub mod build;
mod command_maps;
pub mod describe;
pub mod error;
pub mod file;
pub mod kinds;
pub mod overrides;
pub mod plan;
pub mod rate_limit;

pub use build::{build_node, BuildContext};
pub use describe::{describe, describe_kinds};
pub use error::LaunchError;
pub use file::{Baseline, LaunchFile, NodeSection, RunSection};
pub use kinds::{NodeConfig, NodeKind};
pub use plan::{LaunchPlan, PlannedNode};

/// The shipped `launch/quarter-bump.toml` with `extra` appended and the `--set` overrides
/// `sets` applied: the plan the unit tests of this crate build on.
#[cfg(test)]
pub(crate) fn quarter_bump_plan(extra: &str, sets: &[String]) -> LaunchPlan {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../launch/quarter-bump.toml"
    );
    let text = std::fs::read_to_string(path).unwrap();
    LaunchPlan::from_text("quarter-bump.toml", &format!("{text}\n{extra}"), sets).unwrap()
}
