//! Events a pure model raises during `step`: `Copy`, no strings, a fixed-size buffer.
//! The shell turns them into JSON [`railcosim_msgs::events::Event`]s.

use railcosim_msgs::events::EventKind;
use railcosim_msgs::SenderId;

/// An event raised by a model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NodeEvent {
    /// The damper node entered fail-safe.
    FailSafeEnter {
        /// `true`: the controller's liveliness token vanished; `false`: commands missing.
        token_lost: bool,
        /// Ticks without a fresh command.
        missing_ticks: u64,
    },
    /// The damper node left fail-safe.
    FailSafeExit,
    /// Command values were clamped into [0, 1].
    CommandClamped {
        /// Total clamped values so far.
        count: u64,
    },
    /// The damper node changed its active controller.
    ControllerSwap {
        /// Previous id.
        from: SenderId,
        /// New id.
        to: SenderId,
    },
    /// The controller changed strategy.
    StrategySwap {
        /// Previous strategy.
        from: &'static str,
        /// New strategy.
        to: &'static str,
    },
    /// A static note.
    Note(&'static str),
}

impl NodeEvent {
    /// JSON event kind.
    pub fn to_kind(self) -> EventKind {
        match self {
            NodeEvent::FailSafeEnter {
                token_lost,
                missing_ticks,
            } => EventKind::FailSafeEnter {
                reason: if token_lost {
                    "active controller's liveliness token disappeared".into()
                } else {
                    format!("no fresh command from the active controller for {missing_ticks} ticks")
                },
            },
            NodeEvent::FailSafeExit => EventKind::FailSafeExit,
            NodeEvent::CommandClamped { count } => EventKind::CommandClamped { count },
            NodeEvent::ControllerSwap { from, to } => EventKind::ControllerSwap {
                from: from.as_string(),
                to: to.as_string(),
            },
            NodeEvent::StrategySwap { from, to } => EventKind::StrategySwap {
                from: from.into(),
                to: to.into(),
            },
            NodeEvent::Note(text) => EventKind::Note { text: text.into() },
        }
    }
}

/// Capacity of an [`EventBuf`].
pub const EVENT_CAPACITY: usize = 8;

/// Fixed-capacity event buffer; events past the capacity are counted, not stored.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct EventBuf {
    items: [Option<NodeEvent>; EVENT_CAPACITY],
    len: usize,
    /// Events that did not fit.
    pub overflow: u64,
}

impl EventBuf {
    /// Adds an event.
    pub fn push(&mut self, e: NodeEvent) {
        if self.len < EVENT_CAPACITY {
            self.items[self.len] = Some(e);
            self.len += 1;
        } else {
            self.overflow += 1;
        }
    }

    /// Removes every event.
    pub fn clear(&mut self) {
        self.items = [None; EVENT_CAPACITY];
        self.len = 0;
        self.overflow = 0;
    }

    /// Events in order.
    pub fn iter(&self) -> impl Iterator<Item = NodeEvent> + '_ {
        self.items[..self.len].iter().flatten().copied()
    }

    /// Number of stored events.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether no event is stored.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
}
