//! The track node kind as the launcher sees it: name, ports, configuration and build.

use crate::node::{ProfileConfig, TrackConfig, TrackNode};
use railcosim_msgs::MsgKind;
use railcosim_runtime::kind::{
    from_table_or_default, BuildEnv, Capabilities, ConfigError, ConfigTable, NodeSpec, NodeType,
};
use railcosim_runtime::{Node, NodeError};

/// The `track` kind: one output, the rail under every wheelset at the RK4 stage times.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TrackKind;

impl NodeType for TrackKind {
    const SPEC: NodeSpec = NodeSpec {
        name: "track",
        about: "track irregularity generator: Eq. 19 harmonic, random PSD, bump or measured CSV",
        inputs: &[],
        required_inputs: &[],
        outputs: &[MsgKind::Track],
        caps: Capabilities::NONE,
    };
    type Config = ProfileConfig;

    fn parse(table: &ConfigTable) -> Result<ProfileConfig, ConfigError> {
        from_table_or_default(table)
    }

    fn build(profile: &ProfileConfig, env: &BuildEnv) -> Result<Box<dyn Node>, NodeError> {
        let cfg = TrackConfig::for_run(env.speed_mps, env.duration_s, env.seed);
        Ok(Box::new(TrackNode::new(profile.build(&cfg)?, cfg)))
    }
}
