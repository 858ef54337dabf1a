//! The Zenoh shell: runs one [`Node`] in its own OS process.
//!
//! Zenoh callbacks only decode and hand over to an unbounded channel (so a callback never
//! blocks the session's receive thread, which would stall every other input); the tick loop
//! runs on the calling thread with Zenoh's synchronous `.wait()` API. In `lockstep` the loop
//! steps tick k as soon as it holds every input stamped k-1; in `realtime` it steps at
//! absolute deadlines and holds late inputs. Bad payloads are rejected, counted, logged
//! once per kind and published as events; they never stop the node.

use crate::clock::{instant_of_unix_ns, percentile, set_rt_priority, wait_until};
use crate::event::NodeEvent;
use crate::inbox::{Inbox, Outbox, Stamped};
use crate::node::{Node, NodeError, TickCtx};
use crate::schedule::{ClockMode, RunClock};
use railcosim_msgs::codec::{self, DecodeError};
use railcosim_msgs::events::{Event, EventKind};
use railcosim_msgs::{
    keys, DamperCommand, DamperForce, Envelope, Message, MsgKind, PlantState, SenderId,
    TrackIrregularity,
};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, HashMap, VecDeque};
use std::time::{Duration, Instant};
use zenoh::bytes::Encoding;
use zenoh::pubsub::Publisher;
use zenoh::qos::CongestionControl;
use zenoh::query::Query;
use zenoh::sample::{Sample, SampleKind};
use zenoh::{Session, Wait};

/// How one node process runs.
#[derive(Debug, Clone)]
pub struct ShellConfig {
    /// Run id (key prefix `railcosim/<run>/`).
    pub run_id: String,
    /// Node name (launch-file table name).
    pub node_name: String,
    /// Sender id stamped on outputs.
    pub sender: SenderId,
    /// Clock mode.
    pub mode: ClockMode,
    /// Tick length and end tick.
    pub clock: RunClock,
    /// Wired inputs: kind and source node name.
    pub inputs: Vec<(MsgKind, String)>,
    /// Lockstep watchdog: waiting this long for an input ends the run with an error naming
    /// its source.
    pub watchdog: Duration,
    /// How long to wait for the launcher's start signal.
    pub start_timeout: Duration,
    /// Lockstep pacing of a node without inputs: it may run at most `window` ticks ahead of
    /// the output `(node, kind)` it is paced on.
    pub pace: Option<(String, MsgKind, u64)>,
    /// Subscribe to the run's events and hand them to [`Node::on_event`] (the recorder).
    pub subscribe_events: bool,
    /// Also publish the node's final summary on `recorder/summary` and answer queries there.
    pub serves_summary: bool,
    /// `SCHED_FIFO` priority for the tick thread (realtime), if any.
    pub rt_priority: Option<i32>,
    /// With `serves_summary`: keep answering summary queries with the final summary this
    /// long after the end (zero: stop at once).
    pub linger: Duration,
}

/// The start signal the launcher publishes (JSON).
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct StartSignal {
    /// Wall-clock time of tick 0 [ns since the Unix epoch] (realtime); lockstep ignores it.
    pub t0_unix_ns: u64,
}

/// What a node reports when it ends (JSON on `control/done/<node>`).
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct DoneReport {
    /// Node name.
    pub node: String,
    /// Whether the node ran to the end tick without error.
    pub ok: bool,
    /// The error, if any.
    pub error: Option<String>,
    /// Lockstep watchdog: the node this one waited for in vain.
    pub blamed: Option<String>,
    /// Last tick stepped.
    pub ticks: u64,
    /// Rejected payloads per `port:reason`.
    pub rejected: BTreeMap<String, u64>,
    /// Realtime: stale (held) inputs per port.
    pub stale: BTreeMap<String, u64>,
    /// Realtime: deadline misses (a step that ended after the next tick's deadline).
    pub deadline_misses: u64,
    /// Realtime: median release jitter [us].
    pub jitter_p50_us: u32,
    /// Realtime: 99th-percentile release jitter [us].
    pub jitter_p99_us: u32,
    /// Realtime: largest release jitter [us]: the worst stall of the tick loop.
    pub jitter_max_us: u32,
    /// Realtime: tick whose release was the latest (where `jitter_max_us` happened).
    #[serde(default)]
    pub jitter_max_tick: u64,
    /// Wall time of the tick loop [s].
    pub wall_s: f64,
    /// Realtime join ([`Entry::Join`]): the first tick this process stepped.
    #[serde(default)]
    pub joined_at: Option<u64>,
    /// The node's own summary ([`Node::finish`]).
    pub summary: serde_json::Value,
}

/// A shell failure.
#[derive(Debug, thiserror::Error)]
pub enum ShellError {
    /// Zenoh refused an operation.
    #[error("zenoh: {0}")]
    Zenoh(String),
    /// The node's model failed.
    #[error("node {node:?} failed at tick {tick}: {error}")]
    Node {
        /// Node name.
        node: String,
        /// Tick being computed.
        tick: u64,
        /// The model's error.
        error: NodeError,
    },
    /// Lockstep watchdog: an input never came.
    #[error("node {node:?} waited {waited:?} at tick {tick} for {port} from node {source_node:?}: node {source_node:?} stopped answering")]
    Watchdog {
        /// Waiting node.
        node: String,
        /// Tick being computed.
        tick: u64,
        /// Input port.
        port: &'static str,
        /// Node that did not answer.
        source_node: String,
        /// How long it waited.
        waited: Duration,
    },
    /// No start signal.
    #[error("node {0:?}: no start signal from the launcher within the start timeout")]
    NoStart(String),
    /// A mid-run join was impossible.
    #[error("node {node:?} cannot join the running run: {reason}")]
    Join {
        /// Node name.
        node: String,
        /// Why.
        reason: String,
    },
    /// Stopped from outside before the end tick.
    #[error("node {node:?} stopped by the launcher at tick {tick}")]
    Stopped {
        /// Node name.
        node: String,
        /// Last tick stepped.
        tick: u64,
    },
}

fn zerr(e: impl std::fmt::Display) -> ShellError {
    ShellError::Zenoh(e.to_string())
}

// Messages stay inline (no Box): the channel moves them without an allocation each.
#[allow(clippy::large_enum_variant)]
enum Incoming {
    Track(Envelope<TrackIrregularity>),
    State(Envelope<PlantState>),
    Command(Envelope<DamperCommand>),
    Force(Envelope<DamperForce>),
    Rejected(&'static str, DecodeError),
    Live(String, bool),
    Start(StartSignal),
    Stop,
    Event(Box<Event>),
    Pace(u64),
    Done(String),
    Admin(Query),
    SummaryQuery(Query),
}

/// Per-input message queue (per sender for commands).
#[derive(Default)]
struct InputQueue {
    by_sender: HashMap<SenderId, VecDeque<Stamped<Payload>>>,
    last_used: Option<Stamped<Payload>>,
}

// Inline `Copy` payloads, for the same reason.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Copy)]
enum Payload {
    Track(TrackIrregularity),
    State(PlantState),
    Command(DamperCommand),
    Force(DamperForce),
}

impl InputQueue {
    fn push(&mut self, s: Stamped<Payload>) {
        self.by_sender.entry(s.sender).or_default().push_back(s);
    }

    /// Lockstep: the message stamped exactly `tick` from `sender` (or any sender), dropping
    /// older ones. The first one that arrived wins; it is looked for in the whole queue, so
    /// messages stamped ahead (a duplicate, a foreign publisher's) cannot hide it.
    fn take_exact(&mut self, tick: u64, sender: Option<SenderId>) -> Option<Stamped<Payload>> {
        let mut found = None;
        for (id, q) in self.by_sender.iter_mut() {
            while q.front().is_some_and(|m| m.tick < tick) {
                q.pop_front();
            }
            if sender.is_none_or(|s| s == *id) {
                if let Some(i) = q.iter().position(|m| m.tick == tick) {
                    found = q.remove(i);
                }
            }
        }
        if found.is_some() {
            self.last_used = found;
        }
        found
    }

    /// Realtime: the newest message stamped <= `tick`, else the held one marked stale.
    fn take_latest(&mut self, tick: u64, sender: Option<SenderId>) -> Option<Stamped<Payload>> {
        let mut newest: Option<Stamped<Payload>> = None;
        for (id, q) in self.by_sender.iter_mut() {
            let mut last = None;
            while q.front().is_some_and(|m| m.tick <= tick) {
                last = q.pop_front();
            }
            if sender.is_none_or(|s| s == *id) {
                if let Some(m) = last {
                    newest = Some(m);
                }
            }
        }
        match newest {
            Some(m) => {
                self.last_used = Some(m);
                Some(m)
            }
            None => self
                .last_used
                .filter(|m| sender.is_none_or(|s| s == m.sender))
                .map(|mut m| {
                    m.stale = true;
                    m
                }),
        }
    }
}

fn put_into(inbox: &mut Inbox, m: Stamped<Payload>) {
    match m.body {
        Payload::Track(b) => inbox.track = Some(m.with(b)),
        Payload::State(b) => inbox.state = Some(m.with(b)),
        Payload::Command(b) => inbox.command = Some(m.with(b)),
        Payload::Force(b) => inbox.force = Some(m.with(b)),
    }
}

fn stamped<T>(env: Envelope<T>, wrap: fn(T) -> Payload) -> Stamped<Payload> {
    Stamped {
        tick: env.header.tick,
        sender: env.header.sender,
        stale: false,
        body: wrap(env.body),
    }
}

/// Encodes and publishes the outputs of one tick.
struct Outputs {
    pubs: Vec<(MsgKind, Publisher<'static>)>,
    buf: Vec<u8>,
}

impl Outputs {
    fn publish(&mut self, out: &Outbox, tick: u64, sender: SenderId) -> Result<(), ShellError> {
        for (kind, p) in &self.pubs {
            let n = match kind {
                MsgKind::Track => out
                    .track
                    .map(|b| codec::encode(&Envelope::new(tick, sender, b), &mut self.buf)),
                MsgKind::State => out
                    .state
                    .map(|b| codec::encode(&Envelope::new(tick, sender, b), &mut self.buf)),
                MsgKind::Command => out
                    .command
                    .map(|b| codec::encode(&Envelope::new(tick, sender, b), &mut self.buf)),
                MsgKind::Force => out
                    .force
                    .map(|b| codec::encode(&Envelope::new(tick, sender, b), &mut self.buf)),
            };
            if let Some(n) = n {
                let n = n.map_err(zerr)?;
                p.put(&self.buf[..n]).wait().map_err(zerr)?;
            }
        }
        Ok(())
    }
}

fn decode_into<T: Message>(
    port: &'static str,
    wrap: fn(Envelope<T>) -> Incoming,
) -> impl Fn(Sample) -> Option<Incoming> {
    move |sample: Sample| {
        let bytes = sample.payload().to_bytes();
        Some(match codec::decode::<T>(&bytes) {
            Ok(env) => wrap(env),
            Err(e) => Incoming::Rejected(port, e),
        })
    }
}

/// [`decode_into`] for commands, which also must come from the node of their key
/// ([`crate::key_identity`]): the damper listens to every node's command port.
fn decode_command(port: &'static str) -> impl Fn(Sample) -> Option<Incoming> {
    move |sample: Sample| {
        let bytes = sample.payload().to_bytes();
        let checked = codec::decode::<DamperCommand>(&bytes).and_then(|env| {
            let key = sample.key_expr().as_str();
            crate::key_identity::check_sender(key, MsgKind::Command, env.header.sender)
                .map(|()| env)
        });
        Some(match checked {
            Ok(env) => Incoming::Command(env),
            Err(e) => Incoming::Rejected(port, e),
        })
    }
}

/// How a node process enters the run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Entry {
    /// Waits for the launcher's start signal and steps from tick 1 (every normal run).
    #[default]
    FromStart,
    /// Realtime only: joins a run that is already going (a respawned controller). It asks
    /// the launchers for the start signal (a query on `control/start`), publishes its
    /// initial outputs stamped `k0 - 1` and steps from `k0`, the first tick at least
    /// [`JOIN_MARGIN_TICKS`] ahead of the wall clock ([`join_tick`]). Lockstep refuses: a
    /// node cannot resume mid-run there without a replay of every input since tick 0.
    Join,
}

/// Ticks of slack a joining node leaves itself between the query answer and its first
/// deadline (initialisation and the first publication happen in between).
pub const JOIN_MARGIN_TICKS: u64 = 5;

/// First tick a node joining at wall time `now_unix_ns` steps, for a run whose tick 0 was
/// at `t0_unix_ns` with ticks of `dt` [s]: the tick in progress plus
/// [`JOIN_MARGIN_TICKS`]; 1 if the run has not started yet.
pub fn join_tick(t0_unix_ns: u64, now_unix_ns: u64, dt: f64) -> u64 {
    if now_unix_ns <= t0_unix_ns || dt.is_nan() || dt <= 0.0 {
        return 1;
    }
    let elapsed = (now_unix_ns - t0_unix_ns) as f64 * 1e-9;
    (elapsed / dt).floor() as u64 + 1 + JOIN_MARGIN_TICKS
}

/// Runs `node` to the end tick (or until stopped or failed) and returns its report. The
/// caller publishes nothing else; the report is also published on `control/done/<node>`.
pub fn run_node(session: &Session, node: Box<dyn Node>, cfg: &ShellConfig) -> DoneReport {
    run_node_with(session, node, cfg, Entry::FromStart)
}

/// [`run_node`] with a choice of [`Entry`].
pub fn run_node_with(
    session: &Session,
    mut node: Box<dyn Node>,
    cfg: &ShellConfig,
    entry: Entry,
) -> DoneReport {
    let started = Instant::now();
    let mut report = DoneReport {
        node: cfg.node_name.clone(),
        ..Default::default()
    };
    let mut token = None;
    let result = run_inner(session, node.as_mut(), cfg, &mut report, entry, &mut token);
    report.wall_s = started.elapsed().as_secs_f64();
    match result {
        Ok(summary) => {
            report.ok = true;
            report.summary = summary;
        }
        Err(e) => {
            tracing::error!(node = %cfg.node_name, "{e}");
            report.ok = false;
            report.error = Some(e.to_string());
            if let ShellError::Watchdog { source_node, .. } = &e {
                report.blamed = Some(source_node.clone());
            }
            // Keep whatever the node has recorded so far.
            if let Err(fe) = node.flush() {
                tracing::error!(node = %cfg.node_name, "flush after failure: {fe}");
            }
            if let Ok(summary) = node.finish() {
                report.summary = summary;
            }
        }
    }
    let json = serde_json::to_vec(&report).unwrap_or_default();
    // Declared before the final summary goes out, so a query prompted by it is answered.
    let lingering = (cfg.serves_summary && !cfg.linger.is_zero())
        .then(|| final_summary_queryable(session, cfg, &report.summary));
    if cfg.serves_summary {
        let _ = session
            .put(keys::summary(&cfg.run_id), report.summary.to_string())
            .encoding(Encoding::APPLICATION_JSON)
            .wait();
    }
    if let Err(e) = session
        .put(keys::done(&cfg.run_id, &cfg.node_name), json)
        .encoding(Encoding::APPLICATION_JSON)
        .congestion_control(CongestionControl::Block)
        .wait()
    {
        tracing::error!("could not publish the done report: {e}");
    }
    if let Some(q) = lingering {
        std::thread::sleep(cfg.linger);
        drop(q);
    }
    // The token goes last, a moment after the report, so that the other nodes know this
    // one finished rather than was lost (no `node-lost` event for a node that is done).
    if token.is_some() {
        std::thread::sleep(Duration::from_millis(20));
    }
    drop(token);
    report
}

/// A queryable answering `recorder/summary` with the final summary (kept for `cfg.linger`).
fn final_summary_queryable(
    session: &Session,
    cfg: &ShellConfig,
    summary: &serde_json::Value,
) -> Option<zenoh::query::Queryable<()>> {
    let text = summary.to_string();
    session
        .declare_queryable(keys::summary(&cfg.run_id))
        .callback(move |q| {
            let key = q.key_expr().clone();
            if let Err(e) = q
                .reply(key, text.clone())
                .encoding(Encoding::APPLICATION_JSON)
                .wait()
            {
                tracing::warn!("summary reply failed: {e}");
            }
        })
        .wait()
        .map_err(|e| tracing::warn!("no final summary queryable: {e}"))
        .ok()
}

fn run_inner(
    session: &Session,
    node: &mut dyn Node,
    cfg: &ShellConfig,
    report: &mut DoneReport,
    entry: Entry,
    token: &mut Option<zenoh::liveliness::LivelinessToken>,
) -> Result<serde_json::Value, ShellError> {
    let run = cfg.run_id.as_str();
    let (tx, rx) = flume::unbounded::<Incoming>();

    // Inputs.
    let mut subs = Vec::new();
    for (kind, source) in &cfg.inputs {
        let key = match kind {
            MsgKind::Command => keys::any_node_port(run, kind.port()),
            _ => keys::port(run, source, kind.port()),
        };
        let port = kind.port();
        let decode: Box<dyn Fn(Sample) -> Option<Incoming> + Send + Sync> = match kind {
            MsgKind::Track => Box::new(decode_into::<TrackIrregularity>(port, Incoming::Track)),
            MsgKind::State => Box::new(decode_into::<PlantState>(port, Incoming::State)),
            MsgKind::Command => Box::new(decode_command(port)),
            MsgKind::Force => Box::new(decode_into::<DamperForce>(port, Incoming::Force)),
        };
        let tx = tx.clone();
        let sub = session
            .declare_subscriber(key)
            .callback(move |s| {
                if let Some(m) = decode(s) {
                    let _ = tx.send(m);
                }
            })
            .wait()
            .map_err(zerr)?;
        subs.push(sub);
    }
    // Pacing source.
    let _pace_sub = match &cfg.pace {
        Some((src, kind, _)) if cfg.mode == ClockMode::Lockstep => {
            let tx = tx.clone();
            Some(
                session
                    .declare_subscriber(keys::port(run, src, kind.port()))
                    .callback(move |s| {
                        if let Ok(h) = codec::decode_header(&s.payload().to_bytes()) {
                            let _ = tx.send(Incoming::Pace(h.tick));
                        }
                    })
                    .wait()
                    .map_err(zerr)?,
            )
        }
        _ => None,
    };
    // Control: start and stop.
    let tx_start = tx.clone();
    let _start_sub = session
        .declare_subscriber(keys::start(run))
        .callback(move |s| {
            if let Ok(sig) = serde_json::from_slice::<StartSignal>(&s.payload().to_bytes()) {
                let _ = tx_start.send(Incoming::Start(sig));
            }
        })
        .wait()
        .map_err(zerr)?;
    let tx_stop = tx.clone();
    let _stop_sub = session
        .declare_subscriber(keys::stop(run))
        .callback(move |_| {
            let _ = tx_stop.send(Incoming::Stop);
        })
        .wait()
        .map_err(zerr)?;
    // Liveliness of every node of the run.
    let tx_live = tx.clone();
    let _live_sub = session
        .liveliness()
        .declare_subscriber(keys::alive_all(run))
        .history(true)
        .callback(move |s| {
            let name = keys::last_segment(s.key_expr().as_str()).to_owned();
            let _ = tx_live.send(Incoming::Live(name, s.kind() == SampleKind::Put));
        })
        .wait()
        .map_err(zerr)?;
    let _events_sub = if cfg.subscribe_events {
        let tx_ev = tx.clone();
        Some(
            session
                .declare_subscriber(keys::events(run))
                .callback(move |s| {
                    if let Ok(e) = serde_json::from_slice::<Event>(&s.payload().to_bytes()) {
                        let _ = tx_ev.send(Incoming::Event(Box::new(e)));
                    }
                })
                .wait()
                .map_err(zerr)?,
        )
    } else {
        None
    };
    // Summary queries: answered at tick boundaries with the node's snapshot.
    let tx_sq = tx.clone();
    let _summary_q = session
        .declare_queryable(keys::port(run, &cfg.node_name, "summary"))
        .callback(move |q| {
            let _ = tx_sq.send(Incoming::SummaryQuery(q));
        })
        .wait()
        .map_err(zerr)?;
    // Admin requests: `<node>/admin/<what>`, applied at a tick boundary by the loop.
    let tx_admin = tx.clone();
    let _admin_q = session
        .declare_queryable(keys::admin(run, &cfg.node_name, "*"))
        .callback(move |q| {
            let _ = tx_admin.send(Incoming::Admin(q));
        })
        .wait()
        .map_err(zerr)?;
    let tx_stop_done = tx.clone();
    drop(tx);

    // Outputs.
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
    let events_pub = session
        .declare_publisher(keys::events(run))
        .encoding(Encoding::APPLICATION_JSON)
        .priority(zenoh::qos::Priority::DataHigh)
        .wait()
        .map_err(zerr)?;

    // Completion reports of the other nodes: a finished node's token loss is no loss.
    let tx_done = tx_stop_done.clone();
    let _done_sub = session
        .declare_subscriber(keys::done_all(run))
        .callback(move |s| {
            let name = s
                .key_expr()
                .as_str()
                .rsplit('/')
                .next()
                .unwrap_or("")
                .to_owned();
            let _ = tx_done.send(Incoming::Done(name));
        })
        .wait()
        .map_err(zerr)?;
    drop(tx_stop_done);

    // Ready: the token tells the launcher every subscriber above is declared.
    *token = Some(
        session
            .liveliness()
            .declare_token(keys::alive(run, &cfg.node_name))
            .wait()
            .map_err(zerr)?,
    );

    let dt = cfg.clock.dt;
    let mut st = LoopState::new(cfg, report);
    let (start, first) = match entry {
        Entry::FromStart => (st.wait_start(&rx, node)?, 1),
        Entry::Join => {
            let s = query_start(session, cfg)?;
            let k0 = join_tick(s.t0_unix_ns, crate::clock::unix_ns(), dt);
            if k0 > cfg.clock.end_tick {
                return Err(ShellError::Join {
                    node: cfg.node_name.clone(),
                    reason: format!("tick {k0} is past the end tick {}", cfg.clock.end_tick),
                });
            }
            st.report.joined_at = Some(k0);
            tracing::info!(node = %cfg.node_name, "joining the running run at tick {k0}");
            (s, k0)
        }
    };
    if cfg.mode == ClockMode::Realtime {
        crate::clock::tighten_timer_slack();
    }
    if let (ClockMode::Realtime, Some(p)) = (cfg.mode, cfg.rt_priority) {
        if let Err(e) = set_rt_priority(p) {
            tracing::warn!(node = %cfg.node_name, "{e}; running at normal priority");
        }
    }
    let t0 = instant_of_unix_ns(start.t0_unix_ns);

    let mut out = Outbox::default();
    let ctx0 = TickCtx {
        tick: first - 1,
        dt,
    };
    node.init(&ctx0, &mut out)
        .map_err(|error| ShellError::Node {
            node: cfg.node_name.clone(),
            tick: 0,
            error,
        })?;
    if cfg.mode == ClockMode::Realtime {
        wait_until(t0 + Duration::from_secs_f64((first - 1) as f64 * dt));
    }
    outputs.publish(&out, first - 1, cfg.sender)?;
    st.publish_events(&events_pub, &out, first - 1, dt);

    let mut jitter: Vec<u32> = Vec::with_capacity((cfg.clock.end_tick + 1 - first) as usize);
    for k in first..=cfg.clock.end_tick {
        let ctx = TickCtx { tick: k, dt };
        if cfg.mode == ClockMode::Realtime {
            let deadline = t0 + Duration::from_secs_f64(k as f64 * dt);
            wait_until(deadline);
            let late = Instant::now().saturating_duration_since(deadline);
            jitter.push(late.as_micros().min(u32::MAX as u128) as u32);
        }
        // Admin requests due at k apply before the inputs of k are gathered (as in the
        // in-process runner), so that a swap of the damper's active controller at k takes
        // that controller's command stamped k-1: no tick is missed.
        while let Ok(m) = rx.try_recv() {
            st.handle(m, node);
        }
        st.apply_admin(node, &ctx);
        let inbox = match cfg.mode {
            ClockMode::Lockstep => st.gather_lockstep(&rx, node, k)?,
            ClockMode::Realtime => st.gather_realtime(&rx, node, k)?,
        };
        out.clear();
        node.step(&ctx, &inbox, &mut out)
            .map_err(|error| ShellError::Node {
                node: cfg.node_name.clone(),
                tick: k,
                error,
            })?;
        outputs.publish(&out, k, cfg.sender)?;
        st.publish_events(&events_pub, &out, k, dt);
        if cfg.mode == ClockMode::Realtime {
            let next = t0 + Duration::from_secs_f64((k + 1) as f64 * dt);
            if Instant::now() > next {
                st.report.deadline_misses += 1;
                if st.report.deadline_misses.is_power_of_two() {
                    let late_us = Instant::now().saturating_duration_since(next).as_micros() as u64;
                    st.emit(
                        &events_pub,
                        k,
                        dt,
                        EventKind::DeadlineMiss {
                            late_us,
                            count: st.report.deadline_misses,
                        },
                    );
                }
            }
        }
        if k % crate::inproc::FLUSH_EVERY == 0 {
            node.flush().map_err(|error| ShellError::Node {
                node: cfg.node_name.clone(),
                tick: k,
                error,
            })?;
            for (suffix, value) in node.publications() {
                let _ = session
                    .put(keys::port(run, &cfg.node_name, suffix), value.to_string())
                    .encoding(Encoding::APPLICATION_JSON)
                    .wait();
            }
        }
        st.answer_summary_queries(node);
        st.report.ticks = k;
        if cfg.serves_summary && k % crate::inproc::FLUSH_EVERY == 0 {
            let p = serde_json::json!({ "tick": k, "end_tick": cfg.clock.end_tick, "t": k as f64 * dt });
            let _ = session
                .put(keys::progress(run), p.to_string())
                .encoding(Encoding::APPLICATION_JSON)
                .wait();
        }
        if st.stopped {
            return Err(ShellError::Stopped {
                node: cfg.node_name.clone(),
                tick: k,
            });
        }
    }
    if let Some((i, j)) = jitter.iter().enumerate().max_by_key(|(_, j)| **j) {
        st.report.jitter_max_us = *j;
        st.report.jitter_max_tick = first + i as u64;
    }
    st.report.jitter_p50_us = percentile(&mut jitter, 50.0);
    st.report.jitter_p99_us = percentile(&mut jitter, 99.0);
    node.flush().map_err(|error| ShellError::Node {
        node: cfg.node_name.clone(),
        tick: cfg.clock.end_tick,
        error,
    })?;
    node.finish().map_err(|error| ShellError::Node {
        node: cfg.node_name.clone(),
        tick: cfg.clock.end_tick,
        error,
    })
}

/// How long lockstep still waits for a source after its liveliness token disappeared.
pub const LOST_GRACE: Duration = Duration::from_secs(1);

/// [`Entry::Join`]: asks the launchers for the run's start signal (they answer on
/// `control/start` once the run has started), retrying until the start timeout.
fn query_start(session: &Session, cfg: &ShellConfig) -> Result<StartSignal, ShellError> {
    let join_err = |reason: String| ShellError::Join {
        node: cfg.node_name.clone(),
        reason,
    };
    if cfg.mode != ClockMode::Realtime {
        return Err(join_err(
            "joining mid-run needs realtime mode: in lockstep every node must step every tick from 0, \
             and a restarted node could only catch up by replaying every input"
                .into(),
        ));
    }
    let deadline = Instant::now() + cfg.start_timeout;
    while Instant::now() < deadline {
        let replies = session
            .get(keys::start(&cfg.run_id))
            .timeout(Duration::from_millis(500))
            .wait()
            .map_err(zerr)?;
        while let Ok(reply) = replies.recv() {
            if let Ok(sample) = reply.result() {
                if let Ok(s) = serde_json::from_slice::<StartSignal>(&sample.payload().to_bytes()) {
                    return Ok(s);
                }
            }
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    Err(join_err(format!(
        "no launcher answered the start query on {} within {:?}",
        keys::start(&cfg.run_id),
        cfg.start_timeout
    )))
}

/// Everything the tick loop keeps between ticks.
struct LoopState<'a> {
    cfg: &'a ShellConfig,
    report: &'a mut DoneReport,
    queues: BTreeMap<MsgKind, InputQueue>,
    sources: BTreeMap<MsgKind, String>,
    /// Sender id of the node wired to each input (messages of other senders on the same
    /// kind, e.g. a shadow controller's commands, are not taken unless the node asks).
    wired: BTreeMap<MsgKind, SenderId>,
    pending_admin: Vec<Query>,
    pending_events: Vec<EventKind>,
    pending_summary: Vec<Query>,
    /// Nodes whose liveliness token has disappeared, and when (lockstep stops waiting for
    /// them [`LOST_GRACE`] later).
    lost: BTreeMap<SenderId, Instant>,
    paced_to: u64,
    stopped: bool,
    logged: std::collections::HashSet<String>,
    /// Nodes whose completion report arrived.
    finished: std::collections::HashSet<String>,
}

impl<'a> LoopState<'a> {
    fn new(cfg: &'a ShellConfig, report: &'a mut DoneReport) -> Self {
        Self {
            cfg,
            report,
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
            lost: Default::default(),
            paced_to: 0,
            stopped: false,
            logged: Default::default(),
            finished: Default::default(),
        }
    }

    fn emit(&self, p: &Publisher<'_>, tick: u64, dt: f64, kind: EventKind) {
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
    fn publish_events(&mut self, p: &Publisher<'_>, out: &Outbox, tick: u64, dt: f64) {
        for e in out.events.iter() {
            self.emit(p, tick, dt, NodeEvent::to_kind(e));
        }
        for e in std::mem::take(&mut self.pending_events) {
            self.emit(p, tick, dt, e);
        }
    }

    /// Handles one incoming item; events it raises wait in `pending_events`.
    fn handle(&mut self, m: Incoming, node: &mut dyn Node) {
        if let Some(e) = self.handle_inner(m, node) {
            self.pending_events.push(e);
        }
    }

    fn handle_inner(&mut self, m: Incoming, node: &mut dyn Node) -> Option<EventKind> {
        match m {
            Incoming::Track(e) => self.push(MsgKind::Track, stamped(e, Payload::Track)),
            Incoming::State(e) => self.push(MsgKind::State, stamped(e, Payload::State)),
            Incoming::Command(e) => self.push(MsgKind::Command, stamped(e, Payload::Command)),
            Incoming::Force(e) => self.push(MsgKind::Force, stamped(e, Payload::Force)),
            Incoming::Rejected(port, err) => {
                let key = format!("{port}:{}", err.reason_code());
                let count = {
                    let c = self.report.rejected.entry(key.clone()).or_insert(0);
                    *c += 1;
                    *c
                };
                if self.logged.insert(key) {
                    tracing::warn!(node = %self.cfg.node_name, port, "rejected payload: {err}");
                }
                if count.is_power_of_two() {
                    return Some(EventKind::Rejected {
                        port: port.into(),
                        reason: err.reason_code().into(),
                        detail: err.to_string(),
                        count,
                    });
                }
            }
            Incoming::Live(name, alive) => {
                if let Ok(id) = SenderId::new(&name) {
                    node.on_liveliness(id, alive);
                    if alive {
                        self.lost.remove(&id);
                    } else {
                        self.lost.entry(id).or_insert_with(Instant::now);
                    }
                }
                if !alive && !self.finished.contains(&name) {
                    return Some(EventKind::NodeLost { lost: name });
                }
            }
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

    fn push(&mut self, kind: MsgKind, s: Stamped<Payload>) {
        if let Some(q) = self.queues.get_mut(&kind) {
            q.push(s);
        }
    }

    fn wait_start(
        &mut self,
        rx: &flume::Receiver<Incoming>,
        node: &mut dyn Node,
    ) -> Result<StartSignal, ShellError> {
        let deadline = Instant::now() + self.cfg.start_timeout;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            match rx.recv_timeout(left) {
                Ok(Incoming::Start(s)) => return Ok(s),
                Ok(Incoming::Stop) => {
                    return Err(ShellError::Stopped {
                        node: self.cfg.node_name.clone(),
                        tick: 0,
                    })
                }
                Ok(m) => {
                    self.handle(m, node);
                }
                Err(_) => return Err(ShellError::NoStart(self.cfg.node_name.clone())),
            }
        }
    }

    /// Lockstep: blocks until every waited-for input stamped `k-1` is there.
    fn gather_lockstep(
        &mut self,
        rx: &flume::Receiver<Incoming>,
        node: &mut dyn Node,
        k: u64,
    ) -> Result<Inbox, ShellError> {
        let want = k - 1;
        let mut inbox = Inbox::default();
        let waiting_since = Instant::now();
        loop {
            while let Ok(m) = rx.try_recv() {
                self.handle(m, node);
            }
            if self.stopped {
                return Ok(inbox);
            }
            let mut missing: Option<MsgKind> = None;
            for (kind, q) in self.queues.iter_mut() {
                let have = inbox.tick_of(*kind) == Some(want);
                if have {
                    continue;
                }
                let from = node
                    .expected_sender(*kind)
                    .or(self.wired.get(kind).copied());
                if let Some(m) = q.take_exact(want, from) {
                    put_into(&mut inbox, m);
                } else if node.must_wait_for(*kind)
                    && !from.is_some_and(|f| {
                        self.lost.get(&f).is_some_and(|t| t.elapsed() >= LOST_GRACE)
                    })
                {
                    // A source whose liveliness token is gone is not waited for: its loss
                    // is the launcher's (or the damper's fail-safe's) business. Not at once:
                    // the token's undeclaration travels at control priority and can overtake
                    // the source's last messages (a node that just finished its run).
                    missing = Some(*kind);
                }
            }
            if let Some((_, _, window)) = self.cfg.pace {
                if k > self.paced_to + window && missing.is_none() {
                    missing = Some(MsgKind::State);
                }
            }
            let Some(kind) = missing else {
                return Ok(inbox);
            };
            match rx.recv_timeout(Duration::from_millis(50)) {
                Ok(m) => {
                    self.handle(m, node);
                }
                Err(flume::RecvTimeoutError::Timeout) => {}
                Err(flume::RecvTimeoutError::Disconnected) => {
                    return Err(ShellError::Zenoh("input channel closed".into()))
                }
            }
            let waited = waiting_since.elapsed();
            if waited >= self.cfg.watchdog {
                let source = match &self.cfg.pace {
                    Some((src, _, _)) if self.cfg.inputs.is_empty() => src.clone(),
                    _ => self.sources.get(&kind).cloned().unwrap_or_default(),
                };
                let source = match (kind, node.expected_sender(kind)) {
                    (MsgKind::Command, Some(id)) => id.as_string(),
                    _ => source,
                };
                return Err(ShellError::Watchdog {
                    node: self.cfg.node_name.clone(),
                    tick: k,
                    port: kind.port(),
                    source_node: source,
                    waited,
                });
            }
        }
    }

    /// Realtime: takes the newest input stamped <= k-1 of each kind; older ones are held and
    /// counted stale.
    fn gather_realtime(
        &mut self,
        rx: &flume::Receiver<Incoming>,
        node: &mut dyn Node,
        k: u64,
    ) -> Result<Inbox, ShellError> {
        while let Ok(m) = rx.try_recv() {
            self.handle(m, node);
        }
        let mut inbox = Inbox::default();
        let mut stale_events = Vec::new();

        for (kind, q) in self.queues.iter_mut() {
            let from = node
                .expected_sender(*kind)
                .or(self.wired.get(kind).copied());
            if let Some(m) = q.take_latest(k - 1, from) {
                if m.tick + 1 < k {
                    let c = self.report.stale.entry(kind.port().to_owned()).or_insert(0);
                    *c += 1;
                    if c.is_power_of_two() {
                        stale_events.push(EventKind::StaleInput {
                            port: kind.port().into(),
                            count: *c,
                        });
                    }
                }
                put_into(&mut inbox, m);
            } else if k > 1 {
                *self.report.stale.entry(kind.port().to_owned()).or_insert(0) += 1;
            }
        }
        self.pending_events.extend(stale_events);
        Ok(inbox)
    }

    /// Answers pending summary queries with the node's snapshot.
    fn answer_summary_queries(&mut self, node: &dyn Node) {
        if self.pending_summary.is_empty() {
            return;
        }
        let snap = node.snapshot().to_string();
        for q in self.pending_summary.drain(..) {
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

    /// Applies the admin requests due at tick `ctx.tick` and answers them.
    fn apply_admin(&mut self, node: &mut dyn Node, ctx: &TickCtx) {
        if self.pending_admin.is_empty() {
            return;
        }
        let mut keep = Vec::new();
        for q in self.pending_admin.drain(..) {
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
        self.pending_admin = keep;
    }
}

/// Opens a Zenoh session from an optional JSON5 file plus overrides: `mode`
/// (`router`, `peer`, `client`), listen and connect endpoints. Without a file, multicast
/// scouting is off (processes find each other through the endpoints given) and the
/// transport lease is the project's 1 s ([`crate::session::LinkTuning::PROJECT`]). For
/// credentials and link tuning use [`crate::session::SessionOptions`].
pub fn open_session(
    config_file: Option<&std::path::Path>,
    mode: &str,
    listen: &[String],
    connect: &[String],
) -> Result<Session, ShellError> {
    crate::session::SessionOptions {
        config_file: config_file.map(std::path::Path::to_path_buf),
        mode: mode.to_owned(),
        listen: listen.to_vec(),
        connect: connect.to_vec(),
        ..Default::default()
    }
    .open()
    .map_err(zerr)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn join_tick_is_ahead_of_the_clock() {
        let t0 = 1_000_000_000_000u64;
        // Before the start: from tick 1.
        assert_eq!(join_tick(t0, t0 - 5, 1e-3), 1);
        // 2.5 ticks into the run: tick 3 is in progress, join JOIN_MARGIN_TICKS later.
        assert_eq!(join_tick(t0, t0 + 2_500_000, 1e-3), 3 + JOIN_MARGIN_TICKS);
        // 7.2 s into a 1 ms run.
        assert_eq!(
            join_tick(t0, t0 + 7_200_000_000, 1e-3),
            7201 + JOIN_MARGIN_TICKS
        );
        assert_eq!(join_tick(t0, t0 + 10, 0.0), 1);
    }
}
