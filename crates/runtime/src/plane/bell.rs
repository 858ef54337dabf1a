//! A node's doorbell: one futex word that every producer of its inputs (and its own Zenoh
//! callbacks) rings after handing it something, so the tick thread sleeps on one word
//! whatever it waits for.
//!
//! The sleeper says how many rings it waits for (the inputs it still misses, or a batch),
//! and an ordinary ring wakes it only once that many came: a node that misses two inputs
//! is woken once, not twice, and a sink that reads a batch of ticks at a time is woken
//! once per batch. An urgent ring (the node's Zenoh callbacks, a writer facing a full
//! ring, a run's last message) wakes it whatever it waits for.

use super::futex;
use super::map::Mapped;
use std::io;
use std::path::Path;
use std::sync::atomic::Ordering::SeqCst;
use std::time::{Duration, Instant};

/// How long a lockstep node yields the core while it waits for an input on the plane
/// ([`Bell::wait_yielding`]) before it sleeps: 100 us, a few hops. `launch/vehicle-mr.toml`,
/// 100 000 ticks in lockstep on two cores, three alternated runs each: 19 900-22 100
/// ticks/s sleeping at once, 27 900-31 600 with 100 us (CPU time 5.8-6.7 s down to
/// 4.3-5.0 s, context switches 282 000-287 000 down to 168 000-174 000). Trials of the
/// other settings, one or two runs each: 25 000-26 000 ticks/s with 30 us, 28 000-32 000
/// with 1 ms, and 12 000-18 000 with a busy spin of 10 or 30 us instead of yielding.
pub const LOCKSTEP_SPIN: Duration = Duration::from_micros(100);

/// Bytes of a doorbell file: the ring count, the sleepers count and the ring count the
/// sleeper waits for, one cache line.
const LEN: usize = 64;
const SEQ: usize = 0;
const SLEEPERS: usize = 4;
const NEED: usize = 8;

/// A doorbell shared by the processes that map its file.
///
/// ```
/// use railcosim_runtime::plane::Bell;
/// let dir = tempfile::tempdir().unwrap();
/// let path = dir.path().join("plant.bell");
/// let mine = Bell::create(&path).unwrap();
/// let theirs = Bell::open(&path).unwrap();
/// let seen = mine.seen();
/// theirs.ring();
/// // Rung since `seen`: the wait returns at once.
/// mine.wait(seen, 1, std::time::Duration::from_secs(5));
/// assert_ne!(mine.seen(), seen);
/// ```
pub struct Bell {
    map: Mapped,
}

impl Bell {
    /// Creates the doorbell file `path` (it must not exist).
    pub fn create(path: &Path) -> io::Result<Self> {
        Ok(Self {
            map: Mapped::create(path, LEN)?,
        })
    }

    /// Opens the doorbell file `path`.
    pub fn open(path: &Path) -> io::Result<Self> {
        Ok(Self {
            map: Mapped::open(path, LEN)?,
        })
    }

    /// The ring count now: pass it to [`Bell::wait`] after looking at what is there.
    pub fn seen(&self) -> u32 {
        self.map.u32_at(SEQ).load(SeqCst)
    }

    /// Rings: wakes the owner if it sleeps and this is the last ring it waits for (a
    /// system call only then).
    pub fn ring(&self) {
        let rung = self.map.u32_at(SEQ).fetch_add(1, SeqCst).wrapping_add(1);
        if self.map.u32_at(SLEEPERS).load(SeqCst) != 0 {
            let need = self.map.u32_at(NEED).load(SeqCst);
            // Wrapping comparison: `rung` is at or past `need`.
            if rung.wrapping_sub(need) as i32 >= 0 {
                futex::wake_all(self.map.u32_at(SEQ));
            }
        }
    }

    /// Rings and wakes the owner if it sleeps, whatever it waits for.
    pub fn ring_urgent(&self) {
        self.map.u32_at(SEQ).fetch_add(1, SeqCst);
        if self.map.u32_at(SLEEPERS).load(SeqCst) != 0 {
            futex::wake_all(self.map.u32_at(SEQ));
        }
    }

    /// Lockstep's wait: first yields the core for up to `spin` while it looks for `rings`
    /// rings (at least one), then sleeps as [`Bell::wait`] does, at most `timeout`.
    ///
    /// While it yields, the owner is not counted as a sleeper, so a ringer makes no system
    /// call and the owner wakes without a context switch when its input comes within
    /// `spin` (a few microseconds on the plane). It yields (`sched_yield`) rather than
    /// spins, so that on a core shared with the node it waits for that node runs first; a
    /// plain spin halved lockstep's rate on two cores (see [`LOCKSTEP_SPIN`]).
    pub fn wait_yielding(&self, seen: u32, rings: u32, spin: Duration, timeout: Duration) {
        let (need, start) = (rings.max(1), Instant::now());
        while start.elapsed() < spin {
            if self.map.u32_at(SEQ).load(SeqCst).wrapping_sub(seen) >= need {
                return;
            }
            std::thread::yield_now();
        }
        self.wait(seen, rings, timeout.saturating_sub(start.elapsed()));
    }

    /// Sleeps until `rings` (at least one) ordinary rings or one urgent ring came after
    /// `seen` was read, at most `timeout`; returns at once if any ring came already (the
    /// caller looks again and says what it still waits for). `rings` must not count
    /// more rings than what the caller waits for can bring, or it sleeps to `timeout`.
    pub fn wait(&self, seen: u32, rings: u32, timeout: Duration) {
        let sleepers = self.map.u32_at(SLEEPERS);
        // Before the sleepers count: a ringer that sees the sleeper sees what it needs.
        self.map
            .u32_at(NEED)
            .store(seen.wrapping_add(rings.max(1)), SeqCst);
        sleepers.fetch_add(1, SeqCst);
        if self.map.u32_at(SEQ).load(SeqCst) == seen {
            futex::wait(self.map.u32_at(SEQ), seen, timeout);
        }
        sleepers.fetch_sub(1, SeqCst);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Waits for `rings` (at most `timeout`) while another thread, once the sleeper
    /// sleeps, rings `n` times 30 ms apart, the last one urgent if asked. Returns the rings
    /// there when the sleeper woke and how long it slept.
    fn sleep_while_rung(rings: u32, n: usize, urgent: bool, timeout: Duration) -> (u32, Duration) {
        sleep_after_yielding(Duration::ZERO, rings, n, urgent, timeout)
    }

    /// As [`sleep_while_rung`], the sleeper yielding for `spin` first.
    fn sleep_after_yielding(
        spin: Duration,
        rings: u32,
        n: usize,
        urgent: bool,
        timeout: Duration,
    ) -> (u32, Duration) {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("b");
        let mine = Bell::create(&path).unwrap();
        let theirs = Bell::open(&path).unwrap();
        let ringer = std::thread::spawn(move || {
            while theirs.map.u32_at(SLEEPERS).load(SeqCst) == 0 {
                std::thread::yield_now();
            }
            for i in 0..n {
                std::thread::sleep(Duration::from_millis(30));
                if urgent && i + 1 == n {
                    theirs.ring_urgent();
                } else {
                    theirs.ring();
                }
            }
        });
        let (seen, t) = (mine.seen(), Instant::now());
        mine.wait_yielding(seen, rings, spin, timeout);
        let (woke_at, slept) = (mine.seen().wrapping_sub(seen), t.elapsed());
        ringer.join().unwrap();
        (woke_at, slept)
    }

    #[test]
    fn a_sleeper_waiting_for_three_rings_sleeps_through_two() {
        let (rung, slept) = sleep_while_rung(3, 3, false, Duration::from_secs(10));
        assert_eq!(rung, 3, "woken before the third ring");
        assert!(slept < Duration::from_secs(5), "woken, not timed out");
    }

    #[test]
    fn an_urgent_ring_wakes_a_sleeper_that_waits_for_more() {
        let (rung, slept) = sleep_while_rung(100, 1, true, Duration::from_secs(10));
        assert_eq!(rung, 1);
        assert!(slept < Duration::from_secs(5), "woken, not timed out");
    }

    #[test]
    fn too_few_rings_leave_the_sleeper_to_its_timeout() {
        let (rung, slept) = sleep_while_rung(2, 1, false, Duration::from_millis(300));
        assert_eq!(rung, 1);
        assert!(
            slept >= Duration::from_millis(300),
            "one ring of two woke it"
        );
    }

    #[test]
    fn a_yielding_waiter_is_rung_with_no_system_call() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("b");
        let mine = Bell::create(&path).unwrap();
        let theirs = Bell::open(&path).unwrap();
        let ringer = std::thread::spawn(move || {
            std::thread::sleep(Duration::from_millis(30));
            // The waiter still yields: no sleeper, so a ring makes no futex call.
            let sleepers = theirs.map.u32_at(SLEEPERS).load(SeqCst);
            theirs.ring();
            theirs.ring();
            sleepers
        });
        let (seen, t) = (mine.seen(), Instant::now());
        let long = Duration::from_secs(60);
        mine.wait_yielding(seen, 2, long, long);
        assert_eq!(mine.seen().wrapping_sub(seen), 2);
        assert!(t.elapsed() < Duration::from_secs(30), "it saw the rings");
        assert_eq!(ringer.join().unwrap(), 0, "the waiter slept");
    }

    #[test]
    fn a_yielding_waiter_sleeps_once_its_spin_is_over() {
        // The ringer rings only once the waiter sleeps; woken by that ring, not timed out.
        let spin = Duration::from_millis(1);
        let (rung, slept) = sleep_after_yielding(spin, 1, 1, false, Duration::from_secs(10));
        assert_eq!(rung, 1);
        assert!(slept < Duration::from_secs(5), "woken, not timed out");
    }
}
