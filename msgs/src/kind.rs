//! Message kinds: the tag in the header, and the trait every hot-path body implements.

use serde::{de::DeserializeOwned, Serialize};

/// Calls macro `$m` with the list of hot-path message kinds, one line each:
/// `Variant = wire tag, slot name, body type, "port", "human name";`.
///
/// This list is the one place a message kind is named. [`MsgKind`] is generated from it
/// here; the runtime generates from it the step's input and output slots (`Inbox`,
/// `Outbox`), the decoded payload and the shells' decode, delivery and publication
/// (docs/cosim-protocol.md §4). A new message kind is its body type (a `Copy` struct
/// implementing [`Message`], with its byte layout in docs/byte-layout.md) plus one line here.
#[macro_export]
macro_rules! for_each_message {
    ($m:ident) => {
        $m! {
            Track = 1, track, $crate::TrackIrregularity, "irregularity", "track irregularity";
            State = 2, state, $crate::PlantState, "state", "plant state";
            Command = 3, command, $crate::DamperCommand, "command", "damper command";
            Force = 4, force, $crate::DamperForce, "force", "damper force";
        }
    };
}

/// Generates [`MsgKind`] from the [`for_each_message`] list.
macro_rules! msg_kind {
    ($($variant:ident = $tag:literal, $slot:ident, $ty:ty, $port:literal, $name:literal;)+) => {
        /// Kind tag of a hot-path message (the `kind` field of the header).
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
        #[repr(u16)]
        pub enum MsgKind {
            $(#[doc = concat!("A ", $name, " message.")] $variant = $tag,)+
        }

        impl MsgKind {
            /// Every kind, in tag order.
            pub const ALL: [MsgKind; [$($tag,)+].len()] = [$(MsgKind::$variant,)+];

            /// Port name used in launch files and key expressions (`<node>/<port>`).
            pub fn port(self) -> &'static str {
                match self {
                    $(MsgKind::$variant => $port,)+
                }
            }

            /// Short human name.
            pub fn name(self) -> &'static str {
                match self {
                    $(MsgKind::$variant => $name,)+
                }
            }
        }
    };
}

crate::for_each_message!(msg_kind);

impl MsgKind {
    /// Kind for a wire tag.
    pub fn from_u16(tag: u16) -> Option<Self> {
        Self::ALL.into_iter().find(|k| *k as u16 == tag)
    }

    /// Kind for a port name.
    pub fn from_port(port: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.port() == port)
    }
}

/// A hot-path message body.
pub trait Message: Copy + Default + Serialize + DeserializeOwned + Send + 'static {
    /// Kind tag written in the header.
    const KIND: MsgKind;
    /// Checks that every value is finite and in range; the error names the field.
    fn validate(&self) -> Result<(), String>;
}

/// Checks that every value of `values` is finite; the error names `field[i]`.
pub fn check_finite(field: &str, values: &[f64]) -> Result<(), String> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(format!("{field}[{i}] is {} (not finite)", values[i])),
    }
}

impl std::fmt::Display for MsgKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}
