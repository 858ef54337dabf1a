//! Helpers of the recorder tests: an MCAP reader tolerating a file cut short (the top-level
//! record framing read here, the messages through the `mcap` crate's streaming reader, chunk
//! CRCs checked) and a CSV reader for the recorder's time series.
#![allow(dead_code)]

use std::collections::BTreeMap;

fn u16_at(b: &[u8], i: usize) -> u16 {
    u16::from_le_bytes([b[i], b[i + 1]])
}
fn u32_at(b: &[u8], i: usize) -> u32 {
    u32::from_le_bytes(b[i..i + 4].try_into().unwrap())
}
fn u64_at(b: &[u8], i: usize) -> u64 {
    u64::from_le_bytes(b[i..i + 8].try_into().unwrap())
}
fn str_at(b: &[u8], i: usize) -> (String, usize) {
    let n = u32_at(b, i) as usize;
    (
        String::from_utf8(b[i + 4..i + 4 + n].to_vec()).unwrap(),
        i + 4 + n,
    )
}

/// The records of an MCAP file, in order.
pub struct Mcap {
    /// The file.
    pub bytes: Vec<u8>,
    /// (opcode, content) of every complete top-level record.
    pub records: Vec<(u8, Vec<u8>)>,
    /// Whether the file ended inside a record (or without footer and magic).
    pub truncated: bool,
}

/// Reads every complete record of `b` (which must start with the magic).
pub fn parse(b: &[u8]) -> Mcap {
    const MAGIC: [u8; 8] = [0x89, b'M', b'C', b'A', b'P', b'0', b'\r', b'\n'];
    assert!(b.len() >= 8 && b[..8] == MAGIC, "no MCAP magic");
    let mut i = 8;
    let mut records = Vec::new();
    let mut truncated = true;
    while i + 9 <= b.len() {
        let op = b[i];
        let len = u64_at(b, i + 1) as usize;
        if i + 9 + len > b.len() {
            break;
        }
        records.push((op, b[i + 9..i + 9 + len].to_vec()));
        i += 9 + len;
        if op == 0x02 {
            truncated = !(b.len() == i + 8 && b[i..] == MAGIC);
            break;
        }
    }
    Mcap {
        bytes: b.to_vec(),
        records,
        truncated,
    }
}

/// A message: channel id, log time [ns], data.
pub type Msg = (u16, u64, Vec<u8>);

impl Mcap {
    /// Every channel: from the summary section of a finished file, else from the records
    /// the streaming reader meets (the `mcap` crate writes a channel and its schema into
    /// the chunk of the channel's first message).
    pub fn channel_list(&self) -> Vec<std::sync::Arc<mcap::Channel<'static>>> {
        if let Ok(Some(s)) = mcap::Summary::read(&self.bytes) {
            return s.channels.into_values().collect();
        }
        use mcap::read::Options;
        let opts = Options::IgnoreEndMagic | Options::ValidateChunkCrcs;
        let mut seen = BTreeMap::new();
        for m in mcap::MessageStream::new_with_options(&self.bytes, opts)
            .expect("MCAP start")
            .map_while(Result::ok)
        {
            seen.entry(m.channel.id).or_insert(m.channel);
        }
        seen.into_values().collect()
    }

    /// Channel id -> topic.
    pub fn channels(&self) -> BTreeMap<u16, String> {
        self.channel_list()
            .into_iter()
            .map(|c| (c.id, c.topic.clone()))
            .collect()
    }

    /// Schema id -> (name, encoding, data).
    pub fn schemas(&self) -> BTreeMap<u16, (String, String, String)> {
        self.channel_list()
            .into_iter()
            .filter_map(|c| c.schema.clone())
            .map(|s| {
                let data = String::from_utf8_lossy(&s.data).into_owned();
                (s.id, (s.name.clone(), s.encoding.clone(), data))
            })
            .collect()
    }

    /// Every message up to the end or the cut (`mcap::MessageStream`, which decompresses
    /// the zstd chunks and checks their CRCs; a cut file ends in an error, after which
    /// nothing is taken).
    pub fn messages(&self) -> Vec<Msg> {
        use mcap::read::Options;
        let opts = Options::IgnoreEndMagic | Options::ValidateChunkCrcs;
        let stream = mcap::MessageStream::new_with_options(&self.bytes, opts).expect("MCAP start");
        let mut out = Vec::new();
        for m in stream {
            match m {
                Ok(m) => out.push((m.channel.id, m.log_time, m.data.into_owned())),
                Err(e) => {
                    eprintln!("MCAP read ends: {e}");
                    break;
                }
            }
        }
        out
    }

    /// Chunk records: (compression, compressed bytes).
    pub fn chunks(&self) -> Vec<(String, usize)> {
        self.records
            .iter()
            .filter(|r| r.0 == 0x06)
            .map(|(_, c)| {
                let (comp, j) = str_at(c, 28);
                (comp, u64_at(c, j) as usize)
            })
            .collect()
    }

    /// Messages per topic.
    pub fn counts(&self) -> BTreeMap<String, usize> {
        let ch = self.channels();
        let mut m = BTreeMap::new();
        for (c, _, _) in self.messages() {
            *m.entry(ch.get(&c).cloned().unwrap_or_default())
                .or_insert(0) += 1;
        }
        m
    }
}

/// A recorder CSV: header and rows of fields.
pub struct Csv {
    pub header: Vec<String>,
    pub rows: Vec<Vec<String>>,
    /// Whether the last line ended without a newline (a cut write).
    pub partial_last_line: bool,
}

impl Csv {
    /// The rows of a file a killed recorder left: a SIGKILL can end the `write` of the last
    /// flush part-way (Linux stops a write at a page boundary on a fatal signal), so a last
    /// line without its newline is a cut row, dropped as a reader must.
    pub fn without_cut_line(mut self) -> Self {
        if self.partial_last_line {
            self.rows.pop();
            self.partial_last_line = false;
        }
        self
    }
}

pub fn read_csv(path: &std::path::Path) -> Csv {
    let text = std::fs::read_to_string(path).unwrap();
    let partial_last_line = !text.ends_with('\n');
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_owned)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(str::to_owned).collect())
        .collect();
    Csv {
        header,
        rows,
        partial_last_line,
    }
}

impl Csv {
    /// Column `name` as numbers.
    pub fn column(&self, name: &str) -> Vec<f64> {
        let i = self
            .header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name}"));
        self.rows.iter().map(|r| r[i].parse().unwrap()).collect()
    }
}

pub fn rms(x: &[f64]) -> f64 {
    (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt()
}

/// The `f64` at byte `i` of a CDR message (offsets include the 4-byte encapsulation header).
pub fn cdr_f64(b: &[u8], i: usize) -> f64 {
    f64::from_le_bytes(b[i..i + 8].try_into().unwrap())
}

/// Byte offset of `az`, `ay`, `z`, `y` (`q` = 0..4) at point `p` (0 cg, 1 front, 2 rear) in
/// a `/carbody` message (`railcosim/msg/Carbody`: header, t, then 4 float64 per point).
pub fn carbody_at(p: usize, q: usize) -> usize {
    4 + 8 + 32 * p + 8 * q
}
