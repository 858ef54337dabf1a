//! The railcosim runtime: the [`Node`] trait every model implements, the in-process
//! lockstep scheduler ([`inproc`]), and (feature `zenoh`) the Zenoh shell that runs one
//! node per OS process with the Jacobi tick protocol in `lockstep` or `realtime` clock mode.
//!
//! Tick protocol: at tick k every node consumes the inputs stamped k-1 and publishes its
//! outputs stamped k; tick 0 is the node's initial output ([`Node::init`]). The one-tick
//! delay breaks the plant -> damper -> plant loop identically in every mode, so the
//! in-process and the multi-process lockstep runs give byte-identical traces.

pub mod cpu;
pub mod event;
pub mod frozen;
pub mod host_steal;
pub mod inbox;
pub mod inproc;
pub mod key_identity;
pub mod kind;
pub mod node;
pub mod plane;
pub mod priority;
pub mod rng;
pub mod schedule;

#[cfg(feature = "zenoh")]
pub mod clock;
#[cfg(feature = "zenoh")]
pub mod session;
#[cfg(feature = "zenoh")]
pub mod shell;
/// The Zenoh shell under its former name.
#[cfg(feature = "zenoh")]
pub use shell as zenoh_shell;

pub use event::{EventBuf, NodeEvent};
pub use inbox::{Inbox, Outbox, Stamped};
pub use kind::{BuildEnv, Capabilities, ConfigError, ConfigTable, NodeSpec, NodeType};
pub use node::{AdminReply, Node, NodeError, TickCtx};
#[doc(hidden)]
pub use railcosim_msgs::{MsgKind as __MsgKind, SenderId as __SenderId};
pub use rng::Rng;
pub use schedule::{ClockMode, RunClock};
#[doc(hidden)]
pub use serde_json as __serde_json;
