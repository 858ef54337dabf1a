//! The `Node` trait: a pure model behind the tick protocol.

use crate::inbox::{Inbox, Outbox};
use railcosim_msgs::{MsgKind, SenderId};

/// Time of the tick being computed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TickCtx {
    /// Tick k being produced (inputs are stamped k-1).
    pub tick: u64,
    /// Tick length [s].
    pub dt: f64,
}

impl TickCtx {
    /// Time of tick k, t_k = k dt [s].
    pub fn t(&self) -> f64 {
        self.tick as f64 * self.dt
    }
}

/// Error a node returns; it ends the run with the node named.
#[derive(Debug, thiserror::Error)]
pub enum NodeError {
    /// The model cannot go on (diverged state, speed too low, ...).
    #[error("{0}")]
    Model(String),
    /// A configuration value is unusable.
    #[error("bad configuration: {0}")]
    Config(String),
    /// Writing an output file failed (recorder flush).
    #[error("i/o: {0}")]
    Io(#[from] std::io::Error),
    /// An admin request was refused.
    #[error("admin request refused: {0}")]
    Admin(String),
}

/// Answer to an admin request (JSON body sent back to the querier).
pub type AdminReply = serde_json::Value;

/// A co-simulation node: a pure model stepped by a shell.
///
/// `step` does no I/O, reads no clock and allocates nothing: time is in [`TickCtx`], inputs
/// are in the [`Inbox`] (stamped k-1), outputs go to the [`Outbox`] (stamped k by the
/// shell). I/O a node needs (the recorder's files) happens in [`Node::flush`] and
/// [`Node::finish`], which the shell calls between steps.
pub trait Node: Send {
    /// Node kind (`track`, `plant`, `damper`, `controller`, `recorder`).
    fn kind(&self) -> &'static str;
    /// Message kinds this node reads, each on the input port named by [`MsgKind::port`].
    fn inputs(&self) -> &'static [MsgKind];
    /// Message kinds this node publishes.
    fn outputs(&self) -> &'static [MsgKind];
    /// Sender whose messages satisfy input `kind`; `None` accepts the wired source. The
    /// damper node answers its active controller for [`MsgKind::Command`].
    fn expected_sender(&self, _kind: MsgKind) -> Option<SenderId> {
        None
    }
    /// Whether lockstep waits for input `kind` at every tick. A node that can go on without
    /// it (the damper without commands, in fail-safe) answers `false` once it has decided to.
    fn must_wait_for(&self, _kind: MsgKind) -> bool {
        true
    }
    /// An event published by any node of the run (the recorder keeps them for its summary).
    fn on_event(&mut self, _event: &railcosim_msgs::events::Event) {}
    /// Called when the liveliness token of `sender` disappears (or reappears). `seen_at`
    /// is, in realtime, the tick of the wall clock when the shell saw the change (every
    /// message a process sent before it died is stamped at or before it, whatever this
    /// node's own lag); `None` in lockstep, where the node's last tick is the reference.
    fn on_liveliness(&mut self, _sender: SenderId, _alive: bool, _seen_at: Option<u64>) {}
    /// Outputs stamped 0, from the initial state.
    fn init(&mut self, ctx: &TickCtx, out: &mut Outbox) -> Result<(), NodeError>;
    /// Advances from t_{k-1} to t_k with the inputs stamped k-1, writing outputs stamped k.
    fn step(&mut self, ctx: &TickCtx, inbox: &Inbox, out: &mut Outbox) -> Result<(), NodeError>;
    /// Shell hook between steps for I/O (flushing recorded rows). Default: nothing.
    fn flush(&mut self) -> Result<(), NodeError> {
        Ok(())
    }
    /// Monitoring outputs (JSON) the shell publishes after each [`Node::flush`], as
    /// `(suffix, value)` on `railcosim/<run>/<node>/<suffix>` (the recorder's windowed
    /// `indices` and `progress`). Called outside `step`; may allocate. Default: none.
    fn publications(&mut self) -> Vec<(&'static str, serde_json::Value)> {
        Vec::new()
    }
    /// The node's summary so far (answers `railcosim/<run>/<node>/summary` queries during
    /// the run). Default: `Null`.
    fn snapshot(&self) -> serde_json::Value {
        serde_json::Value::Null
    }
    /// End of run: returns the node's summary (JSON; `Null` if it has none).
    fn finish(&mut self) -> Result<serde_json::Value, NodeError> {
        Ok(serde_json::Value::Null)
    }
    /// Admin request `what` (for example `strategy`, `active-controller`), applied by the
    /// shell at a tick boundary, just before `step` of the effective tick.
    fn admin(
        &mut self,
        what: &str,
        _request: &serde_json::Value,
        _ctx: &TickCtx,
    ) -> Result<AdminReply, NodeError> {
        Err(NodeError::Admin(format!(
            "node kind {} has no admin request {what:?}",
            self.kind()
        )))
    }
}

/// Inside `impl Node for W`: forwards to `self.<inner>` (a `Box<dyn Node>`) every method of a
/// wrapper that changes how a node is stepped, not what it is: `kind`, `inputs`, `outputs`,
/// `expected_sender`, `must_wait_for`, `init` and `admin`. The wrapper writes `step` and
/// whatever else it changes (`railcosim_runtime::frozen::Frozen`, the bench's timed node).
///
/// ```
/// use railcosim_runtime::{Inbox, Node, NodeError, Outbox, TickCtx};
/// struct Counted { inner: Box<dyn Node>, steps: u64 }
/// impl Node for Counted {
///     railcosim_runtime::forward_node_identity!(inner);
///     fn step(&mut self, ctx: &TickCtx, inbox: &Inbox, out: &mut Outbox) -> Result<(), NodeError> {
///         self.steps += 1;
///         self.inner.step(ctx, inbox, out)
///     }
/// }
/// ```
#[macro_export]
macro_rules! forward_node_identity {
    ($inner:ident) => {
        fn kind(&self) -> &'static str {
            self.$inner.kind()
        }
        fn inputs(&self) -> &'static [$crate::__MsgKind] {
            self.$inner.inputs()
        }
        fn outputs(&self) -> &'static [$crate::__MsgKind] {
            self.$inner.outputs()
        }
        fn expected_sender(&self, kind: $crate::__MsgKind) -> Option<$crate::__SenderId> {
            self.$inner.expected_sender(kind)
        }
        fn must_wait_for(&self, kind: $crate::__MsgKind) -> bool {
            self.$inner.must_wait_for(kind)
        }
        fn init(
            &mut self,
            ctx: &$crate::TickCtx,
            out: &mut $crate::Outbox,
        ) -> Result<(), $crate::NodeError> {
            self.$inner.init(ctx, out)
        }
        fn admin(
            &mut self,
            what: &str,
            request: &$crate::__serde_json::Value,
            ctx: &$crate::TickCtx,
        ) -> Result<$crate::AdminReply, $crate::NodeError> {
            self.$inner.admin(what, request, ctx)
        }
    };
}
