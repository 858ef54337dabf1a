//! The plant node kind as the launcher sees it: name, ports, configuration and build.

use crate::node::{PlantModelConfig, PlantNode};
use railcosim_msgs::MsgKind;
use railcosim_runtime::kind::{
    from_table_or_default, BuildEnv, Capabilities, ConfigError, ConfigTable, NodeSpec, NodeType,
};
use railcosim_runtime::{Node, NodeError};

/// The `plant` kind: the vehicle (23-DOF or 2-DOF) driven by the track and the dampers'
/// forces, publishing its state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PlantKind;

impl NodeType for PlantKind {
    const SPEC: NodeSpec = NodeSpec {
        name: "plant",
        about: "vehicle plant: 23-DOF rail vehicle or 2-DOF quarter car, RK4 at the tick",
        inputs: &[MsgKind::Track, MsgKind::Force],
        required_inputs: &[],
        outputs: &[MsgKind::State],
        caps: Capabilities::NONE,
    };
    type Config = PlantModelConfig;

    fn parse(table: &ConfigTable) -> Result<PlantModelConfig, ConfigError> {
        from_table_or_default(table)
    }

    fn build(model: &PlantModelConfig, env: &BuildEnv) -> Result<Box<dyn Node>, NodeError> {
        Ok(Box::new(PlantNode::new(model, env.speed_mps)?))
    }
}
