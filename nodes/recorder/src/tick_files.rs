//! The per-tick files of a run, `timeseries.csv` and `run.mcap`, optionally rotated every
//! `rotate_s` simulated seconds.
//!
//! Without rotation the run writes one `timeseries.csv` and one `run.mcap`. With
//! `rotate_s = S` (R = S / dt ticks) part `p` holds exactly the ticks `[p R, (p + 1) R)`:
//! `timeseries-00000.csv` + `run-00000.mcap`, `timeseries-00001.csv` + `run-00001.mcap`, ...
//! (five digits, so the names sort in time order; wider past 99 999 parts). Each part is a
//! whole file on its own: the CSV with its header, the MCAP file with its schemas and channels,
//! and, once the part is over, its summary section and footer, written by the flush that
//! reaches the next part's first tick (which opens the next part). A recorder killed mid-run
//! so leaves every earlier part complete and the open one readable up to its last flush (both
//! files: the MCAP file has one chunk per flush).
//! Events and live-index messages go to the MCAP part open at the end of the flush that
//! writes them (their log time is their tick). The ride indices and statistics in
//! `summary.json` are computed over the whole run, whatever the rotation.

use crate::channels::Row;
use crate::csv::CsvWriter;
use crate::mcap::{McapError, McapWriter};
use crate::options::Timeseries;
use crate::summary::FilePart;
use crate::topics;
use railcosim_msgs::events::Event;
use std::path::PathBuf;

/// A live-index window message: its tick and its JSON.
pub type Window<'a> = Option<(u64, &'a [u8])>;

/// What the last segment of a flush also writes: the pending events and the window.
type Extras<'a> = Option<(&'a mut Vec<Event>, Window<'a>)>;

/// What the per-tick files keep, and where.
#[derive(Debug, Clone, PartialEq)]
pub struct TickFileOptions {
    /// Run folder.
    pub dir: PathBuf,
    /// Ticks written to the tick channels of the MCAP file and (with `csv_rows`) to the CSV.
    pub timeseries: Timeseries,
    /// Of those, the ticks written to the CSV (`Off`: no CSV).
    pub csv_rows: Timeseries,
    /// Write the MCAP file.
    pub mcap: bool,
    /// Simulated seconds per part (`None`: one part, unsuffixed names).
    pub rotate_s: Option<f64>,
}

/// The CSV and MCAP files of one part.
struct Part {
    csv: Option<CsvWriter>,
    mcap: Option<McapWriter>,
    /// Exclusive end tick (`u64::MAX` without rotation).
    end: u64,
}

/// Writes the per-tick files; see the module documentation.
pub struct TickFiles {
    opt: TickFileOptions,
    /// Ticks per part, known once the tick length is ([`TickFiles::set_dt`]).
    rotate_ticks: Option<u64>,
    library: String,
    dt_ns: u64,
    open: Option<Part>,
    /// Every part opened so far (file names and tick ranges), for the summary.
    parts: Vec<FilePart>,
    /// The first MCAP failure; the MCAP file is then dropped, the run goes on.
    mcap_error: Option<String>,
    /// The message being encoded (reused).
    message: Vec<u8>,
}

impl TickFiles {
    /// Opens the first part (the files exist from the start of the run).
    pub fn create(opt: TickFileOptions) -> std::io::Result<Self> {
        let mut f = Self {
            library: format!("railcosim {}", env!("CARGO_PKG_VERSION")),
            dt_ns: 0,
            rotate_ticks: None,
            opt,
            open: None,
            parts: Vec::new(),
            mcap_error: None,
            message: Vec::with_capacity(1024),
        };
        f.open_part(0)?;
        Ok(f)
    }

    /// The tick length [s] (at the node's `init`): MCAP log times and the part length.
    pub fn set_dt(&mut self, dt: f64) {
        self.dt_ns = (dt * 1e9).round() as u64;
        self.rotate_ticks = self.opt.rotate_s.map(|s| ((s / dt).round() as u64).max(1));
        if let (Some(r), Some(p)) = (self.rotate_ticks, self.open.as_mut()) {
            p.end = r;
        }
    }

    fn csv_on(&self) -> bool {
        !matches!(
            (self.opt.timeseries, self.opt.csv_rows),
            (Timeseries::Off, _) | (_, Timeseries::Off)
        )
    }

    fn names(&self, index: u64) -> (String, String) {
        match self.opt.rotate_s {
            None => ("timeseries.csv".into(), "run.mcap".into()),
            Some(_) => (
                format!("timeseries-{index:05}.csv"),
                format!("run-{index:05}.mcap"),
            ),
        }
    }

    /// Opens the part holding `tick`.
    fn open_part(&mut self, tick: u64) -> std::io::Result<()> {
        let (index, from, end) = match self.rotate_ticks {
            None => (0, 0, u64::MAX),
            Some(r) => (tick / r, tick / r * r, (tick / r + 1).saturating_mul(r)),
        };
        let (csv_name, mcap_name) = self.names(index);
        // The MCAP file first: once a part's CSV exists, its MCAP file is readable.
        let mut mcap = None;
        if self.opt.mcap && self.mcap_error.is_none() {
            match McapWriter::create(
                &self.opt.dir.join(&mcap_name),
                &self.library,
                &topics::CHANNELS,
            ) {
                Ok(m) => mcap = Some(m),
                Err(e) => self.mcap_failed(&mcap_name, e),
            }
        }
        let csv = if self.csv_on() {
            Some(CsvWriter::create(&self.opt.dir.join(&csv_name))?)
        } else {
            None
        };
        self.parts.push(FilePart {
            csv: csv.as_ref().map(|_| csv_name),
            mcap: mcap.as_ref().map(|_| mcap_name),
            from_tick: from,
            to_tick: from,
        });
        self.open = Some(Part { csv, mcap, end });
        Ok(())
    }

    /// A failure of the MCAP file of the latest part.
    fn open_mcap_failed(&mut self, e: McapError) {
        let name = self
            .parts
            .last()
            .and_then(|p| p.mcap.clone())
            .unwrap_or_default();
        self.mcap_failed(&name, e);
    }

    fn mcap_failed(&mut self, file: &str, e: McapError) {
        if self.mcap_error.is_none() {
            self.mcap_error = Some(format!("{file}: {e}"));
        }
        if let Some(p) = self.open.as_mut() {
            p.mcap = None;
        }
        // The failed part's file is not listed; earlier parts are whole and stay listed.
        if let Some(p) = self.parts.last_mut() {
            p.mcap = None;
        }
    }

    /// Writes one flush: the pending `rows` (consecutive ticks), each into the part of its
    /// tick, then the `events` (drained) and the new live window (`(tick, JSON)`) into the
    /// part open at the end.
    pub fn write(
        &mut self,
        rows: &[Row],
        events: &mut Vec<Event>,
        window: Window<'_>,
    ) -> std::io::Result<()> {
        let mut rest = rows;
        loop {
            if let Some(first) = rest.first() {
                if self.open.as_ref().is_some_and(|p| first.tick >= p.end) {
                    self.close_part()?;
                }
                if self.open.is_none() {
                    self.open_part(first.tick)?;
                }
            }
            let end = self.open.as_ref().map_or(u64::MAX, |p| p.end);
            let n = rest
                .iter()
                .position(|r| r.tick >= end)
                .unwrap_or(rest.len());
            let (segment, tail) = rest.split_at(n);
            let extras = tail.is_empty().then_some((&mut *events, window));
            self.write_segment(segment, extras)?;
            rest = tail;
            if rest.is_empty() {
                return Ok(());
            }
        }
    }

    /// Rows of the open part, and (last segment of a flush) the events and window message.
    fn write_segment(&mut self, rows: &[Row], extras: Extras<'_>) -> std::io::Result<()> {
        let (every, csv_rows) = (self.opt.timeseries, self.opt.csv_rows);
        let Some(part) = self.open.as_mut() else {
            return Ok(());
        };
        if let Some(csv) = part.csv.as_mut() {
            for r in rows
                .iter()
                .filter(|r| every.keeps(r.tick) && csv_rows.keeps(r.tick))
            {
                csv.push(r);
            }
            csv.write_block()?;
        }
        if let (Some(last), Some(p)) = (rows.last(), self.parts.last_mut()) {
            p.to_tick = last.tick + 1;
        }
        let Some(m) = part.mcap.as_mut() else {
            if let Some((events, _)) = extras {
                events.clear();
            }
            return Ok(());
        };
        if let Err(e) = mcap_segment(m, &mut self.message, self.dt_ns, every, rows, extras) {
            self.open_mcap_failed(e);
        }
        Ok(())
    }

    /// Finishes the open part (MCAP summary and footer; the CSV is complete at every flush).
    fn close_part(&mut self) -> std::io::Result<()> {
        let Some(part) = self.open.take() else {
            return Ok(());
        };
        if let Some(m) = part.mcap {
            if let Err(e) = m.finish() {
                self.open_mcap_failed(e);
            }
        }
        Ok(())
    }

    /// Closes the last part; returns every part and the first MCAP error.
    pub fn finish(&mut self) -> std::io::Result<(Vec<FilePart>, Option<String>)> {
        self.close_part()?;
        Ok((std::mem::take(&mut self.parts), self.mcap_error.clone()))
    }
}

/// The MCAP messages of one segment, then its chunk written.
fn mcap_segment(
    m: &mut McapWriter,
    buf: &mut Vec<u8>,
    dt_ns: u64,
    every: Timeseries,
    rows: &[Row],
    extras: Extras<'_>,
) -> Result<(), McapError> {
    for r in rows.iter().filter(|r| every.keeps(r.tick)) {
        let at = r.tick * dt_ns;
        for (ch, f) in [
            (topics::CARBODY, topics::carbody as fn(&mut Vec<u8>, &Row)),
            (topics::SUSPENSION, topics::suspension),
            (topics::TRACK, topics::track),
        ] {
            f(buf, r);
            m.message(ch, at, buf)?;
        }
    }
    if let Some((events, window)) = extras {
        for e in events.drain(..) {
            m.message(topics::EVENTS, e.tick * dt_ns, &e.to_json())?;
        }
        if let Some((tick, json)) = window {
            m.message(topics::INDICES, tick * dt_ns, json)?;
        }
    }
    m.flush_chunk()
}
