//! Real-time pacing: absolute deadlines t0 + k dt, reached by a sleep that stops short of
//! the deadline and a short spin (never `sleep(dt)` in a loop, which drifts), and the
//! optional `SCHED_FIFO` priority for the tick thread.

use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

/// How long before a deadline the sleep stops and the spin starts.
/// With a 1 us timer slack ([`tighten_timer_slack`]) the kernel wakes a sleeper within tens
/// of microseconds, so a short spin keeps five realtime processes from burning two cores.
pub const SPIN_MARGIN: Duration = Duration::from_micros(100);

/// Asks the kernel for 1 us timer slack on this thread (default 50 us), so sleeps end close
/// to their deadline.
pub fn tighten_timer_slack() {
    // SAFETY: prctl with PR_SET_TIMERSLACK only changes this thread's timer slack.
    unsafe {
        libc::prctl(libc::PR_SET_TIMERSLACK, 1000 as libc::c_ulong, 0, 0, 0);
    }
}

/// Waits until `deadline`: sleeps to `deadline - SPIN_MARGIN`, then spins.
pub fn wait_until(deadline: Instant) {
    let now = Instant::now();
    if deadline > now + SPIN_MARGIN {
        std::thread::sleep(deadline - now - SPIN_MARGIN);
    }
    while Instant::now() < deadline {
        std::hint::spin_loop();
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

/// Gives the calling thread real-time FIFO priority `prio` (1..=99). Needs root or
/// `CAP_SYS_NICE`; the error says why it failed.
pub fn set_rt_priority(prio: i32) -> Result<(), String> {
    let param = libc::sched_param {
        sched_priority: prio,
    };
    // SAFETY: plain syscall on the calling thread with a valid parameter struct.
    let rc = unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) };
    if rc == 0 {
        Ok(())
    } else {
        Err(format!(
            "sched_setscheduler(SCHED_FIFO, {prio}) failed: {}",
            std::io::Error::last_os_error()
        ))
    }
}

/// Percentile `p` (0..=100) of a set of samples (sorted in place).
pub fn percentile(samples: &mut [u32], p: f64) -> u32 {
    if samples.is_empty() {
        return 0;
    }
    samples.sort_unstable();
    let idx = ((p / 100.0) * (samples.len() - 1) as f64).round() as usize;
    samples[idx.min(samples.len() - 1)]
}
