//! A small MCAP writer (format version 0, <https://mcap.dev/spec>): JSON messages with
//! JSON-schema schemas, which Foxglove opens, written incrementally so that a file cut
//! short (a killed recorder) stays readable up to the last complete chunk.
//!
//! Layout written:
//!
//! ```text
//! Magic Header Schema* Channel*                  (written at creation)
//! [Chunk MessageIndex*]*                         (one chunk per flush, appended with one write)
//! DataEnd                                        (at finish)
//! Schema* Channel* Statistics ChunkIndex*        (summary section)
//! SummaryOffset* Footer Magic
//! ```
//!
//! Chunks are uncompressed (`compression = ""`), so the writer needs no codec. Every CRC
//! (chunk, data section, summary) is computed, so readers that validate CRCs accept the
//! file. A file without its footer is read by a streaming reader record by record (the
//! Python `mcap` package: `StreamReader(path).records`) up to the cut; the seeking readers
//! need the summary and footer written by [`McapWriter::finish`].

use std::fs::File;
use std::io::Write;
use std::path::Path;

/// The MCAP magic bytes, at both ends of a file.
pub const MAGIC: [u8; 8] = [0x89, b'M', b'C', b'A', b'P', b'0', b'\r', b'\n'];

/// Record opcodes used here.
mod op {
    pub const HEADER: u8 = 0x01;
    pub const FOOTER: u8 = 0x02;
    pub const SCHEMA: u8 = 0x03;
    pub const CHANNEL: u8 = 0x04;
    pub const MESSAGE: u8 = 0x05;
    pub const CHUNK: u8 = 0x06;
    pub const MESSAGE_INDEX: u8 = 0x07;
    pub const CHUNK_INDEX: u8 = 0x08;
    pub const STATISTICS: u8 = 0x0B;
    pub const SUMMARY_OFFSET: u8 = 0x0E;
    pub const DATA_END: u8 = 0x0F;
}

/// CRC-32 (IEEE 802.3, reflected, polynomial 0xEDB88320), as MCAP and zlib use.
#[derive(Debug, Clone, Copy)]
pub struct Crc32 {
    state: u32,
}

/// Slicing-by-8 tables: `T[0]` is the classic byte table, `T[k][i]` the CRC of byte `i`
/// followed by `k` zero bytes.
const fn crc_tables() -> [[u32; 256]; 8] {
    let mut t = [[0u32; 256]; 8];
    let mut i = 0;
    while i < 256 {
        let mut c = i as u32;
        let mut k = 0;
        while k < 8 {
            c = if c & 1 != 0 {
                0xEDB8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
            k += 1;
        }
        t[0][i] = c;
        i += 1;
    }
    let mut i = 0;
    while i < 256 {
        let mut k = 1;
        while k < 8 {
            let prev = t[k - 1][i];
            t[k][i] = (prev >> 8) ^ t[0][(prev & 0xFF) as usize];
            k += 1;
        }
        i += 1;
    }
    t
}

static CRC_TABLES: [[u32; 256]; 8] = crc_tables();

impl Default for Crc32 {
    fn default() -> Self {
        Self::new()
    }
}

impl Crc32 {
    /// A new CRC (of no bytes).
    pub fn new() -> Self {
        Self { state: 0xFFFF_FFFF }
    }

    /// Feeds `bytes`.
    pub fn update(&mut self, bytes: &[u8]) {
        let t = &CRC_TABLES;
        let mut c = self.state;
        let mut chunks = bytes.chunks_exact(8);
        for w in &mut chunks {
            let lo = c ^ u32::from_le_bytes([w[0], w[1], w[2], w[3]]);
            c = t[7][(lo & 0xFF) as usize]
                ^ t[6][((lo >> 8) & 0xFF) as usize]
                ^ t[5][((lo >> 16) & 0xFF) as usize]
                ^ t[4][(lo >> 24) as usize]
                ^ t[3][w[4] as usize]
                ^ t[2][w[5] as usize]
                ^ t[1][w[6] as usize]
                ^ t[0][w[7] as usize];
        }
        for &b in chunks.remainder() {
            c = t[0][((c ^ b as u32) & 0xFF) as usize] ^ (c >> 8);
        }
        self.state = c;
    }

    /// The CRC of every byte fed so far.
    pub fn value(&self) -> u32 {
        self.state ^ 0xFFFF_FFFF
    }

    /// CRC of one buffer.
    pub fn of(bytes: &[u8]) -> u32 {
        let mut c = Self::new();
        c.update(bytes);
        c.value()
    }
}

/// One channel (topic) with its JSON schema.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChannelSpec {
    /// Topic, e.g. `/carbody`.
    pub topic: &'static str,
    /// Schema name, e.g. `railcosim.Carbody`.
    pub schema_name: &'static str,
    /// JSON Schema (draft 7) of the messages, as text.
    pub schema: &'static str,
}

fn put_u16(b: &mut Vec<u8>, v: u16) {
    b.extend_from_slice(&v.to_le_bytes());
}
fn put_u32(b: &mut Vec<u8>, v: u32) {
    b.extend_from_slice(&v.to_le_bytes());
}
fn put_u64(b: &mut Vec<u8>, v: u64) {
    b.extend_from_slice(&v.to_le_bytes());
}
fn put_str(b: &mut Vec<u8>, s: &str) {
    put_u32(b, s.len() as u32);
    b.extend_from_slice(s.as_bytes());
}

/// Appends one record `<opcode><u64 length><content>` whose content `fill` writes.
fn record(b: &mut Vec<u8>, opcode: u8, fill: impl FnOnce(&mut Vec<u8>)) {
    b.push(opcode);
    let at = b.len();
    put_u64(b, 0);
    fill(b);
    let len = (b.len() - at - 8) as u64;
    b[at..at + 8].copy_from_slice(&len.to_le_bytes());
}

#[derive(Debug, Clone)]
struct ChunkIndexEntry {
    start_time: u64,
    end_time: u64,
    offset: u64,
    length: u64,
    index_offsets: Vec<(u16, u64)>,
    index_length: u64,
    size: u64,
}

/// Incremental MCAP writer; see the module documentation.
///
/// ```
/// use railcosim_recorder::mcap::{ChannelSpec, McapWriter, MAGIC};
/// let path = std::env::temp_dir().join(format!("railcosim-mcap-doc-{}.mcap", std::process::id()));
/// let ch = [ChannelSpec { topic: "/x", schema_name: "X", schema: r#"{"type":"object"}"# }];
/// let mut w = McapWriter::create(&path, "doc", &ch).unwrap();
/// for k in 0..10u64 {
///     w.message(1, k * 1_000_000, format!("{{\"k\":{k}}}").as_bytes());
///     if k % 5 == 4 {
///         w.flush_chunk().unwrap(); // one chunk every 5 messages
///     }
/// }
/// let stats = w.finish().unwrap();
/// assert_eq!((stats.messages, stats.chunks), (10, 2));
/// let bytes = std::fs::read(&path).unwrap();
/// assert!(bytes.starts_with(&MAGIC) && bytes.ends_with(&MAGIC));
/// ```
#[derive(Debug)]
pub struct McapWriter {
    out: File,
    pos: u64,
    data_crc: Crc32,
    channels: Vec<ChannelSpec>,
    chunk: Vec<u8>,
    chunk_index: Vec<Vec<(u64, u64)>>,
    chunk_times: Option<(u64, u64)>,
    block: Vec<u8>,
    sequence: Vec<u32>,
    counts: Vec<u64>,
    times: Option<(u64, u64)>,
    chunks: Vec<ChunkIndexEntry>,
}

/// What a finished file holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct McapStats {
    /// Messages written.
    pub messages: u64,
    /// Chunks written.
    pub chunks: u64,
    /// File size [bytes].
    pub bytes: u64,
}

impl McapWriter {
    /// Creates `path` and writes the magic, the header and every schema and channel (ids 1..).
    pub fn create(path: &Path, library: &str, channels: &[ChannelSpec]) -> std::io::Result<Self> {
        let mut w = Self {
            out: File::create(path)?,
            pos: 0,
            data_crc: Crc32::new(),
            channels: channels.to_vec(),
            chunk: Vec::with_capacity(1 << 20),
            chunk_index: vec![Vec::with_capacity(1024); channels.len()],
            chunk_times: None,
            block: Vec::with_capacity(1 << 20),
            sequence: vec![0; channels.len()],
            counts: vec![0; channels.len()],
            times: None,
            chunks: Vec::new(),
        };
        let mut b = std::mem::take(&mut w.block);
        b.clear();
        b.extend_from_slice(&MAGIC);
        record(&mut b, op::HEADER, |c| {
            put_str(c, "");
            put_str(c, library);
        });
        w.schemas(&mut b);
        w.channel_records(&mut b);
        w.write_data(&b)?;
        w.block = b;
        Ok(w)
    }

    fn schemas(&self, b: &mut Vec<u8>) {
        for (i, ch) in self.channels.iter().enumerate() {
            let id = (i + 1) as u16;
            record(b, op::SCHEMA, |c| {
                put_u16(c, id);
                put_str(c, ch.schema_name);
                put_str(c, "jsonschema");
                put_str(c, ch.schema);
            });
        }
    }

    fn channel_records(&self, b: &mut Vec<u8>) {
        for (i, ch) in self.channels.iter().enumerate() {
            let id = (i + 1) as u16;
            record(b, op::CHANNEL, |c| {
                put_u16(c, id);
                put_u16(c, id);
                put_str(c, ch.topic);
                put_str(c, "json");
                put_u32(c, 0); // no metadata
            });
        }
    }

    fn write_data(&mut self, bytes: &[u8]) -> std::io::Result<()> {
        self.out.write_all(bytes)?;
        self.data_crc.update(bytes);
        self.pos += bytes.len() as u64;
        Ok(())
    }

    /// Adds a message on channel `channel` (1-based, in the order given to
    /// [`McapWriter::create`]) at `log_time` [ns] to the open chunk. Unknown channels are
    /// ignored.
    pub fn message(&mut self, channel: u16, log_time: u64, data: &[u8]) {
        let Some(i) = (channel as usize)
            .checked_sub(1)
            .filter(|&i| i < self.channels.len())
        else {
            return;
        };
        let offset = self.chunk.len() as u64;
        let seq = self.sequence[i];
        self.sequence[i] = seq.wrapping_add(1);
        record(&mut self.chunk, op::MESSAGE, |c| {
            put_u16(c, channel);
            put_u32(c, seq);
            put_u64(c, log_time);
            put_u64(c, log_time);
            c.extend_from_slice(data);
        });
        self.chunk_index[i].push((log_time, offset));
        self.counts[i] += 1;
        self.chunk_times = Some(match self.chunk_times {
            None => (log_time, log_time),
            Some((a, b)) => (a.min(log_time), b.max(log_time)),
        });
    }

    /// Writes the open chunk and its message indexes with one `write` (nothing if empty).
    pub fn flush_chunk(&mut self) -> std::io::Result<()> {
        let Some((start, end)) = self.chunk_times.take() else {
            return Ok(());
        };
        let mut b = std::mem::take(&mut self.block);
        b.clear();
        let chunk_offset = self.pos;
        let crc = Crc32::of(&self.chunk);
        let records = &self.chunk;
        record(&mut b, op::CHUNK, |c| {
            put_u64(c, start);
            put_u64(c, end);
            put_u64(c, records.len() as u64);
            put_u32(c, crc);
            put_str(c, "");
            put_u64(c, records.len() as u64);
            c.extend_from_slice(records);
        });
        let chunk_length = b.len() as u64;
        let mut index_offsets = Vec::new();
        for (i, entries) in self.chunk_index.iter_mut().enumerate() {
            if entries.is_empty() {
                continue;
            }
            entries.sort_by_key(|&(t, o)| (t, o));
            index_offsets.push(((i + 1) as u16, chunk_offset + b.len() as u64));
            record(&mut b, op::MESSAGE_INDEX, |c| {
                put_u16(c, (i + 1) as u16);
                put_u32(c, (entries.len() * 16) as u32);
                for &(t, o) in entries.iter() {
                    put_u64(c, t);
                    put_u64(c, o);
                }
            });
            entries.clear();
        }
        let entry = ChunkIndexEntry {
            start_time: start,
            end_time: end,
            offset: chunk_offset,
            length: chunk_length,
            index_offsets,
            index_length: b.len() as u64 - chunk_length,
            size: self.chunk.len() as u64,
        };
        let written = self.write_data(&b);
        self.block = b;
        self.chunk.clear();
        written?;
        self.out.flush()?;
        self.times = Some(match self.times {
            None => (start, end),
            Some((a, z)) => (a.min(start), z.max(end)),
        });
        self.chunks.push(entry);
        Ok(())
    }

    /// Writes the last chunk, the data end, the summary section, the summary offsets and the
    /// footer; the file is then complete and indexed.
    pub fn finish(mut self) -> std::io::Result<McapStats> {
        self.flush_chunk()?;
        let mut b = Vec::with_capacity(4096 + 128 * self.chunks.len());
        let data_crc = self.data_crc.value();
        record(&mut b, op::DATA_END, |c| put_u32(c, data_crc));
        self.out.write_all(&b)?;
        self.pos += b.len() as u64;

        let summary_start = self.pos;
        let mut s = Vec::with_capacity(b.capacity());
        let mut groups: Vec<(u8, u64, u64)> = Vec::new();
        let mut group = |s: &mut Vec<u8>, opcode: u8, fill: &dyn Fn(&mut Vec<u8>)| {
            let start = s.len() as u64;
            fill(s);
            if s.len() as u64 > start {
                groups.push((opcode, summary_start + start, s.len() as u64 - start));
            }
        };
        let mut schemas = Vec::new();
        self.schemas(&mut schemas);
        let mut channels = Vec::new();
        self.channel_records(&mut channels);
        group(&mut s, op::SCHEMA, &|s| s.extend_from_slice(&schemas));
        group(&mut s, op::CHANNEL, &|s| s.extend_from_slice(&channels));
        let total: u64 = self.counts.iter().sum();
        let (t0, t1) = self.times.unwrap_or((0, 0));
        let nch = self.channels.len();
        let counts = self.counts.clone();
        let nchunks = self.chunks.len() as u32;
        group(&mut s, op::STATISTICS, &|s| {
            record(s, op::STATISTICS, |c| {
                put_u64(c, total);
                put_u16(c, nch as u16);
                put_u32(c, nch as u32);
                put_u32(c, 0);
                put_u32(c, 0);
                put_u32(c, nchunks);
                put_u64(c, t0);
                put_u64(c, t1);
                put_u32(c, (nch * 10) as u32);
                for (i, n) in counts.iter().enumerate() {
                    put_u16(c, (i + 1) as u16);
                    put_u64(c, *n);
                }
            })
        });
        let chunks = self.chunks.clone();
        group(&mut s, op::CHUNK_INDEX, &|s| {
            for ci in &chunks {
                record(s, op::CHUNK_INDEX, |c| {
                    put_u64(c, ci.start_time);
                    put_u64(c, ci.end_time);
                    put_u64(c, ci.offset);
                    put_u64(c, ci.length);
                    put_u32(c, (ci.index_offsets.len() * 10) as u32);
                    for &(ch, off) in &ci.index_offsets {
                        put_u16(c, ch);
                        put_u64(c, off);
                    }
                    put_u64(c, ci.index_length);
                    put_str(c, "");
                    put_u64(c, ci.size);
                    put_u64(c, ci.size);
                })
            }
        });
        let summary_offset_start = summary_start + s.len() as u64;
        for (opcode, start, len) in &groups {
            record(&mut s, op::SUMMARY_OFFSET, |c| {
                c.push(*opcode);
                put_u64(c, *start);
                put_u64(c, *len);
            });
        }
        // Footer; its CRC covers the summary and the footer up to summary_offset_start.
        s.push(op::FOOTER);
        put_u64(&mut s, 8 + 8 + 4);
        put_u64(&mut s, summary_start);
        put_u64(&mut s, summary_offset_start);
        let crc = Crc32::of(&s);
        put_u32(&mut s, crc);
        s.extend_from_slice(&MAGIC);
        self.out.write_all(&s)?;
        self.out.flush()?;
        self.pos += s.len() as u64;
        Ok(McapStats {
            messages: total,
            chunks: self.chunks.len() as u64,
            bytes: self.pos,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc32_check_value() {
        // The standard check value of CRC-32/ISO-HDLC.
        assert_eq!(Crc32::of(b"123456789"), 0xCBF4_3926);
        let mut c = Crc32::new();
        c.update(b"1234");
        c.update(b"56789");
        assert_eq!(c.value(), 0xCBF4_3926);
        assert_eq!(Crc32::of(b""), 0);
        // Slicing-by-8 equals the bitwise definition at every length and split.
        let data: Vec<u8> = (0..300u32)
            .map(|i| (i.wrapping_mul(2654435761) >> 13) as u8)
            .collect();
        let bitwise = |b: &[u8]| {
            let mut c = 0xFFFF_FFFFu32;
            for &x in b {
                c ^= x as u32;
                for _ in 0..8 {
                    c = if c & 1 != 0 {
                        0xEDB8_8320 ^ (c >> 1)
                    } else {
                        c >> 1
                    };
                }
            }
            !c
        };
        for n in 0..data.len() {
            assert_eq!(Crc32::of(&data[..n]), bitwise(&data[..n]), "length {n}");
            let mut c = Crc32::new();
            c.update(&data[..n / 3]);
            c.update(&data[n / 3..n]);
            assert_eq!(c.value(), bitwise(&data[..n]));
        }
    }

    #[test]
    fn record_framing() {
        let mut b = Vec::new();
        record(&mut b, op::HEADER, |c| {
            put_str(c, "");
            put_str(c, "lib");
        });
        assert_eq!(b[0], op::HEADER);
        assert_eq!(u64::from_le_bytes(b[1..9].try_into().unwrap()), 4 + 4 + 3);
        assert_eq!(&b[9..13], &0u32.to_le_bytes());
        assert_eq!(&b[13..17], &3u32.to_le_bytes());
        assert_eq!(&b[17..], b"lib");
    }
}
