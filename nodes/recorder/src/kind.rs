//! The recorder node kind as the launcher sees it: name, ports, capabilities, options
//! and build.

use crate::node::{RecorderConfig, RecorderNode};
use crate::options::RecorderOptions;
use railcosim_msgs::MsgKind;
use railcosim_runtime::kind::{
    from_table, BuildEnv, Capabilities, ConfigError, ConfigTable, NodeSpec, NodeType,
};
use railcosim_runtime::{Node, NodeError};
use std::time::Duration;

/// The `recorder` kind: a sink that takes any message, keeps the run's files, computes the
/// ride indices, serves the run summary and collects every node's events.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RecorderKind;

impl NodeType for RecorderKind {
    const SPEC: NodeSpec = NodeSpec {
        name: "recorder",
        about: "recorder: time series (CSV, MCAP), ride indices, summary.json, plots",
        inputs: &MsgKind::ALL,
        required_inputs: &[MsgKind::State],
        outputs: &[],
        caps: Capabilities {
            summary: true,
            events: true,
            joinable: false,
        },
    };
    type Config = RecorderOptions;

    /// Every option has a default; the values are range-checked.
    fn parse(table: &ConfigTable) -> Result<RecorderOptions, ConfigError> {
        let o: RecorderOptions = from_table(table)?;
        o.validate()
            .map_err(|message| ConfigError { key: None, message })?;
        Ok(o)
    }

    fn build(options: &RecorderOptions, env: &BuildEnv) -> Result<Box<dyn Node>, NodeError> {
        Ok(Box::new(RecorderNode::new(RecorderConfig {
            out_dir: env.out_dir.to_path_buf(),
            settle_s: env.settle_s,
            end_tick: env.end_tick,
            inputs: env.inputs.iter().map(|(k, _)| *k).collect(),
            meta: env.meta.clone(),
            options: options.for_run(env.duration_s),
        })?))
    }

    fn linger(options: &RecorderOptions) -> Duration {
        Duration::from_secs_f64(options.linger_s)
    }
}
