//! The same-host fast path of a local run: which link the embedded router listens on, and
//! how many Zenoh runtime threads each node process gets.
//!
//! **Link.** The embedded router and the node peers listen on Unix-domain stream sockets
//! ([`LinkKind::Unix`], the default: `unixsock-stream/<dir>/r` for the router and
//! `unixsock-stream/<dir>/<node>` for each node, so the direct peer links are Unix sockets
//! too), or on loopback TCP ([`LinkKind::Tcp`]; hidden `launch --local-link tcp`, `bench
//! --link tcp`). Measured side by side on the 2-core development host with its builds paused
//! (10 s realtime runs of `vehicle-mr.toml` alternated, `SCHED_FIFO` 50): Unix links held
//! every input on time in three runs of three, TCP in one of two (the other: 25 stale
//! ticks, 10 fail-safe ticks), and the Unix tail was shorter (worst release jitter 0.6-1.2
//! ms against 1.1-8.6 ms); README's benchmark section has the figures. The sockets live in a per-run
//! folder under the temporary directory, short enough for the 108-byte `sun_path` limit,
//! and the folder is removed when the run ends ([`SocketDir`]). If the temporary
//! directory's path is too long, the router falls back to loopback TCP with a warning (a
//! node whose socket path would not fit listens on loopback TCP). Multi-host runs, which
//! join an external router (`--connect`), are not affected.
//!
//! **Threads.** Zenoh builds five tokio runtimes per process (`app`, `acc`, `tx`, `rx`,
//! `net`; 6 worker threads plus up to 50 blocking threads each, zenoh-runtime 1.10.2). Six
//! processes on two cores then carry well over a hundred threads that compete with the tick
//! threads. Node processes get [`runtime_for`] their clock mode in `ZENOH_RUNTIME` (there
//! is no config-file equivalent in 1.10.2) unless the user already set that variable; every
//! node process, local or joined to an external router, since it is a matter of the host's
//! cores. Lockstep processes get [`NODE_RUNTIME_LOCKSTEP`], where one thread reads every
//! link and runs the callbacks; see there for the measurements.

use anyhow::anyhow;
use railcosim_runtime::schedule::ClockMode;
use railcosim_runtime::session::SessionOptions;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Zenoh's environment variable for its runtime pools (RON, read once per process).
pub const ZENOH_RUNTIME_ENV: &str = "ZENOH_RUNTIME";

/// The realtime node processes' Zenoh runtime: one worker thread in every pool (Zenoh's
/// default gives `rx` two). The blocking pools keep Zenoh's bound: capping them at 2
/// stalled links under load (leases expired, lockstep runs lost messages) in the bench of
/// the change that set it.
pub const NODE_RUNTIME: &str = "(rx: (worker_threads: 1))";

/// The lockstep node processes' Zenoh runtime: `app`, `acc` and `rx` handed over to `net`,
/// one worker thread for the four, and `tx` on its own. A link's socket is registered with
/// the reactor of the runtime that opened it (`acc` for an accepted link, `net` for a
/// connected one) while its read task runs on `rx`, so with separate pools every arrival
/// woke two threads, the reactor's and then the reader's (perf `sched_wakeup` of a
/// five-process lockstep run: `acc` and `net` woke `rx` 12 263 times a second at about
/// 2 800 ticks/s, 4.4 per tick). On one
/// pool the thread that sees a socket ready reads it. Measured on the 2-core development
/// host, five-process lockstep `vehicle-mr.toml`, 20 s runs alternated: 3 487 and 3 842
/// ticks/s against 3 088 and 2 971 with [`NODE_RUNTIME`]; handing `tx` over as well gave
/// 3 562 and 3 907, but then a reply a callback sends to a session that reads nothing can
/// block the one thread that also receives. Stepping the node in the callback that brings
/// its last input (no hand-over to the tick thread) reached about 5 000 ticks/s, but then a
/// `Block` publication waits on the receiving thread: after a `kill -9` of the controller
/// the plant's publication waited for the dead peer's full queue until Zenoh closed that
/// link 5 s later ("Unable to push non droppable network message ... Closing transport!"),
/// past the lockstep watchdog (tests/failsafe.rs, 1 run of 4); with two threads in the
/// pool, 2 runs of 6 still stalled 5 s. So the node steps on its own tick thread.
pub const NODE_RUNTIME_LOCKSTEP: &str =
    "(app: (handover: net), acc: (handover: net), rx: (handover: net), net: (worker_threads: 1))";

/// The Zenoh runtime of a node process in `mode`.
pub fn runtime_for(mode: ClockMode) -> &'static str {
    match mode {
        ClockMode::Lockstep => NODE_RUNTIME_LOCKSTEP,
        ClockMode::Realtime => NODE_RUNTIME,
    }
}

/// Longest Unix socket path the kernel accepts (`sun_path` is 108 bytes with the NUL).
const SUN_PATH_MAX: usize = 107;

/// Link of the embedded router and of the peers' direct links.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LinkKind {
    /// Loopback TCP on free ports.
    Tcp,
    /// Unix-domain stream sockets in a per-run folder (the default).
    #[default]
    Unix,
}

impl std::str::FromStr for LinkKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "tcp" => Ok(Self::Tcp),
            "unix" => Ok(Self::Unix),
            _ => Err(format!("link {s:?}: expected tcp or unix")),
        }
    }
}

/// A per-run socket folder, removed (with the socket and Zenoh's lock file) on drop.
#[derive(Debug)]
pub struct SocketDir(PathBuf);

impl Drop for SocketDir {
    fn drop(&mut self) {
        if let Err(e) = std::fs::remove_dir_all(&self.0) {
            tracing::warn!(
                "removing the router socket folder {}: {e}",
                self.0.display()
            );
        }
    }
}

impl SocketDir {
    /// The Unix socket a peer node listens on in this folder (`<node>` or, for the n-th
    /// respawn, `<node>.<n>`), or `None` if its path would exceed the `sun_path` limit.
    pub fn peer_endpoint(&self, node: &str, respawn: Option<u32>) -> Option<String> {
        let file = match respawn {
            None => node.to_owned(),
            Some(n) => format!("{node}.{n}"),
        };
        let path = self.0.join(file);
        let ep = format!("unixsock-stream/{}", path.display());
        // Zenoh locks `<socket>.lock` beside the socket.
        fits(Path::new(&format!("{}.lock", path.display()))).then_some(ep)
    }
}

/// The folder of a run's shared-memory data plane (`run.data_plane`):
/// its ring and doorbell files, created before any node starts and removed on drop.
#[derive(Debug)]
pub struct PlaneDir(PathBuf);

impl Drop for PlaneDir {
    fn drop(&mut self) {
        if let Err(e) = std::fs::remove_dir_all(&self.0) {
            tracing::warn!("removing the data plane folder {}: {e}", self.0.display());
        }
    }
}

impl PlaneDir {
    /// The folder.
    pub fn path(&self) -> &Path {
        &self.0
    }
}

/// A fresh folder (mode 0700) for a shared-memory plane under `/dev/shm` (memory, never
/// written back to a disk), or the temporary directory where there is none.
pub fn plane_folder() -> anyhow::Result<PlaneDir> {
    use std::os::unix::fs::DirBuilderExt;
    let shm = Path::new("/dev/shm");
    let base = if shm.is_dir() {
        shm.to_path_buf()
    } else {
        std::env::temp_dir()
    };
    // Unique among the runs of one process too (a study runs cases in parallel).
    static RUNS: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
    let n = RUNS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let x = railcosim_runtime::clock::unix_ns() as u32;
    let dir = base.join(format!("rcs-plane-{}-{n}-{x:08x}", std::process::id()));
    std::fs::DirBuilder::new()
        .mode(0o700)
        .create(&dir)
        .map_err(|e| anyhow!("creating the data plane folder {}: {e}", dir.display()))?;
    Ok(PlaneDir(dir))
}

/// Creates the shared-memory plane of `plan`'s nodes in a [`plane_folder`].
pub fn create_plane(plan: &railcosim_launch::LaunchPlan) -> anyhow::Result<PlaneDir> {
    let guard = plane_folder()?;
    let spec = railcosim_runtime::plane::PlaneSpec {
        dir: guard.0.clone(),
        rings: plan.plane_rings(),
    };
    let names: Vec<&str> = plan.nodes.iter().map(|n| n.name.as_str()).collect();
    spec.create(&names)?;
    Ok(guard)
}

/// The embedded router of a local run.
pub struct LocalRouter {
    /// The router's session.
    pub session: zenoh::Session,
    /// What node processes connect to.
    pub endpoints: Vec<String>,
    /// The socket folder, removed on drop (Unix link only).
    pub socket_dir: Option<SocketDir>,
}

/// Opens the embedded router on `kind` (retried on a fresh port or path if taken).
pub fn open_router(base: &SessionOptions, kind: LinkKind) -> anyhow::Result<LocalRouter> {
    let mut last = None;
    for attempt in 0..5 {
        let (ep, dir) = match kind {
            LinkKind::Unix => match socket_dir(attempt)? {
                Some(d) => (
                    format!("unixsock-stream/{}", d.0.join("r").display()),
                    Some(d),
                ),
                None => (tcp_endpoint()?, None),
            },
            LinkKind::Tcp => (tcp_endpoint()?, None),
        };
        let opts = SessionOptions {
            mode: "router".into(),
            listen: vec![ep.clone()],
            ..base.clone()
        };
        match opts.open() {
            Ok(session) => {
                return Ok(LocalRouter {
                    session,
                    endpoints: vec![ep],
                    socket_dir: dir,
                })
            }
            Err(e) => last = Some(e),
        }
    }
    Err(anyhow!(
        "could not open the embedded router: {}",
        last.map(|e| e.to_string()).unwrap_or_default()
    ))
}

/// Gives a node process the project's Zenoh runtime for `mode` unless the user chose one.
pub fn node_env(cmd: &mut Command, mode: ClockMode) {
    if std::env::var_os(ZENOH_RUNTIME_ENV).is_none() {
        cmd.env(ZENOH_RUNTIME_ENV, runtime_for(mode));
    }
}

fn tcp_endpoint() -> anyhow::Result<String> {
    let port = std::net::TcpListener::bind("127.0.0.1:0")?
        .local_addr()?
        .port();
    Ok(format!("tcp/127.0.0.1:{port}"))
}

/// A fresh `rcs-<pid>-<n>` folder under the temporary directory, or `None` if a socket in
/// it would exceed the `sun_path` limit.
fn socket_dir(attempt: u32) -> anyhow::Result<Option<SocketDir>> {
    let x = railcosim_runtime::clock::unix_ns() as u32 ^ attempt;
    let dir = std::env::temp_dir().join(format!("rcs-{}-{x:08x}", std::process::id()));
    // "r" + ".lock" (Zenoh's lock file next to the socket).
    if !fits(&dir.join("r.lock")) {
        tracing::warn!(
            "temporary directory {} too long for a Unix socket path: the embedded router uses loopback TCP",
            std::env::temp_dir().display()
        );
        return Ok(None);
    }
    std::fs::create_dir(&dir)
        .map_err(|e| anyhow!("creating the router socket folder {}: {e}", dir.display()))?;
    Ok(Some(SocketDir(dir)))
}

fn fits(p: &Path) -> bool {
    p.as_os_str().len() <= SUN_PATH_MAX
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn socket_folder_is_removed_and_paths_are_bounded() {
        let d = socket_dir(7).unwrap().expect("the test temp dir is short");
        let p = d.0.clone();
        std::fs::write(p.join("r.lock"), b"").unwrap();
        assert!(p.is_dir());
        drop(d);
        assert!(!p.exists(), "the socket folder must be removed");
        assert!(fits(Path::new("/tmp/rcs-1-00000000/r.lock")));
        assert!(!fits(&PathBuf::from("/".repeat(200))));
        assert_eq!("unix".parse::<LinkKind>().unwrap(), LinkKind::Unix);
        assert!("udp".parse::<LinkKind>().is_err());
    }
}
