//! Builds the model of a planned node: the same code for the in-process run and for each
//! node process. The kind's own crate builds it ([`railcosim_runtime::NodeType::build`]).

use crate::error::LaunchError;
use crate::plan::{LaunchPlan, PlannedNode};
use railcosim_runtime::{BuildEnv, Node};
use std::path::PathBuf;

/// What a node needs from outside the launch file.
#[derive(Debug, Clone)]
pub struct BuildContext {
    /// Run folder (recorder files).
    pub out_dir: PathBuf,
    /// Run metadata for the recorder's summary.
    pub meta: serde_json::Value,
}

/// Builds the model of `node`; an error names the file, the node and its `config`.
pub fn build_node(
    plan: &LaunchPlan,
    node: &PlannedNode,
    ctx: &BuildContext,
) -> Result<Box<dyn Node>, LaunchError> {
    let run = &plan.launch.run;
    let env = BuildEnv {
        speed_mps: run.speed_mps(),
        duration_s: run.duration,
        seed: run.seed,
        end_tick: plan.clock().end_tick,
        settle_s: plan.settle_s(),
        inputs: &node.inputs,
        out_dir: &ctx.out_dir,
        meta: &ctx.meta,
    };
    node.config
        .build(&env)
        .map_err(|e| LaunchError::node(&plan.file, &node.name, Some("config"), e.to_string()))
}
