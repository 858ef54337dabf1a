//! `sa-low`: the target paper's semi-active-low mode, the MR damper held at a low current
//! (0.25 A by default: 0.0833 with the default command map, i_max = 3 A).

use crate::corner::clip01;
use crate::strategy::{Strategy, StrategyInput};
use railcosim_msgs::CORNERS;
use railcosim_runtime::NodeError;

/// Constant low command on every corner.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SaLow {
    command: f64,
}

impl SaLow {
    /// Law holding the normalised `command` in [0, 1].
    pub fn new(command: f64) -> Result<Self, NodeError> {
        if !(0.0..=1.0).contains(&command) {
            return Err(NodeError::Config(format!(
                "sa-low level must be a command in [0, 1] (0 to i_max), got {command}"
            )));
        }
        Ok(Self { command })
    }
}

impl Strategy for SaLow {
    fn name(&self) -> &'static str {
        "sa-low"
    }
    fn command(&mut self, _input: &StrategyInput<'_>) -> [f64; CORNERS] {
        [clip01(self.command); CORNERS]
    }
}
