//! Damper command message: what a controller asks of the MR dampers.

use crate::kind::{check_finite, Message, MsgKind};
use crate::CORNERS;
use serde::{Deserialize, Serialize};

/// One normalised command per damper corner.
///
/// The controller id is the envelope's sender; the damper node applies commands from the
/// active controller only. Values outside [0, 1] are clamped by the damper node and counted.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct DamperCommand {
    /// Normalised command per corner, 0 = no field, 1 = full field [-].
    pub command: [f64; CORNERS],
}

impl Message for DamperCommand {
    const KIND: MsgKind = MsgKind::Command;

    fn validate(&self) -> Result<(), String> {
        check_finite("command", &self.command)
    }
}
