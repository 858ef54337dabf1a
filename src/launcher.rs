//! The distributed run: an embedded Zenoh router (or an external one), one OS process per
//! node, a start barrier on the liveliness tokens, supervision, and a clean stop.

use anyhow::{anyhow, bail, Context};
use railcosim_launch::{LaunchPlan, NodeKind};
use railcosim_msgs::keys;
use railcosim_runtime::clock::unix_ns;
use railcosim_runtime::zenoh_shell::{open_session, DoneReport, StartSignal};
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
}

/// Outcome of a distributed run.
#[derive(Debug)]
pub struct Outcome {
    /// Each node's report, by name.
    pub reports: BTreeMap<String, DoneReport>,
    /// The run id.
    pub run_id: String,
}

struct Proc {
    name: String,
    child: Child,
    log: PathBuf,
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

/// Opens the embedded router on a free loopback port (asked of the OS, retried if another
/// process takes it first).
fn embedded_router(cfg_file: Option<&Path>) -> anyhow::Result<(zenoh::Session, Vec<String>)> {
    let mut last = None;
    for _ in 0..5 {
        let port = std::net::TcpListener::bind("127.0.0.1:0")?
            .local_addr()?
            .port();
        let ep = format!("tcp/127.0.0.1:{port}");
        match open_session(cfg_file, "router", std::slice::from_ref(&ep), &[]) {
            Ok(s) => return Ok((s, vec![ep])),
            Err(e) => last = Some(e),
        }
    }
    Err(anyhow!(
        "could not open the embedded router: {}",
        last.map(|e| e.to_string()).unwrap_or_default()
    ))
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

    // Zenoh: an embedded router on a free loopback port, or a client of an external router.
    let cfg_file = transport.zenoh_config.as_deref();
    let (session, endpoint) = if transport.connect.is_empty() {
        embedded_router(cfg_file)?
    } else {
        let s = open_session(cfg_file, "client", &[], &transport.connect)?;
        (s, transport.connect.clone())
    };
    tracing::info!(run = %run_id, endpoint = ?endpoint, "zenoh ready");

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
    let all: BTreeSet<String> = plan.nodes.iter().map(|n| n.name.clone()).collect();

    // Done reports and liveliness.
    let reports: Arc<Mutex<BTreeMap<String, DoneReport>>> = Arc::default();
    let r2 = reports.clone();
    let _done_sub = session
        .declare_subscriber(keys::done_all(&run_id))
        .callback(move |s| {
            if let Ok(r) = serde_json::from_slice::<DoneReport>(&s.payload().to_bytes()) {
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
            let name = keys::last_segment(s.key_expr().as_str()).to_owned();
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

    // Spawn.
    let exe = std::env::current_exe().context("locating the railcosim executable")?;
    let mut procs: Vec<Proc> = Vec::new();
    for name in &mine {
        let node = plan.node(name).context("planned node vanished")?;
        let log = logs.join(format!("{name}.log"));
        let f = File::create(&log)?;
        let mut cmd = Command::new(&exe);
        cmd.arg("node")
            .arg(node.kind.name())
            .args(["--name", name])
            .arg("--launch")
            .arg(&launch_path)
            .args(["--run-id", &run_id])
            .arg("--out")
            .arg(out_dir);
        for ep in &endpoint {
            cmd.args(["--connect", ep]);
        }
        if let Some(c) = cfg_file {
            cmd.arg("--zenoh-config").arg(c);
        }
        cmd.stdin(Stdio::null())
            .stdout(f.try_clone()?)
            .stderr(f)
            .process_group(0);
        let child = cmd
            .spawn()
            .with_context(|| format!("spawning node '{name}'"))?;
        procs.push(Proc {
            name: (*name).to_owned(),
            child,
            log,
        });
    }

    let pids: BTreeMap<&str, u32> = procs
        .iter()
        .map(|p| (p.name.as_str(), p.child.id()))
        .collect();
    std::fs::write(out_dir.join("pids.json"), serde_json::to_vec_pretty(&pids)?)?;
    let result = supervise(
        plan,
        &session,
        &run_id,
        &all,
        &mut procs,
        &alive,
        &reports,
        &progress_tick,
        show_progress,
    );
    if result.is_err() {
        let _ = session.put(keys::stop(&run_id), "stop").wait();
        let grace = Instant::now() + Duration::from_secs(2);
        for p in procs.iter_mut() {
            while Instant::now() < grace && matches!(p.child.try_wait(), Ok(None)) {
                std::thread::sleep(Duration::from_millis(10));
            }
            let _ = p.child.kill();
            let _ = p.child.wait();
        }
    }
    result?;
    let reports = reports.lock().map(|m| m.clone()).unwrap_or_default();
    Ok(Outcome { reports, run_id })
}

/// Why the run failed, starting from the first failed process `first`: a lockstep watchdog
/// error blames the node it waited for; the chain of blame is followed (waiting a moment for
/// the other reports) to the node that really stopped answering.
fn diagnose(
    procs: &mut [Proc],
    first: usize,
    status: std::process::ExitStatus,
    reports: &Mutex<BTreeMap<String, DoneReport>>,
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
    anyhow!(text)
}

#[allow(clippy::too_many_arguments)]
fn supervise(
    plan: &LaunchPlan,
    session: &zenoh::Session,
    run_id: &str,
    all: &BTreeSet<String>,
    procs: &mut [Proc],
    alive: &Mutex<BTreeSet<String>>,
    reports: &Mutex<BTreeMap<String, DoneReport>>,
    progress_tick: &std::sync::atomic::AtomicU64,
    show_progress: bool,
) -> anyhow::Result<f64> {
    let mut lost_controllers: BTreeSet<String> = BTreeSet::new();
    let mut check_children = |procs: &mut [Proc],
                              reports: &Mutex<BTreeMap<String, DoneReport>>|
     -> anyhow::Result<usize> {
        let mut exited = 0;
        for i in 0..procs.len() {
            if let Some(status) = procs[i].child.try_wait()? {
                exited += 1;
                let rep = reports
                    .lock()
                    .ok()
                    .and_then(|m| m.get(&procs[i].name).cloned());
                if !status.success() || rep.as_ref().is_some_and(|r| !r.ok) {
                    // A lost controller is survivable: the damper node falls back to its
                    // fail-safe command and the recorder marks the interval.
                    let is_controller = plan
                        .node(&procs[i].name)
                        .is_some_and(|n| n.kind == NodeKind::Controller);
                    if is_controller {
                        if lost_controllers.insert(procs[i].name.clone()) {
                            eprintln!(
                                "warning: controller '{}' (pid {}) was lost ({status}); the damper node applies its fail-safe command",
                                procs[i].name,
                                procs[i].child.id()
                            );
                        }
                        continue;
                    }
                    return Err(diagnose(procs, i, status, reports));
                }
            }
        }
        Ok(exited)
    };

    // Start barrier: every node of the run (on every host) has declared its token.
    let deadline = Instant::now() + Duration::from_secs(60);
    loop {
        if INTERRUPTED.load(Ordering::SeqCst) {
            bail!("interrupted before the start");
        }
        check_children(procs, reports)?;
        let up = alive.lock().map(|s| s.clone()).unwrap_or_default();
        if all.iter().all(|n| up.contains(n)) {
            break;
        }
        if Instant::now() > deadline {
            let missing: Vec<_> = all.iter().filter(|n| !up.contains(*n)).collect();
            bail!("nodes {missing:?} did not declare their liveliness token within 60 s");
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    let t0 = unix_ns() + 300_000_000;
    let sig = serde_json::to_vec(&StartSignal { t0_unix_ns: t0 })?;
    session
        .put(keys::start(run_id), sig)
        .encoding(Encoding::APPLICATION_JSON)
        .wait()
        .map_err(|e| anyhow!("zenoh: {e}"))?;
    let started = Instant::now();
    let end = plan.clock().end_tick;
    let mut last_print = Instant::now();
    loop {
        if INTERRUPTED.load(Ordering::SeqCst) {
            bail!("interrupted (Ctrl-C): stopping every node");
        }
        let exited = check_children(procs, reports)?;
        if exited == procs.len() {
            break;
        }
        if show_progress && last_print.elapsed() > Duration::from_millis(500) {
            let k = progress_tick.load(Ordering::Relaxed);
            eprint!(
                "\r  processes: tick {k}/{end} ({:5.1} %)",
                100.0 * k as f64 / end.max(1) as f64
            );
            last_print = Instant::now();
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    if show_progress {
        eprintln!();
    }
    let wall = started.elapsed().as_secs_f64();
    // Reports may trail the exit by a moment.
    let wait_until = Instant::now() + Duration::from_secs(2);
    while Instant::now() < wait_until {
        let have = reports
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
