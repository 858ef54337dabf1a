//! `passive`: the MR damper held at a fixed command (also the fail-safe law).

use crate::strategy::{Strategy, StrategyInput};
use railcosim_msgs::CORNERS;
use railcosim_runtime::NodeError;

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
