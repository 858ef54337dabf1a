//! What the tick loop keeps between ticks, and how it handles each incoming item: input
//! messages into their queues, rejections counted, liveliness, control, admin and summary
//! queries answered at tick boundaries.

use super::admit::{Gate, Refusal};
use super::declare::Incoming;
use super::plane_in::PlaneIn;
use super::queue::{stamped, InputQueue};
use super::replies::ReplyBudget;
use super::{DoneReport, ShellConfig};
use crate::event::NodeEvent;
use crate::inbox::{Outbox, Payload, Stamped};
use crate::node::{Node, TickCtx};
use railcosim_msgs::events::{Event, EventKind};
use railcosim_msgs::{keys, MsgKind, SenderId};
use std::collections::{BTreeMap, HashSet};
use std::sync::Arc;
use std::time::Instant;
use zenoh::bytes::{Encoding, ZBytes};
use zenoh::pubsub::Publisher;
use zenoh::query::Query;
use zenoh::Wait;

/// Ticks one summary snapshot text answers queries for.
pub const SUMMARY_REUSE_TICKS: u64 = 100;

/// Everything the tick loop keeps between ticks.
pub(crate) struct LoopState<'a> {
    pub cfg: &'a ShellConfig,
    pub report: &'a mut DoneReport,
    /// Refusal counts and waiting queries, shared with the callbacks ([`super::admit`]).
    pub gate: Arc<Gate>,
    pub queues: BTreeMap<MsgKind, InputQueue>,
    pub sources: BTreeMap<MsgKind, String>,
    /// Sender id of the node wired to each input (messages of other senders on the same
    /// kind, e.g. a shadow controller's commands, are not taken unless the node asks).
    pub wired: BTreeMap<MsgKind, SenderId>,
    pending_admin: Vec<Query>,
    pub pending_events: Vec<EventKind>,
    pending_summary: Vec<Query>,
    /// Replies each kind may still send ([`super::replies`]).
    admin_budget: ReplyBudget,
    summary_budget: ReplyBudget,
    /// The snapshot text summary queries were last answered with (shared by every reply,
    /// not copied), and its tick.
    summary_text: Option<(u64, ZBytes)>,
    /// Nodes whose liveliness token has disappeared, and when (lockstep stops waiting for
    /// them [`super::LOST_GRACE`] later).
    pub lost: BTreeMap<SenderId, Instant>,
    pub paced_to: u64,
    /// Realtime: the run's tick 0 on this host's clock, for the wall-clock tick of a
    /// liveliness change ([`Node::on_liveliness`]).
    pub t0: Option<Instant>,
    pub stopped: bool,
    /// The rings this node reads on the shared-memory plane, and its doorbell.
    pub plane: Option<PlaneIn>,
    logged: HashSet<String>,
    /// Nodes whose completion report arrived.
    finished: HashSet<String>,
}

impl<'a> LoopState<'a> {
    pub fn new(cfg: &'a ShellConfig, report: &'a mut DoneReport) -> Self {
        Self {
            cfg,
            report,
            gate: Gate::new(cfg.clock.end_tick),
            queues: cfg
                .inputs
                .iter()
                .map(|(k, _)| (*k, InputQueue::default()))
                .collect(),
            sources: cfg.inputs.iter().map(|(k, s)| (*k, s.clone())).collect(),
            wired: cfg
                .inputs
                .iter()
                .filter_map(|(k, s)| SenderId::new(s).ok().map(|id| (*k, id)))
                .collect(),
            pending_admin: Vec::new(),
            pending_events: Vec::new(),
            pending_summary: Vec::new(),
            admin_budget: ReplyBudget::default(),
            summary_budget: ReplyBudget::default(),
            summary_text: None,
            lost: Default::default(),
            paced_to: 0,
            t0: None,
            stopped: false,
            plane: None,
            logged: Default::default(),
            finished: Default::default(),
        }
    }

    /// The sender an input is taken from: the one the node asks for, else the wired one.
    pub fn sender_of(&self, node: &dyn Node, kind: MsgKind) -> Option<SenderId> {
        sender_in(&self.wired, node, kind)
    }

    pub fn emit(&self, p: &Publisher<'_>, tick: u64, dt: f64, kind: EventKind) {
        let e = Event {
            tick,
            t: tick as f64 * dt,
            node: self.cfg.node_name.clone(),
            kind,
        };
        if let Err(err) = p.put(e.to_json()).wait() {
            tracing::warn!("event not published: {err}");
        }
    }

    /// Publishes the step's events and those the shell raised since the last call.
    pub fn publish_events(&mut self, p: &Publisher<'_>, out: &Outbox, tick: u64, dt: f64) {
        for e in out.events.iter() {
            self.emit(p, tick, dt, NodeEvent::to_kind(e));
        }
        for e in std::mem::take(&mut self.pending_events) {
            self.emit(p, tick, dt, e);
        }
    }

    /// Handles every item already waiting on the channel and in the plane's rings.
    pub fn drain(&mut self, rx: &flume::Receiver<Incoming>, node: &mut dyn Node) {
        while let Ok(m) = rx.try_recv() {
            self.handle(m, node);
        }
        self.poll_plane(node);
    }

    /// Handles every message waiting in the plane's rings; whether there was any.
    pub fn poll_plane(&mut self, node: &mut dyn Node) -> bool {
        let Some(mut p) = self.plane.take() else {
            return false;
        };
        let gate = self.gate.clone();
        let mut any = false;
        p.poll(&gate, |m| {
            any = true;
            self.handle(m, node);
        });
        self.plane = Some(p);
        any
    }

    /// Handles one incoming item; events it raises wait in `pending_events`.
    pub fn handle(&mut self, m: Incoming, node: &mut dyn Node) {
        if let Some(e) = self.handle_inner(m, node) {
            self.pending_events.push(e);
        }
    }

    fn handle_inner(&mut self, m: Incoming, node: &mut dyn Node) -> Option<EventKind> {
        match m {
            Incoming::Msg(e) => return self.push(e.body.kind(), stamped(e)),
            Incoming::Rejected(port, err, count) => return Some(self.rejected(port, &err, count)),
            Incoming::Live(name, alive) => return self.liveliness(name, alive, node),
            Incoming::Start(_) => {}
            Incoming::Stop => self.stopped = true,
            Incoming::Event(e) => node.on_event(&e),
            Incoming::Pace(t) => self.paced_to = self.paced_to.max(t),
            Incoming::Done(name) => {
                self.finished.insert(name);
            }
            Incoming::Admin(q) => self.pending_admin.push(q),
            Incoming::SummaryQuery(q) => self.pending_summary.push(q),
        }
        None
    }

    /// Records the `count`th refusal of its `port:reason` (a power of two: the gate passes
    /// on no others); logs the first of each, and raises an event.
    fn rejected(&mut self, port: &'static str, err: &Refusal, count: u64) -> EventKind {
        let key = format!("{port}:{}", err.reason_code());
        let c = self.report.rejected.entry(key.clone()).or_insert(0);
        *c = (*c).max(count);
        if self.logged.insert(key) {
            tracing::warn!(node = %self.cfg.node_name, port, "rejected payload: {err}");
        }
        EventKind::Rejected {
            port: port.into(),
            reason: err.reason_code().into(),
            detail: err.to_string(),
            count,
        }
    }

    /// Every refusal the gate counted, into the report (its totals, not only the powers
    /// of two the loop heard of).
    pub fn total_refusals(&mut self) {
        for (key, n) in self.gate.totals() {
            let c = self.report.rejected.entry(key).or_insert(0);
            *c = (*c).max(n);
        }
    }

    fn liveliness(&mut self, name: String, alive: bool, node: &mut dyn Node) -> Option<EventKind> {
        if let Ok(id) = SenderId::new(&name) {
            let dt = self.cfg.clock.dt;
            let seen_at = self.t0.map(|t0| wall_tick(t0, Instant::now(), dt));
            node.on_liveliness(id, alive, seen_at);
            if alive {
                self.lost.remove(&id);
            } else {
                self.lost.entry(id).or_insert_with(Instant::now);
            }
        }
        (!alive && !self.finished.contains(&name)).then_some(EventKind::NodeLost { lost: name })
    }

    /// Queues `s`, or counts it refused when its sender's queue is full.
    fn push(&mut self, kind: MsgKind, s: Stamped<Payload>) -> Option<EventKind> {
        let q = self.queues.get_mut(&kind)?;
        if q.push(s) {
            return None;
        }
        let r = Refusal::QueueFull {
            kind,
            sender: s.sender,
            tick: s.tick,
        };
        let n = self.gate.count(kind.port(), &r);
        n.is_power_of_two()
            .then(|| self.rejected(kind.port(), &r, n))
    }

    /// Answers pending summary queries (at most [`super::admit::QUERIES_PER_TICK`], no faster than
    /// [`super::replies::REPLIES_PER_S`]) at tick `tick` with
    /// the node's snapshot. One snapshot text serves the queries of
    /// [`SUMMARY_REUSE_TICKS`] ticks, up to the next flush (whose publications it must
    /// not predate): a flood of summary queries costs one snapshot per 100 ticks.
    pub fn answer_summary_queries(&mut self, node: &dyn Node, tick: u64) {
        if self.pending_summary.is_empty() {
            return;
        }
        let allowed = self.summary_budget.allowed(Instant::now());
        if allowed == 0 {
            return;
        }
        let flush = crate::inproc::FLUSH_EVERY;
        let reusable = self
            .summary_text
            .as_ref()
            .is_some_and(|(t, _)| tick < t + SUMMARY_REUSE_TICKS && tick / flush == t / flush);
        if !reusable {
            self.summary_text = Some((tick, ZBytes::from(node.snapshot().to_string())));
        }
        let snap = self
            .summary_text
            .as_ref()
            .map(|(_, s)| s.clone())
            .unwrap_or_default();
        let n = self.pending_summary.len().min(allowed);
        self.summary_budget.spend(n);
        for q in self.pending_summary.drain(..n) {
            self.gate.query_out();
            let key = q.key_expr().clone();
            if let Err(e) = q
                .reply(key, snap.clone())
                .encoding(Encoding::APPLICATION_JSON)
                .wait()
            {
                tracing::warn!("summary reply failed: {e}");
            }
        }
    }

    /// Applies the admin requests due at tick `ctx.tick` and answers them, at most
    /// [`super::admit::QUERIES_PER_TICK`] and no faster than [`super::replies::REPLIES_PER_S`] (the
    /// others wait for the next tick, in order).
    pub fn apply_admin(&mut self, node: &mut dyn Node, ctx: &TickCtx) {
        if self.pending_admin.is_empty() {
            return;
        }
        let allowed = self.admin_budget.allowed(Instant::now());
        let mut keep = Vec::new();
        let mut answered = 0;
        for q in self.pending_admin.drain(..) {
            if answered == allowed {
                keep.push(q);
                continue;
            }
            let what = keys::last_segment(q.key_expr().as_str()).to_owned();
            let body: serde_json::Value = q
                .payload()
                .and_then(|p| serde_json::from_slice(&p.to_bytes()).ok())
                .unwrap_or(serde_json::Value::Null);
            let at = body
                .get("at_tick")
                .and_then(|v| v.as_u64())
                .unwrap_or(ctx.tick);
            if at > ctx.tick {
                keep.push(q);
                continue;
            }
            answered += 1;
            self.gate.query_out();
            let reply = match node.admin(&what, &body, ctx) {
                Ok(mut v) => {
                    if let Some(o) = v.as_object_mut() {
                        o.insert("effective_tick".into(), ctx.tick.into());
                        o.insert("ok".into(), true.into());
                    }
                    v
                }
                Err(e) => serde_json::json!({ "ok": false, "error": e.to_string() }),
            };
            let key = q.key_expr().clone();
            if let Err(e) = q
                .reply(key, reply.to_string())
                .encoding(Encoding::APPLICATION_JSON)
                .wait()
            {
                tracing::warn!("admin reply failed: {e}");
            }
        }
        self.admin_budget.spend(answered);
        self.pending_admin = keep;
    }
}

/// The tick of a run whose tick 0 was at `t0`, at `now`, with ticks of `dt` [s]: the
/// newest stamp a node of that run can have published by then (before tick 0: 0).
pub(crate) fn wall_tick(t0: Instant, now: Instant, dt: f64) -> u64 {
    (now.saturating_duration_since(t0).as_secs_f64() / dt).floor() as u64
}

/// The sender an input of `kind` is taken from: the one `node` asks for, else the one
/// `wired` to it.
pub(crate) fn sender_in(
    wired: &BTreeMap<MsgKind, SenderId>,
    node: &dyn Node,
    kind: MsgKind,
) -> Option<SenderId> {
    node.expected_sender(kind).or(wired.get(&kind).copied())
}

#[cfg(test)]
mod tests {
    use super::wall_tick;
    use std::time::{Duration, Instant};

    #[test]
    fn the_wall_tick_is_the_newest_stamp_published_by_then() {
        let t0 = Instant::now();
        let at = |us| t0 + Duration::from_micros(us);
        assert_eq!(wall_tick(at(5_000), t0, 1e-3), 0, "before tick 0");
        assert_eq!(wall_tick(t0, at(999), 1e-3), 0);
        assert_eq!(wall_tick(t0, at(1_000), 1e-3), 1, "released at t0 + dt");
        assert_eq!(wall_tick(t0, at(7_200_500), 1e-3), 7_200);
    }
}
