//! `sa-high`: the target paper's semi-active-high mode: the high current (1 A by default,
//! 0.333 with i_max = 3 A) at a corner while its secondary relative velocity exceeds a
//! threshold, the low current (0.25 A) otherwise.

use crate::corner::Corner;
use crate::strategy::{resolve_level, Law, Strategy, StrategyInput};
use railcosim_msgs::{CommandMap, CommandValue, CORNERS, SA_H_AMPS, SA_L_AMPS};
use railcosim_runtime::NodeError;
use serde::{Deserialize, Serialize};

/// Default velocity threshold |x'| above which the high level is applied [m/s].
pub const DEFAULT_THRESHOLD: f64 = 0.02;

/// Threshold switch between two levels, per corner.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SaHigh {
    high: f64,
    low: f64,
    threshold: f64,
}

impl SaHigh {
    /// `high` while |x'| > `threshold` [m/s], else `low` (normalised commands).
    pub fn new(high: f64, low: f64, threshold: f64) -> Result<Self, NodeError> {
        for (name, v) in [("high", high), ("low", low)] {
            if !(0.0..=1.0).contains(&v) {
                return Err(NodeError::Config(format!(
                    "sa-high {name} must be a command in [0, 1], got {v}"
                )));
            }
        }
        if !(threshold.is_finite() && threshold >= 0.0) {
            return Err(NodeError::Config(format!(
                "sa-high threshold must be >= 0 m/s, got {threshold}"
            )));
        }
        Ok(Self {
            high,
            low,
            threshold,
        })
    }
}

impl Strategy for SaHigh {
    fn name(&self) -> &'static str {
        "sa-high"
    }
    fn command(&mut self, input: &StrategyInput<'_>) -> [f64; CORNERS] {
        std::array::from_fn(|c| {
            if Corner::of(input, c).xd.abs() > self.threshold {
                self.high
            } else {
                self.low
            }
        })
    }
}

/// `sa-high`'s parameters: the keys of the controller's config with
/// `strategy = "sa-high"`, each optional (the defaults below), unknown keys refused.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// High level (default 1 A, the paper's Sa-H).
    pub high: CommandValue,
    /// Low level (default 0.25 A).
    pub low: CommandValue,
    /// Stroke-rate threshold [m/s] ([`DEFAULT_THRESHOLD`]).
    pub threshold: f64,
    /// Map used to resolve volts / amperes.
    pub command_map: CommandMap,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            high: CommandValue::Amps(SA_H_AMPS),
            low: CommandValue::Amps(SA_L_AMPS),
            threshold: DEFAULT_THRESHOLD,
            command_map: CommandMap::default(),
        }
    }
}

impl Law for SaHigh {
    type Params = Params;

    fn from_params(p: &Params) -> Result<Self, NodeError> {
        Self::new(
            resolve_level(&p.command_map, p.high)?,
            resolve_level(&p.command_map, p.low)?,
            p.threshold,
        )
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
    fn high_only_above_the_threshold_per_corner() {
        let mut s = SaHigh::new(1.0 / 3.0, 1.0 / 12.0, 0.02).unwrap();
        let st = PlantState {
            stroke_rate: [0.03, -0.03, 0.01, -0.02],
            ..Default::default()
        };
        let c = s.command(&StrategyInput {
            dt: 1e-3,
            state: &st,
            force: None,
        });
        assert_eq!(c, [1.0 / 3.0, 1.0 / 3.0, 1.0 / 12.0, 1.0 / 12.0]);
        assert!(SaHigh::new(1.5, 0.1, 0.02).is_err());
        assert!(SaHigh::new(0.5, 0.1, -1.0).is_err());
    }
}
