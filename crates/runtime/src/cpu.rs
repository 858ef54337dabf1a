//! CPU time of this process and of the calling thread [ns], for the bench's breakdown of a
//! tick (work a node hands to threads of its own, such as the recorder's file writer, does
//! not show in the tick thread's clock).

fn clock_ns(id: libc::clockid_t) -> u64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes the timespec it is given; the clock ids are valid.
    if unsafe { libc::clock_gettime(id, &mut ts) } != 0 {
        return 0;
    }
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

/// CPU time used by every thread of this process so far [ns].
pub fn process_cpu_ns() -> u64 {
    clock_ns(libc::CLOCK_PROCESS_CPUTIME_ID)
}

/// CPU time used by the calling thread so far [ns].
pub fn thread_cpu_ns() -> u64 {
    clock_ns(libc::CLOCK_THREAD_CPUTIME_ID)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn another_threads_work_shows_in_the_process_clock_only() {
        let (p0, t0) = (process_cpu_ns(), thread_cpu_ns());
        std::thread::spawn(|| {
            let start = thread_cpu_ns();
            let mut x = 0u64;
            while thread_cpu_ns() - start < 20_000_000 {
                x = std::hint::black_box(x.wrapping_add(1));
            }
        })
        .join()
        .unwrap();
        let (dp, dt) = (process_cpu_ns() - p0, thread_cpu_ns() - t0);
        assert!(
            dp >= 20_000_000,
            "the process clock has the other thread's 20 ms: {dp}"
        );
        assert!(dt < 10_000_000, "this thread only waited: {dt}");
    }
}
