//! `run.mcap` through the `mcap` crate: indexed, zstd-compressed chunks, one per recorder
//! flush (1000 ticks), so a file cut short (a killed recorder) is readable up to its last
//! flush, like `timeseries.csv`.
//!
//! Layout written (MCAP format version 0, <https://mcap.dev/spec>):
//!
//! ```text
//! Magic Header Chunk(Schema* Channel*)           (at creation: the crate writes them in a chunk)
//! [Chunk(zstd) MessageIndex*]*                   (one chunk per flush, buffered and appended whole)
//! DataEnd Summary* SummaryOffset* Footer Magic   (at finish: statistics, chunk indexes)
//! ```
//!
//! Settings, and why:
//!
//! - **one chunk per flush**: the file is then whole to its last flush, which is the
//!   recorder's guarantee for every per-tick file (docs/cosim-protocol.md §7). The crate keeps
//!   every chunk's index in memory until it writes the file's summary (about 330 B a chunk
//!   with its message-index offsets, measured: 331 B per flush), i.e. 1.2 MB per simulated
//!   hour at 1 kHz; runs longer than an hour are therefore rotated hourly by default
//!   (`crate::options::AUTO_ROTATE_S`), each part with its own index, so the index never
//!   exceeds 1.2 MB. A chunk (about 150 kB compressed, 3000 messages) is small enough for
//!   Foxglove, which seeks by chunk index and decompresses one chunk at a time;
//! - chunks are built in memory (`disable_seeking`) and written at the flush that ends them
//!   through a 1 MiB buffer; no automatic chunk split (`chunk_size(None)`), the recorder
//!   decides where chunks end;
//! - zstd level 1 (the fastest level the crate's `u32` setting reaches; the compression is
//!   most of the MCAP file's cost per tick), single-threaded (`compression_threads(0)`): the
//!   recorder must not start threads of its own beside the pipeline, and the file's bytes
//!   stay the same from run to run.
//!
//! Every CRC (chunk, data section, summary) is computed by the crate. A file without its
//! footer is read by a streaming reader (Python `mcap`: `StreamReader`, Rust
//! `mcap::read::LinearReader`) record by record up to the cut.

use mcap::records::MessageHeader;
use mcap::{Compression, WriteOptions, Writer};
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::Path;

/// One channel (topic) with its schema.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChannelSpec {
    /// Topic, e.g. `/carbody`.
    pub topic: &'static str,
    /// Schema name, e.g. `railcosim/msg/Carbody`.
    pub schema_name: &'static str,
    /// Schema encoding: `ros2msg` (binary CDR messages) or `jsonschema` (JSON messages).
    pub schema_encoding: &'static str,
    /// Message encoding: `cdr` or `json`.
    pub message_encoding: &'static str,
    /// The schema text.
    pub schema: &'static str,
}

/// What a finished file holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct McapStats {
    /// Messages written.
    pub messages: u64,
    /// Chunks written: the first one with the schemas and channels, then one per
    /// [`McapWriter::flush_chunk`] that had messages, and the last one at finish.
    pub chunks: u64,
}

/// Errors of the MCAP file (the crate's, with the file named by the caller).
pub type McapError = mcap::McapError;

/// Incremental MCAP writer; see the module documentation.
///
/// ```
/// use railcosim_recorder::mcap::{ChannelSpec, McapWriter};
/// let path = std::env::temp_dir().join(format!("railcosim-mcap-doc-{}.mcap", std::process::id()));
/// let ch = [ChannelSpec { topic: "/x", schema_name: "X", schema_encoding: "jsonschema",
///     message_encoding: "json", schema: r#"{"type":"object"}"# }];
/// let mut w = McapWriter::create(&path, "doc", &ch).unwrap();
/// for k in 0..10u64 {
///     w.message(1, k * 1_000_000, format!("{{\"k\":{k}}}").as_bytes()).unwrap();
///     if k % 5 == 4 {
///         w.flush_chunk().unwrap(); // one chunk every 5 messages
///     }
/// }
/// let stats = w.finish().unwrap();
/// // The schemas and channels' chunk, then the two flushes' chunks.
/// assert_eq!((stats.messages, stats.chunks), (10, 3));
/// let bytes = std::fs::read(&path).unwrap();
/// let n = mcap::MessageStream::new(&bytes).unwrap().count();
/// assert_eq!(n, 10);
/// ```
pub struct McapWriter {
    out: Writer<BufWriter<File>>,
    /// The crate's channel id of each channel, in the order given to `create`.
    ids: Vec<u16>,
    sequence: Vec<u32>,
}

impl std::fmt::Debug for McapWriter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("McapWriter")
            .field("channels", &self.ids)
            .finish_non_exhaustive()
    }
}

/// Bytes of the file buffer: a whole flush's chunk fits, so it reaches the file in one write.
const FILE_BUFFER: usize = 1 << 20;

impl McapWriter {
    /// Creates `path` and writes the magic, the header and every schema and channel (ids 1..,
    /// in the order of `channels`).
    ///
    /// The file gets its name only once these are on disk: it is written as `<path>.tmp`
    /// and renamed, so a recorder killed while it opens a part leaves either no file under
    /// `path` or one that a reader can open (a 0-byte `run-NNNNN.mcap` was seen when a kill
    /// fell between the file's creation and its first write).
    pub fn create(path: &Path, library: &str, channels: &[ChannelSpec]) -> Result<Self, McapError> {
        let mut tmp = path.as_os_str().to_owned();
        tmp.push(".tmp");
        let tmp = std::path::PathBuf::from(tmp);
        let file = BufWriter::with_capacity(FILE_BUFFER, File::create(&tmp)?);
        let mut out = WriteOptions::new()
            .compression(Some(Compression::Zstd))
            .compression_level(1)
            .compression_threads(0)
            .chunk_size(None)
            .disable_seeking(true)
            .library(library)
            .create(file)?;
        let mut ids = Vec::with_capacity(channels.len());
        for ch in channels {
            let schema =
                out.add_schema(ch.schema_name, ch.schema_encoding, ch.schema.as_bytes())?;
            ids.push(out.add_channel(schema, ch.topic, ch.message_encoding, &BTreeMap::new())?);
        }
        // Schemas and channels reach the file now, in a chunk of their own.
        out.flush()?;
        std::fs::rename(&tmp, path)?;
        Ok(Self {
            sequence: vec![0; ids.len()],
            ids,
            out,
        })
    }

    /// Adds a message on channel `channel` (1-based, in the order given to
    /// [`McapWriter::create`]) at `log_time` [ns] to the open chunk. Unknown channels are
    /// ignored.
    pub fn message(&mut self, channel: u16, log_time: u64, data: &[u8]) -> Result<(), McapError> {
        let Some(i) = (channel as usize)
            .checked_sub(1)
            .filter(|&i| i < self.ids.len())
        else {
            return Ok(());
        };
        let sequence = self.sequence[i];
        self.sequence[i] = sequence.wrapping_add(1);
        let header = MessageHeader {
            channel_id: self.ids[i],
            sequence,
            log_time,
            publish_time: log_time,
        };
        self.out.write_to_known_channel(&header, data)
    }

    /// Ends the open chunk (compressed, with its message indexes) and writes it to the file
    /// (nothing if no message was added since the last flush).
    pub fn flush_chunk(&mut self) -> Result<(), McapError> {
        self.out.flush()
    }

    /// Writes the last chunk, the data end, the summary section, the summary offsets and the
    /// footer; the file is then complete and indexed.
    pub fn finish(mut self) -> Result<McapStats, McapError> {
        let summary = self.out.finish()?;
        let (messages, chunks) = summary
            .stats
            .map(|s| (s.message_count, u64::from(s.chunk_count)))
            .unwrap_or((0, summary.chunk_indexes.len() as u64));
        Ok(McapStats { messages, chunks })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const CH: [ChannelSpec; 1] = [ChannelSpec {
        topic: "/x",
        schema_name: "X",
        schema_encoding: "jsonschema",
        message_encoding: "json",
        schema: r#"{"type":"object"}"#,
    }];

    fn messages(bytes: &[u8]) -> (Vec<u64>, Option<String>) {
        use mcap::read::Options;
        let opts = Options::IgnoreEndMagic | Options::ValidateChunkCrcs;
        let mut times = Vec::new();
        for m in mcap::MessageStream::new_with_options(bytes, opts).unwrap() {
            match m {
                Ok(m) => times.push(m.log_time),
                Err(e) => return (times, Some(e.to_string())),
            }
        }
        (times, None)
    }

    /// A created file is under its name only with its magic, header and channels on disk
    /// (a reader can open it at once); the temporary name is gone.
    #[test]
    fn a_created_file_is_readable_before_its_first_flush() {
        let tmp = tempfile::tempdir().unwrap();
        let path = tmp.path().join("new.mcap");
        let w = McapWriter::create(&path, "test", &CH).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert!(bytes.starts_with(mcap::MAGIC), "{} bytes", bytes.len());
        assert!(!tmp.path().join("new.mcap.tmp").exists());
        let stream = mcap::MessageStream::new_with_options(
            &bytes,
            mcap::read::Options::IgnoreEndMagic.into(),
        );
        assert_eq!(stream.unwrap().count(), 0);
        drop(w);
    }

    #[test]
    fn each_flush_with_messages_is_one_chunk() {
        let tmp = tempfile::tempdir().unwrap();
        let path = tmp.path().join("flushes.mcap");
        let mut w = McapWriter::create(&path, "test", &CH).unwrap();
        let ms = 1_000_000;
        // 2.5 s at 1 ms, a flush every 1000 ticks, and a second flush with nothing new.
        for k in 0..2500u64 {
            w.message(1, k * ms, b"{}").unwrap();
            if k % 1000 == 999 {
                w.flush_chunk().unwrap();
                w.flush_chunk().unwrap();
            }
        }
        let before_finish = std::fs::read(&path).unwrap();
        let stats = w.finish().unwrap();
        // Schemas' chunk, [0, 1 s), [1 s, 2 s), then [2 s, 2.5 s) written by finish.
        assert_eq!((stats.messages, stats.chunks), (2500, 4));
        let (times, _) = messages(&before_finish);
        assert_eq!(times, (0..2000).map(|k| k * ms).collect::<Vec<_>>());
    }

    #[test]
    fn a_file_cut_after_a_flush_reads_to_that_flush() {
        let tmp = tempfile::tempdir().unwrap();
        let path = tmp.path().join("cut.mcap");
        let mut w = McapWriter::create(&path, "test", &CH).unwrap();
        for k in 0..3000u64 {
            w.message(1, k, format!("{{\"k\":{k}}}").as_bytes())
                .unwrap();
            if k % 1000 == 999 {
                w.flush_chunk().unwrap();
            }
        }
        let flushed = std::fs::read(&path).unwrap();
        // A kill: the writer never finishes (no summary, no footer).
        std::mem::forget(w);
        let (times, err) = messages(&flushed);
        assert_eq!(times, (0..3000).collect::<Vec<_>>(), "{err:?}");
        // Cut inside the last chunk (the file ends with its 16 kB of message indexes): the
        // first two chunks still read, then the reader names the cut.
        let cut = &flushed[..flushed.len() - 20_000];
        let (times, err) = messages(cut);
        assert_eq!(times.len(), 2000, "{err:?}");
        assert!(err.is_some_and(|e| e.contains("ended in the middle")));
    }
}
