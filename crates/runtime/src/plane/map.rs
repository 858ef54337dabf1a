//! A small file mapped shared and read-write: the ring and doorbell files of the plane.

use memmap2::MmapMut;
use std::fs::OpenOptions;
use std::io;
use std::os::unix::fs::OpenOptionsExt;
use std::path::Path;
use std::sync::atomic::{AtomicU32, AtomicU64};

/// A file of the plane mapped into this process.
pub(crate) struct Mapped {
    map: MmapMut,
}

impl Mapped {
    /// Creates `path` (owner read/write only; it must not exist) of `len` zero bytes and
    /// maps it.
    pub fn create(path: &Path, len: usize) -> io::Result<Self> {
        let f = OpenOptions::new()
            .read(true)
            .write(true)
            .create_new(true)
            .mode(0o600)
            .open(path)?;
        f.set_len(len as u64)?;
        Self::map(&f)
    }

    /// Maps the existing `path`; `min_len` is the least length it must have.
    pub fn open(path: &Path, min_len: usize) -> io::Result<Self> {
        let f = OpenOptions::new().read(true).write(true).open(path)?;
        let m = Self::map(&f)?;
        if m.map.len() < min_len {
            return Err(io::Error::new(
                io::ErrorKind::InvalidData,
                format!(
                    "{}: {} bytes, expected at least {min_len}",
                    path.display(),
                    m.map.len()
                ),
            ));
        }
        Ok(m)
    }

    fn map(f: &std::fs::File) -> io::Result<Self> {
        // SAFETY: the plane's files are private to the run's user (0600 in a 0700 folder)
        // and are never truncated while mapped; every shared word is accessed atomically
        // and message bytes only under the ring's sequence protocol.
        let map = unsafe { MmapMut::map_mut(f)? };
        Ok(Self { map })
    }

    /// The 64-bit word at byte `at` (8-aligned, inside the mapping).
    pub fn u64_at(&self, at: usize) -> &AtomicU64 {
        assert!(at.is_multiple_of(8) && at + 8 <= self.map.len());
        // SAFETY: in bounds and aligned (the mapping is page-aligned); AtomicU64 has the
        // size and alignment of u64 and every access to the word is atomic.
        unsafe { &*(self.map.as_ptr().add(at) as *const AtomicU64) }
    }

    /// The 32-bit word at byte `at` (4-aligned, inside the mapping).
    pub fn u32_at(&self, at: usize) -> &AtomicU32 {
        assert!(at.is_multiple_of(4) && at + 4 <= self.map.len());
        // SAFETY: as in `u64_at`.
        unsafe { &*(self.map.as_ptr().add(at) as *const AtomicU32) }
    }

    /// Copies `src` to byte `at` (bounds checked).
    pub fn write(&mut self, at: usize, src: &[u8]) {
        self.map[at..at + src.len()].copy_from_slice(src);
    }

    /// Copies `dst.len()` bytes from byte `at` into `dst` (bounds checked).
    pub fn read(&self, at: usize, dst: &mut [u8]) {
        dst.copy_from_slice(&self.map[at..at + dst.len()]);
    }
}
