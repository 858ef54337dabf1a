//! One output port's ring: a single writer, a fixed set of readers, fixed-size slots in a
//! shared file. The writer never overtakes the slowest reader: a full ring makes a
//! lockstep writer wait (lockstep drops nothing, as Zenoh's `Block` congestion control),
//! and a realtime writer drop the message (as `Drop`; `shell/declare.rs`).
//!
//! Layout (every word on its own cache line): magic, slot size, capacity and readers at 0;
//! the write sequence (messages written) at 64; the space word (bumped by a reader after
//! each read, a futex) and the writer's sleeping flag at 128; reader `i`'s read sequence at
//! `192 + 64 i`; slots from [`SLOTS_AT`], each a `u32` length and the message bytes.

use super::futex;
use super::map::Mapped;
use std::io;
use std::path::Path;
use std::sync::atomic::Ordering::{Acquire, Relaxed, Release, SeqCst};
use std::time::Duration;

/// Most readers of one ring.
pub const READERS_MAX: usize = 8;
/// Bytes of one slot, the length word included: room for the largest hot-path message
/// (a track irregularity, 600 bytes and its header; docs/byte-layout.md), checked by a
/// test of [`super`].
pub const SLOT_BYTES: usize = 1024;
/// Slots of a ring: how far a writer may run ahead of its slowest reader [ticks].
pub const CAPACITY: usize = 1024;

const MAGIC: u64 = 0x7263_735f_7269_6e67; // "rcs_ring"
const WRITE_SEQ: usize = 64;
const SPACE: usize = 128;
const WRITER_SLEEPS: usize = 132;
const READ_SEQ: usize = 192;
const SLOTS_AT: usize = READ_SEQ + 64 * READERS_MAX;

fn file_len() -> usize {
    SLOTS_AT + SLOT_BYTES * CAPACITY
}

/// A ring mapped into this process.
///
/// ```
/// use railcosim_runtime::plane::Ring;
/// let dir = tempfile::tempdir().unwrap();
/// let path = dir.path().join("plant.state.ring");
/// Ring::create(&path, 2).unwrap();
/// let mut writer = Ring::open(&path).unwrap();
/// let mut reader = Ring::open(&path).unwrap();
/// let mut buf = [0u8; 64];
/// for tick in 0..3u8 {
///     assert!(writer.try_push(&[tick; 8]).unwrap());
///     assert_eq!(reader.pop(1, &mut buf), Some(8)); // reader 1 keeps up
/// }
/// assert_eq!(reader.pop(0, &mut buf), Some(8)); // reader 0 is 3 behind
/// assert_eq!(&buf[..8], &[0u8; 8]);
/// ```
pub struct Ring {
    map: Mapped,
    readers: usize,
    /// Writer only: readers it no longer waits for (a lost node), one bit each.
    detached: u32,
}

/// A message that does not fit a slot.
#[derive(Debug, thiserror::Error)]
#[error("a {0}-byte message does not fit a ring slot of {SLOT_BYTES} bytes")]
pub struct TooLarge(pub usize);

impl Ring {
    /// Creates the ring file `path` (it must not exist) for `readers` readers.
    pub fn create(path: &Path, readers: usize) -> io::Result<()> {
        if readers == 0 || readers > READERS_MAX {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!("a ring has 1 to {READERS_MAX} readers, not {readers}"),
            ));
        }
        let m = Mapped::create(path, file_len())?;
        m.u64_at(8).store(SLOT_BYTES as u64, Relaxed);
        m.u64_at(16).store(CAPACITY as u64, Relaxed);
        m.u64_at(24).store(readers as u64, Relaxed);
        m.u64_at(0).store(MAGIC, SeqCst);
        Ok(())
    }

    /// Opens the ring file `path` and checks its layout.
    pub fn open(path: &Path) -> io::Result<Self> {
        let map = Mapped::open(path, file_len())?;
        let bad = |what: &str| {
            io::Error::new(
                io::ErrorKind::InvalidData,
                format!("{}: not a ring of this build ({what})", path.display()),
            )
        };
        if map.u64_at(0).load(SeqCst) != MAGIC {
            return Err(bad("magic"));
        }
        if map.u64_at(8).load(Relaxed) != SLOT_BYTES as u64
            || map.u64_at(16).load(Relaxed) != CAPACITY as u64
        {
            return Err(bad("slot size or capacity"));
        }
        let readers = map.u64_at(24).load(Relaxed) as usize;
        if readers == 0 || readers > READERS_MAX {
            return Err(bad("readers"));
        }
        Ok(Self {
            map,
            readers,
            detached: 0,
        })
    }

    /// Readers of the ring.
    pub fn readers(&self) -> usize {
        self.readers
    }

    /// Writer: stops waiting for reader `reader` (its node is lost): the ring is no
    /// longer full because of it, and what it reads after this may be overwritten (the
    /// admission gate refuses such messages by their stamps).
    pub fn detach(&mut self, reader: usize) {
        if reader < self.readers {
            self.detached |= 1 << reader;
        }
    }

    /// The slowest attached reader's sequence and its index (the write sequence when
    /// every reader is detached).
    fn slowest(&self) -> (u64, usize) {
        (0..self.readers)
            .filter(|i| self.detached & (1 << i) == 0)
            .map(|i| (self.map.u64_at(READ_SEQ + 64 * i).load(Acquire), i))
            .min()
            .unwrap_or((self.map.u64_at(WRITE_SEQ).load(Relaxed), 0))
    }

    /// Writer: appends `msg` unless the ring is full (`Ok(false)`: the slowest reader is
    /// [`CAPACITY`] behind).
    pub fn try_push(&mut self, msg: &[u8]) -> Result<bool, TooLarge> {
        if msg.len() + 4 > SLOT_BYTES {
            return Err(TooLarge(msg.len()));
        }
        let w = self.map.u64_at(WRITE_SEQ).load(Relaxed);
        if w - self.slowest().0 >= CAPACITY as u64 {
            return Ok(false);
        }
        let at = SLOTS_AT + (w as usize % CAPACITY) * SLOT_BYTES;
        self.map.write(at, &(msg.len() as u32).to_le_bytes());
        self.map.write(at + 4, msg);
        self.map.u64_at(WRITE_SEQ).store(w + 1, Release);
        Ok(true)
    }

    /// Writer: sleeps until a reader has read since the last failed [`Ring::try_push`],
    /// at most `timeout`; returns the slowest reader's index.
    pub fn wait_space(&self, timeout: Duration) -> usize {
        let space = self.map.u32_at(SPACE);
        let flag = self.map.u32_at(WRITER_SLEEPS);
        flag.store(1, SeqCst);
        let seen = space.load(SeqCst);
        let w = self.map.u64_at(WRITE_SEQ).load(Relaxed);
        let (r, slowest) = self.slowest();
        if w - r >= CAPACITY as u64 {
            futex::wait(space, seen, timeout);
        }
        flag.store(0, SeqCst);
        slowest
    }

    /// Reader `reader`: copies the next message into `buf` and returns its length, or
    /// `None` when there is none. A length word that does not fit `buf` or a slot (a
    /// corrupt ring) yields `Some(0)` for that slot, which no message decodes from.
    pub fn pop(&mut self, reader: usize, buf: &mut [u8]) -> Option<usize> {
        let seq = self.map.u64_at(READ_SEQ + 64 * reader);
        let r = seq.load(Relaxed);
        if r == self.map.u64_at(WRITE_SEQ).load(Acquire) {
            return None;
        }
        let at = SLOTS_AT + (r as usize % CAPACITY) * SLOT_BYTES;
        let mut len = [0u8; 4];
        self.map.read(at, &mut len);
        let len = u32::from_le_bytes(len) as usize;
        let n = if len + 4 <= SLOT_BYTES && len <= buf.len() {
            self.map.read(at + 4, &mut buf[..len]);
            len
        } else {
            0
        };
        seq.store(r + 1, Release);
        self.map.u32_at(SPACE).fetch_add(1, SeqCst);
        if self.map.u32_at(WRITER_SLEEPS).load(SeqCst) != 0 {
            futex::wake_all(self.map.u32_at(SPACE));
        }
        Some(n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ring(readers: usize) -> (tempfile::TempDir, Ring, Ring) {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("r");
        Ring::create(&path, readers).unwrap();
        let w = Ring::open(&path).unwrap();
        let r = Ring::open(&path).unwrap();
        (dir, w, r)
    }

    #[test]
    fn the_writer_never_overtakes_the_slowest_reader() {
        let (_d, mut w, mut r) = ring(2);
        let mut buf = [0u8; 16];
        for i in 0..CAPACITY as u64 {
            assert!(w.try_push(&i.to_le_bytes()).unwrap(), "slot {i}");
            assert_eq!(r.pop(0, &mut buf), Some(8));
        }
        // Reader 1 has read nothing: the ring is full for it, whatever reader 0 did.
        assert!(!w.try_push(&[9; 8]).unwrap());
        assert_eq!(w.wait_space(Duration::from_millis(1)), 1);
        assert_eq!(r.pop(1, &mut buf), Some(8));
        assert_eq!(u64::from_le_bytes(buf[..8].try_into().unwrap()), 0);
        assert!(w.try_push(&[9; 8]).unwrap(), "one slot freed");
        assert_eq!(r.pop(0, &mut buf), Some(8));
        assert_eq!(&buf[..8], &[9; 8]);
        assert_eq!(r.pop(0, &mut buf), None);
    }

    #[test]
    fn a_detached_reader_no_longer_holds_the_writer() {
        let (_d, mut w, mut r) = ring(2);
        let mut buf = [0u8; 8];
        for _ in 0..CAPACITY {
            assert!(w.try_push(&[0; 4]).unwrap());
            assert_eq!(r.pop(1, &mut buf), Some(4));
        }
        assert!(!w.try_push(&[1; 4]).unwrap(), "reader 0 is a ring behind");
        w.detach(0);
        assert!(w.try_push(&[1; 4]).unwrap(), "only reader 1 counts now");
        w.detach(1);
        for _ in 0..2 * CAPACITY {
            assert!(w.try_push(&[2; 4]).unwrap(), "no reader: never full");
        }
    }

    #[test]
    fn messages_wrap_around_in_order_and_byte_equal() {
        let (_d, mut w, mut r) = ring(1);
        let mut buf = [0u8; SLOT_BYTES];
        for i in 0..3 * CAPACITY {
            let msg: Vec<u8> = (0..(i % 300) + 1).map(|j| (i + j) as u8).collect();
            assert!(w.try_push(&msg).unwrap());
            assert_eq!(r.pop(0, &mut buf), Some(msg.len()));
            assert_eq!(&buf[..msg.len()], &msg[..]);
        }
    }

    #[test]
    fn an_oversized_message_is_an_error_and_a_small_buffer_reads_nothing() {
        let (_d, mut w, mut r) = ring(1);
        let e = w.try_push(&vec![0; SLOT_BYTES]).unwrap_err();
        assert!(e.to_string().contains("1024-byte"), "{e}");
        assert!(w.try_push(&[1; 100]).unwrap());
        let mut small = [0u8; 10];
        assert_eq!(r.pop(0, &mut small), Some(0), "no partial message");
        assert_eq!(r.pop(0, &mut small), None);
    }

    #[test]
    fn a_file_of_another_layout_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("x");
        std::fs::write(&path, vec![0u8; file_len()]).unwrap();
        let e = Ring::open(&path).err().unwrap();
        assert!(e.to_string().contains("magic"), "{e}");
        assert!(
            Ring::create(&path, 1).is_err(),
            "an existing file is not reused"
        );
        assert!(Ring::create(&dir.path().join("y"), READERS_MAX + 1).is_err());
    }

    #[test]
    fn a_waiting_writer_wakes_when_a_reader_in_another_thread_reads() {
        let (_d, mut w, mut r) = ring(1);
        for _ in 0..CAPACITY {
            assert!(w.try_push(&[0; 4]).unwrap());
        }
        let reader = std::thread::spawn(move || {
            std::thread::sleep(Duration::from_millis(20));
            let mut buf = [0u8; 8];
            r.pop(0, &mut buf)
        });
        let t = std::time::Instant::now();
        while !w.try_push(&[1; 4]).unwrap() {
            w.wait_space(Duration::from_secs(10));
        }
        assert!(t.elapsed() < Duration::from_secs(5), "woken, not timed out");
        assert_eq!(reader.join().unwrap(), Some(4));
    }
}
