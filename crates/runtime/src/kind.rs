//! Node kinds that describe themselves.
//!
//! Every node crate defines one [`NodeType`]: its name, its ports with their message
//! types and its capabilities ([`NodeSpec`]), its configuration type, and how its model is
//! built for a run. The launch crate's registry (`crates/launch/src/kinds.rs`) lists these
//! types, one line each; the planner, the launcher, both runners and `describe` ask a
//! kind's spec instead of matching on kind names (docs/cosim-protocol.md §9).
//!
//! ```
//! use railcosim_msgs::MsgKind;
//! use railcosim_runtime::kind::{Capabilities, NodeSpec};
//! const ECHO: NodeSpec = NodeSpec {
//!     name: "echo",
//!     about: "republishes the plant state",
//!     inputs: &[MsgKind::State],
//!     required_inputs: &[MsgKind::State],
//!     outputs: &[MsgKind::State],
//!     caps: Capabilities::NONE,
//! };
//! assert!(ECHO.requires(MsgKind::State) && !ECHO.is_sink());
//! ```

use crate::node::{Node, NodeError};
use railcosim_msgs::{CommandMap, MsgKind};
use serde::de::DeserializeOwned;
use std::fmt::Debug;
use std::path::Path;
use std::time::Duration;

/// What a node kind does besides stepping, as the shells and the launcher need to know.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Capabilities {
    /// Serves the run summary (`<run>/summary`), publishes the monitoring topics
    /// (progress, windowed indices) and keeps the run's files: the recorder.
    pub summary: bool,
    /// Subscribes to every node's events (fail-safe intervals, swaps, losses).
    pub events: bool,
    /// May join a running realtime run (`--join`), be respawned (`--respawn`), and be lost
    /// once the run is going without ending it, because its consumers have a fail-safe
    /// (docs/cosim-protocol.md §6): the controller.
    pub joinable: bool,
}

impl Capabilities {
    /// No capability: a plain stepping node.
    pub const NONE: Self = Self {
        summary: false,
        events: false,
        joinable: false,
    };
}

/// A node kind's name, ports and capabilities.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NodeSpec {
    /// Name in launch files (`kind = "..."`) and in [`Node::kind`].
    pub name: &'static str,
    /// One line for `railcosim describe --kinds`.
    pub about: &'static str,
    /// Input ports, each named by [`MsgKind::port`].
    pub inputs: &'static [MsgKind],
    /// Inputs a launch file must wire.
    pub required_inputs: &'static [MsgKind],
    /// Output ports.
    pub outputs: &'static [MsgKind],
    /// What it does besides stepping.
    pub caps: Capabilities,
}

impl NodeSpec {
    /// Whether input `kind` must be wired.
    pub fn requires(&self, kind: MsgKind) -> bool {
        self.required_inputs.contains(&kind)
    }

    /// Whether the kind publishes nothing (it only observes the run).
    pub fn is_sink(&self) -> bool {
        self.outputs.is_empty()
    }
}

/// What a node needs from the run to build its model.
#[derive(Debug, Clone, Copy)]
pub struct BuildEnv<'a> {
    /// Vehicle speed [m/s].
    pub speed_mps: f64,
    /// Simulated duration [s].
    pub duration_s: f64,
    /// Run seed (random track).
    pub seed: u64,
    /// Last tick of the run.
    pub end_tick: u64,
    /// Settling time the statistics skip [s].
    pub settle_s: f64,
    /// The node's wired inputs: message kind and source node.
    pub inputs: &'a [(MsgKind, String)],
    /// Run folder (the recorder's files).
    pub out_dir: &'a Path,
    /// Run metadata (the recorder's summary).
    pub meta: &'a serde_json::Value,
}

/// A configuration value that cannot be used: the key (dotted path inside the node's
/// `config` table, when known) and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{message}")]
pub struct ConfigError {
    /// Dotted key inside `[nodes.<name>.config]`, if known.
    pub key: Option<String>,
    /// What is wrong.
    pub message: String,
}

impl ConfigError {
    /// Error about `key` of the config table.
    pub fn at(key: &str, message: impl Into<String>) -> Self {
        Self {
            key: Some(key.to_owned()),
            message: message.into(),
        }
    }
}

/// A node's `[nodes.<name>.config]` table as the launch file gives it.
pub type ConfigTable = toml::Table;

/// A node kind, as its crate defines it.
pub trait NodeType {
    /// Name, ports and capabilities.
    const SPEC: NodeSpec;
    /// The parsed `[nodes.<name>.config]` table.
    type Config: Clone + Debug + PartialEq + Send + Sync + 'static;

    /// Parses the config table: most kinds deserialise it as their config type with
    /// [`from_table_or_default`]; the damper's holds node options beside the model's keys,
    /// the recorder's is range-checked.
    fn parse(table: &ConfigTable) -> Result<Self::Config, ConfigError>;

    /// Builds the model for a run.
    fn build(config: &Self::Config, env: &BuildEnv) -> Result<Box<dyn Node>, NodeError>;

    /// The command map the node resolves or reads commands with, if it uses one: the
    /// planner refuses a file whose command writers and readers disagree
    /// (docs/damper-and-control.md §1.3). Default: none.
    fn command_map(_config: &Self::Config) -> Option<&CommandMap> {
        None
    }

    /// How long the node process keeps serving after the run's end (the recorder answers
    /// summary queries). Default: not at all.
    fn linger(_config: &Self::Config) -> Duration {
        Duration::ZERO
    }

    /// Rewrites a config table into this kind's passive-suspension baseline
    /// (`run.baseline = "passive"`: the same run with passive dampers). Default: unchanged.
    fn passive_baseline(_table: &mut ConfigTable) {}
}

/// Deserialises `table` as `T`, or gives `T::default()` for an empty table.
pub fn from_table_or_default<T: DeserializeOwned + Default>(
    table: &ConfigTable,
) -> Result<T, ConfigError> {
    if table.is_empty() {
        Ok(T::default())
    } else {
        from_table(table)
    }
}

/// Deserialises `table` as `T`; the error names the key where serde knows it.
pub fn from_table<T: DeserializeOwned>(table: &ConfigTable) -> Result<T, ConfigError> {
    serde_path_to_error::deserialize::<_, T>(toml::Value::Table(table.clone())).map_err(|e| {
        let path = e.path().to_string();
        ConfigError {
            key: (path != ".").then_some(path),
            message: e.inner().to_string(),
        }
    })
}
