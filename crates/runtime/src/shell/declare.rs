//! Declares everything a node process needs on the Zenoh session: its input, control,
//! liveliness, event and query subscriptions (each callback only decodes, passes the item
//! through the admission gate, [`super::admit`], and hands it to one unbounded channel, so
//! a callback never blocks the session's receive thread) and its output and event
//! publishers.

use super::admit::{Admit, Gate, InputGate, Refusal};
use super::{zerr, ShellConfig, ShellError, StartSignal};
use crate::inbox::{Outbox, Payload};
use crate::node::Node;
use crate::schedule::ClockMode;
use railcosim_msgs::codec;
use railcosim_msgs::events::Event;
use railcosim_msgs::{keys, Envelope, MsgKind, SenderId};
use zenoh::bytes::Encoding;
use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::qos::CongestionControl;
use zenoh::query::{Query, Queryable};
use zenoh::sample::{Sample, SampleKind};
use zenoh::{Session, Wait};

/// One item handed from a Zenoh callback to the tick loop. Messages stay inline (no Box):
/// the channel moves them without an allocation each.
#[allow(clippy::large_enum_variant)]
pub(crate) enum Incoming {
    /// A decoded input message of any kind.
    Msg(Envelope<Payload>),
    /// The 1st, 2nd, 4th ... refusal of its `port:reason`, and that count.
    Rejected(&'static str, Refusal, u64),
    Live(String, bool),
    Start(StartSignal),
    Stop,
    Event(Box<Event>),
    Pace(u64),
    Done(String),
    Admin(Query),
    SummaryQuery(Query),
}

/// The declarations of one node (dropping it undeclares them).
pub(crate) struct Declared {
    _subs: Vec<Subscriber<()>>,
    _queryables: Vec<Queryable<()>>,
    /// The node's outputs.
    pub outputs: Outputs,
    /// The run's event topic (its own priority queue).
    pub events: Publisher<'static>,
}

/// Encodes and publishes the outputs of one tick.
pub(crate) struct Outputs {
    pubs: Vec<(MsgKind, Publisher<'static>)>,
    buf: Vec<u8>,
}

impl Outputs {
    /// Publishes every output `out` holds, stamped `tick`.
    pub(crate) fn publish(
        &mut self,
        out: &Outbox,
        tick: u64,
        sender: SenderId,
    ) -> Result<(), ShellError> {
        for (kind, p) in &self.pubs {
            if let Some(body) = out.payload(*kind) {
                let n = body.encode(tick, sender, &mut self.buf).map_err(zerr)?;
                p.put(&self.buf[..n]).wait().map_err(zerr)?;
            }
        }
        Ok(())
    }
}

/// Decodes an input of `kind` and passes it through `gate`. The header must name the node
/// of the key as sender ([`crate::key_identity`]): the damper listens to every node's
/// command port, and on the other ports a foreign sender is a spoof. A refusal is counted
/// and reaches the loop only at powers of two ([`super::admit`]).
fn decode_input(kind: MsgKind, gate: InputGate) -> impl Fn(Sample) -> Option<Incoming> {
    let port = kind.port();
    move |sample: Sample| {
        let bytes = sample.payload().to_bytes();
        let key = sample.key_expr().as_str();
        let checked = Payload::decode(kind, &bytes)
            .and_then(|env| {
                crate::key_identity::check_sender(key, kind, env.header.sender).map(|()| env)
            })
            .map_err(Refusal::from)
            .and_then(|env| {
                gate.admit(kind, env.header.sender, env.header.tick)
                    .map(|a| (a, env))
            });
        match checked {
            Ok((Admit::Take, env)) => Some(Incoming::Msg(env)),
            Ok((Admit::Resent | Admit::AfterLast, _)) => None,
            Err(r) => refused(gate.gate(), port, r),
        }
    }
}

/// Counts refusal `r` on `port`; the item for the loop when its count is a power of two.
fn refused(gate: &Gate, port: &'static str, r: Refusal) -> Option<Incoming> {
    let n = gate.count(port, &r);
    n.is_power_of_two()
        .then_some(Incoming::Rejected(port, r, n))
}

type Tx = flume::Sender<Incoming>;

/// Subscribes `key`, mapping each sample to at most one item on `tx`.
fn sub(
    session: &Session,
    key: String,
    tx: &Tx,
    f: impl Fn(Sample) -> Option<Incoming> + Send + Sync + 'static,
) -> Result<Subscriber<()>, ShellError> {
    let tx = tx.clone();
    session
        .declare_subscriber(key)
        .callback(move |s| {
            if let Some(m) = f(s) {
                let _ = tx.send(m);
            }
        })
        .wait()
        .map_err(zerr)
}

/// Declares a queryable handing its queries to the loop, at most
/// [`super::admit::QUERIES_PENDING_MAX`] waiting at once: more are answered at once with
/// an error and counted on `port`.
fn queryable(
    session: &Session,
    key: String,
    port: &'static str,
    (tx, gate): (&Tx, &std::sync::Arc<Gate>),
    wrap: fn(Query) -> Incoming,
) -> Result<Queryable<()>, ShellError> {
    let (tx, gate) = (tx.clone(), gate.clone());
    session
        .declare_queryable(key)
        .callback(move |q| {
            if gate.query_in() {
                let _ = tx.send(wrap(q));
                return;
            }
            let r = Refusal::QueriesBusy;
            let _ = q.reply_err(r.to_string()).wait();
            if let Some(m) = refused(&gate, port, r) {
                let _ = tx.send(m);
            }
        })
        .wait()
        .map_err(zerr)
}

/// The input subscriptions: one per wired input (commands from any node: a shadow
/// controller's too, the node picks by sender).
fn input_subs(
    session: &Session,
    cfg: &ShellConfig,
    tx: &Tx,
    gate: &std::sync::Arc<Gate>,
) -> Result<Vec<Subscriber<()>>, ShellError> {
    let run = cfg.run_id.as_str();
    let mut subs = Vec::new();
    for (kind, source) in &cfg.inputs {
        let key = match kind {
            MsgKind::Command => keys::any_node_port(run, kind.port()),
            _ => keys::port(run, source, kind.port()),
        };
        let gate = InputGate::new(gate, SenderId::new(source).ok());
        subs.push(sub(session, key, tx, decode_input(*kind, gate))?);
    }
    Ok(subs)
}

/// The pacing source's stamp in `s`, if its header names the node of its key and the stamp
/// is inside the run: a spoofed stamp past the end would let this node run unpaced to the
/// end (tests/flood.rs found it). Refusals are counted on port `pace`.
fn pace_of(gate: &Gate, kind: MsgKind, s: &Sample) -> Option<Incoming> {
    let checked = codec::decode_header(&s.payload().to_bytes())
        .and_then(|h| {
            crate::key_identity::check_sender(s.key_expr().as_str(), kind, h.sender).map(|()| h)
        })
        .map_err(Refusal::from)
        .and_then(|h| gate.within_run(kind, h.sender, h.tick).map(|()| h));
    match checked {
        Ok(h) => Some(Incoming::Pace(h.tick)),
        Err(r) => refused(gate, "pace", r),
    }
}

/// Control, pacing, events and completion subscriptions.
fn control_subs(
    session: &Session,
    cfg: &ShellConfig,
    tx: &Tx,
    gate: &std::sync::Arc<Gate>,
) -> Result<Vec<Subscriber<()>>, ShellError> {
    let run = cfg.run_id.as_str();
    let mut subs = Vec::new();
    if let (Some((src, kind, _)), ClockMode::Lockstep) = (&cfg.pace, cfg.mode) {
        let (gate, kind) = (gate.clone(), *kind);
        subs.push(sub(
            session,
            keys::port(run, src, kind.port()),
            tx,
            move |s| pace_of(&gate, kind, &s),
        )?);
    }
    subs.push(sub(session, keys::start(run), tx, |s| {
        serde_json::from_slice::<StartSignal>(&s.payload().to_bytes())
            .ok()
            .map(Incoming::Start)
    })?);
    subs.push(sub(session, keys::stop(run), tx, |_| Some(Incoming::Stop))?);
    let tx_live = tx.clone();
    subs.push(
        session
            .liveliness()
            .declare_subscriber(keys::alive_all(run))
            .history(true)
            .callback(move |s| {
                let name = keys::last_segment(s.key_expr().as_str()).to_owned();
                let _ = tx_live.send(Incoming::Live(name, s.kind() == SampleKind::Put));
            })
            .wait()
            .map_err(zerr)?,
    );
    if cfg.subscribe_events {
        subs.push(sub(session, keys::events(run), tx, |s| {
            serde_json::from_slice::<Event>(&s.payload().to_bytes())
                .ok()
                .map(|e| Incoming::Event(Box::new(e)))
        })?);
    }
    // Completion reports of the other nodes: a finished node's token loss is no loss.
    subs.push(sub(session, keys::done_all(run), tx, |s| {
        let name = s.key_expr().as_str().rsplit('/').next().unwrap_or("");
        Some(Incoming::Done(name.to_owned()))
    })?);
    Ok(subs)
}

/// Declares the node's subscriptions, queryables and publishers; items that pass `gate`
/// arrive on the returned channel.
pub(crate) fn declare(
    session: &Session,
    cfg: &ShellConfig,
    node: &dyn Node,
    gate: &std::sync::Arc<Gate>,
) -> Result<(Declared, flume::Receiver<Incoming>), ShellError> {
    let run = cfg.run_id.as_str();
    let (tx, rx) = flume::unbounded::<Incoming>();
    let mut subs = input_subs(session, cfg, &tx, gate)?;
    subs.extend(control_subs(session, cfg, &tx, gate)?);
    // Summary queries are answered at tick boundaries with the node's snapshot; admin
    // requests `<node>/admin/<what>` are applied at a tick boundary by the loop.
    let queryables = vec![
        queryable(
            session,
            keys::port(run, &cfg.node_name, "summary"),
            "summary",
            (&tx, gate),
            Incoming::SummaryQuery,
        )?,
        queryable(
            session,
            keys::admin(run, &cfg.node_name, "*"),
            "admin",
            (&tx, gate),
            Incoming::Admin,
        )?,
    ];
    drop(tx);

    let cc = match cfg.mode {
        ClockMode::Lockstep => CongestionControl::Block,
        ClockMode::Realtime => CongestionControl::Drop,
    };
    let mut outputs = Outputs {
        pubs: Vec::new(),
        buf: vec![0u8; 4096],
    };
    for kind in node.outputs() {
        let p = session
            .declare_publisher(keys::port(run, &cfg.node_name, kind.port()))
            .congestion_control(cc)
            .express(true)
            .wait()
            .map_err(zerr)?;
        outputs.pubs.push((*kind, p));
    }
    // Events travel in their own priority queue: when a slow subscriber's link is
    // congested, Zenoh drops the hot-path samples queued there (`Drop` in realtime), not
    // the few events the recorder builds its summary from.
    let events = session
        .declare_publisher(keys::events(run))
        .encoding(Encoding::APPLICATION_JSON)
        .priority(zenoh::qos::Priority::DataHigh)
        .wait()
        .map_err(zerr)?;
    Ok((
        Declared {
            _subs: subs,
            _queryables: queryables,
            outputs,
            events,
        },
        rx,
    ))
}
