//! The strategy interface and the launch-file selection of a strategy.

use crate::passive::Passive;
use railcosim_msgs::{DamperForce, PlantState, CORNERS};
use railcosim_runtime::NodeError;
use serde::{Deserialize, Serialize};

/// What a strategy sees at tick k (all stamped k-1).
#[derive(Debug, Clone, Copy)]
pub struct StrategyInput<'a> {
    /// Tick length [s].
    pub dt: f64,
    /// Plant state at t_{k-1}.
    pub state: &'a PlantState,
    /// Damper forces and applied commands stamped k-1, if wired.
    pub force: Option<&'a DamperForce>,
}

/// A control law: plant state in, one normalised command per corner out.
///
/// `command` does no I/O, reads no clock and allocates nothing.
pub trait Strategy: Send {
    /// Name as written in launch files.
    fn name(&self) -> &'static str;
    /// Command per corner in [0, 1].
    fn command(&mut self, input: &StrategyInput<'_>) -> [f64; CORNERS];
    /// Called when this strategy takes over from `previous_command` (live swap), so that
    /// stateful laws (PI, PID) can start bumplessly.
    fn take_over(&mut self, _previous_command: &[f64; CORNERS]) {}
}

/// Strategy selection and parameters (`strategy = "..."` in the controller's config).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "strategy", rename_all = "kebab-case", deny_unknown_fields)]
pub enum StrategyConfig {
    /// Constant command on every corner.
    Passive {
        /// Normalised command [-].
        #[serde(default)]
        command: f64,
    },
}

impl Default for StrategyConfig {
    fn default() -> Self {
        StrategyConfig::Passive { command: 0.0 }
    }
}

impl StrategyConfig {
    /// Builds the strategy.
    pub fn build(&self) -> Result<Box<dyn Strategy>, NodeError> {
        match *self {
            StrategyConfig::Passive { command } => Ok(Box::new(Passive::new(command)?)),
        }
    }
}
