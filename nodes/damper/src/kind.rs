//! The damper node kind as the launcher sees it: name, ports, the config table (the
//! model's keys beside the node's options), build, command map and passive baseline.

use crate::node::{DamperConfig, DamperModelConfig, DamperNode};
use railcosim_msgs::{CommandMap, CommandValue, MsgKind, SenderId};
use railcosim_runtime::kind::{
    from_table, BuildEnv, Capabilities, ConfigError, ConfigTable, NodeSpec, NodeType,
};
use railcosim_runtime::{Node, NodeError};
use serde::Deserialize;

/// Keys of the damper config that are node options, not model keys.
pub const OPTION_KEYS: [&str; 3] = ["active", "failsafe_after_ticks", "failsafe_command"];

/// Damper options besides the model (`active`, `failsafe_after_ticks`, `failsafe_command`
/// beside the model's own keys in `[nodes.<damper>.config]`).
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DamperOptionsFile {
    /// Initially active controller (default: the node wired to the `command` input).
    #[serde(default)]
    pub active: Option<String>,
    /// Fail-safe after more than this many ticks without a fresh command (default
    /// [`crate::node::DEFAULT_FAILSAFE_AFTER_TICKS`], 30).
    #[serde(default)]
    pub failsafe_after_ticks: Option<u64>,
    /// Fail-safe command: a normalised number or `"0.25A"` / `"0.3V"` (default Sa-L).
    #[serde(default)]
    pub failsafe_command: Option<CommandValue>,
}

/// Damper model and options: the parsed config table.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DamperOptions {
    /// Model.
    pub model: DamperModelConfig,
    /// Node options.
    pub options: DamperOptionsFile,
}

/// The `damper` kind: four dampers, one per corner of the secondary suspension, stepped
/// from the plant's corner strokes and the active controller's commands.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DamperKind;

impl NodeType for DamperKind {
    const SPEC: NodeSpec = NodeSpec {
        name: "damper",
        about: "four secondary vertical dampers: passive, or MR (modified Bouc-Wen) with fail-safe",
        inputs: &[MsgKind::State, MsgKind::Command],
        required_inputs: &[MsgKind::State],
        outputs: &[MsgKind::Force],
        caps: Capabilities::NONE,
    };
    type Config = DamperOptions;

    /// The node options and the model's keys share one table: each is parsed as its own
    /// type, so that an unknown key is refused by the model.
    fn parse(table: &ConfigTable) -> Result<DamperOptions, ConfigError> {
        let (opts, model): (ConfigTable, ConfigTable) = table
            .clone()
            .into_iter()
            .partition(|(k, _)| OPTION_KEYS.contains(&k.as_str()));
        let options: DamperOptionsFile = from_table(&opts)?;
        if let Some(a) = &options.active {
            SenderId::new(a).map_err(|e| ConfigError::at("active", e.to_string()))?;
        }
        let model = if model.is_empty() {
            DamperModelConfig::default()
        } else {
            from_table(&model)?
        };
        Ok(DamperOptions { model, options })
    }

    /// The active controller is `active`, else the node wired to the `command` input, else
    /// `controller`.
    fn build(d: &DamperOptions, env: &BuildEnv) -> Result<Box<dyn Node>, NodeError> {
        let wired = env
            .inputs
            .iter()
            .find(|(k, _)| *k == MsgKind::Command)
            .map(|(_, s)| s.as_str());
        let active = d
            .options
            .active
            .as_deref()
            .or(wired)
            .unwrap_or("controller");
        let active = SenderId::new(active)
            .map_err(|e| NodeError::Config(format!("active controller: {e}")))?;
        let defaults = DamperConfig::default();
        let o = &d.options;
        Ok(Box::new(DamperNode::new(&DamperConfig {
            model: d.model.clone(),
            active,
            failsafe_after_ticks: o
                .failsafe_after_ticks
                .unwrap_or(defaults.failsafe_after_ticks),
            failsafe_command: o.failsafe_command.unwrap_or(defaults.failsafe_command),
        })?))
    }

    fn command_map(d: &DamperOptions) -> Option<&CommandMap> {
        d.model.command_map()
    }

    /// The passive baseline's dampers keep their node options and take the passive law.
    fn passive_baseline(table: &mut ConfigTable) {
        table.retain(|k, _| OPTION_KEYS.contains(&k));
        table.insert("model".into(), "passive".into());
    }
}
