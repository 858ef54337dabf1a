//! The envelope every hot-path message travels in.

use crate::{MsgKind, SenderId};
use serde::{Deserialize, Serialize};

/// Schema version of the binary messages. Bump it whenever a field changes; decoders
/// reject any other value (`DecodeError::SchemaVersion`).
pub const SCHEMA_VERSION: u16 = 1;

/// Fixed header: 28 bytes on the wire (`<HHQ16s`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// Schema version, [`SCHEMA_VERSION`] for messages this build writes.
    pub schema: u16,
    /// Which body follows ([`MsgKind`] as `u16`).
    pub kind: u16,
    /// Tick the message is stamped with: outputs of tick k are computed from inputs
    /// stamped k-1 (Jacobi coupling).
    pub tick: u64,
    /// Node (or controller) that sent it.
    pub sender: SenderId,
}

/// A message with its header.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Envelope<T> {
    /// Header: schema version, kind, tick, sender.
    pub header: Header,
    /// The message itself.
    pub body: T,
}

impl<T> Envelope<T> {
    /// The same header around `f(body)` (e.g. a body wrapped in a payload enum).
    pub fn map<U>(self, f: impl FnOnce(T) -> U) -> Envelope<U> {
        Envelope {
            header: self.header,
            body: f(self.body),
        }
    }
}

impl<T: crate::Message> Envelope<T> {
    /// Wraps `body` with the current schema version and `T`'s kind.
    pub fn new(tick: u64, sender: SenderId, body: T) -> Self {
        Self {
            header: Header {
                schema: SCHEMA_VERSION,
                kind: T::KIND as u16,
                tick,
                sender,
            },
            body,
        }
    }

    /// Tick this message is stamped with.
    pub fn tick(&self) -> u64 {
        self.header.tick
    }
}

impl Header {
    /// The message kind, if the tag is known.
    pub fn msg_kind(&self) -> Option<MsgKind> {
        MsgKind::from_u16(self.kind)
    }
}
