//! The Zenoh shell: runs one [`Node`] in its own OS process.
//!
//! Zenoh callbacks only decode and hand over to an unbounded channel (so a callback never
//! blocks the session's receive thread, which would stall every other input), see
//! [`declare`]; the tick loop ([`ticks`]) runs on the calling thread with Zenoh's
//! synchronous `.wait()` API. In `lockstep` the loop steps tick k as soon as it holds every
//! input stamped k-1; in `realtime` it steps at absolute releases ([`pace`]: an overrun
//! sheds the ticks whose release passed), waits for the inputs stamped k-1 on their arrival
//! until a budget inside the tick and then holds the late ones ([`gather`]); [`monitor`]
//! keeps the jitter statistics. Bad payloads are rejected, counted, logged once per kind
//! and published as events; they never stop the node.

pub mod admit;
mod barrier;
mod declare;
mod gather;
pub mod monitor;
pub mod pace;
mod plane_in;
mod queue;
mod replies;
mod state;
mod ticks;

use crate::clock::instant_of_unix_ns;
use crate::inbox::Outbox;
use crate::node::{Node, NodeError, TickCtx};
use crate::priority::set_rt_priority_all;
use crate::schedule::{ClockMode, RunClock};
use railcosim_msgs::{keys, MsgKind, SenderId};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::time::{Duration, Instant};
use zenoh::bytes::Encoding;
use zenoh::qos::CongestionControl;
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
    /// Realtime: `SCHED_FIFO` priority for every thread of the process (the tick thread and
    /// Zenoh's), if any ([`crate::priority::set_rt_priority_all`]).
    pub rt_priority: Option<i32>,
    /// With `serves_summary`: keep answering summary queries with the final summary this
    /// long after the end (zero: stop at once).
    pub linger: Duration,
    /// Realtime: how many ticks behind the wall clock a node with outputs may come back
    /// from a stall and still step the late ticks instead of shedding them
    /// ([`pace`], "Catch-up"; `run.catch_up_s`).
    pub catch_up: u64,
    /// A run on one host: the shared-memory data plane the hot-path inputs and outputs
    /// also travel on ([`crate::plane`]; `run.data_plane`).
    pub plane: Option<crate::plane::PlaneSpec>,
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
    /// Realtime on the shared-memory plane: outputs dropped per port because a reader of
    /// its ring was a whole ring behind (a realtime writer never waits).
    #[serde(default)]
    pub ring_drops: BTreeMap<String, u64>,
    /// Realtime: deadline misses (a step that ended after the next tick's deadline).
    pub deadline_misses: u64,
    /// Realtime: ticks shed (skipped because their release had passed when the node came
    /// back from an overrun; nothing is published for them, see [`pace`]).
    #[serde(default)]
    pub ticks_shed: u64,
    /// Realtime: ticks caught up after a stall (stepped back to back after the end of their
    /// own window, within `run.catch_up_s`, see [`pace`]); each is also a deadline miss.
    #[serde(default)]
    pub ticks_caught_up: u64,
    /// Realtime: median release jitter [us].
    pub jitter_p50_us: u32,
    /// Realtime: 99th-percentile release jitter [us].
    pub jitter_p99_us: u32,
    /// Realtime: 99.9th-percentile release jitter [us].
    #[serde(default)]
    pub jitter_p999_us: u32,
    /// Realtime: largest release jitter [us]: the worst stall of the tick loop.
    pub jitter_max_us: u32,
    /// Realtime: tick whose release was the latest (where `jitter_max_us` happened).
    #[serde(default)]
    pub jitter_max_tick: u64,
    /// Wall time of the node's whole run: declarations, start barrier, tick loop, flush and
    /// finish [s].
    pub wall_s: f64,
    /// Wall time of the tick loop alone, from the start signal to the end of the last tick
    /// [s] (0 if the loop never ran): what `railcosim bench` divides the ticks by.
    #[serde(default)]
    pub loop_s: f64,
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
    /// Lockstep on the shared-memory plane: a reader fell a whole ring behind and stayed.
    #[error("node {node:?} waited {waited:?} at tick {tick} to write {port}: node {reader:?}, which reads it, stopped reading (its shared-memory ring is full)")]
    RingFull {
        /// Writing node.
        node: String,
        /// Tick being published.
        tick: u64,
        /// Output port.
        port: &'static str,
        /// The slowest reader.
        reader: String,
        /// How long it waited.
        waited: Duration,
    },
    /// No start signal.
    #[error("node {0:?}: no start signal from the launcher within the start timeout")]
    NoStart(String),
    /// The shared-memory plane could not be opened or used.
    #[error("node {node:?}: shared-memory data plane: {reason}")]
    Plane {
        /// Node name.
        node: String,
        /// Why.
        reason: String,
    },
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

pub(crate) fn zerr(e: impl std::fmt::Display) -> ShellError {
    ShellError::Zenoh(e.to_string())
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
            match &e {
                ShellError::Watchdog { source_node: n, .. }
                | ShellError::RingFull { reader: n, .. } => report.blamed = Some(n.clone()),
                _ => {}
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
    publish_done(session, cfg, json);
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

/// How often a node publishes its completion report without a launcher's receipt.
pub const DONE_ATTEMPTS: u32 = 4;

/// How long a node waits for a launcher's receipt of its completion report before it
/// publishes the report again.
pub const DONE_ACK_WAIT: Duration = Duration::from_millis(250);

/// Publishes the completion report until a launcher acknowledges it on `control/done-ack/<node>`
/// (at most [`DONE_ATTEMPTS`] times, [`DONE_ACK_WAIT`] apart). A report published just
/// before the process exits could otherwise be lost with the transmit queue, and the
/// launcher would have no report of a node that finished (docs/cosim-protocol.md §6).
/// Without any launcher (a node run by hand) the node gives up after about 1 s.
fn publish_done(session: &Session, cfg: &ShellConfig, json: Vec<u8>) {
    let (tx, rx) = flume::bounded::<()>(1);
    let ack = session
        .declare_subscriber(keys::done_ack(&cfg.run_id, &cfg.node_name))
        .callback(move |_| {
            let _ = tx.try_send(());
        })
        .wait();
    if let Err(e) = &ack {
        tracing::warn!("no subscriber for the done receipt: {e}");
    }
    for attempt in 1..=DONE_ATTEMPTS {
        if let Err(e) = session
            .put(keys::done(&cfg.run_id, &cfg.node_name), json.clone())
            .encoding(Encoding::APPLICATION_JSON)
            .congestion_control(CongestionControl::Block)
            .priority(zenoh::qos::Priority::RealTime)
            .express(true)
            .wait()
        {
            tracing::error!("could not publish the done report: {e}");
        }
        if ack.is_err() || rx.recv_timeout(DONE_ACK_WAIT).is_ok() {
            return;
        }
        tracing::debug!(node = %cfg.node_name, "no receipt of the done report (attempt {attempt})");
    }
    tracing::warn!(
        node = %cfg.node_name,
        "no launcher acknowledged the done report after {DONE_ATTEMPTS} attempts"
    );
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
    let mut st = state::LoopState::new(cfg, report);
    let plane = open_plane(cfg, entry)?;
    let (decl, rx) = match plane {
        Some(p) => {
            let kinds: Vec<MsgKind> = p.inputs.iter().map(|i| i.kind).collect();
            let sink = p.outputs.is_empty();
            let d = declare::declare(
                session,
                cfg,
                node,
                &st.gate,
                Some((&p.bell, &kinds, p.outputs)),
            )?;
            st.plane = Some(plane_in::PlaneIn::new(
                p.bell,
                p.inputs,
                &st.gate,
                &cfg.inputs,
                sink,
            ));
            d
        }
        None => declare::declare(session, cfg, node, &st.gate, None)?,
    };
    let mut t = ticks::Ticker {
        session,
        node,
        cfg,
        st,
        decl,
        rx,
        out: Outbox::default(),
        shed_episodes: 0,
    };
    let result = run_ticker(&mut t, entry, token);
    t.st.total_refusals();
    result
}

/// The node's view of the shared-memory plane, if the run has one (not for a node
/// joining mid-run: its rings' read positions belong to the process it replaces).
fn open_plane(
    cfg: &ShellConfig,
    entry: Entry,
) -> Result<Option<crate::plane::NodePlane>, ShellError> {
    let Some(spec) = &cfg.plane else {
        return Ok(None);
    };
    let err = |reason: String| ShellError::Plane {
        node: cfg.node_name.clone(),
        reason,
    };
    if entry == Entry::Join {
        return Err(err(
            "a node joining mid-run takes its inputs from Zenoh".into()
        ));
    }
    let plane = spec.open(&cfg.node_name).map_err(|e| err(e.to_string()))?;
    tracing::info!(
        node = %cfg.node_name,
        "shared-memory data plane: {} rings read, {} written, in {}",
        plane.inputs.len(),
        plane.outputs.len(),
        spec.dir.display()
    );
    Ok(Some(plane))
}

/// Enters the run (from the start barrier, or joining it), runs its ticks and finishes.
fn run_ticker(
    t: &mut ticks::Ticker<'_>,
    entry: Entry,
    token: &mut Option<zenoh::liveliness::LivelinessToken>,
) -> Result<serde_json::Value, ShellError> {
    let (session, cfg) = (t.session, t.cfg);
    let (start, first) = match entry {
        Entry::FromStart => (t.start_barrier(token)?, 1),
        Entry::Join => {
            *token = Some(declare_token(session, cfg)?);
            let (s, k0) = join_entry(session, cfg, &mut t.st)?;
            let ctx = TickCtx {
                tick: k0 - 1,
                dt: cfg.clock.dt,
            };
            if let Err(e) = t.node.init(&ctx, &mut t.out) {
                return Err(t.node_err(k0 - 1, e));
            }
            (s, k0)
        }
    };
    let looping = Instant::now();
    match cfg.mode {
        ClockMode::Lockstep => t.run_lockstep(first)?,
        ClockMode::Realtime => {
            realtime_thread_setup(cfg);
            let t0 = instant_of_unix_ns(start.t0_unix_ns);
            t.st.t0 = Some(t0);
            let pacer = realtime_pacer(t.node, cfg, t0, first);
            if entry == Entry::Join {
                pace::Clock::sleep_until(&pace::WallClock, pacer.release(first - 1));
                publish_init(t, first)?;
            }
            t.run_realtime(pacer)?;
        }
    }
    t.st.report.loop_s = looping.elapsed().as_secs_f64();
    let end = cfg.clock.end_tick;
    if let Err(e) = t.node.flush() {
        return Err(t.node_err(end, e));
    }
    t.node.finish().map_err(|e| t.node_err(end, e))
}

/// Declares the node's liveliness token `alive/<node>`: the launcher's start barrier waits
/// for it (see [`barrier`]).
fn declare_token(
    session: &Session,
    cfg: &ShellConfig,
) -> Result<zenoh::liveliness::LivelinessToken, ShellError> {
    session
        .liveliness()
        .declare_token(keys::alive(&cfg.run_id, &cfg.node_name))
        .wait()
        .map_err(zerr)
}

/// Publishes the node's initial outputs (stamped `first - 1`) and events.
fn publish_init(t: &mut ticks::Ticker<'_>, first: u64) -> Result<(), ShellError> {
    t.decl.outputs.publish(&t.out, first - 1, t.cfg.sender)?;
    t.st.publish_events(&t.decl.events, &t.out, first - 1, t.cfg.clock.dt);
    Ok(())
}

/// The pacer of a realtime node: on the wall clock from tick 0 at `t0`, catching up to
/// `cfg.catch_up` ticks; a sink (a node without outputs: the recorder) runs
/// [`pace::sink_lag_ticks`] behind and catches up (up to [`pace::sink_catch_up_ticks`])
/// instead of shedding, since nothing waits for it and it records every tick.
fn realtime_pacer(node: &dyn Node, cfg: &ShellConfig, t0: Instant, first: u64) -> pace::Pacer {
    let (dt, end) = (cfg.clock.dt, cfg.clock.end_tick);
    if node.outputs().is_empty() {
        let lag = pace::sink_lag_ticks(dt);
        let phase = Duration::from_secs_f64(lag as f64 * dt);
        return pace::Pacer::sink(t0, phase, dt, first, end, pace::sink_catch_up_ticks(dt));
    }
    pace::Pacer::new(t0, Duration::ZERO, dt, first, end, cfg.catch_up)
}

/// Realtime: 1 us timer slack on the tick thread; `run.rt_priority` on every thread of the
/// process or on none.
fn realtime_thread_setup(cfg: &ShellConfig) {
    crate::clock::tighten_timer_slack();
    if let Some(p) = cfg.rt_priority {
        match set_rt_priority_all(p) {
            Ok(n) => tracing::info!(node = %cfg.node_name, "SCHED_FIFO {p} on {n} threads"),
            Err(e) => tracing::warn!(node = %cfg.node_name, "{e}; running at normal priority"),
        }
    }
}

/// [`Entry::Join`]: the running run's start and the first tick to step.
fn join_entry(
    session: &Session,
    cfg: &ShellConfig,
    st: &mut state::LoopState<'_>,
) -> Result<(StartSignal, u64), ShellError> {
    let s = query_start(session, cfg)?;
    let k0 = join_tick(s.t0_unix_ns, crate::clock::unix_ns(), cfg.clock.dt);
    if k0 > cfg.clock.end_tick {
        return Err(ShellError::Join {
            node: cfg.node_name.clone(),
            reason: format!("tick {k0} is past the end tick {}", cfg.clock.end_tick),
        });
    }
    st.report.joined_at = Some(k0);
    tracing::info!(node = %cfg.node_name, "joining the running run at tick {k0}");
    Ok((s, k0))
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
