//! `sa-low`: the target paper's semi-active-low mode, the MR damper held at a low current
//! (0.25 A by default: 0.0833 with the default command map, i_max = 3 A).

use crate::corner::clip01;
use crate::strategy::{resolve_level, Law, Strategy, StrategyInput};
use railcosim_msgs::{CommandMap, CommandValue, CORNERS, SA_L_AMPS};
use railcosim_runtime::NodeError;
use serde::{Deserialize, Serialize};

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

/// `sa-low`'s parameters: the keys of the controller's config with
/// `strategy = "sa-low"`, each optional (the defaults below), unknown keys refused.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// Level (default 0.25 A, the paper's Sa-L).
    pub level: CommandValue,
    /// Map used to resolve volts / amperes.
    pub command_map: CommandMap,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            level: CommandValue::Amps(SA_L_AMPS),
            command_map: CommandMap::default(),
        }
    }
}

impl Law for SaLow {
    type Params = Params;

    fn from_params(p: &Params) -> Result<Self, NodeError> {
        Self::new(resolve_level(&p.command_map, p.level)?)
    }
    fn command_map(p: &Params) -> Option<&CommandMap> {
        Some(&p.command_map)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use railcosim_msgs::PlantState;

    #[test]
    fn constant_whatever_the_state() {
        let mut s = SaLow::new(0.25 / 3.0).unwrap();
        let st = PlantState {
            body_velocity: [0.3; 4],
            stroke_rate: [-0.2; 4],
            ..Default::default()
        };
        assert_eq!(
            s.command(&StrategyInput {
                dt: 1e-3,
                state: &st,
                force: None
            }),
            [0.25 / 3.0; 4]
        );
        assert!(SaLow::new(1.2).is_err());
    }
}
