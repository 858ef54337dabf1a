//! Inputs and outputs of one step: one optional slot per message kind (every node kind has
//! at most one input and one output of each kind), all `Copy`, so nothing is allocated.
//!
//! The slots, the decoded [`Payload`] and their dispatch over [`MsgKind`] are generated
//! from the message list of `railcosim_msgs::for_each_message` (docs/cosim-protocol.md §4):
//! a new message kind gets its slots here without an edit.

use crate::event::EventBuf;
use railcosim_msgs::{codec, DecodeError, EncodeError, Envelope, MsgKind, SenderId};

/// A received message with its stamp.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stamped<T> {
    /// Tick the sender stamped it with.
    pub tick: u64,
    /// Who sent it.
    pub sender: SenderId,
    /// Realtime only: true when this is a held (zero-order hold) value older than k-1.
    pub stale: bool,
    /// The message.
    pub body: T,
}

impl<T> Stamped<T> {
    /// A fresh (not stale) message.
    pub fn fresh(tick: u64, sender: SenderId, body: T) -> Self {
        Self {
            tick,
            sender,
            stale: false,
            body,
        }
    }

    /// The same stamp around another body.
    pub fn with<U>(&self, body: U) -> Stamped<U> {
        Stamped {
            tick: self.tick,
            sender: self.sender,
            stale: self.stale,
            body,
        }
    }
}

/// Generates [`Inbox`], [`Outbox`] and [`Payload`] from the message list.
macro_rules! slots {
    ($($variant:ident = $tag:literal, $slot:ident, $ty:ty, $port:literal, $name:literal;)+) => {
        /// Inputs of one step (stamped k-1, or held in realtime mode).
        #[derive(Debug, Clone, Copy, Default, PartialEq)]
        pub struct Inbox {
            $(#[doc = concat!("The ", $name, " input, if wired and received.")]
            pub $slot: Option<Stamped<$ty>>,)+
        }

        impl Inbox {
            /// Stamp of the input of `kind`, if present.
            pub fn tick_of(&self, kind: MsgKind) -> Option<u64> {
                match kind {
                    $(MsgKind::$variant => self.$slot.map(|m| m.tick),)+
                }
            }

            /// Whether the input of `kind` is a held (stale) value.
            pub fn is_stale(&self, kind: MsgKind) -> bool {
                match kind {
                    $(MsgKind::$variant => self.$slot.is_some_and(|m| m.stale),)+
                }
            }

            /// Clears the slot of `kind`.
            pub fn clear(&mut self, kind: MsgKind) {
                match kind {
                    $(MsgKind::$variant => self.$slot = None,)+
                }
            }

            /// Marks the slot of `kind` stale (held value).
            pub fn mark_stale(&mut self, kind: MsgKind) {
                match kind {
                    $(MsgKind::$variant => self.$slot.iter_mut().for_each(|m| m.stale = true),)+
                }
            }

            /// Puts a received message into its slot.
            pub fn put(&mut self, m: Stamped<Payload>) {
                match m.body {
                    $(Payload::$variant(b) => self.$slot = Some(m.with(b)),)+
                }
            }

            /// Fills the slot of `kind` from `out`'s output, stamped `tick` by `sender`
            /// (the in-process bus), or empties it when `out` has none.
            pub fn take_from(&mut self, kind: MsgKind, out: &Outbox, tick: u64, sender: SenderId) {
                match kind {
                    $(MsgKind::$variant => {
                        self.$slot = out.$slot.map(|b| Stamped::fresh(tick, sender, b))
                    })+
                }
            }
        }

        /// Outputs of one step (stamped k by the shell) and the events the step raised.
        #[derive(Debug, Clone, Default, PartialEq)]
        pub struct Outbox {
            $(#[doc = concat!("The ", $name, " output, if the step wrote one.")]
            pub $slot: Option<$ty>,)+
            /// Events raised by this step.
            pub events: EventBuf,
        }

        impl Outbox {
            /// Empties every slot (the shell calls it before each step).
            pub fn clear(&mut self) {
                $(self.$slot = None;)+
                self.events.clear();
            }

            /// Whether the output of `kind` was written.
            pub fn has(&self, kind: MsgKind) -> bool {
                match kind {
                    $(MsgKind::$variant => self.$slot.is_some(),)+
                }
            }

            /// The output of `kind`, if written.
            pub fn payload(&self, kind: MsgKind) -> Option<Payload> {
                match kind {
                    $(MsgKind::$variant => self.$slot.map(Payload::$variant),)+
                }
            }
        }

        /// A message body of any kind, kept inline (`Copy`, no `Box`): the shells' queues
        /// move it without an allocation each.
        #[allow(clippy::large_enum_variant)]
        #[derive(Debug, Clone, Copy, PartialEq)]
        pub enum Payload {
            $(#[doc = concat!("A ", $name, ".")] $variant($ty),)+
        }

        impl Payload {
            /// Its kind.
            pub fn kind(&self) -> MsgKind {
                match self {
                    $(Payload::$variant(_) => MsgKind::$variant,)+
                }
            }

            /// Decodes a message of `kind` (header checked against it).
            pub fn decode(kind: MsgKind, bytes: &[u8]) -> Result<Envelope<Payload>, DecodeError> {
                match kind {
                    $(MsgKind::$variant => codec::decode::<$ty>(bytes).map(|e| e.map(Payload::$variant)),)+
                }
            }

            /// Encodes it stamped `tick` by `sender` into `buf`; the encoded length.
            pub fn encode(self, tick: u64, sender: SenderId, buf: &mut [u8]) -> Result<usize, EncodeError> {
                match self {
                    $(Payload::$variant(b) => codec::encode(&Envelope::new(tick, sender, b), buf),)+
                }
            }
        }

        $(impl From<$ty> for Payload {
            fn from(b: $ty) -> Self {
                Payload::$variant(b)
            }
        })+
    };
}

railcosim_msgs::for_each_message!(slots);
