//! The controller node kind as the launcher sees it: name, ports, configuration, build,
//! its command map and its passive baseline.

use crate::node::ControllerNode;
use crate::strategy::StrategyConfig;
use railcosim_msgs::{CommandMap, MsgKind};
use railcosim_runtime::kind::{
    from_table_or_default, BuildEnv, Capabilities, ConfigError, ConfigTable, NodeSpec, NodeType,
};
use railcosim_runtime::{Node, NodeError};

/// The `controller` kind: a control law from the plant state (and the dampers' forces)
/// to the dampers' commands. It may join a running realtime run and be respawned: the
/// damper's fail-safe covers its absence (docs/cosim-protocol.md §6).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ControllerKind;

impl NodeType for ControllerKind {
    const SPEC: NodeSpec = NodeSpec {
        name: "controller",
        about: "control law: passive, Sa-L, Sa-H, Sa-C (inverse ANFIS), skyhook and others",
        inputs: &[MsgKind::State, MsgKind::Force],
        required_inputs: &[MsgKind::State],
        outputs: &[MsgKind::Command],
        caps: Capabilities {
            joinable: true,
            ..Capabilities::NONE
        },
    };
    type Config = StrategyConfig;

    fn parse(table: &ConfigTable) -> Result<StrategyConfig, ConfigError> {
        from_table_or_default(table)
    }

    fn build(strategy: &StrategyConfig, _env: &BuildEnv) -> Result<Box<dyn Node>, NodeError> {
        Ok(Box::new(ControllerNode::new(strategy)?))
    }

    fn command_map(strategy: &StrategyConfig) -> Option<&CommandMap> {
        strategy.command_map()
    }

    /// The passive baseline's controller holds the passive law.
    fn passive_baseline(table: &mut ConfigTable) {
        table.clear();
        table.insert("strategy".into(), "passive".into());
    }
}
