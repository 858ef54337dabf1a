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
