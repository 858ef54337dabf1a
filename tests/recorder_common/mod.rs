//! Helpers of the recorder tests: an independent MCAP record parser (tolerating a file cut
//! short) and a CSV reader for the recorder's time series.
#![allow(dead_code)]

use std::collections::BTreeMap;

/// Bitwise CRC-32 (IEEE), independent of the recorder's table-driven one.
pub fn crc32(bytes: &[u8]) -> u32 {
    let mut c = 0xFFFF_FFFFu32;
    for &b in bytes {
        c ^= b as u32;
        for _ in 0..8 {
            c = if c & 1 != 0 {
                0xEDB8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
        }
    }
    !c
}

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
    Mcap { records, truncated }
}

/// A message: channel id, log time [ns], data.
pub type Msg = (u16, u64, Vec<u8>);

impl Mcap {
    /// Channel id -> topic (from the channel records of the data section).
    pub fn channels(&self) -> BTreeMap<u16, String> {
        let mut m = BTreeMap::new();
        for (op, c) in &self.records {
            if *op == 0x04 {
                let (topic, _) = str_at(c, 4);
                m.insert(u16_at(c, 0), topic);
            }
        }
        m
    }

    /// Schema id -> (name, encoding, data).
    pub fn schemas(&self) -> BTreeMap<u16, (String, String, String)> {
        let mut m = BTreeMap::new();
        for (op, c) in &self.records {
            if *op == 0x03 {
                let (name, j) = str_at(c, 2);
                let (enc, j) = str_at(c, j);
                let (data, _) = str_at(c, j);
                m.insert(u16_at(c, 0), (name, enc, data));
            }
        }
        m
    }

    /// Every message, from the chunks (whose CRCs are checked) and the top level.
    pub fn messages(&self) -> Vec<Msg> {
        let mut out = Vec::new();
        let take = |c: &[u8]| (u16_at(c, 0), u64_at(c, 6), c[22..].to_vec());
        for (op, c) in &self.records {
            match op {
                0x05 => out.push(take(c)),
                0x06 => {
                    let size = u64_at(c, 16) as usize;
                    let crc = u32_at(c, 24);
                    let (comp, j) = str_at(c, 28);
                    assert_eq!(comp, "", "uncompressed chunks expected");
                    let n = u64_at(c, j) as usize;
                    assert_eq!(n, size);
                    let recs = &c[j + 8..j + 8 + n];
                    assert_eq!(crc32(recs), crc, "chunk CRC");
                    let mut k = 0;
                    while k < recs.len() {
                        let op = recs[k];
                        let len = u64_at(recs, k + 1) as usize;
                        if op == 0x05 {
                            out.push(take(&recs[k + 9..k + 9 + len]));
                        }
                        k += 9 + len;
                    }
                }
                _ => {}
            }
        }
        out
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
