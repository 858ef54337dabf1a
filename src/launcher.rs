//! The distributed run: an embedded Zenoh router (or an external one), one OS process per
//! node, a start barrier on the liveliness tokens, supervision, and a clean stop.
//!
//! **Several hosts.** Each host runs its own launcher on the same launch file and run id,
//! joined to the host's router (`--connect`), starting only its nodes (`--only`). Every
//! launcher waits until the liveliness tokens of *all* the file's nodes are up (the start
//! barrier spans the hosts); one launcher, the leader, then publishes the start signal,
//! the others are `--follower`s and publish none. A leader that sees a start signal
//! before its own barrier completes uses it instead of publishing its own (the first
//! start wins; two leaders whose barriers complete at the same moment can still both
//! publish, hence `--follower`). Every launcher answers
//! start queries (`control/start`) once the run has started, which is how a respawned
//! realtime controller learns t0. The barrier also waits until the launcher of every node
//! agrees on the resolved launch file and the version ([`crate::agreement`]); a launcher
//! that differs ends the run before its start, naming both hashes and the first differing
//! key. A launcher whose node fails publishes the stop with the
//! reason, and the other hosts' launchers report that reason.
//!
//! **Respawn** (`--respawn controller`, realtime only, controller nodes only): a lost
//! controller process is started again and joins at the current tick
//! ([`railcosim_runtime::zenoh_shell::Entry::Join`]); meanwhile the damper is in
//! fail-safe. A controller lost without `--respawn` after the start is survivable: the
//! damper stays in fail-safe to the end and the run completes, with a warning. Any other
//! lost node ends the run with an error naming it.

use crate::agreement;
use crate::local_link::{self, LinkKind, PlaneDir, SocketDir};
use crate::progress::Progress;
use crate::secure::{self, RunSecrets};
use anyhow::{anyhow, bail, Context};
use railcosim_launch::{LaunchPlan, NodeKind};
use railcosim_msgs::keys;
use railcosim_runtime::clock::unix_ns;
use railcosim_runtime::session::{Credentials, SessionOptions};
use railcosim_runtime::zenoh_shell::{DoneReport, StartSignal};
use railcosim_runtime::ClockMode;
use std::collections::{BTreeMap, BTreeSet};
use std::fs::File;
use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use zenoh::bytes::Encoding;
use zenoh::sample::SampleKind;
use zenoh::Wait;

/// How to reach Zenoh.
#[derive(Debug, Clone, Default)]
pub struct Transport {
    /// Join an external router (`zenohd`) at these endpoints instead of embedding one.
    pub connect: Vec<String>,
    /// Zenoh configuration file (JSON5) for the launcher and every node.
    pub zenoh_config: Option<PathBuf>,
    /// Only start these nodes here (the others run on other hosts).
    pub only: Option<Vec<String>>,
    /// Run id to use (default: generated). Hosts sharing a run must use the same one.
    pub run_id: Option<String>,
    /// Do not publish the start signal: another host's launcher (the leader) does.
    pub follower: bool,
    /// `user:password` file: the launcher's and its nodes' Zenoh identities.
    pub credentials: Option<PathBuf>,
    /// The launcher's own Zenoh user (default `launcher`); each node uses its node name.
    pub zenoh_user: Option<String>,
    /// Realtime controller nodes to start again if their process is lost.
    pub respawn: Vec<String>,
    /// Link of the embedded router (default: loopback TCP; `railcosim bench --link`).
    pub local_link: Option<LinkKind>,
    /// Embedded router without credentials or access control (today's open behaviour).
    pub insecure: bool,
    /// Every node with its model frozen (`railcosim node --frozen`): what `railcosim bench`
    /// times as the launch file's own transport limit.
    pub frozen_models: bool,
}

/// Most respawns of one node in one run.
pub const MAX_RESPAWNS: u32 = 5;

/// Where a node of a run on the embedded router listens for its peers: loopback TCP on a
/// free port. Such nodes open `peer` sessions connected to the router and, learning each
/// other's locators from it (Zenoh gossip), link to each other directly, so a hot-path
/// message takes one hop instead of two and the router (in this process) no longer
/// relays every topic. Measured side by side on the loaded 2-core host
/// (`vehicle-mr.toml`, 10 s realtime): stale inputs 6 558 -> 115 ticks, fail-safe
/// 6 754 -> 1 tick; lockstep about twice as fast. Peers authenticate each other with the
/// run's node passwords ([`crate::secure::PeerUsers`]); several-hosts runs (`--connect`)
/// keep client sessions through their routers.
pub const PEER_LISTEN: &str = "tcp/127.0.0.1:0";

/// Makes `o` the session of a node on the embedded router's host: `peer` mode listening on
/// `listen` (the node's Unix socket on a Unix link) or else on [`PEER_LISTEN`], and only the
/// peer of the greater Zenoh id opens each direct link (with both opening at once, one of
/// the two handshakes is refused: "transport already exists").
pub fn peer_session(o: &mut SessionOptions, listen: &[String]) {
    o.mode = "peer".into();
    o.listen = if listen.is_empty() {
        vec![PEER_LISTEN.to_owned()]
    } else {
        listen.to_vec()
    };
    o.overrides.push((
        "scouting/gossip/autoconnect_strategy".into(),
        r#"{ peer: { to_router: "always", to_peer: "greater-zid" } }"#.into(),
    ));
}

/// A lost node that was started again.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Respawn {
    /// Node name.
    pub node: String,
    /// How the lost process ended.
    pub reason: String,
    /// Seconds since the start signal when the loss was seen [s].
    pub lost_after_s: f64,
    /// Pid of the new process.
    pub pid: u32,
}

/// Outcome of a distributed run.
#[derive(Debug)]
pub struct Outcome {
    /// Each node's report, by name.
    pub reports: BTreeMap<String, DoneReport>,
    /// The run id.
    pub run_id: String,
    /// Nodes that were lost and started again.
    pub respawns: Vec<Respawn>,
    /// Where the hot-path messages went: `"shared-memory"` or `"zenoh"` (`run.data_plane`).
    pub data_plane: &'static str,
    /// CPU time the hypervisor took from this machine's CPUs while the nodes ran [ms]
    /// ([`railcosim_runtime::host_steal`]); `None` where the kernel does not say.
    pub host_steal_ms: Option<f64>,
}

struct Proc {
    name: String,
    child: Child,
    log: PathBuf,
    respawns: u32,
    /// A controller lost without respawn: the run goes on with the damper in fail-safe.
    lost: bool,
}

/// How node processes are started (the same for the first start and a respawn).
struct Spawner<'a> {
    exe: PathBuf,
    plan: &'a LaunchPlan,
    launch_path: PathBuf,
    run_id: &'a str,
    out_dir: &'a Path,
    logs: PathBuf,
    endpoint: &'a [String],
    transport: &'a Transport,
    /// Per-run credentials (secure embedded router), handed over on the node's stdin.
    secrets: Option<&'a RunSecrets>,
    /// The embedded router's socket folder (Unix link): peers listen on sockets in it.
    socket_dir: Option<&'a SocketDir>,
    /// The shared-memory data plane's folder, if the run has one.
    plane_dir: Option<&'a PlaneDir>,
}

impl Spawner<'_> {
    /// Starts node `name`; `join` makes it join the running run (respawn). A respawned
    /// node's log goes to `<node>.respawn-<n>.log`.
    fn spawn(&self, name: &str, join: Option<u32>) -> anyhow::Result<Proc> {
        let node = self.plan.node(name).context("planned node vanished")?;
        let log = match join {
            None => self.logs.join(format!("{name}.log")),
            Some(n) => self.logs.join(format!("{name}.respawn-{n}.log")),
        };
        let f = File::create(&log)?;
        let mut cmd = Command::new(&self.exe);
        cmd.arg("node")
            .arg(node.kind.name())
            .args(["--name", name])
            .arg("--launch")
            .arg(&self.launch_path)
            .args(["--run-id", self.run_id])
            .arg("--out")
            .arg(self.out_dir);
        for ep in self.endpoint {
            cmd.args(["--connect", ep]);
        }
        if self.transport.connect.is_empty() {
            // On the embedded router's host the nodes are peers linked to each other
            // directly: one hop per message instead of two through the router.
            cmd.args(["--zenoh-mode", "peer"]);
            if let Some(ep) = self.socket_dir.and_then(|d| d.peer_endpoint(name, join)) {
                cmd.args(["--listen", &ep]);
            }
        }
        if let Some(c) = &self.transport.zenoh_config {
            cmd.arg("--zenoh-config").arg(c);
        }
        if let Some(d) = self.plane_dir {
            cmd.arg("--plane-dir").arg(d.path());
        }
        let creds = self.secrets.and_then(|s| s.credentials(name));
        match (&creds, &self.transport.credentials) {
            (Some(_), _) => secure::pipe_credentials(&mut cmd),
            (None, Some(c)) => {
                cmd.arg("--credentials").arg(c).stdin(Stdio::null());
            }
            (None, None) => {
                cmd.stdin(Stdio::null());
            }
        }
        if join.is_some() {
            cmd.arg("--join");
        }
        if self.transport.frozen_models {
            cmd.arg("--frozen");
        }
        local_link::node_env(&mut cmd, self.plan.launch.run.mode);
        cmd.stdout(f.try_clone()?).stderr(f).process_group(0);
        let mut child = cmd
            .spawn()
            .with_context(|| format!("spawning node '{name}'"))?;
        if let Some(c) = &creds {
            let peers = self
                .secrets
                .map(RunSecrets::node_dictionary)
                .unwrap_or_default();
            secure::send_credentials(&mut child, c, &peers)?;
        }
        Ok(Proc {
            name: name.to_owned(),
            child,
            log,
            respawns: join.unwrap_or(0),
            lost: false,
        })
    }
}

/// The shared-memory data plane of the run, if it has one ([`LaunchPlan::on_plane`]),
/// created before any node starts: every node of a run on it must be on this host, and
/// none may be respawned (a node joining mid-run takes its inputs from Zenoh).
fn data_plane(
    plan: &LaunchPlan,
    transport: &Transport,
    mine: &[&str],
) -> anyhow::Result<Option<PlaneDir>> {
    let local = transport.connect.is_empty() && mine.len() == plan.nodes.len();
    let respawn = !transport.respawn.is_empty();
    if !plan.on_plane(local && !respawn) {
        return Ok(None);
    }
    if respawn {
        bail!(
            "run.data_plane = \"shared-memory\" and --respawn: a respawned node joins the \
             running run over Zenoh; use \"zenoh\" or \"auto\" ({})",
            plan.file
        );
    }
    if !local {
        bail!(
            "run.data_plane = \"shared-memory\" needs every node of {} on this host, started by \
             this launcher: a run over several hosts (--connect, --only) uses \"zenoh\"",
            plan.file
        );
    }
    local_link::create_plane(plan).map(Some)
}

/// What the launcher learns from the other launchers of the run.
#[derive(Default)]
struct RunControl {
    /// The first start signal seen (own or another host's).
    start: Option<StartSignal>,
    /// Why another launcher stopped the run.
    stop_reason: Option<String>,
}

/// Set by Ctrl-C.
static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// Installs the Ctrl-C handler (a tokio signal future on a helper thread).
pub fn install_ctrl_c() {
    std::thread::spawn(|| {
        let Ok(rt) = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
        else {
            return;
        };
        rt.block_on(async {
            if tokio::signal::ctrl_c().await.is_ok() {
                INTERRUPTED.store(true, Ordering::SeqCst);
            }
        });
    });
}

fn random_run_id(name: &str) -> String {
    let x = unix_ns() ^ ((std::process::id() as u64) << 32);
    format!(
        "{name}-{:08x}",
        (x ^ (x >> 29)).wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 32
    )
}

/// Opens the embedded router of a local run: loopback TCP, or a Unix-domain socket in a
/// per-run folder (removed when the returned guard drops), see [`crate::local_link`].
fn embedded_router(
    base: &SessionOptions,
    kind: Option<LinkKind>,
) -> anyhow::Result<(zenoh::Session, Vec<String>, Option<SocketDir>)> {
    let r = local_link::open_router(base, kind.unwrap_or_default())?;
    Ok((r.session, r.endpoints, r.socket_dir))
}

fn tail(path: &Path, lines: usize) -> String {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let v: Vec<&str> = text.lines().collect();
    v[v.len().saturating_sub(lines)..].join("\n")
}

/// Runs `plan` with one process per node. Node logs go to `<out>/logs/<node>.log`.
pub fn run(
    plan: &LaunchPlan,
    out_dir: &Path,
    transport: &Transport,
    show_progress: bool,
) -> anyhow::Result<Outcome> {
    let run_id = transport
        .run_id
        .clone()
        .unwrap_or_else(|| random_run_id(&plan.launch.run.name));
    let launch_path = out_dir.join("launch.toml");
    std::fs::write(&launch_path, &plan.resolved_toml)
        .context("writing the resolved launch file")?;
    let logs = out_dir.join("logs");
    std::fs::create_dir_all(&logs)?;

    // Zenoh: an embedded router (loopback TCP or a per-run Unix socket), or a client of an
    // external router.
    let auth = match &transport.credentials {
        Some(f) => Some(Credentials::from_file(
            f,
            transport.zenoh_user.as_deref().unwrap_or("launcher"),
        )?),
        None => None,
    };
    let base = SessionOptions {
        config_file: transport.zenoh_config.clone(),
        auth,
        ..Default::default()
    };
    let secrets =
        secure::for_embedded_router(plan, out_dir, &transport.connect, transport.insecure)?;
    let (session, endpoint, socket_dir) = if transport.connect.is_empty() {
        let opts = secure::router_options(&base, plan, &run_id, secrets.as_ref())?;
        let (s, ep, dir) = embedded_router(&opts, transport.local_link)?;
        secure::router_opened(secrets.as_ref(), out_dir, &ep)?;
        (s, ep, dir)
    } else {
        let opts = SessionOptions {
            mode: "client".into(),
            connect: transport.connect.clone(),
            ..base.clone()
        };
        (opts.open()?, transport.connect.clone(), None)
    };
    tracing::info!(run = %run_id, endpoint = ?endpoint, "zenoh ready");
    check_respawn(plan, transport)?;

    let mine: Vec<&str> = plan
        .nodes
        .iter()
        .map(|n| n.name.as_str())
        .filter(|n| {
            transport
                .only
                .as_ref()
                .is_none_or(|o| o.iter().any(|x| x == n))
        })
        .collect();
    if mine.is_empty() {
        bail!("--only names no node of {}", plan.file);
    }
    // The start barrier also waits for the foreign controllers of `[access]`.
    let all: BTreeSet<String> = plan
        .nodes
        .iter()
        .map(|n| n.name.clone())
        .chain(plan.launch.access.controllers.iter().cloned())
        .collect();
    if let Some(bad) = transport
        .respawn
        .iter()
        .find(|r| !mine.contains(&r.as_str()))
    {
        bail!("--respawn {bad}: that node is not started by this launcher (--only)");
    }

    // Start and stop signals of every launcher of the run; start queries from joiners.
    let control: Arc<Mutex<RunControl>> = Arc::default();
    let c2 = control.clone();
    let _start_sub = session
        .declare_subscriber(keys::start(&run_id))
        .callback(move |s| {
            if let Ok(sig) = serde_json::from_slice::<StartSignal>(&s.payload().to_bytes()) {
                if let Ok(mut c) = c2.lock() {
                    c.start.get_or_insert(sig);
                }
            }
        })
        .wait()
        .map_err(|e| anyhow!("zenoh: {e}"))?;
    let c3 = control.clone();
    let _stop_sub = session
        .declare_subscriber(keys::stop(&run_id))
        .callback(move |s| {
            let why = String::from_utf8_lossy(&s.payload().to_bytes()).into_owned();
            if let Ok(mut c) = c3.lock() {
                c.stop_reason.get_or_insert(why);
            }
        })
        .wait()
        .map_err(|e| anyhow!("zenoh: {e}"))?;
    let c4 = control.clone();
    let _start_q = session
        .declare_queryable(keys::start(&run_id))
        .callback(move |q| {
            let sig = c4.lock().ok().and_then(|c| c.start);
            if let Some(sig) = sig {
                let body = serde_json::to_vec(&sig).unwrap_or_default();
                let key = q.key_expr().clone();
                if let Err(e) = q
                    .reply(key, body)
                    .encoding(Encoding::APPLICATION_JSON)
                    .wait()
                {
                    tracing::warn!("start query reply failed: {e}");
                }
            }
        })
        .wait()
        .map_err(|e| anyhow!("zenoh: {e}"))?;

    // Done reports and liveliness.
    let reports: Arc<Mutex<BTreeMap<String, DoneReport>>> = Arc::default();
    let r2 = reports.clone();
    let (ack_session, ack_run) = (session.clone(), run_id.clone());
    let _done_sub = session
        .declare_subscriber(keys::done_all(&run_id))
        .callback(move |s| {
            if let Ok(r) = serde_json::from_slice::<DoneReport>(&s.payload().to_bytes()) {
                // The receipt ends the node's republishing (docs/cosim-protocol.md §6);
                // `Drop` inside a callback: a lost receipt only costs a repeat.
                let ack = ack_session.put(keys::done_ack(&ack_run, &r.node), "");
                if let Err(e) = ack.priority(zenoh::qos::Priority::RealTime).wait() {
                    tracing::warn!("done receipt for {}: {e}", r.node);
                }
                if let Ok(mut m) = r2.lock() {
                    m.insert(r.node.clone(), r);
                }
            }
        })
        .wait()
        .map_err(|e| anyhow!("zenoh: {e}"))?;
    let alive: Arc<Mutex<BTreeSet<String>>> = Arc::default();
    let a2 = alive.clone();
    let _live_sub = session
        .liveliness()
        .declare_subscriber(keys::alive_all(&run_id))
        .history(true)
        .callback(move |s| {
            let name = s
                .key_expr()
                .as_str()
                .rsplit('/')
                .next()
                .unwrap_or("")
                .to_owned();
            if let Ok(mut m) = a2.lock() {
                if s.kind() == SampleKind::Put {
                    m.insert(name);
                } else {
                    m.remove(&name);
                }
            }
        })
        .wait()
        .map_err(|e| anyhow!("zenoh: {e}"))?;
    let progress_tick = Arc::new(std::sync::atomic::AtomicU64::new(0));
    let p2 = progress_tick.clone();
    let _progress_sub = session
        .declare_subscriber(keys::progress(&run_id))
        .callback(move |s| {
            if let Ok(v) = serde_json::from_slice::<serde_json::Value>(&s.payload().to_bytes()) {
                if let Some(t) = v.get("tick").and_then(|t| t.as_u64()) {
                    p2.store(t, Ordering::Relaxed);
                }
            }
        })
        .wait()
        .map_err(|e| anyhow!("zenoh: {e}"))?;

    // Several hosts: what this launcher runs, for the others to compare (src/agreement.rs).
    let manifest = agreement::Manifest::new(plan, &mine);
    let _manifest_q = if mine.len() < plan.nodes.len() {
        Some(agreement::serve(&session, &run_id, &manifest)?)
    } else {
        None
    };

    let plane_dir = data_plane(plan, transport, &mine)?;
    let on_plane = plane_dir.is_some();
    // Spawn.
    let spawner = Spawner {
        exe: std::env::current_exe().context("locating the railcosim executable")?,
        plan,
        launch_path: launch_path.clone(),
        run_id: &run_id,
        out_dir,
        logs: logs.clone(),
        endpoint: &endpoint,
        transport,
        secrets: secrets.as_ref(),
        socket_dir: socket_dir.as_ref(),
        plane_dir: plane_dir.as_ref(),
    };
    let mut procs: Vec<Proc> = Vec::new();
    for name in &mine {
        procs.push(spawner.spawn(name, None)?);
    }
    write_pids(out_dir, &procs)?;
    let mut respawns = Vec::new();
    let sup = Supervision {
        plan,
        session: &session,
        run_id: &run_id,
        all: &all,
        alive: &alive,
        reports: &reports,
        progress_tick: &progress_tick,
        control: &control,
        follower: transport.follower,
        spawner: &spawner,
        respawn: &transport.respawn,
        out_dir,
        manifest: &manifest,
    };
    let steal_start = railcosim_runtime::host_steal::total_ms();
    let result = sup.supervise(&mut procs, &mut respawns, show_progress);
    let host_steal_ms = railcosim_runtime::host_steal::since(steal_start);
    if let Err(e) = result {
        let first = e.to_string().lines().next().unwrap_or("").to_owned();
        let why = format!("stop from the launcher of {mine:?}: {first}");
        let killed = stop_all(&session, &run_id, &mut procs, &why);
        if e.downcast_ref::<Box<agreement::Disagreement>>().is_some() {
            agreement::linger();
        }
        if killed.is_empty() {
            return Err(e);
        }
        return Err(anyhow!(
            "{e}\nnodes {killed:?} did not end within {STOP_GRACE:?} of the stop request and were killed"
        ));
    }
    let reports = reports.lock().map(|m| m.clone()).unwrap_or_default();
    Ok(Outcome {
        reports,
        run_id,
        respawns,
        data_plane: if on_plane { "shared-memory" } else { "zenoh" },
        host_steal_ms,
    })
}

/// How long the node processes have to end after the stop request before they are killed.
const STOP_GRACE: Duration = Duration::from_secs(2);

/// Publishes a control message of the run (start, stop). `Block`: never dropped, however
/// congested a node's link is (a dropped stop left the recorder, whose link carries every
/// topic, running until it was killed); `RealTime` priority and express: ahead of the
/// hot-path data queued on the same link.
fn put_control(
    session: &zenoh::Session,
    key: String,
    payload: impl Into<zenoh::bytes::ZBytes>,
    encoding: Encoding,
) -> zenoh::Result<()> {
    session
        .put(key, payload)
        .encoding(encoding)
        .congestion_control(zenoh::qos::CongestionControl::Block)
        .priority(zenoh::qos::Priority::RealTime)
        .express(true)
        .wait()
}

/// After a failure: asks every node to stop (`why`), waits up to [`STOP_GRACE`] for the
/// processes to end (each one flushes what it recorded), kills the rest and returns their
/// names.
fn stop_all(session: &zenoh::Session, run_id: &str, procs: &mut [Proc], why: &str) -> Vec<String> {
    if let Err(e) = put_control(
        session,
        keys::stop(run_id),
        why.to_owned(),
        Encoding::TEXT_PLAIN,
    ) {
        tracing::warn!("could not publish the stop: {e}");
    }
    let grace = Instant::now() + STOP_GRACE;
    let mut killed = Vec::new();
    for p in procs.iter_mut() {
        while Instant::now() < grace && matches!(p.child.try_wait(), Ok(None)) {
            std::thread::sleep(Duration::from_millis(5));
        }
        if matches!(p.child.try_wait(), Ok(None)) {
            killed.push(p.name.clone());
        }
        let _ = p.child.kill();
        let _ = p.child.wait();
    }
    killed
}

fn write_pids(out_dir: &Path, procs: &[Proc]) -> anyhow::Result<()> {
    let pids: BTreeMap<&str, u32> = procs
        .iter()
        .map(|p| (p.name.as_str(), p.child.id()))
        .collect();
    std::fs::write(out_dir.join("pids.json"), serde_json::to_vec_pretty(&pids)?)?;
    Ok(())
}

/// `--respawn` is for controllers in realtime runs only: a lockstep run cannot resume a
/// node mid-run without a replay, and the plant, track, damper and recorder carry state
/// (or files) the run cannot lose.
fn check_respawn(plan: &LaunchPlan, transport: &Transport) -> anyhow::Result<()> {
    for name in &transport.respawn {
        let node = plan
            .node(name)
            .with_context(|| format!("--respawn {name}: {} has no node '{name}'", plan.file))?;
        if !node.kind.spec().caps.joinable {
            bail!(
                "--respawn {name}: only {} nodes can be respawned ('{name}' is a {} node, whose state the run cannot lose)",
                NodeKind::names_with(|c| c.joinable),
                node.kind.name()
            );
        }
        if plan.launch.run.mode != ClockMode::Realtime {
            bail!(
                "--respawn {name}: needs run.mode = \"realtime\"; in lockstep every node steps every tick from 0 and a restarted node could only catch up by replaying every input"
            );
        }
    }
    Ok(())
}

/// Why the run failed, starting from the first failed process `first`: a lockstep watchdog
/// error blames the node it waited for; the chain of blame is followed (waiting a moment for
/// the other reports) to the node that really stopped answering.
fn diagnose(
    procs: &mut [Proc],
    first: usize,
    status: std::process::ExitStatus,
    reports: &Mutex<BTreeMap<String, DoneReport>>,
    control: &Mutex<RunControl>,
) -> anyhow::Error {
    let get = |n: &str| reports.lock().ok().and_then(|m| m.get(n).cloned());
    let p = &procs[first];
    let rep = get(&p.name);
    let why = match (rep.as_ref().and_then(|r| r.error.clone()), status.signal()) {
        (Some(e), _) => e,
        (None, Some(sig)) => format!("killed by signal {sig}"),
        (None, None) => format!("exited with {status} without a report"),
    };
    let mut text = format!(
        "node '{}' (pid {}) failed: {why}\n--- last lines of {} ---\n{}",
        p.name,
        p.child.id(),
        p.log.display(),
        tail(&p.log, 15)
    );
    let mut culprit = rep.and_then(|r| r.blamed);
    let mut chain = vec![p.name.clone()];
    let deadline = Instant::now() + Duration::from_millis(2500);
    while let Some(c) = culprit.clone() {
        if chain.contains(&c) {
            break;
        }
        chain.push(c.clone());
        // Did the blamed node itself time out waiting for someone else?
        let mut next = None;
        while Instant::now() < deadline {
            if let Some(r) = get(&c) {
                next = r.blamed;
                break;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        match next {
            Some(n) => culprit = Some(n),
            None => break,
        }
    }
    if let Some(c) = culprit {
        text = format!(
            "node '{c}' stopped answering (lockstep watchdog, chain of waiting nodes: {})\n{text}",
            chain.join(" -> ")
        );
    }
    // Stopped by another host's launcher: say why.
    let stop_reason = control.lock().ok().and_then(|c| c.stop_reason.clone());
    if let Some(why) = stop_reason {
        text = format!("{why}\n{text}");
    }
    anyhow!(text)
}

/// Everything supervision needs besides the processes.
struct Supervision<'a> {
    plan: &'a LaunchPlan,
    session: &'a zenoh::Session,
    run_id: &'a str,
    all: &'a BTreeSet<String>,
    alive: &'a Mutex<BTreeSet<String>>,
    reports: &'a Mutex<BTreeMap<String, DoneReport>>,
    progress_tick: &'a std::sync::atomic::AtomicU64,
    control: &'a Mutex<RunControl>,
    follower: bool,
    spawner: &'a Spawner<'a>,
    respawn: &'a [String],
    out_dir: &'a Path,
    manifest: &'a agreement::Manifest,
}

impl Supervision<'_> {
    /// Counts the exited children; a failed one ends the run (with its diagnosis) unless it
    /// may be respawned, in which case it is started again (`started`: the run is going).
    fn check_children(
        &self,
        procs: &mut [Proc],
        started: Option<Instant>,
        respawns: &mut Vec<Respawn>,
    ) -> anyhow::Result<usize> {
        let mut exited = 0;
        for i in 0..procs.len() {
            let Some(status) = procs[i].child.try_wait()? else {
                continue;
            };
            let rep = self
                .reports
                .lock()
                .ok()
                .and_then(|m| m.get(&procs[i].name).cloned());
            let failed = !status.success() || rep.as_ref().is_some_and(|r| !r.ok);
            if !failed {
                exited += 1;
                continue;
            }
            let name = procs[i].name.clone();
            let may = self.respawn.contains(&name) && procs[i].respawns < MAX_RESPAWNS;
            // A lost controller that is not respawned is survivable once the run is going:
            // the damper node falls back to its fail-safe command and the recorder marks
            // the interval.
            let joinable = self
                .plan
                .node(&name)
                .is_some_and(|n| n.kind.spec().caps.joinable);
            if !may && joinable && started.is_some() {
                if !procs[i].lost {
                    procs[i].lost = true;
                    eprintln!(
                        "warning: controller '{name}' (pid {}) was lost ({status}); the damper node applies its fail-safe command",
                        procs[i].child.id()
                    );
                }
                exited += 1;
                continue;
            }
            let Some(t_start) = started.filter(|_| may) else {
                return Err(diagnose(procs, i, status, self.reports, self.control));
            };
            let reason = match (rep.and_then(|r| r.error), status.signal()) {
                (Some(e), _) => e,
                (None, Some(sig)) => format!("killed by signal {sig}"),
                (None, None) => format!("exited with {status}"),
            };
            let n = procs[i].respawns + 1;
            tracing::warn!("node '{name}' lost ({reason}): respawning it (respawn {n} of at most {MAX_RESPAWNS})");
            eprintln!("node '{name}' lost ({reason}); respawning it to join the running run");
            let p = self.spawner.spawn(&name, Some(n))?;
            respawns.push(Respawn {
                node: name,
                reason,
                lost_after_s: t_start.elapsed().as_secs_f64(),
                pid: p.child.id(),
            });
            procs[i] = p;
            write_pids(self.out_dir, procs)?;
        }
        Ok(exited)
    }

    /// Start barrier, start signal (leader), supervision to the end. Returns the wall time
    /// of the run [s].
    fn supervise(
        &self,
        procs: &mut [Proc],
        respawns: &mut Vec<Respawn>,
        show_progress: bool,
    ) -> anyhow::Result<f64> {
        // Start barrier: every node of the run (on every host) has declared its token, and
        // the launcher of every node agrees with this one on the launch file and version.
        let deadline = Instant::now() + Duration::from_secs(60);
        let mut agreed = agreement::Agreement::new(self.manifest);
        let nodes: Vec<&String> = self.plan.nodes.iter().map(|n| &n.name).collect();
        let mut next_ask = Instant::now();
        loop {
            if INTERRUPTED.load(Ordering::SeqCst) {
                bail!("interrupted before the start");
            }
            // Another host's launcher refused the run (or lost a node) before the start.
            if let Some(why) = self.control.lock().ok().and_then(|c| c.stop_reason.clone()) {
                bail!("the run was stopped before its start: {why}");
            }
            self.check_children(procs, None, respawns)?;
            let covered = agreed.covers(nodes.iter().copied());
            if !covered && Instant::now() >= next_ask {
                agreement::ask(self.session, self.run_id, self.manifest, &mut agreed)?;
                next_ask = Instant::now() + Duration::from_millis(200);
            }
            let up = self.alive.lock().map(|s| s.clone()).unwrap_or_default();
            if covered && self.all.iter().all(|n| up.contains(n)) {
                break;
            }
            if Instant::now() > deadline {
                let missing: Vec<_> = self.all.iter().filter(|n| !up.contains(*n)).collect();
                if !missing.is_empty() {
                    bail!("nodes {missing:?} did not declare their liveliness token within 60 s");
                }
                let unanswered: Vec<_> = nodes
                    .iter()
                    .filter(|n| !agreed.covers(std::iter::once(**n)))
                    .collect();
                bail!(
                    "no launcher answered for nodes {unanswered:?} within 60 s \
                     (every host's launcher serves its manifest on {})",
                    keys::launchers_all(self.run_id)
                );
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        // The first start wins: a leader publishes one only if no other launcher has.
        let seen = self.control.lock().ok().and_then(|c| c.start);
        if !self.follower && seen.is_none() {
            let sig = StartSignal {
                t0_unix_ns: unix_ns() + 300_000_000,
            };
            if let Ok(mut c) = self.control.lock() {
                c.start.get_or_insert(sig);
            }
            put_control(
                self.session,
                keys::start(self.run_id),
                serde_json::to_vec(&sig)?,
                Encoding::APPLICATION_JSON,
            )
            .map_err(|e| anyhow!("zenoh: {e}"))?;
        } else if !self.follower {
            tracing::info!(
                "another launcher already started run {}: not publishing a start",
                self.run_id
            );
        }
        let started = Instant::now();
        let end = self.plan.clock().end_tick;
        let bar = Progress::new("processes", end, "ticks", show_progress);
        loop {
            if INTERRUPTED.load(Ordering::SeqCst) {
                bail!("interrupted (Ctrl-C): stopping every node");
            }
            let exited = self.check_children(procs, Some(started), respawns)?;
            if exited == procs.len() {
                break;
            }
            bar.set(self.progress_tick.load(Ordering::Relaxed));
            std::thread::sleep(Duration::from_millis(5));
        }
        bar.finish();
        let wall = started.elapsed().as_secs_f64();
        // Reports may trail the exit by a moment.
        let wait_until = Instant::now() + Duration::from_secs(2);
        while Instant::now() < wait_until {
            let have = self
                .reports
                .lock()
                .map(|m| procs.iter().all(|p| m.contains_key(&p.name)))
                .unwrap_or(false);
            if have {
                break;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        Ok(wall)
    }
}
