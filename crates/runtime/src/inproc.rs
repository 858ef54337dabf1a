//! The in-memory bus: every node of a graph in one process, stepped in lockstep with the
//! same Jacobi schedule as the multi-process run (outputs of tick k from inputs of k-1), so
//! the two give byte-identical traces.

use crate::inbox::{Inbox, Outbox};
use crate::node::{Node, NodeError, TickCtx};
use crate::schedule::RunClock;
use railcosim_msgs::events::Event;
use railcosim_msgs::{MsgKind, SenderId};

/// One node of an in-process graph.
pub struct InprocNode {
    /// Node name (launch-file table name).
    pub name: String,
    /// Sender id stamped on its outputs.
    pub sender: SenderId,
    /// The model.
    pub node: Box<dyn Node>,
    /// For each input kind, the indices of the nodes whose output of that kind may feed it.
    /// The first is the wired source; the others (other controllers) are candidates the
    /// node can select through [`Node::expected_sender`].
    pub sources: Vec<(MsgKind, Vec<usize>)>,
}

/// An admin request applied at a tick boundary (live swap in a scripted in-process run).
#[derive(Debug, Clone)]
pub struct ScheduledAdmin {
    /// Tick whose step sees the change first.
    pub tick: u64,
    /// Index of the node.
    pub node: usize,
    /// Request name (`strategy`, `active-controller`).
    pub what: String,
    /// Request body.
    pub request: serde_json::Value,
}

/// A node failed.
#[derive(Debug, thiserror::Error)]
#[error("node {node:?} failed at tick {tick}: {error}")]
pub struct InprocError {
    /// Node name.
    pub node: String,
    /// Tick being computed.
    pub tick: u64,
    /// What the node said.
    pub error: NodeError,
}

/// Ticks between [`Node::flush`] calls.
pub const FLUSH_EVERY: u64 = 1000;

/// Runs the graph from tick 0 to `clock.end_tick`. `on_event` sees every event (after the
/// recorder has); `progress` is called with each finished tick that is a multiple of 1000.
/// Returns each node's summary from [`Node::finish`].
pub fn run(
    nodes: &mut [InprocNode],
    clock: RunClock,
    admin: &[ScheduledAdmin],
    on_event: &mut dyn FnMut(&Event),
    progress: &mut dyn FnMut(u64),
) -> Result<Vec<(String, serde_json::Value)>, InprocError> {
    let n = nodes.len();
    let mut prev: Vec<Outbox> = vec![Outbox::default(); n];
    let mut cur: Vec<Outbox> = vec![Outbox::default(); n];
    let mut events: Vec<Event> = Vec::new();
    let fail = |node: &InprocNode, tick, error| InprocError {
        node: node.name.clone(),
        tick,
        error,
    };

    for (i, nd) in nodes.iter_mut().enumerate() {
        let ctx = TickCtx {
            tick: 0,
            dt: clock.dt,
        };
        nd.node
            .init(&ctx, &mut prev[i])
            .map_err(|e| fail(nd, 0, e))?;
    }
    collect_events(nodes, &prev, 0, clock.dt, &mut events);
    deliver(nodes, &mut events, on_event);

    for k in 1..=clock.end_tick {
        let ctx = TickCtx {
            tick: k,
            dt: clock.dt,
        };
        for a in admin.iter().filter(|a| a.tick == k) {
            let nd = &mut nodes[a.node];
            nd.node
                .admin(&a.what, &a.request, &ctx)
                .map_err(|e| fail(nd, k, e))?;
        }
        for i in 0..n {
            let inbox = gather(nodes, i, &prev, k - 1);
            let out = &mut cur[i];
            out.clear();
            let nd = &mut nodes[i];
            nd.node
                .step(&ctx, &inbox, out)
                .map_err(|e| fail(nd, k, e))?;
        }
        std::mem::swap(&mut prev, &mut cur);
        collect_events(nodes, &prev, k, clock.dt, &mut events);
        deliver(nodes, &mut events, on_event);
        if k % FLUSH_EVERY == 0 {
            for nd in nodes.iter_mut() {
                nd.node.flush().map_err(|e| fail(nd, k, e))?;
            }
            progress(k);
        }
    }
    let mut summaries = Vec::with_capacity(n);
    for nd in nodes.iter_mut() {
        nd.node.flush().map_err(|e| fail(nd, clock.end_tick, e))?;
        let s = nd.node.finish().map_err(|e| fail(nd, clock.end_tick, e))?;
        summaries.push((nd.name.clone(), s));
    }
    Ok(summaries)
}

/// Builds node `i`'s inbox from the outputs stamped `tick`.
fn gather(nodes: &[InprocNode], i: usize, outs: &[Outbox], tick: u64) -> Inbox {
    let mut inbox = Inbox::default();
    let me = &nodes[i];
    for (kind, srcs) in &me.sources {
        let want = me.node.expected_sender(*kind);
        let src = match want {
            None => srcs.first().copied(),
            Some(id) => srcs.iter().copied().find(|&s| nodes[s].sender == id),
        };
        let Some(s) = src else { continue };
        let sender = nodes[s].sender;
        inbox.take_from(*kind, &outs[s], tick, sender);
    }
    inbox
}

fn collect_events(
    nodes: &[InprocNode],
    outs: &[Outbox],
    tick: u64,
    dt: f64,
    into: &mut Vec<Event>,
) {
    for (nd, o) in nodes.iter().zip(outs) {
        for e in o.events.iter() {
            into.push(Event {
                tick,
                t: tick as f64 * dt,
                node: nd.name.clone(),
                kind: e.to_kind(),
            });
        }
    }
}

fn deliver(nodes: &mut [InprocNode], events: &mut Vec<Event>, on_event: &mut dyn FnMut(&Event)) {
    for e in events.drain(..) {
        for nd in nodes.iter_mut() {
            nd.node.on_event(&e);
        }
        on_event(&e);
    }
}
