//! `sa-high`: the target paper's semi-active-high mode: the high current (1 A by default,
//! 0.333 with i_max = 3 A) at a corner while its secondary relative velocity exceeds a
//! threshold, the low current (0.25 A) otherwise.

use crate::corner::Corner;
use crate::strategy::{Strategy, StrategyInput};
use railcosim_msgs::CORNERS;
use railcosim_runtime::NodeError;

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
