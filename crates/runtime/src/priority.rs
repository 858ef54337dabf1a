//! Scheduling priority of a node's threads: `run.rt_priority` (SCHED_FIFO) on the hot path,
//! normal priority for background work (docs/cosim-protocol.md §3).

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
///
/// Threads named [`BACKGROUND_PREFIX`]`*` (work off the hot path, such as the recorder's file
/// writer) are left at normal priority.
pub fn set_rt_priority_all(prio: i32) -> Result<usize, String> {
    let tasks = std::fs::read_dir("/proc/self/task")
        .map_err(|e| format!("cannot list this process's threads: {e}"))?;
    let mut raised = 0;
    for t in tasks.flatten() {
        let Some(tid) = t.file_name().to_str().and_then(|s| s.parse().ok()) else {
            continue;
        };
        let comm = std::fs::read_to_string(t.path().join("comm")).unwrap_or_default();
        if comm.starts_with(BACKGROUND_PREFIX) {
            continue;
        }
        set_fifo(tid, prio)?;
        raised += 1;
    }
    Ok(raised)
}

/// Name prefix of threads that do no hot-path work; [`set_rt_priority_all`] skips them.
pub const BACKGROUND_PREFIX: &str = "rcs-bg";

/// Puts the calling thread at normal priority (`SCHED_OTHER`, whatever it inherited) and
/// nice 10, below the tick thread and Zenoh's threads: for work off the hot path (the
/// recorder's file writer). Best effort: a failure leaves the priority as it was.
pub fn run_in_background() {
    let param = libc::sched_param { sched_priority: 0 };
    // SAFETY: plain syscalls on the calling thread (tid 0) with a valid parameter struct.
    unsafe {
        libc::sched_setscheduler(0, libc::SCHED_OTHER, &param);
        libc::setpriority(libc::PRIO_PROCESS, 0, 10);
    }
}
