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

/// Gives thread `tid` (0: the calling thread) real-time FIFO priority `prio` (1..=99).
fn set_fifo(tid: libc::pid_t, prio: i32) -> Result<(), String> {
    let param = libc::sched_param {
        sched_priority: prio,
    };
    // SAFETY: plain syscall on a thread of this process with a valid parameter struct.
    let rc = unsafe { libc::sched_setscheduler(tid, libc::SCHED_FIFO, &param) };
    if rc == 0 {
        Ok(())
    } else {
        Err(format!(
            "sched_setscheduler(SCHED_FIFO, {prio}) failed: {}",
            std::io::Error::last_os_error()
        ))
    }
}

/// Gives the calling thread real-time FIFO priority `prio` (1..=99). Needs root or
/// `CAP_SYS_NICE`; the error says why it failed.
pub fn set_rt_priority(prio: i32) -> Result<(), String> {
    set_fifo(0, prio)
}

/// Gives **every** thread of this process (the tick thread and Zenoh's runtime threads,
/// which receive, route and send the hot-path samples) FIFO priority `prio`; threads they
/// start later inherit it. A tick thread at FIFO priority above Zenoh's own threads starves
/// them on a small host (measured: stale inputs 7-9 % -> 19-23 %), so the priority goes to
/// all of the hot path or to none. Returns how many threads were raised.
pub fn set_rt_priority_all(prio: i32) -> Result<usize, String> {
    let tasks = std::fs::read_dir("/proc/self/task")
        .map_err(|e| format!("cannot list this process's threads: {e}"))?;
    let mut raised = 0;
    for t in tasks.flatten() {
        let Some(tid) = t.file_name().to_str().and_then(|s| s.parse().ok()) else {
            continue;
        };
        set_fifo(tid, prio)?;
        raised += 1;
    }
    Ok(raised)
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
