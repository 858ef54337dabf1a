//! The recorder node.

use crate::channels::{Row, ANY_STALE};
use crate::kind::RecorderKind;
use crate::live::{LiveIndices, LiveWindow};
use crate::options::RecorderOptions;
use crate::plot_data::PlotData;
use crate::plots::{self, PlotInput};
use crate::ride::{PointRide, POINT_NAMES};
use crate::summary::{Interval, PointStats, RunSummary};
use crate::tick_files::{TickFileOptions, TickFiles};
use crate::writer::TickWriter;
use railcosim_msgs::events::{Event, EventKind};
use railcosim_msgs::force::STATUS_FAILSAFE;
use railcosim_msgs::{MsgKind, SenderId, POINTS};
use railcosim_ride::stream::FFT_RECORD_MAX;
use railcosim_ride::{RideConfig, RideStream, WeightingMethod};
use railcosim_runtime::inproc::FLUSH_EVERY;
use railcosim_runtime::{Inbox, Node, NodeError, NodeType, Outbox, TickCtx};
use std::path::PathBuf;

/// Events kept in `summary.json` (the first ones): every event is still counted in
/// `counts.events` and written to `run.mcap` (`/events`), but the list in memory stays
/// bounded. Measured: a one-hour realtime run on an overloaded machine (load 25 on 2 cores)
/// raised 31 617 events, which grew the recorder from 35 to 73 MB when all were kept.
pub const SUMMARY_EVENTS_MAX: usize = 1000;

/// Recorder configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct RecorderConfig {
    /// Folder of the run's files.
    pub out_dir: PathBuf,
    /// Time discarded before computing statistics and indices [s].
    pub settle_s: f64,
    /// Last tick of the run (sizes the plot thinning; memory does not depend on it).
    pub end_tick: u64,
    /// Inputs wired to the recorder (gaps are looked for on these).
    pub inputs: Vec<MsgKind>,
    /// Run metadata copied into the summary (launch file, seed, software, ...).
    pub meta: serde_json::Value,
    /// Launch-file options (window, Sperling form, Wb sets, outputs).
    pub options: RecorderOptions,
}

impl Default for RecorderConfig {
    fn default() -> Self {
        Self {
            out_dir: PathBuf::from("runs/recorder"),
            settle_s: 0.0,
            end_tick: 0,
            inputs: MsgKind::ALL.to_vec(),
            meta: serde_json::Value::Null,
            options: RecorderOptions::default(),
        }
    }
}

/// Online rms and peak values after settling at the three points: sums of squares of
/// vertical/lateral acceleration and displacement, largest |vertical acceleration|.
#[derive(Debug, Clone, Copy, Default)]
struct OnlineStats {
    n: u64,
    sum2: [[f64; 4]; POINTS],
    peak: [f64; POINTS],
}

impl OnlineStats {
    fn push(&mut self, q: [&[f64; POINTS]; 4]) {
        self.n += 1;
        for p in 0..POINTS {
            for (i, v) in q.iter().enumerate() {
                self.sum2[p][i] += v[p].powi(2);
            }
            self.peak[p] = self.peak[p].max(q[0][p].abs());
        }
    }

    fn result(&self) -> [PointStats; 3] {
        let n = self.n.max(1) as f64;
        std::array::from_fn(|p| {
            let rms = |i: usize| (self.sum2[p][i] / n).sqrt();
            PointStats {
                rms_acc_vertical: rms(0),
                rms_acc_lateral: rms(1),
                rms_disp_vertical: rms(2),
                rms_disp_lateral: rms(3),
                peak_acc_vertical: self.peak[p],
            }
        })
    }
}

/// Records every tick and writes the run's files: `timeseries.csv` and `run.mcap` at every
/// flush, `summary.json` and the SVG plots at the end.
///
/// `step` feeds the tick into the streaming ride indices, statistics and plot data and
/// keeps its row until the next flush (no I/O; memory independent of the run's length:
/// O(1) in simulated time); [`Node::flush`] hands the pending rows to the writer thread
/// ([`crate::writer`]: one `write` per file and flush) and evaluates the live window, which [`Node::publications`] hands to the shell.
pub struct RecorderNode {
    cfg: RecorderConfig,
    ride: RideConfig,
    dt: f64,
    pending: Vec<Row>,
    first_stat_tick: u64,
    stats: OnlineStats,
    streams: Result<Vec<RideStream>, String>,
    plot: Option<PlotData>,
    files: TickWriter,
    live: Option<LiveIndices>,
    window: Option<LiveWindow>,
    window_fresh: bool,
    gap_open: [Option<u64>; 4],
    summary: RunSummary,
    failsafe_open: Option<u64>,
    last_active: Option<SenderId>,
    pending_events: Vec<Event>,
    notes: Vec<serde_json::Value>,
    /// Gaps (per port, in map order) and fail-safe intervals already in `notes`.
    noted_gaps: Vec<usize>,
    noted_failsafe: usize,
    finished: Option<serde_json::Value>,
}

fn kind_index(k: MsgKind) -> usize {
    k as usize - 1
}

fn io_error(what: &str, e: impl std::fmt::Display) -> NodeError {
    NodeError::Io(std::io::Error::other(format!("{what}: {e}")))
}

impl RecorderNode {
    /// Creates the run folder, the CSV file and (option `mcap`) the MCAP file.
    ///
    /// ```
    /// use railcosim_msgs::{MsgKind, PlantState, SenderId};
    /// use railcosim_recorder::{RecorderConfig, RecorderNode};
    /// use railcosim_runtime::{Inbox, Node, Outbox, Stamped, TickCtx};
    /// let dir = std::env::temp_dir().join(format!("railcosim-doc-{}", std::process::id()));
    /// let n = 8000; // 8 s at 1 ms: 3 s settling, then a 5-s record
    /// let cfg = RecorderConfig { out_dir: dir.clone(), settle_s: 3.0, end_tick: n, inputs: vec![MsgKind::State], ..Default::default() };
    /// let mut rec = RecorderNode::new(cfg).unwrap();
    /// let mut out = Outbox::default();
    /// rec.init(&TickCtx { tick: 0, dt: 1e-3 }, &mut out).unwrap();
    /// for k in 1..=n {
    ///     let t = (k - 1) as f64 * 1e-3;
    ///     let mut s = PlantState::default();
    ///     s.acc_vertical = [0.1 * (2.0 * std::f64::consts::PI * t).sin(); 3]; // 0.1 m/s^2 at 1 Hz
    ///     let inbox = Inbox { state: Some(Stamped { tick: k - 1, sender: SenderId::new("plant").unwrap(), stale: false, body: s }), ..Default::default() };
    ///     rec.step(&TickCtx { tick: k, dt: 1e-3 }, &inbox, &mut out).unwrap();
    ///     if k % 1000 == 0 {
    ///         rec.flush().unwrap(); // the shell's flush, every 1000 ticks
    ///     }
    /// }
    /// let summary = rec.finish().unwrap();
    /// // docs/ride-indices.md §3.1: vertical ride comfort of 0.1 m/s^2 at 1 Hz, filter form, = 1.6100.
    /// let wz = summary["ride"][0]["headline"]["wz_comfort_vertical"].as_f64().unwrap();
    /// assert!((wz - 1.61).abs() < 2e-3);
    /// assert!(dir.join("timeseries.csv").exists() && dir.join("run.mcap").exists());
    /// ```
    pub fn new(cfg: RecorderConfig) -> Result<Self, NodeError> {
        cfg.options.validate().map_err(NodeError::Config)?;
        if !(cfg.settle_s.is_finite() && cfg.settle_s >= 0.0) {
            return Err(NodeError::Config(format!(
                "settling time must be >= 0 s, got {}",
                cfg.settle_s
            )));
        }
        let ride = cfg.options.ride_config().map_err(NodeError::Config)?;
        if ride.iso.method == WeightingMethod::Fft && cfg.end_tick > FFT_RECORD_MAX {
            return Err(NodeError::Config(format!(
                "weighting = \"fft\" keeps the whole record in memory: at most {FFT_RECORD_MAX} ticks, \
                 this run has {}; use weighting = \"iir\" (streamed) for long runs",
                cfg.end_tick
            )));
        }
        let timeseries = cfg.options.timeseries_mode().map_err(NodeError::Config)?;
        let csv_rows = cfg.options.csv_mode().map_err(NodeError::Config)?;
        std::fs::create_dir_all(&cfg.out_dir)?;
        let files = TickWriter::start(TickFiles::create(TickFileOptions {
            dir: cfg.out_dir.clone(),
            timeseries,
            csv_rows,
            mcap: cfg.options.mcap,
            rotate_s: cfg.options.rotate_s,
        })?)?;
        let mut summary = RunSummary {
            version: env!("CARGO_PKG_VERSION").to_owned(),
            settle_s: cfg.settle_s,
            end_tick: cfg.end_tick,
            meta: cfg.meta.clone(),
            ride_config: serde_json::to_value(&ride).unwrap_or_default(),
            ..Default::default()
        };
        summary.counts.source = "events".into();
        for k in &cfg.inputs {
            summary
                .gaps
                .insert(k.port().to_owned(), Vec::with_capacity(64));
            summary.gap_ticks.insert(k.port().to_owned(), 0);
        }
        summary.failsafe.reserve(64);
        summary.active_controllers.reserve(16);
        Ok(Self {
            ride,
            dt: 0.0,
            pending: Vec::with_capacity(2 * FLUSH_EVERY as usize),
            first_stat_tick: 0,
            stats: OnlineStats::default(),
            streams: Err("the recorder was not initialised".into()),
            plot: None,
            files,
            live: None,
            window: None,
            window_fresh: false,
            gap_open: [None; 4],
            summary,
            failsafe_open: None,
            last_active: None,
            pending_events: Vec::new(),
            notes: Vec::new(),
            noted_gaps: vec![0; cfg.inputs.len()],
            noted_failsafe: 0,
            finished: None,
            cfg,
        })
    }

    fn track_gap(&mut self, kind: MsgKind, tick: u64, missing: bool) {
        let i = kind_index(kind);
        match (self.gap_open[i], missing) {
            (None, true) => self.gap_open[i] = Some(tick),
            (Some(from), false) => {
                self.gap_open[i] = None;
                self.close_gap(kind, from, tick);
            }
            _ => {}
        }
    }

    fn close_gap(&mut self, kind: MsgKind, from: u64, to: u64) {
        // Listed up to SUMMARY_GAPS_MAX per port, then counted (bounded over hours).
        self.summary.add_gap(kind.port(), from, to - from);
    }

    fn close_failsafe(&mut self, to: u64) {
        if let Some(from) = self.failsafe_open.take() {
            self.summary.failsafe.push(Interval {
                from_tick: from,
                to_tick: to,
                from_s: from as f64 * self.dt,
                to_s: to as f64 * self.dt,
            });
        }
    }

    /// Recorder-side events of the last flush period (gaps and fail-safe intervals that
    /// closed), published on `recorder/events`.
    fn note_closed_intervals(&mut self) {
        self.noted_gaps.resize(self.summary.gaps.len(), 0);
        for (port, noted) in self.summary.gaps.iter().zip(self.noted_gaps.iter_mut()) {
            let new = port.1.get(*noted..).unwrap_or(&[]);
            *noted = port.1.len();
            for g in new {
                let e = Event {
                    tick: g.from_tick,
                    t: g.from_tick as f64 * self.dt,
                    node: "recorder".into(),
                    kind: EventKind::Gap {
                        port: port.0.clone(),
                        from_tick: g.from_tick,
                        ticks: g.ticks,
                    },
                };
                self.notes
                    .push(serde_json::to_value(&e).unwrap_or_default());
            }
        }
        let new = self
            .summary
            .failsafe
            .get(self.noted_failsafe..)
            .unwrap_or(&[]);
        self.noted_failsafe = self.summary.failsafe.len();
        for iv in new {
            self.notes.push(serde_json::json!({
                "tick": iv.from_tick, "t": iv.from_s, "node": "recorder", "kind": "fail-safe-interval",
                "from_tick": iv.from_tick, "to_tick": iv.to_tick, "from_s": iv.from_s, "to_s": iv.to_s,
            }));
        }
    }

    /// Why the point statistics cover no sample (settling time not shorter than the
    /// recorded run), naming both values; their zeros are then no measurement.
    fn empty_window_error(&self) -> Option<String> {
        (self.stats.n == 0).then(|| {
            format!(
                "settle_s = {} s is not shorter than the recorded run of {} s: the statistics \
                 cover no sample",
                self.cfg.settle_s,
                self.summary.ticks_recorded as f64 * self.dt
            )
        })
    }

    fn label(&self) -> String {
        let m = &self.cfg.meta;
        match (m["run"].as_str(), m["speed_kmh"].as_f64()) {
            (Some(r), Some(v)) => format!("{r}, {v} km/h"),
            (Some(r), None) => r.to_owned(),
            _ => "run".to_owned(),
        }
    }
}

impl Node for RecorderNode {
    fn kind(&self) -> &'static str {
        RecorderKind::SPEC.name
    }
    fn inputs(&self) -> &'static [MsgKind] {
        RecorderKind::SPEC.inputs
    }
    fn outputs(&self) -> &'static [MsgKind] {
        RecorderKind::SPEC.outputs
    }
    fn init(&mut self, ctx: &TickCtx, _out: &mut Outbox) -> Result<(), NodeError> {
        self.dt = ctx.dt;
        self.summary.dt = ctx.dt;
        self.files.set_dt(ctx.dt)?;
        let live = LiveIndices::new(
            1.0 / ctx.dt,
            self.cfg.options.window_s,
            self.cfg.settle_s,
            &self.ride,
        )
        .map_err(|e| NodeError::Config(format!("live ride indices: {e}")))?;
        self.live = Some(live);
        let fs = 1.0 / ctx.dt;
        self.first_stat_tick = (self.cfg.settle_s / ctx.dt.max(1e-12)).round() as u64;
        self.streams = (0..POINTS)
            .map(|_| RideStream::new(fs, self.cfg.settle_s, &self.ride))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| e.to_string());
        if self.cfg.options.plots {
            self.plot = Some(PlotData::new(
                self.cfg.end_tick as usize,
                ctx.dt,
                self.cfg.settle_s,
            ));
        }
        Ok(())
    }
    fn step(&mut self, ctx: &TickCtx, inbox: &Inbox, _out: &mut Outbox) -> Result<(), NodeError> {
        let tick = ctx.tick - 1;
        let fresh = |t: Option<u64>, stale: bool| t == Some(tick) && !stale;
        let mut any_stale = false;
        let mut not_fresh = 0u8;
        for i in 0..self.cfg.inputs.len() {
            let kind = self.cfg.inputs[i];
            let stale = inbox.is_stale(kind);
            any_stale |= stale;
            let ok = fresh(inbox.tick_of(kind), stale);
            if !ok {
                not_fresh |= crate::channels::present_bit(kind);
            }
            self.track_gap(kind, tick, !ok);
        }
        let mut row = Row::new(
            tick,
            self.dt,
            inbox.track.as_ref().map(|m| &m.body),
            inbox.state.as_ref().map(|m| &m.body),
            inbox.command.as_ref().map(|m| &m.body),
            inbox.force.as_ref().map(|m| &m.body),
        );
        // `present` marks the inputs stamped k-1 that arrived in time; held values stay in
        // the row (zero-order hold) without their bit.
        row.present &= !not_fresh;
        if any_stale {
            row.present |= ANY_STALE;
            self.summary.stale_ticks += 1;
        }
        if let Some(f) = inbox.force.as_ref() {
            let fs = f.body.status & STATUS_FAILSAFE != 0;
            match (self.failsafe_open, fs) {
                (None, true) => self.failsafe_open = Some(tick),
                (Some(_), false) => self.close_failsafe(tick),
                _ => {}
            }
            if fs {
                self.summary.failsafe_ticks += 1;
            }
            if self.last_active != Some(f.body.active) {
                self.last_active = Some(f.body.active);
                self.summary
                    .active_controllers
                    .push((f.body.active.as_string(), tick));
            }
        }
        let s = &row.state;
        if let Some(live) = self.live.as_mut() {
            live.push(&s.acc_vertical, &s.acc_lateral);
        }
        let q = [
            &s.acc_vertical,
            &s.acc_lateral,
            &s.disp_vertical,
            &s.disp_lateral,
        ];
        if self.summary.ticks_recorded >= self.first_stat_tick {
            self.stats.push(q);
        }
        if let Ok(streams) = self.streams.as_mut() {
            for (p, st) in streams.iter_mut().enumerate() {
                st.push(q[0][p], q[1][p], Some((q[2][p], q[3][p])));
            }
        }
        if let Some(plot) = self.plot.as_mut() {
            plot.push(q);
        }
        // Preallocated for two flush periods (the shells flush every 1000 ticks).
        self.pending.push(row);
        self.summary.ticks_recorded += 1;
        Ok(())
    }
    fn on_event(&mut self, event: &Event) {
        if let Ok(v) = serde_json::to_value(event) {
            self.summary.counts.count_event(&v);
            if self.summary.events.len() < SUMMARY_EVENTS_MAX {
                self.summary.events.push(v);
            } else {
                self.summary.events_dropped += 1;
            }
        }
        if self.cfg.options.mcap {
            self.pending_events.push(event.clone());
        }
    }
    fn flush(&mut self) -> Result<(), NodeError> {
        let last = self.pending.last().map(|r| (r.tick, r.t));
        let mut new_window = false;
        if let (Some(live), Some((tick, t))) = (self.live.as_mut(), last) {
            if let Some(w) = live.window(tick, t) {
                self.window = Some(w);
                self.window_fresh = true;
                new_window = true;
                self.summary.windows += 1;
            }
        }
        let mut batch = self.files.spare();
        batch.window = match (new_window, self.window.as_ref()) {
            (true, Some(w)) => serde_json::to_vec(w).ok().map(|b| (w.tick, b)),
            _ => None,
        };
        std::mem::swap(&mut batch.rows, &mut self.pending);
        std::mem::swap(&mut batch.events, &mut self.pending_events);
        if self.pending.capacity() == 0 {
            self.pending.reserve(2 * FLUSH_EVERY as usize);
        }
        self.files.write(batch)?;
        self.note_closed_intervals();
        Ok(())
    }
    fn publications(&mut self) -> Vec<(&'static str, serde_json::Value)> {
        let mut out = Vec::new();
        if std::mem::take(&mut self.window_fresh) {
            if let Some(w) = self
                .window
                .as_ref()
                .and_then(|w| serde_json::to_value(w).ok())
            {
                out.push(("indices", w));
            }
        }
        if !self.notes.is_empty() {
            out.push((
                "events",
                serde_json::Value::Array(std::mem::take(&mut self.notes)),
            ));
        }
        out
    }
    fn snapshot(&self) -> serde_json::Value {
        if let Some(done) = &self.finished {
            return done.clone();
        }
        serde_json::json!({
            "complete": false,
            "version": self.summary.version,
            "ticks_recorded": self.summary.ticks_recorded,
            "end_tick": self.summary.end_tick,
            "dt": self.dt,
            "settle_s": self.cfg.settle_s,
            "gaps": self.summary.gaps,
            "stale_ticks": self.summary.stale_ticks,
            "failsafe": self.summary.failsafe,
            "failsafe_ticks": self.summary.failsafe_ticks,
            "active_controllers": self.summary.active_controllers,
            "counts": self.summary.counts,
            "events": self.summary.events.len(),
            "windows": self.summary.windows,
            "window": self.window,
            "meta": self.cfg.meta,
        })
    }
    fn finish(&mut self) -> Result<serde_json::Value, NodeError> {
        if let Some(done) = &self.finished {
            return Ok(done.clone());
        }
        self.flush()?;
        let end = self.summary.ticks_recorded;
        for kind in self.cfg.inputs.clone() {
            if let Some(from) = self.gap_open[kind_index(kind)].take() {
                self.close_gap(kind, from, end);
            }
        }
        self.close_failsafe(end);
        self.summary.complete = self.summary.ticks_recorded == self.cfg.end_tick;
        self.summary.points = self.stats.result();
        let recorded = self.summary.ticks_recorded;
        self.summary.record_s = recorded.saturating_sub(self.first_stat_tick) as f64 * self.dt;
        self.summary.ride = match &self.streams {
            Ok(streams) => streams
                .iter()
                .zip(POINT_NAMES)
                .map(|(st, name)| PointRide::of(name, st.finish()))
                .collect(),
            Err(e) => POINT_NAMES
                .iter()
                .map(|name| PointRide::from_text(name, Err(e.clone())))
                .collect(),
        };
        let dir = self.cfg.out_dir.clone();
        let mut files = Vec::new();
        let (parts, mcap_error) = self.files.finish()?;
        for p in &parts {
            files.extend(p.csv.iter().chain(&p.mcap).cloned());
        }
        if self.cfg.options.rotate_s.is_some() {
            self.summary.parts = parts;
        }
        if let Some(data) = self.plot.as_ref().filter(|p| !p.is_empty()) {
            let label = self.label();
            let input = PlotInput {
                data,
                label: &label,
            };
            let written = plots::write_all(&dir, &input, self.cfg.options.plot_data)
                .map_err(|e| io_error("plots", e))?;
            files.extend(
                written
                    .iter()
                    .filter_map(|p| p.file_name())
                    .map(|n| n.to_string_lossy().into_owned()),
            );
        }
        files.push("summary.json".into());
        self.summary.files = files;
        let mut v =
            serde_json::to_value(&self.summary).map_err(|e| NodeError::Model(e.to_string()))?;
        if let (Some(e), Some(o)) = (&mcap_error, v.as_object_mut()) {
            o.insert("mcap_error".into(), e.clone().into());
        }
        if let (Some(e), Some(o)) = (self.empty_window_error(), v.as_object_mut()) {
            o.insert("points_error".into(), e.into());
        }
        let text = serde_json::to_string_pretty(&v).map_err(|e| NodeError::Model(e.to_string()))?;
        std::fs::write(dir.join("summary.json"), text)?;
        self.finished = Some(v.clone());
        Ok(v)
    }
}
