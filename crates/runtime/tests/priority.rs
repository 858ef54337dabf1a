//! `run.rt_priority` raises every thread of a node process but its background threads
//! (`rcs-bg-*`, the recorder's file writer), and a background thread started by a FIFO
//! thread drops back to normal priority (docs/cosim-protocol.md §3).
//!
//! Its own test binary: it raises every thread of the process to SCHED_FIFO 1 and puts them
//! back at the end. Needs root or CAP_SYS_NICE (CI runs as root); without, it says so and
//! checks only that the refusal is explained.

use railcosim_runtime::priority::{run_in_background, set_rt_priority_all, BACKGROUND_PREFIX};
use std::sync::mpsc::channel;

fn policy() -> i32 {
    // SAFETY: query of the calling thread's policy.
    unsafe { libc::sched_getscheduler(0) }
}

fn nice() -> i32 {
    // SAFETY: query of the calling thread's nice value (`who` 0 on Linux: the thread).
    unsafe { libc::getpriority(libc::PRIO_PROCESS, 0) }
}

/// Back to SCHED_OTHER for every thread, so nothing of this process stays real-time.
fn all_back_to_normal() {
    let param = libc::sched_param { sched_priority: 0 };
    for t in std::fs::read_dir("/proc/self/task").unwrap().flatten() {
        let tid: libc::pid_t = t.file_name().to_str().unwrap().parse().unwrap();
        // SAFETY: plain syscall on a thread of this process with a valid parameter struct.
        unsafe { libc::sched_setscheduler(tid, libc::SCHED_OTHER, &param) };
    }
}

#[test]
fn background_threads_stay_at_normal_priority() {
    let (go, wait) = channel::<()>();
    let (report, seen) = channel::<i32>();
    let bg = std::thread::Builder::new()
        .name(format!("{BACKGROUND_PREFIX}-test"))
        .spawn(move || {
            // Running: the thread's name is set (std names it before the closure runs).
            report.send(0).unwrap();
            wait.recv().unwrap();
            report.send(policy()).unwrap();
        })
        .unwrap();

    seen.recv().unwrap();
    let raised = set_rt_priority_all(1);
    if let Err(e) = &raised {
        go.send(()).unwrap();
        bg.join().unwrap();
        assert!(
            e.contains("sched_setscheduler(SCHED_FIFO, 1) failed"),
            "{e}"
        );
        eprintln!("NOT CHECKED: no permission for SCHED_FIFO here ({e}); CI runs as root");
        return;
    }
    let main_policy = policy();
    go.send(()).unwrap();
    let bg_policy = seen.recv().unwrap();
    bg.join().unwrap();

    // A thread started now inherits FIFO from this one, and drops it by itself.
    let (inherited, after) = std::thread::spawn(|| {
        let inherited = policy();
        run_in_background();
        (inherited, (policy(), nice()))
    })
    .join()
    .unwrap();
    all_back_to_normal();

    assert!(raised.unwrap() >= 1);
    assert_eq!(
        main_policy,
        libc::SCHED_FIFO,
        "the calling thread is raised"
    );
    assert_eq!(bg_policy, libc::SCHED_OTHER, "the rcs-bg thread is skipped");
    assert_eq!(inherited, libc::SCHED_FIFO, "a new thread inherits FIFO");
    assert_eq!(
        after,
        (libc::SCHED_OTHER, 10),
        "run_in_background: SCHED_OTHER, nice 10"
    );
}
