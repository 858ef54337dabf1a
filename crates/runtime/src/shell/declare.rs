//! Declares everything a node process needs on the Zenoh session: its input, control,
//! liveliness, event and query subscriptions (each callback only decodes, passes the item
//! through the admission gate, [`super::admit`], and hands it to one unbounded channel, so
//! a callback never blocks the session's receive thread) and its output and event
//! publishers.

use super::admit::{Admit, Gate, InputGate, Refusal};
use super::{zerr, ShellConfig, ShellError, StartSignal};
use crate::inbox::{Outbox, Payload};
use crate::node::Node;
use crate::plane::{Bell, PlaneOutput};
use crate::schedule::ClockMode;
use railcosim_msgs::codec;
use railcosim_msgs::events::Event;
use railcosim_msgs::{keys, Envelope, MsgKind, SenderId};
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};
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
    /// Each output's publisher and, on the shared-memory plane, whether some Zenoh
    /// subscriber (a monitor) matches it: without one the put is skipped.
    pubs: Vec<(MsgKind, Publisher<'static>, Option<Heard>)>,
    buf: Vec<u8>,
    /// The outputs' rings on the shared-memory plane, and the stamp each took last (the
    /// start barrier's repeats of tick 0 go to Zenoh only).
    rings: Vec<(PlaneOutput, Option<u64>)>,
    node: String,
    /// How long a full ring may keep the writer waiting (the lockstep watchdog).
    watchdog: Duration,
    /// The run's end tick: its messages wake every reader (one waiting for a batch too).
    end_tick: u64,
    /// Set by the launcher's stop request: a writer waiting for a full ring gives up.
    stopped: Arc<AtomicBool>,
    /// Nodes whose liveliness token is gone: a full ring stops waiting for them.
    lost: Arc<LostNodes>,
    /// Realtime: a full ring drops the message instead of making the writer wait.
    drop_when_full: bool,
    /// Realtime: messages dropped per output port because a reader was a whole ring behind.
    pub dropped: BTreeMap<String, u64>,
}

/// The nodes whose liveliness token is gone, as the liveliness callback sees them (the
/// writer of a full ring reads it while the tick loop cannot).
#[derive(Default)]
struct LostNodes(std::sync::Mutex<Vec<String>>);

impl LostNodes {
    fn note(&self, name: &str, alive: bool) {
        let mut v = self.0.lock().unwrap_or_else(|e| e.into_inner());
        v.retain(|n| n != name);
        if !alive {
            v.push(name.to_owned());
        }
    }

    /// Detaches every lost reader of `r`.
    fn detach_from(&self, r: &mut PlaneOutput) {
        let v = self.0.lock().unwrap_or_else(|e| e.into_inner());
        for (i, reader) in r.readers.iter().enumerate() {
            if v.contains(reader) {
                r.ring.detach(i);
            }
        }
    }
}

impl Outputs {
    /// Publishes every output `out` holds, stamped `tick`: on Zenoh, and into its ring on
    /// the shared-memory plane (waiting while a reader is a ring behind in lockstep,
    /// dropping the message in realtime).
    pub(crate) fn publish(
        &mut self,
        out: &Outbox,
        tick: u64,
        sender: SenderId,
    ) -> Result<(), ShellError> {
        for (kind, p, heard) in &self.pubs {
            if let Some(body) = out.payload(*kind) {
                let n = body.encode(tick, sender, &mut self.buf).map_err(zerr)?;
                if heard.as_ref().is_none_or(Heard::now) {
                    p.put(&self.buf[..n]).wait().map_err(zerr)?;
                }
                let ring = self.rings.iter_mut().find(|(r, _)| r.kind == *kind);
                let Some((r, last)) = ring.filter(|(_, last)| *last != Some(tick)) else {
                    continue;
                };
                *last = Some(tick);
                if self.drop_when_full {
                    if !push_or_drop(r, &self.buf[..n], &self.lost, tick >= self.end_tick)? {
                        count_drop(&mut self.dropped, &self.node, r.kind, tick);
                    }
                    continue;
                }
                let wait = Waiting {
                    node: &self.node,
                    tick,
                    last: tick >= self.end_tick,
                    watchdog: self.watchdog,
                    stopped: &self.stopped,
                    lost: &self.lost,
                };
                push(r, &self.buf[..n], wait)?;
            }
        }
        Ok(())
    }
}

/// Whether a publisher has a matching subscriber, kept up to date by Zenoh's matching
/// listener (which it owns).
pub(crate) struct Heard {
    matching: Arc<AtomicBool>,
    _listener: zenoh::matching::MatchingListener<()>,
}

impl Heard {
    fn now(&self) -> bool {
        self.matching.load(Ordering::Relaxed)
    }
}

/// The matching state of `p` (Zenoh 1.10.2 calls a new listener at once when the
/// publisher already matches, and on every change after).
fn matching(p: &Publisher<'static>) -> Result<Heard, ShellError> {
    let matching = Arc::new(AtomicBool::new(false));
    let m = matching.clone();
    let listener = p
        .matching_listener()
        .callback(move |s| m.store(s.matching(), Ordering::Relaxed))
        .wait()
        .map_err(zerr)?;
    Ok(Heard {
        matching,
        _listener: listener,
    })
}

/// How a writer waits for a full ring: at most the watchdog, not past a stop request, and
/// not for a lost reader.
struct Waiting<'a> {
    node: &'a str,
    tick: u64,
    /// The run's last message on this ring.
    last: bool,
    watchdog: Duration,
    stopped: &'a AtomicBool,
    lost: &'a LostNodes,
}

/// Writes `msg` into the ring of `r` and rings its readers, waiting while the slowest
/// reader is a full ring behind (lockstep drops nothing, as Zenoh's `Block`; a lost reader
/// is no longer waited for, as Zenoh closes a dead peer's link): past the watchdog the
/// run ends naming that reader, and a stop request ends the wait. A full ring or the
/// run's last message rings the readers urgently (a sink that reads in batches wakes).
fn push(r: &mut PlaneOutput, msg: &[u8], w: Waiting<'_>) -> Result<(), ShellError> {
    let since = Instant::now();
    let mut full = false;
    while !r.ring.try_push(msg).map_err(zerr)? {
        if !full {
            full = true;
            r.ring_bells(true);
        }
        w.lost.detach_from(r);
        if r.ring.try_push(msg).map_err(zerr)? {
            break;
        }
        if w.stopped.load(Ordering::SeqCst) {
            return Err(ShellError::Stopped {
                node: w.node.to_owned(),
                tick: w.tick.saturating_sub(1),
            });
        }
        let slowest = r.ring.wait_space(Duration::from_millis(50));
        let waited = since.elapsed();
        if waited >= w.watchdog {
            return Err(ShellError::RingFull {
                node: w.node.to_owned(),
                tick: w.tick,
                port: r.kind.port(),
                reader: r.readers.get(slowest).cloned().unwrap_or_default(),
                waited,
            });
        }
    }
    r.ring_bells(full || w.last);
    Ok(())
}

/// Realtime: writes `msg` into the ring of `r` and rings its readers, unless the slowest
/// reader is a whole ring behind ([`crate::plane::ring::CAPACITY`] ticks, about a second
/// at 1 kHz): then the message is dropped (`false`) and the writer goes on, as with Zenoh's
/// `Drop` congestion control, since a realtime node never waits for a reader. A lost
/// reader is detached first; a full ring rings the readers urgently, as does the run's
/// `last` message.
fn push_or_drop(
    r: &mut PlaneOutput,
    msg: &[u8],
    lost: &LostNodes,
    last: bool,
) -> Result<bool, ShellError> {
    let mut pushed = r.ring.try_push(msg).map_err(zerr)?;
    if !pushed {
        lost.detach_from(r);
        pushed = r.ring.try_push(msg).map_err(zerr)?;
    }
    r.ring_bells(!pushed || last);
    Ok(pushed)
}

/// Counts a message of `kind` dropped at `tick` for a full ring; a warning at powers of two.
fn count_drop(dropped: &mut BTreeMap<String, u64>, node: &str, kind: MsgKind, tick: u64) {
    let c = dropped.entry(kind.port().to_owned()).or_insert(0);
    *c += 1;
    if c.is_power_of_two() {
        tracing::warn!(
            node,
            port = kind.port(),
            tick,
            dropped = *c,
            "a reader of the shared-memory ring is a whole ring behind: message dropped"
        );
    }
}

/// Decodes an input of `kind` and passes it through `gate` ([`input_item`]), with the node
/// of the sample's key as its source.
fn decode_input(kind: MsgKind, gate: InputGate) -> impl Fn(Sample) -> Option<Incoming> {
    move |sample: Sample| {
        let source = crate::key_identity::key_node(sample.key_expr().as_str());
        input_item(kind, &gate, source, &sample.payload().to_bytes())
    }
}

/// The item for the loop from an input message of `kind` from the port of node `source`
/// (its key's node, or its shared-memory ring's writer), if any. The header must name
/// `source` as sender ([`crate::key_identity`]): the damper listens to every node's command
/// port, and on the other ports a foreign sender is a spoof. A refusal is counted and
/// reaches the loop only at powers of two ([`super::admit`]).
pub(crate) fn input_item(
    kind: MsgKind,
    gate: &InputGate,
    source: &str,
    bytes: &[u8],
) -> Option<Incoming> {
    let checked = Payload::decode(kind, bytes)
        .and_then(|env| {
            crate::key_identity::check_source(source, kind, env.header.sender).map(|()| env)
        })
        .map_err(Refusal::from)
        .and_then(|env| {
            gate.admit(kind, env.header.sender, env.header.tick)
                .map(|a| (a, env))
        });
    match checked {
        Ok((Admit::Take, env)) => Some(Incoming::Msg(env)),
        Ok((Admit::Resent | Admit::AfterLast, _)) => None,
        Err(r) => refused(gate.gate(), kind.port(), r),
    }
}

/// Counts refusal `r` on `port`; the item for the loop when its count is a power of two.
fn refused(gate: &Gate, port: &'static str, r: Refusal) -> Option<Incoming> {
    let n = gate.count(port, &r);
    n.is_power_of_two()
        .then_some(Incoming::Rejected(port, r, n))
}

/// The loop's channel, and its doorbell on the shared-memory plane (the tick thread then
/// sleeps on the doorbell, so every item handed over rings it, urgently: whatever the
/// loop waits for on the rings, a Zenoh item wakes it).
#[derive(Clone)]
struct Tx {
    tx: flume::Sender<Incoming>,
    bell: Option<Arc<Bell>>,
}

impl Tx {
    fn send(&self, m: Incoming) {
        let _ = self.tx.send(m);
        if let Some(b) = &self.bell {
            b.ring_urgent();
        }
    }
}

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
                tx.send(m);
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
                tx.send(wrap(q));
                return;
            }
            let r = Refusal::QueriesBusy;
            let _ = q.reply_err(r.to_string()).wait();
            if let Some(m) = refused(&gate, port, r) {
                tx.send(m);
            }
        })
        .wait()
        .map_err(zerr)
}

/// The input subscriptions: one per wired input (commands from any node: a shadow
/// controller's too, the node picks by sender), except those the shared-memory plane
/// brings (`on_plane`).
fn input_subs(
    session: &Session,
    cfg: &ShellConfig,
    tx: &Tx,
    gate: &std::sync::Arc<Gate>,
    on_plane: &[MsgKind],
) -> Result<Vec<Subscriber<()>>, ShellError> {
    let run = cfg.run_id.as_str();
    let mut subs = Vec::new();
    for (kind, source) in cfg.inputs.iter().filter(|(k, _)| !on_plane.contains(k)) {
        let key = match kind {
            MsgKind::Command => keys::any_node_port(run, kind.port()),
            _ => keys::port(run, source, kind.port()),
        };
        let gate = InputGate::new(gate, SenderId::new(source).ok());
        subs.push(sub(session, key, tx, decode_input(*kind, gate))?);
    }
    Ok(subs)
}

/// The pacing source's stamp in a message from the port of node `source` (its key's node,
/// or its ring's writer), if its header names `source` and the stamp is inside the run: a
/// spoofed stamp past the end would let this node run unpaced to the end (tests/flood.rs
/// found it). Refusals are counted on port `pace`.
pub(crate) fn pace_item(
    gate: &Gate,
    kind: MsgKind,
    source: &str,
    bytes: &[u8],
) -> Option<Incoming> {
    let checked = codec::decode_header(bytes)
        .and_then(|h| crate::key_identity::check_source(source, kind, h.sender).map(|()| h))
        .map_err(Refusal::from)
        .and_then(|h| gate.within_run(kind, h.sender, h.tick).map(|()| h));
    match checked {
        Ok(h) => Some(Incoming::Pace(h.tick)),
        Err(r) => refused(gate, "pace", r),
    }
}

/// Control, pacing (unless the shared-memory plane brings it: `on_plane`), events and
/// completion subscriptions.
fn control_subs(
    session: &Session,
    cfg: &ShellConfig,
    tx: &Tx,
    gate: &std::sync::Arc<Gate>,
    (on_plane, stopped, lost): (&[MsgKind], &Arc<AtomicBool>, &Arc<LostNodes>),
) -> Result<Vec<Subscriber<()>>, ShellError> {
    let run = cfg.run_id.as_str();
    let mut subs = Vec::new();
    let paced = cfg.pace.as_ref().filter(|(_, k, _)| !on_plane.contains(k));
    if let (Some((src, kind, _)), ClockMode::Lockstep) = (paced, cfg.mode) {
        let (gate, kind) = (gate.clone(), *kind);
        subs.push(sub(
            session,
            keys::port(run, src, kind.port()),
            tx,
            move |s| {
                let source = crate::key_identity::key_node(s.key_expr().as_str());
                pace_item(&gate, kind, source, &s.payload().to_bytes())
            },
        )?);
    }
    subs.push(sub(session, keys::start(run), tx, |s| {
        serde_json::from_slice::<StartSignal>(&s.payload().to_bytes())
            .ok()
            .map(Incoming::Start)
    })?);
    let stop = stopped.clone();
    subs.push(sub(session, keys::stop(run), tx, move |_| {
        stop.store(true, Ordering::SeqCst);
        Some(Incoming::Stop)
    })?);
    let tx_live = tx.clone();
    let lost = lost.clone();
    subs.push(
        session
            .liveliness()
            .declare_subscriber(keys::alive_all(run))
            .history(true)
            .callback(move |s| {
                let name = keys::last_segment(s.key_expr().as_str()).to_owned();
                let alive = s.kind() == SampleKind::Put;
                lost.note(&name, alive);
                tx_live.send(Incoming::Live(name, alive));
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
/// arrive on the returned channel. With the shared-memory plane (`plane`) the inputs it
/// brings are not subscribed to, every item handed over rings the node's doorbell, and
/// the outputs also go to their rings.
pub(crate) fn declare(
    session: &Session,
    cfg: &ShellConfig,
    node: &dyn Node,
    gate: &std::sync::Arc<Gate>,
    plane: Option<(&Arc<Bell>, &[MsgKind], Vec<PlaneOutput>)>,
) -> Result<(Declared, flume::Receiver<Incoming>), ShellError> {
    let run = cfg.run_id.as_str();
    let (tx, rx) = flume::unbounded::<Incoming>();
    let (bell, on_plane, rings) = match plane {
        Some((b, k, r)) => (Some(b.clone()), k, r),
        None => (None, &[][..], Vec::new()),
    };
    let tx = Tx { tx, bell };
    let mut subs = input_subs(session, cfg, &tx, gate, on_plane)?;
    let stopped = Arc::new(AtomicBool::new(false));
    let lost = Arc::new(LostNodes::default());
    subs.extend(control_subs(
        session,
        cfg,
        &tx,
        gate,
        (on_plane, &stopped, &lost),
    )?);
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
        rings: rings.into_iter().map(|r| (r, None)).collect(),
        node: cfg.node_name.clone(),
        watchdog: cfg.watchdog,
        end_tick: cfg.clock.end_tick,
        stopped,
        lost,
        drop_when_full: cfg.mode == ClockMode::Realtime,
        dropped: BTreeMap::new(),
    };
    for kind in node.outputs() {
        let p = session
            .declare_publisher(keys::port(run, &cfg.node_name, kind.port()))
            .congestion_control(cc)
            .express(true)
            .wait()
            .map_err(zerr)?;
        let heard = if outputs.rings.is_empty() {
            None
        } else {
            Some(matching(&p)?)
        };
        outputs.pubs.push((*kind, p, heard));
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plane::ring::CAPACITY;
    use crate::plane::{PlaneSpec, RingSpec};

    /// The plant's state ring read by the damper and the recorder, as the plant writes it.
    fn plane() -> (tempfile::TempDir, PlaneSpec) {
        let dir = tempfile::tempdir().unwrap();
        let spec = PlaneSpec {
            dir: dir.path().to_path_buf(),
            rings: vec![RingSpec {
                source: "plant".into(),
                kind: MsgKind::State,
                readers: vec!["damper".into(), "recorder".into()],
            }],
        };
        spec.create(&["plant", "damper", "recorder"]).unwrap();
        (dir, spec)
    }

    #[test]
    fn a_realtime_writer_drops_for_a_full_ring_instead_of_waiting() {
        let (_d, spec) = plane();
        let mut plant = spec.open("plant").unwrap();
        let mut damper = spec.open("damper").unwrap();
        let mut recorder = spec.open("recorder").unwrap();
        let (lost, mut buf) = (LostNodes::default(), [0u8; 16]);
        let out = &mut plant.outputs[0];
        for _ in 0..CAPACITY {
            assert!(push_or_drop(out, &[1; 8], &lost, false).unwrap());
            assert_eq!(damper.inputs[0].ring.pop(0, &mut buf), Some(8));
        }
        // The recorder has read nothing: dropped at once, the ring unchanged.
        let seen = damper.bell.seen();
        assert!(!push_or_drop(out, &[2; 8], &lost, false).unwrap());
        assert_ne!(damper.bell.seen(), seen, "a full ring rings its readers");
        assert_eq!(damper.inputs[0].ring.pop(0, &mut buf), None);
        // One read by the recorder frees one slot.
        assert_eq!(recorder.inputs[0].ring.pop(1, &mut buf), Some(8));
        assert!(push_or_drop(out, &[3; 8], &lost, false).unwrap());
        assert!(!push_or_drop(out, &[4; 8], &lost, false).unwrap());
        // A recorder whose token is gone is no longer waited for.
        lost.note("recorder", false);
        assert!(push_or_drop(out, &[5; 8], &lost, false).unwrap());
        assert_eq!(damper.inputs[0].ring.pop(0, &mut buf), Some(8));
        assert_eq!(&buf[..8], &[3; 8]);
        assert_eq!(damper.inputs[0].ring.pop(0, &mut buf), Some(8));
        assert_eq!(&buf[..8], &[5; 8]);
    }

    #[test]
    fn drops_are_counted_per_port() {
        let mut dropped = BTreeMap::new();
        for tick in 1..=3 {
            count_drop(&mut dropped, "plant", MsgKind::State, tick);
        }
        count_drop(&mut dropped, "plant", MsgKind::Force, 4);
        assert_eq!(dropped.get("state"), Some(&3));
        assert_eq!(dropped.get("force"), Some(&1));
    }
}
