//! A node with its model taken out: [`Frozen`] steps the model once (tick 1) and then
//! repeats that step's outputs every tick, so a run of frozen nodes costs what the shell,
//! the transport and the wiring of its launch file cost, and the models nothing.
//!
//! Why: the hop-bound rate of two processes ping-ponging on two cores is not the limit of
//! five processes sharing those two cores. `railcosim bench` runs each file's processes
//! frozen beside the real run (`railcosim node --frozen`): the same graph, the same
//! sessions or rings, the same gather, pacing window and start barrier, so the ratio of the
//! two rates is the share of the transport's own limit that the run reaches (README,
//! Benchmarks).

use crate::inbox::{Inbox, Outbox};
use crate::node::{Node, NodeError, TickCtx};

/// A node that steps its model at tick 1 only and repeats that step's outputs after.
///
/// ```
/// use railcosim_msgs::MsgKind;
/// use railcosim_runtime::frozen::Frozen;
/// use railcosim_runtime::{Inbox, Node, NodeError, Outbox, TickCtx};
///
/// struct Counter(u64);
/// impl Node for Counter {
///     fn kind(&self) -> &'static str { "counter" }
///     fn inputs(&self) -> &'static [MsgKind] { &[] }
///     fn outputs(&self) -> &'static [MsgKind] { &[MsgKind::Command] }
///     fn init(&mut self, _: &TickCtx, _: &mut Outbox) -> Result<(), NodeError> { Ok(()) }
///     fn step(&mut self, _: &TickCtx, _: &Inbox, out: &mut Outbox) -> Result<(), NodeError> {
///         self.0 += 1;
///         out.command = Some(Default::default());
///         Ok(())
///     }
/// }
/// let mut n = Frozen::new(Box::new(Counter(0)));
/// let mut out = Outbox::default();
/// for tick in 1..=100 {
///     out.clear();
///     n.step(&TickCtx { tick, dt: 1e-3 }, &Inbox::default(), &mut out).unwrap();
///     assert!(out.command.is_some());
/// }
/// ```
pub struct Frozen {
    inner: Box<dyn Node>,
    /// The outputs of the model's one step, without its events (`None` before it).
    kept: Option<Outbox>,
}

impl Frozen {
    /// Freezes `inner`.
    pub fn new(inner: Box<dyn Node>) -> Self {
        Self { inner, kept: None }
    }
}

impl Node for Frozen {
    crate::forward_node_identity!(inner);

    /// The model's step the first time; after, its outputs again (no events: an event
    /// happens once). An [`Outbox`] holds only `Copy` fields: the copy allocates nothing.
    fn step(&mut self, ctx: &TickCtx, inbox: &Inbox, out: &mut Outbox) -> Result<(), NodeError> {
        if let Some(kept) = &self.kept {
            out.clone_from(kept);
            return Ok(());
        }
        self.inner.step(ctx, inbox, out)?;
        let mut kept = out.clone();
        kept.events.clear();
        self.kept = Some(kept);
        Ok(())
    }

    /// Nothing to write: the model stepped once.
    fn flush(&mut self) -> Result<(), NodeError> {
        Ok(())
    }

    /// No figures: a frozen model's are those of one tick.
    fn finish(&mut self) -> Result<serde_json::Value, NodeError> {
        Ok(serde_json::json!({ "frozen": true }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::event::NodeEvent;
    use railcosim_msgs::MsgKind;

    /// Counts its steps; writes a command stamped with the step count and an event.
    struct Counter(u64);

    impl Node for Counter {
        fn kind(&self) -> &'static str {
            "counter"
        }
        fn inputs(&self) -> &'static [MsgKind] {
            &[]
        }
        fn outputs(&self) -> &'static [MsgKind] {
            &[MsgKind::Command]
        }
        fn init(&mut self, _: &TickCtx, _: &mut Outbox) -> Result<(), NodeError> {
            Ok(())
        }
        fn step(&mut self, _: &TickCtx, _: &Inbox, out: &mut Outbox) -> Result<(), NodeError> {
            self.0 += 1;
            let mut c = railcosim_msgs::DamperCommand::default();
            c.command[0] = self.0 as f64;
            out.command = Some(c);
            out.events.push(NodeEvent::Note("stepped"));
            Ok(())
        }
        fn finish(&mut self) -> Result<serde_json::Value, NodeError> {
            Ok(serde_json::json!({ "steps": self.0 }))
        }
    }

    #[test]
    fn the_model_steps_once_and_its_outputs_repeat_without_its_events() {
        let mut n = Frozen::new(Box::new(Counter(0)));
        let mut out = Outbox::default();
        let mut firsts = Vec::new();
        for tick in 1..=5 {
            out.clear();
            n.step(&TickCtx { tick, dt: 1e-3 }, &Inbox::default(), &mut out)
                .unwrap();
            firsts.push((out.command.map(|c| c.command[0]), out.events.len()));
        }
        assert_eq!(
            firsts,
            [
                (Some(1.0), 1),
                (Some(1.0), 0),
                (Some(1.0), 0),
                (Some(1.0), 0),
                (Some(1.0), 0)
            ]
        );
        assert_eq!(n.finish().unwrap(), serde_json::json!({ "frozen": true }));
        assert_eq!(n.inner.finish().unwrap(), serde_json::json!({ "steps": 1 }));
    }
}
