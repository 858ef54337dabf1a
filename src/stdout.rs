//! Standard output that a closed pipe does not crash.
//!
//! Rust ignores SIGPIPE, so a write to a pipe whose reader has gone (`railcosim ... | head`)
//! returns EPIPE, and std's `println!` panics on it. The binary's `println!`/`print!`
//! (macros in `main.rs`) write through [`write`] instead: after the first EPIPE every later
//! write is skipped silently and the command runs to its end (its files, written before
//! or after the printing, are complete) with its normal exit code. Any other write error
//! is logged once at `warn` and printing stops too.

use std::io::Write;
use std::sync::atomic::{AtomicBool, Ordering};

/// Set once stdout cannot be written any more.
static CLOSED: AtomicBool = AtomicBool::new(false);

/// Writes `args` to stdout unless it has been closed.
pub fn write(args: std::fmt::Arguments<'_>) {
    if CLOSED.load(Ordering::Relaxed) {
        return;
    }
    let mut out = std::io::stdout().lock();
    if let Err(e) = out.write_fmt(args) {
        CLOSED.store(true, Ordering::Relaxed);
        if e.kind() != std::io::ErrorKind::BrokenPipe {
            tracing::warn!("stdout: {e}; no more output");
        }
    }
}
