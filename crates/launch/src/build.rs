//! Builds the model of a planned node: the same code for the in-process run and for each
//! node process.

use crate::error::LaunchError;
use crate::kinds::NodeKind;
use crate::plan::{LaunchPlan, NodeConfig, PlannedNode};
use railcosim_controller::ControllerNode;
use railcosim_damper::{DamperConfig, DamperNode};
use railcosim_msgs::{MsgKind, SenderId};
use railcosim_plant::PlantNode;
use railcosim_recorder::{RecorderConfig, RecorderNode};
use railcosim_runtime::{Node, NodeError};
use railcosim_track::{TrackConfig, TrackNode};
use std::path::PathBuf;

/// What a node needs from outside the launch file.
#[derive(Debug, Clone)]
pub struct BuildContext {
    /// Run folder (recorder files).
    pub out_dir: PathBuf,
    /// Run metadata for the recorder's summary.
    pub meta: serde_json::Value,
}

/// Builds the model of `node`.
pub fn build_node(
    plan: &LaunchPlan,
    node: &PlannedNode,
    ctx: &BuildContext,
) -> Result<Box<dyn Node>, LaunchError> {
    let run = &plan.launch.run;
    let err =
        |e: NodeError| LaunchError::node(&plan.file, &node.name, Some("config"), e.to_string());
    Ok(match &node.config {
        NodeConfig::Track(p) => {
            let cfg = TrackConfig::for_run(run.speed_mps(), run.duration, run.seed);
            Box::new(TrackNode::new(p.build(&cfg).map_err(err)?, cfg))
        }
        NodeConfig::Plant(p) => Box::new(PlantNode::new(p, run.speed_mps()).map_err(err)?),
        NodeConfig::Damper(d) => {
            let wired = node
                .inputs
                .iter()
                .find(|(k, _)| *k == MsgKind::Command)
                .map(|(_, s)| s.clone());
            let active = d
                .options
                .active
                .clone()
                .or(wired)
                .unwrap_or_else(|| "controller".into());
            let active = SenderId::new(&active).map_err(|e| {
                LaunchError::node(&plan.file, &node.name, Some("config.active"), e.to_string())
            })?;
            let defaults = DamperConfig::default();
            Box::new(
                DamperNode::new(&DamperConfig {
                    model: d.model.clone(),
                    active,
                    failsafe_after_ticks: d
                        .options
                        .failsafe_after_ticks
                        .unwrap_or(defaults.failsafe_after_ticks),
                    failsafe_command: d
                        .options
                        .failsafe_command
                        .unwrap_or(defaults.failsafe_command),
                })
                .map_err(err)?,
            )
        }
        NodeConfig::Controller(s) => Box::new(ControllerNode::new(s).map_err(err)?),
        NodeConfig::Recorder(options) => {
            debug_assert_eq!(node.kind, NodeKind::Recorder);
            Box::new(
                RecorderNode::new(RecorderConfig {
                    out_dir: ctx.out_dir.clone(),
                    settle_s: plan.settle_s(),
                    end_tick: plan.clock().end_tick,
                    inputs: node.inputs.iter().map(|(k, _)| *k).collect(),
                    meta: ctx.meta.clone(),
                    options: options.for_run(run.duration),
                })
                .map_err(err)?,
            )
        }
    })
}
