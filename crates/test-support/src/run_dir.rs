//! Waiting on a launched run's output folder: the integration tests start `railcosim launch
//! --out DIR` as a child process and act once the run has reached a point they can see in
//! DIR, the launcher's `pids.json` or the recorder's flushed `timeseries.csv`.
//!
//! Every wait polls and gives up after [`WAIT`], which bounds a hang and measures nothing;
//! what a test asserts is the event it waited for, not how long it took.

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

/// Longest a test waits for a run to reach a point. Five node processes starting on a loaded
/// 2-core machine take seconds, so this is generous.
pub const WAIT: Duration = Duration::from_secs(60);

/// Polls `f` every 10 ms until it returns `Some`; panics naming `what` after [`WAIT`].
pub fn wait_for<T>(what: &str, mut f: impl FnMut() -> Option<T>) -> T {
    let deadline = Instant::now() + WAIT;
    loop {
        if let Some(v) = f() {
            return v;
        }
        assert!(
            Instant::now() < deadline,
            "waited {WAIT:?} for {what} in vain"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// The launcher's `pids.json` in `out` (node name -> process id), once it is written whole.
pub fn pids(out: &Path) -> serde_json::Value {
    wait_for("pids.json", || {
        std::fs::read(out.join("pids.json"))
            .ok()
            .and_then(|b| serde_json::from_slice(&b).ok())
    })
}

/// The process id of `node` in the run writing to `out`.
pub fn pid_of(out: &Path, node: &str) -> u64 {
    let pids = pids(out);
    pids[node]
        .as_u64()
        .unwrap_or_else(|| panic!("no process id for {node} in pids.json: {pids}"))
}

/// Size of the file at `path` [bytes]; 0 while it does not exist.
pub fn file_len(path: &Path) -> u64 {
    std::fs::metadata(path).map(|m| m.len()).unwrap_or(0)
}

/// Lines in the file at `path` (its header included); 0 while it does not exist.
pub fn lines(path: &Path) -> usize {
    std::fs::read(path)
        .map(|b| b.iter().filter(|&&c| c == b'\n').count())
        .unwrap_or(0)
}

/// Waits until the recorder's `out/timeseries.csv` holds at least `bytes` bytes: with more
/// than a header's worth, the recorder has flushed a block of ticks, so the run is stepping.
pub fn wait_csv_bytes(out: &Path, bytes: u64) {
    let csv = out.join("timeseries.csv");
    wait_for(&format!("{bytes} bytes in {}", csv.display()), || {
        (file_len(&csv) >= bytes).then_some(())
    });
}

/// Waits until the recorder's `out/timeseries.csv` holds at least `n` lines, header included.
pub fn wait_csv_lines(out: &Path, n: usize) {
    let csv = out.join("timeseries.csv");
    wait_for(&format!("{n} lines in {}", csv.display()), || {
        (lines(&csv) >= n).then_some(())
    });
}

/// Sends `signal` (`-9`, `-INT`, `-STOP`, ...) to process `pid` with kill(1), and asserts that
/// it was delivered.
pub fn signal(pid: u64, signal: &str) {
    let status = Command::new("kill")
        .args([signal, &pid.to_string()])
        .status()
        .expect("running kill");
    assert!(status.success(), "kill {signal} {pid}: {status}");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pids_waits_for_a_whole_file_and_a_missing_node_is_named() {
        let dir = tempfile::tempdir().expect("scratch");
        let out = dir.path().to_path_buf();
        // A writer that first leaves the file half written, then whole.
        let writer = {
            let out = out.clone();
            std::thread::spawn(move || {
                std::fs::write(out.join("pids.json"), b"{\"plant\": 4").expect("write");
                std::thread::sleep(Duration::from_millis(50));
                std::fs::write(out.join("pids.json"), b"{\"plant\": 42}").expect("write");
            })
        };
        assert_eq!(pid_of(&out, "plant"), 42);
        writer.join().expect("writer");
        let missing = std::panic::catch_unwind(|| pid_of(&out, "track"));
        let msg = missing.expect_err("no track pid").downcast::<String>();
        assert!(msg.expect("message").contains("no process id for track"));
    }

    #[test]
    fn csv_waits_count_lines_and_bytes() {
        let dir = tempfile::tempdir().expect("scratch");
        let csv = dir.path().join("timeseries.csv");
        assert_eq!((lines(&csv), file_len(&csv)), (0, 0));
        std::fs::write(&csv, b"t,x\n0,1\n1,2\n").expect("write");
        wait_csv_lines(dir.path(), 3);
        wait_csv_bytes(dir.path(), 12);
        assert_eq!((lines(&csv), file_len(&csv)), (3, 12));
    }
}
