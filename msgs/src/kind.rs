//! Message kinds: the tag in the header, and the trait every hot-path body implements.

use serde::{de::DeserializeOwned, Serialize};

/// Kind tag of a hot-path message (the `kind` field of the header).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(u16)]
pub enum MsgKind {
    /// [`crate::TrackIrregularity`]
    Track = 1,
    /// [`crate::PlantState`]
    State = 2,
    /// [`crate::DamperCommand`]
    Command = 3,
    /// [`crate::DamperForce`]
    Force = 4,
}

impl MsgKind {
    /// Every kind, in tag order.
    pub const ALL: [MsgKind; 4] = [
        MsgKind::Track,
        MsgKind::State,
        MsgKind::Command,
        MsgKind::Force,
    ];

    /// Kind for a wire tag.
    pub fn from_u16(tag: u16) -> Option<Self> {
        Self::ALL.into_iter().find(|k| *k as u16 == tag)
    }

    /// Port name used in launch files and key expressions (`<node>/<port>`).
    pub fn port(self) -> &'static str {
        match self {
            MsgKind::Track => "irregularity",
            MsgKind::State => "state",
            MsgKind::Command => "command",
            MsgKind::Force => "force",
        }
    }

    /// Kind for a port name.
    pub fn from_port(port: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.port() == port)
    }

    /// Short human name.
    pub fn name(self) -> &'static str {
        match self {
            MsgKind::Track => "track irregularity",
            MsgKind::State => "plant state",
            MsgKind::Command => "damper command",
            MsgKind::Force => "damper force",
        }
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
