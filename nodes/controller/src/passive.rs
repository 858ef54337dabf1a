//! `passive`: the MR damper held at a fixed command (also the fail-safe law).

use crate::strategy::{Law, Strategy, StrategyInput};
use railcosim_msgs::CORNERS;
use railcosim_runtime::NodeError;
use serde::{Deserialize, Serialize};

/// Constant command on every corner.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Passive {
    command: f64,
}

impl Passive {
    /// Law holding `command` in [0, 1].
    pub fn new(command: f64) -> Result<Self, NodeError> {
        if !(0.0..=1.0).contains(&command) {
            return Err(NodeError::Config(format!(
                "passive command must be in [0, 1], got {command}"
            )));
        }
        Ok(Self { command })
    }
}

impl Strategy for Passive {
    fn name(&self) -> &'static str {
        "passive"
    }
    fn command(&mut self, _input: &StrategyInput<'_>) -> [f64; CORNERS] {
        [self.command; CORNERS]
    }
}

/// `passive`'s parameters: the keys of the controller's config with
/// `strategy = "passive"`, each optional (the defaults below), unknown keys refused.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// Normalised command on every corner [-] (default 0).
    pub command: f64,
}

impl Law for Passive {
    type Params = Params;

    fn from_params(p: &Params) -> Result<Self, NodeError> {
        Self::new(p.command)
    }
}
