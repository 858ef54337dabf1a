//! CSV time-series writer (deterministic text: shortest round-trip `f64` formatting, see
//! [`crate::format::number`], so identical runs give byte-identical files).
//!
//! Rows are buffered by the recorder and written in blocks by [`CsvWriter::write_block`]:
//! one `write` per flush, so a killed recorder leaves whole rows up to its last flush.

use crate::channels::{header, Row};
use crate::format::number;
use std::fmt::Write as _;
use std::fs::File;
use std::io::Write;
use std::path::Path;

/// Appends rows to a CSV file.
pub struct CsvWriter {
    out: File,
    block: String,
}

impl CsvWriter {
    /// Creates the file and writes the header.
    pub fn create(path: &Path) -> std::io::Result<Self> {
        let mut out = File::create(path)?;
        out.write_all(format!("{}\n", header()).as_bytes())?;
        Ok(Self {
            out,
            block: String::with_capacity(1 << 20),
        })
    }

    /// Appends the text of one row to the pending block.
    pub fn push(&mut self, r: &Row) {
        let l = &mut self.block;
        let s = &r.state;
        let _ = write!(l, "{},", r.tick);
        number(l, r.t);
        let _ = write!(l, ",{}", r.present);
        for v in s
            .acc_vertical
            .iter()
            .chain(&s.acc_lateral)
            .chain(&s.disp_vertical)
            .chain(&s.disp_lateral)
            .chain(&s.stroke)
            .chain(&s.stroke_rate)
            .chain(&s.body_velocity)
            .chain(&r.force.force)
            .chain(&r.force.command)
            .chain(&r.command.command)
        {
            l.push(',');
            number(l, *v);
        }
        let _ = write!(l, ",{},", r.force.status);
        push_id(l, &r.force.active.0);
        l.push(',');
        number(l, r.rail_z);
        l.push('\n');
    }

    /// Text of the pending block (rows not yet written).
    pub fn pending(&self) -> &str {
        &self.block
    }

    /// Writes the pending block with one `write_all` and empties it.
    pub fn write_block(&mut self) -> std::io::Result<()> {
        if self.block.is_empty() {
            return Ok(());
        }
        let r = self.out.write_all(self.block.as_bytes());
        self.block.clear();
        r
    }
}

/// A sender id as safe text bytes: bytes up to the first zero, anything but
/// `[A-Za-z0-9_.-]` shown as `?` (ids from the wire are not trusted).
pub fn id_bytes(id: &[u8; 16]) -> impl ExactSizeIterator<Item = u8> + '_ {
    let n = id.iter().position(|&b| b == 0).unwrap_or(id.len());
    id[..n].iter().map(|&b| {
        let ok = b.is_ascii_alphanumeric() || matches!(b, b'_' | b'-' | b'.');
        if ok {
            b
        } else {
            b'?'
        }
    })
}

/// Writes a sender id as CSV-safe text ([`id_bytes`]).
pub fn push_id(out: &mut String, id: &[u8; 16]) {
    out.extend(id_bytes(id).map(char::from));
}
