//! Real-time helpers of a node process: the start time's conversion to a local `Instant`,
//! the timer slack of the tick thread, and the optional `SCHED_FIFO` priority. The pacing
//! itself (absolute releases, shedding) is in [`crate::shell::pace`].

use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

/// Asks the kernel for 1 us timer slack on this thread (default 50 us), so sleeps end close
/// to their deadline.
pub fn tighten_timer_slack() {
    // SAFETY: prctl with PR_SET_TIMERSLACK only changes this thread's timer slack.
    unsafe {
        libc::prctl(libc::PR_SET_TIMERSLACK, 1000 as libc::c_ulong, 0, 0, 0);
    }
}

/// Nanoseconds since the Unix epoch (the launcher's start time travels in this unit).
pub fn unix_ns() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_nanos() as u64)
        .unwrap_or(0)
}

/// The local `Instant` of a Unix-epoch time in nanoseconds.
pub fn instant_of_unix_ns(t_unix_ns: u64) -> Instant {
    let now_i = Instant::now();
    let now_u = unix_ns();
    if t_unix_ns >= now_u {
        now_i + Duration::from_nanos(t_unix_ns - now_u)
    } else {
        now_i
            .checked_sub(Duration::from_nanos(now_u - t_unix_ns))
            .unwrap_or(now_i)
    }
}

/// Percentile `p` (0..=100) of a set of samples (sorted in place); 0 for none. The
/// nodes' own jitter goes into a histogram ([`crate::shell::monitor`]); this is for the
/// bench's raw latency samples.
pub fn percentile(samples: &mut [u32], p: f64) -> u32 {
    if samples.is_empty() {
        return 0;
    }
    samples.sort_unstable();
    let idx = ((p / 100.0) * (samples.len() - 1) as f64).round() as usize;
    samples[idx.min(samples.len() - 1)]
}
