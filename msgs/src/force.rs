//! Damper force message: what the actuator node applies to the plant.

use crate::kind::{check_finite, Message, MsgKind};
use crate::{SenderId, CORNERS};
use serde::{Deserialize, Serialize};

/// `status` bit: the damper node is applying its fail-safe command.
pub const STATUS_FAILSAFE: u32 = 1;
/// `status` bit: at least one command this tick was out of range and clamped.
pub const STATUS_CLAMPED: u32 = 2;

/// Force of each secondary vertical damper, tension (extension-resisting) positive:
/// the carbody receives -F and the bogie +F at the corner.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct DamperForce {
    /// Force per corner [N].
    pub force: [f64; CORNERS],
    /// Normalised command actually applied per corner (after clamping or fail-safe) [-].
    pub command: [f64; CORNERS],
    /// Controller whose commands the node applies (the active controller id).
    pub active: SenderId,
    /// Status bits ([`STATUS_FAILSAFE`], [`STATUS_CLAMPED`]).
    pub status: u32,
}

impl Message for DamperForce {
    const KIND: MsgKind = MsgKind::Force;

    fn validate(&self) -> Result<(), String> {
        check_finite("force", &self.force)?;
        check_finite("command", &self.command)
    }
}
