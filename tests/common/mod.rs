//! Helpers shared by the integration tests: the binary, scratch folders, launch files, and
//! (from `railcosim-test-support`) waiting on a launched run's output folder.
#![allow(dead_code)]

#[allow(unused_imports)]
pub use railcosim_test_support::run_dir::*;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::Duration;

/// The `railcosim` binary under test.
pub fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_railcosim")
}

/// A fresh scratch folder for one call, unique even between tests of one binary running in
/// parallel (`tempfile` picks the name and creates it atomically). It is kept after the test
/// so that a failure can be read; the OS's temp cleaning removes it.
pub fn scratch(name: &str) -> PathBuf {
    tempfile::Builder::new()
        .prefix(&format!("railcosim-test-{name}-"))
        .tempdir()
        .expect("scratch dir")
        .keep()
}

/// A launch file shipped in `launch/`.
pub fn shipped(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("launch")
        .join(name)
}

/// Runs `railcosim` with `args`, returning its output.
pub fn railcosim(args: &[&str]) -> Output {
    Command::new(bin())
        .args(args)
        .output()
        .expect("running railcosim")
}

/// Stdout+stderr as text.
pub fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// A free loopback TCP port.
pub fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .expect("free port")
}

/// Longest a run may take to end after a node is killed or the launcher is interrupted:
/// 3x the launcher's stop grace (2 s, `src/launcher.rs` `STOP_GRACE`). The death is seen at
/// once from the exit status and the other nodes end on the stop within milliseconds; only
/// a node that ignored the stop would need the grace (and the tests assert none did).
pub const STOP_BOUND: Duration = Duration::from_secs(6);

/// The repository's root (tests run there).
pub fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// A `railcosim router` on `ep`, killed when dropped.
pub struct Router(std::process::Child);

impl Drop for Router {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Starts a `railcosim router` listening on `ep`, with the shipped access control
/// (`launch/acl/`) when `acl`, and waits until it is ready.
pub fn start_router(ep: &str, acl: bool) -> Router {
    use std::io::{BufRead, BufReader};
    let mut cmd = Command::new(bin());
    cmd.current_dir(repo()).arg("router");
    if acl {
        cmd.args([
            "--config",
            "launch/acl/router.json5",
            "--dictionary",
            "launch/acl/users.txt",
        ]);
    }
    let mut c = cmd
        .args(["--listen", ep])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("starting the router");
    let mut line = String::new();
    if let Some(out) = c.stdout.take() {
        let _ = BufReader::new(out).read_line(&mut line);
    }
    assert!(line.contains("ready"), "router: {line}");
    Router(c)
}

/// The time series (`timeseries.csv`) of `file` run in-process with `sets`, in
/// `dir/in-process`: the reference a distributed run must equal byte for byte.
pub fn in_process_trace(file: &Path, sets: &[&str], dir: &Path) -> Vec<u8> {
    let reference = dir.join("in-process");
    let mut args: Vec<&str> = vec!["launch", file.to_str().unwrap(), "--in-process", "--quiet"];
    for s in sets {
        args.extend(["--set", s]);
    }
    args.extend(["--out", reference.to_str().unwrap()]);
    let o = railcosim(&args);
    assert!(o.status.success(), "{}", text(&o));
    std::fs::read(reference.join("timeseries.csv")).unwrap()
}
