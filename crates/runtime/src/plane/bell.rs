//! A node's doorbell: one futex word that every producer of its inputs (and its own Zenoh
//! callbacks) rings after handing it something, so the tick thread sleeps on one word
//! whatever it waits for.

use super::futex;
use super::map::Mapped;
use std::io;
use std::path::Path;
use std::sync::atomic::Ordering::SeqCst;
use std::time::Duration;

/// Bytes of a doorbell file: the ring count and the sleepers count, one cache line.
const LEN: usize = 64;
const SEQ: usize = 0;
const SLEEPERS: usize = 4;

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
/// mine.wait(seen, std::time::Duration::from_secs(5));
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

    /// Rings: wakes the owner if it sleeps (a system call only then).
    pub fn ring(&self) {
        self.map.u32_at(SEQ).fetch_add(1, SeqCst);
        if self.map.u32_at(SLEEPERS).load(SeqCst) != 0 {
            futex::wake_all(self.map.u32_at(SEQ));
        }
    }

    /// Sleeps until the bell is rung after `seen` was read, at most `timeout` (at once if
    /// it already was).
    pub fn wait(&self, seen: u32, timeout: Duration) {
        let sleepers = self.map.u32_at(SLEEPERS);
        sleepers.fetch_add(1, SeqCst);
        if self.map.u32_at(SEQ).load(SeqCst) == seen {
            futex::wait(self.map.u32_at(SEQ), seen, timeout);
        }
        sleepers.fetch_sub(1, SeqCst);
    }
}
