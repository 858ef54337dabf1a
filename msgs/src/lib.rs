//! Every message that crosses a railcosim process boundary.
//!
//! Hot-path messages ([`TrackIrregularity`], [`PlantState`], [`DamperCommand`],
//! [`DamperForce`]) are plain `Copy` structs of `f64`/`u64` and fixed arrays, wrapped in an
//! [`Envelope`] (schema version, message kind, tick, sender) and encoded by the one codec
//! module, [`codec`], as fixed little-endian records a Python or C client can read with
//! `struct` (layout in `docs/byte-layout.md`). Monitoring messages ([`events::Event`],
//! recorder indices and summaries) are JSON.

pub mod codec;
pub mod command;
pub mod command_map;
pub mod envelope;
pub mod events;
pub mod force;
pub mod keys;
pub mod kind;
pub mod sender;
pub mod state;
pub mod track;

pub use codec::{decode, encode, encoded_len, DecodeError, EncodeError};
pub use command::DamperCommand;
pub use command_map::{
    parse_command_list, CommandError, CommandMap, CommandValue, SA_H_AMPS, SA_L_AMPS,
};
pub use envelope::{Envelope, Header, SCHEMA_VERSION};
pub use force::DamperForce;
pub use kind::{Message, MsgKind};
pub use sender::SenderId;
pub use state::PlantState;
pub use track::{stage_time, RailSample, TrackIrregularity, STAGES};

/// Number of bogies in the vehicle.
pub const BOGIES: usize = 2;
/// Number of wheelsets in the vehicle.
pub const WHEELSETS: usize = 4;
/// Number of MR damper corners (one per bogie side): 0 front-left, 1 front-right,
/// 2 rear-left, 3 rear-right.
pub const CORNERS: usize = 4;
/// Carbody measuring points: 0 centre of gravity, 1 floor above the front bogie,
/// 2 floor above the rear bogie.
pub const POINTS: usize = 3;
