//! The recorder's file writer thread: the per-tick files ([`TickFiles`]: CSV formatting, CDR
//! encoding, zstd compression, the `write` calls) are produced on a thread of their own, so a
//! [`railcosim_runtime::Node::flush`] on the tick thread only hands its rows over
//! (docs/cosim-protocol.md §7).
//!
//! Why a thread: a flush of 1000 rows costs about 5 ms of formatting and compression
//! (`railcosim bench`, recorder flush), and on the tick thread that stalled five ticks of
//! every second in a realtime run. Here the hand-over swaps two buffers (no copy, no
//! allocation once the buffers have circulated) and the writer runs at normal priority
//! (below any `run.rt_priority` of the hot path, [`railcosim_runtime::priority::run_in_background`]).
//!
//! What is kept: the files are the same bytes as a writer on the tick thread would write, in
//! the same order (one queue, one writer); nothing is dropped: when [`QUEUE_DEPTH`] flushes
//! are waiting, the next flush waits for the writer (a disk slower than the run slows the run
//! rather than losing rows). A recorder killed mid-run leaves the files readable up to the
//! last flush the writer completed. A write error stops the writing and is returned by the
//! next [`TickWriter::write`] (the run ends naming it, one flush later than it happened) or
//! by [`TickWriter::finish`].

use crate::channels::Row;
use crate::summary::FilePart;
use crate::tick_files::TickFiles;
use railcosim_msgs::events::Event;
use std::sync::mpsc::{channel, sync_channel, Receiver, Sender, SyncSender};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;

/// Flushes that may wait for the writer before a flush blocks [-] (8 s of rows at 1 ms ticks
/// and 1000-tick flushes).
pub const QUEUE_DEPTH: usize = 8;

/// Name of the writer thread (the `rcs-bg` prefix keeps it out of `run.rt_priority`).
pub const THREAD_NAME: &str = "rcs-bg-recorder";

/// One flush: its rows, events and live window (tick and JSON).
#[derive(Default)]
pub struct Batch {
    /// Pending rows, consecutive ticks.
    pub rows: Vec<Row>,
    /// Pending events (drained by the writer).
    pub events: Vec<Event>,
    /// The new live-index window, if any.
    pub window: Option<(u64, Vec<u8>)>,
}

enum Job {
    Dt(f64),
    Write(Batch),
}

/// The per-tick files written on a thread of their own; see the module documentation.
pub struct TickWriter {
    jobs: Option<SyncSender<Job>>,
    spare: Receiver<Batch>,
    error: Arc<Mutex<Option<String>>>,
    thread: Option<JoinHandle<TickFiles>>,
}

impl TickWriter {
    /// Starts the writer thread on `files` (already open: the files exist from the start).
    pub fn start(files: TickFiles) -> std::io::Result<Self> {
        let (jobs, rx) = sync_channel(QUEUE_DEPTH);
        let (back, spare) = channel();
        let error = Arc::new(Mutex::new(None));
        let failed = Arc::clone(&error);
        let thread = std::thread::Builder::new()
            .name(THREAD_NAME.into())
            .spawn(move || writer_loop(files, &rx, &back, &failed))?;
        Ok(Self {
            jobs: Some(jobs),
            spare,
            error,
            thread: Some(thread),
        })
    }

    /// The tick length [s] (at the node's `init`), before the first write.
    pub fn set_dt(&mut self, dt: f64) -> std::io::Result<()> {
        self.send(Job::Dt(dt))
    }

    /// A recycled, empty batch (its buffers keep their capacity), or a new one.
    pub fn spare(&mut self) -> Batch {
        self.spare.try_recv().unwrap_or_default()
    }

    /// Queues one flush; returns an earlier write's error, if one happened.
    pub fn write(&mut self, batch: Batch) -> std::io::Result<()> {
        self.check()?;
        self.send(Job::Write(batch))
    }

    /// Waits for every queued flush, closes the files and returns every part and the first
    /// MCAP error (as [`TickFiles::finish`]).
    pub fn finish(&mut self) -> std::io::Result<(Vec<FilePart>, Option<String>)> {
        let mut files = self.join()?;
        self.check()?;
        files.finish()
    }

    fn send(&mut self, job: Job) -> std::io::Result<()> {
        let sent = self.jobs.as_ref().map(|tx| tx.send(job).is_ok());
        if sent == Some(true) {
            return Ok(());
        }
        self.check()?;
        Err(std::io::Error::other(
            "the recorder's writer thread has ended",
        ))
    }

    fn check(&self) -> std::io::Result<()> {
        match self.error.lock().ok().and_then(|e| e.clone()) {
            Some(e) => Err(std::io::Error::other(e)),
            None => Ok(()),
        }
    }

    fn join(&mut self) -> std::io::Result<TickFiles> {
        drop(self.jobs.take());
        let thread = self
            .thread
            .take()
            .ok_or_else(|| std::io::Error::other("the recorder's files are already closed"))?;
        thread
            .join()
            .map_err(|_| std::io::Error::other("the recorder's writer thread panicked"))
    }
}

impl Drop for TickWriter {
    /// A recorder dropped without `finish` (a run ended by an error) still writes what it
    /// queued and closes its files.
    fn drop(&mut self) {
        if let Ok(mut files) = self.join() {
            let _ = files.finish();
        }
    }
}

/// The writer thread: every job in order; after a write error only the buffers go back.
fn writer_loop(
    mut files: TickFiles,
    jobs: &Receiver<Job>,
    back: &Sender<Batch>,
    failed: &Mutex<Option<String>>,
) -> TickFiles {
    let mut ok = true;
    for job in jobs {
        // Every batch, in case `run.rt_priority` raised this thread after it started.
        railcosim_runtime::priority::run_in_background();
        match job {
            Job::Dt(dt) => files.set_dt(dt),
            Job::Write(mut b) => {
                if ok {
                    let window = b.window.as_ref().map(|(t, j)| (*t, j.as_slice()));
                    if let Err(e) = files.write(&b.rows, &mut b.events, window) {
                        ok = false;
                        if let Ok(mut slot) = failed.lock() {
                            *slot = Some(format!("writing the per-tick files: {e}"));
                        }
                    }
                }
                b.rows.clear();
                b.events.clear();
                b.window = None;
                let _ = back.send(b);
            }
        }
    }
    files
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::options::Timeseries;
    use crate::tick_files::TickFileOptions;
    use railcosim_msgs::events::EventKind;
    use std::path::Path;

    const DT: f64 = 1e-3;

    fn files(dir: &Path, rotate_s: Option<f64>) -> TickFiles {
        let mut f = TickFiles::create(TickFileOptions {
            dir: dir.to_path_buf(),
            timeseries: Timeseries::Every,
            csv_rows: Timeseries::Every,
            mcap: true,
            rotate_s,
        })
        .expect("create the files");
        f.set_dt(DT);
        f
    }

    /// Rows `from..to` with values that change every tick.
    fn rows(from: u64, to: u64) -> Vec<Row> {
        (from..to)
            .map(|k| {
                let mut r = Row {
                    tick: k,
                    t: k as f64 * DT,
                    present: 0x0f,
                    rail_z: 1e-3 * (k as f64 * 0.01).sin(),
                    ..Default::default()
                };
                r.state.acc_vertical[0] = (k as f64 * 0.1).cos();
                r
            })
            .collect()
    }

    fn event(tick: u64) -> Event {
        Event {
            tick,
            t: tick as f64 * DT,
            node: "damper".into(),
            kind: EventKind::FailSafeExit,
        }
    }

    /// The flushes `(rows, events, window)` of the comparison runs.
    fn flushes() -> Vec<Batch> {
        [(0, 700), (700, 1400), (1400, 2100), (2100, 2101)]
            .into_iter()
            .map(|(a, b)| Batch {
                rows: rows(a, b),
                events: vec![event(a + 3)],
                window: Some((b - 1, format!("{{\"tick\":{}}}", b - 1).into_bytes())),
            })
            .collect()
    }

    fn read_all(dir: &Path) -> Vec<(String, Vec<u8>)> {
        let mut out: Vec<_> = std::fs::read_dir(dir)
            .expect("list")
            .flatten()
            .map(|e| {
                let name = e.file_name().to_string_lossy().into_owned();
                (name, std::fs::read(e.path()).expect("read"))
            })
            .collect();
        out.sort();
        out
    }

    #[test]
    fn writes_the_same_bytes_as_the_caller_would() {
        let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
        let mut direct = files(a.path(), Some(1.0));
        for mut f in flushes() {
            let window = f.window.as_ref().map(|(t, j)| (*t, j.as_slice()));
            direct.write(&f.rows, &mut f.events, window).unwrap();
        }
        let direct_parts = direct.finish().unwrap();

        let mut writer = TickWriter::start(files(b.path(), Some(1.0))).unwrap();
        for f in flushes() {
            writer.write(f).unwrap();
        }
        assert_eq!(writer.finish().unwrap(), direct_parts);
        let (da, db) = (read_all(a.path()), read_all(b.path()));
        assert_eq!(
            da.iter().map(|(n, _)| n.as_str()).collect::<Vec<_>>(),
            [
                "run-00000.mcap",
                "run-00001.mcap",
                "run-00002.mcap",
                "timeseries-00000.csv",
                "timeseries-00001.csv",
                "timeseries-00002.csv"
            ]
        );
        assert_eq!(da, db, "the writer thread changed the files");
    }

    #[test]
    fn a_write_error_is_returned_and_earlier_flushes_are_kept() {
        let dir = tempfile::tempdir().unwrap();
        // The second part's CSV cannot be created: a folder holds its name.
        std::fs::create_dir(dir.path().join("timeseries-00001.csv")).unwrap();
        let mut writer = TickWriter::start(files(dir.path(), Some(1.0))).unwrap();
        let mut batch = writer.spare();
        batch.rows = rows(0, 1000);
        writer.write(batch).unwrap();
        let mut batch = writer.spare();
        batch.rows = rows(1000, 2000);
        writer.write(batch).unwrap();
        let err = writer.finish().expect_err("the second flush fails");
        let text = err.to_string();
        assert!(text.starts_with("writing the per-tick files: "), "{text}");
        let first = std::fs::read_to_string(dir.path().join("timeseries-00000.csv")).unwrap();
        assert_eq!(
            first.lines().count(),
            1 + 1000,
            "part 0: header and 1000 rows"
        );
        // Later writes name the same error rather than queue more rows.
        let later = writer.write(Batch::default()).expect_err("closed");
        assert!(later.to_string().contains("per-tick files"), "{later}");
    }

    #[test]
    fn written_batches_come_back_empty_for_reuse() {
        let dir = tempfile::tempdir().unwrap();
        let mut writer = TickWriter::start(files(dir.path(), None)).unwrap();
        let batch = Batch {
            rows: rows(0, 1000),
            events: vec![event(5)],
            window: None,
        };
        writer.write(batch).unwrap();
        // The writer sends the batch back once written; wait for it (a liveness net only).
        let back = writer
            .spare
            .recv_timeout(std::time::Duration::from_secs(30))
            .expect("the batch comes back");
        assert!(back.rows.is_empty() && back.events.is_empty() && back.window.is_none());
        assert!(
            back.rows.capacity() >= 1000,
            "the row buffer keeps its capacity"
        );
        writer.finish().unwrap();
    }
}
