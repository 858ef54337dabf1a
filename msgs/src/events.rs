//! Monitoring events, published as JSON on `railcosim/<run>/events`.

use serde::{Deserialize, Serialize};

/// What happened. Serialised as `{"kind": "...", ...}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum EventKind {
    /// A payload on an input topic was rejected (undecodable, wrong schema, NaN, ...).
    Rejected {
        /// Input port.
        port: String,
        /// Stable reason code (`DecodeError::reason_code`).
        reason: String,
        /// Full message of the first rejection of this kind.
        detail: String,
        /// Rejections of this kind so far.
        count: u64,
    },
    /// Realtime: a deadline passed before the step ran.
    DeadlineMiss {
        /// Lateness [us].
        late_us: u64,
        /// Misses so far.
        count: u64,
    },
    /// Realtime: an input was held (zero-order hold) because the k-1 message was late.
    StaleInput {
        /// Input port.
        port: String,
        /// Stale inputs so far on that port.
        count: u64,
    },
    /// The damper node switched to its fail-safe command.
    FailSafeEnter {
        /// Why (missing commands, lost liveliness token).
        reason: String,
    },
    /// The damper node resumed the active controller's commands.
    FailSafeExit,
    /// A command value was out of [0, 1] and was clamped.
    CommandClamped {
        /// Clamped values so far.
        count: u64,
    },
    /// The damper node changed its active controller.
    ControllerSwap {
        /// Previous active id.
        from: String,
        /// New active id.
        to: String,
    },
    /// The controller changed strategy.
    StrategySwap {
        /// Previous strategy name.
        from: String,
        /// New strategy name.
        to: String,
    },
    /// The recorder found ticks with no message.
    Gap {
        /// Input port.
        port: String,
        /// First missing tick.
        from_tick: u64,
        /// Number of missing ticks.
        ticks: u64,
    },
    /// A node's liveliness token disappeared.
    NodeLost {
        /// The node.
        node: String,
    },
    /// Free-form note from a node.
    Note {
        /// Text.
        text: String,
    },
}

/// One event with its origin.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Event {
    /// Tick at which it happened.
    pub tick: u64,
    /// Simulation time [s].
    pub t: f64,
    /// Node that reports it.
    pub node: String,
    /// What happened.
    #[serde(flatten)]
    pub kind: EventKind,
}

impl Event {
    /// Encodes as JSON bytes.
    pub fn to_json(&self) -> Vec<u8> {
        serde_json::to_vec(self).unwrap_or_default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_shape() {
        let e = Event {
            tick: 5,
            t: 0.005,
            node: "damper".into(),
            kind: EventKind::FailSafeEnter {
                reason: "controller lost".into(),
            },
        };
        let v: serde_json::Value = serde_json::from_slice(&e.to_json()).unwrap();
        assert_eq!(v["kind"], "fail-safe-enter");
        assert_eq!(v["node"], "damper");
        assert_eq!(v["reason"], "controller lost");
        let back: Event = serde_json::from_value(v).unwrap();
        assert_eq!(back, e);
    }
}
