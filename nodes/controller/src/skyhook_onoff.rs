//! `skyhook-onoff`: Karnopp's two-state skyhook (spec §2.2): the high command while the
//! carbody velocity above the damper and the stroke rate have the same sign
//! (z'_c · x' > 0: the damper force that resists the stroke also opposes the carbody
//! motion), the low command otherwise.

use crate::corner::Corner;
use crate::strategy::{Strategy, StrategyInput};
use railcosim_msgs::CORNERS;
use railcosim_runtime::NodeError;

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
