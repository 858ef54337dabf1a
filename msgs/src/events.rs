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
    /// Realtime: the node overran and skipped ticks whose release had already passed
    /// (shedding, so that the run never drifts behind the wall clock). A shed tick publishes
    /// nothing: consumers hold the previous value (counted stale) and the recorder counts
    /// a gap.
    TicksShed {
        /// First skipped tick.
        first: u64,
        /// Last skipped tick.
        last: u64,
        /// Ticks this node has shed so far.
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
    /// A node's liveliness token disappeared (a killed process at once; a cut link after
    /// the transport lease).
    NodeLost {
        /// The node whose token disappeared (`node` is the reporting node).
        lost: String,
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

    #[test]
    fn every_kind_roundtrips() {
        // A field of a kind named like a field of `Event` would write a duplicate JSON key
        // that no subscriber can read back.
        let kinds = vec![
            EventKind::Rejected {
                port: "state".into(),
                reason: "too-short".into(),
                detail: "d".into(),
                count: 1,
            },
            EventKind::DeadlineMiss {
                late_us: 5,
                count: 2,
            },
            EventKind::StaleInput {
                port: "force".into(),
                count: 3,
            },
            EventKind::TicksShed {
                first: 7,
                last: 9,
                count: 3,
            },
            EventKind::FailSafeEnter { reason: "r".into() },
            EventKind::FailSafeExit,
            EventKind::CommandClamped { count: 4 },
            EventKind::ControllerSwap {
                from: "a".into(),
                to: "b".into(),
            },
            EventKind::StrategySwap {
                from: "a".into(),
                to: "b".into(),
            },
            EventKind::Gap {
                port: "state".into(),
                from_tick: 1,
                ticks: 2,
            },
            EventKind::NodeLost {
                lost: "controller".into(),
            },
            EventKind::Note { text: "n".into() },
        ];
        for kind in kinds {
            let e = Event {
                tick: 9,
                t: 0.009,
                node: "damper".into(),
                kind,
            };
            let back: Event =
                serde_json::from_slice(&e.to_json()).unwrap_or_else(|err| panic!("{e:?}: {err}"));
            assert_eq!(back, e);
        }
    }
}
