//! `skyhook-onoff`: Karnopp's two-state skyhook (docs/damper-and-control.md §2.2): the high command while the
//! carbody velocity above the damper and the stroke rate have the same sign
//! (z'_c · x' > 0: the damper force that resists the stroke also opposes the carbody
//! motion), the low command otherwise.

use crate::corner::Corner;
use crate::strategy::{resolve_level, Law, Strategy, StrategyInput};
use railcosim_msgs::{CommandMap, CommandValue, CORNERS};
use railcosim_runtime::NodeError;
use serde::{Deserialize, Serialize};

/// On-off skyhook per corner.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SkyhookOnOff {
    high: f64,
    low: f64,
}

impl SkyhookOnOff {
    /// Law switching between the normalised commands `high` and `low`.
    pub fn new(high: f64, low: f64) -> Result<Self, NodeError> {
        for (name, v) in [("high", high), ("low", low)] {
            if !(0.0..=1.0).contains(&v) {
                return Err(NodeError::Config(format!(
                    "skyhook-onoff {name} must be a command in [0, 1], got {v}"
                )));
            }
        }
        Ok(Self { high, low })
    }

    /// The command for one corner.
    #[inline]
    pub fn corner(&self, c: &Corner) -> f64 {
        if c.zc_dot * c.xd > 0.0 {
            self.high
        } else {
            self.low
        }
    }
}

impl Strategy for SkyhookOnOff {
    fn name(&self) -> &'static str {
        "skyhook-onoff"
    }
    fn command(&mut self, input: &StrategyInput<'_>) -> [f64; CORNERS] {
        std::array::from_fn(|c| self.corner(&Corner::of(input, c)))
    }
}

/// `skyhook-onoff`'s parameters: the keys of the controller's config with
/// `strategy = "skyhook-onoff"`, each optional (the defaults below), unknown keys refused.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// Command while z'_c x' > 0 (default 1).
    pub high: CommandValue,
    /// Command otherwise (default 0).
    pub low: CommandValue,
    /// Map used to resolve volts / amperes.
    pub command_map: CommandMap,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            high: CommandValue::Normalised(1.0),
            low: CommandValue::Normalised(0.0),
            command_map: CommandMap::default(),
        }
    }
}

impl Law for SkyhookOnOff {
    type Params = Params;

    fn from_params(p: &Params) -> Result<Self, NodeError> {
        Self::new(
            resolve_level(&p.command_map, p.high)?,
            resolve_level(&p.command_map, p.low)?,
        )
    }
    fn command_map(p: &Params) -> Option<&CommandMap> {
        Some(&p.command_map)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn high_when_the_damper_force_opposes_the_carbody() {
        let s = SkyhookOnOff::new(0.9, 0.1).unwrap();
        let c = |zc_dot: f64, xd: f64| Corner {
            zc_dot,
            xd,
            ..Default::default()
        };
        // Carbody rising, stroke extending: the tension force pulls the carbody down.
        assert_eq!(s.corner(&c(0.05, 0.02)), 0.9);
        assert_eq!(s.corner(&c(-0.05, -0.02)), 0.9);
        // Carbody rising, stroke closing: the damper force would push it up: low.
        assert_eq!(s.corner(&c(0.05, -0.02)), 0.1);
        assert_eq!(s.corner(&c(0.0, 0.02)), 0.1);
        assert!(SkyhookOnOff::new(0.9, -0.1).is_err());
    }
}
