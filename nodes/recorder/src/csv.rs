//! CSV time-series writer (deterministic text: shortest round-trip `f64` formatting, so
//! identical runs give byte-identical files).

use crate::channels::{header, Row};
use std::fmt::Write as _;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

/// Appends rows to a CSV file.
pub struct CsvWriter {
    out: BufWriter<File>,
    line: String,
}

impl CsvWriter {
    /// Creates the file and writes the header.
    pub fn create(path: &Path) -> std::io::Result<Self> {
        let mut out = BufWriter::new(File::create(path)?);
        writeln!(out, "{}", header())?;
        out.flush()?;
        Ok(Self {
            out,
            line: String::with_capacity(1024),
        })
    }

    /// Writes one row.
    pub fn write(&mut self, r: &Row) -> std::io::Result<()> {
        let l = &mut self.line;
        l.clear();
        let s = &r.state;
        let _ = write!(l, "{},{},{}", r.tick, r.t, r.present);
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
            let _ = write!(l, ",{v}");
        }
        let _ = writeln!(l, ",{},{},{}", r.force.status, r.force.active, r.rail_z);
        // One write per whole line: when the buffer fills, only whole rows reach the file,
        // so a recorder killed mid-run leaves a file that ends on a complete row.
        self.out.write_all(l.as_bytes())
    }

    /// Flushes buffered rows to the file.
    pub fn flush(&mut self) -> std::io::Result<()> {
        self.out.flush()
    }
}
