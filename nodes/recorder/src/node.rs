//! The recorder node.

use crate::channels::{Row, ANY_STALE};
use crate::csv::CsvWriter;
use crate::summary::{Gap, Interval, PointStats, RunSummary};
use railcosim_msgs::events::Event;
use railcosim_msgs::force::STATUS_FAILSAFE;
use railcosim_msgs::{MsgKind, SenderId, POINTS};
use railcosim_runtime::inproc::FLUSH_EVERY;
use railcosim_runtime::{Inbox, Node, NodeError, Outbox, TickCtx};
use std::path::PathBuf;

/// Recorder configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct RecorderConfig {
    /// Folder of the run's files.
    pub out_dir: PathBuf,
    /// Time discarded before computing statistics [s].
    pub settle_s: f64,
    /// Last tick of the run (sizes the buffers).
    pub end_tick: u64,
    /// Inputs wired to the recorder (gaps are looked for on these).
    pub inputs: Vec<MsgKind>,
    /// Run metadata copied into the summary.
    pub meta: serde_json::Value,
}

/// Index channels kept for the whole run: vertical/lateral acceleration and displacement
/// at the three points.
#[derive(Debug, Clone, Copy, Default)]
struct IndexSample {
    acc_v: [f64; POINTS],
    acc_l: [f64; POINTS],
    disp_v: [f64; POINTS],
    disp_l: [f64; POINTS],
}

/// Keeps every tick and writes the run's files.
pub struct RecorderNode {
    cfg: RecorderConfig,
    dt: f64,
    pending: Vec<Row>,
    samples: Vec<IndexSample>,
    csv: Option<CsvWriter>,
    gap_open: [Option<u64>; 4],
    summary: RunSummary,
    failsafe_open: Option<u64>,
    last_active: Option<SenderId>,
}

fn kind_index(k: MsgKind) -> usize {
    k as usize - 1
}

impl RecorderNode {
    /// Creates the run folder and the CSV file.
    ///
    /// ```
    /// use railcosim_msgs::{MsgKind, PlantState, SenderId};
    /// use railcosim_recorder::{RecorderConfig, RecorderNode};
    /// use railcosim_runtime::{Inbox, Node, Outbox, Stamped, TickCtx};
    /// let dir = std::env::temp_dir().join(format!("railcosim-doc-{}", std::process::id()));
    /// let cfg = RecorderConfig { out_dir: dir.clone(), settle_s: 0.0, end_tick: 10, inputs: vec![MsgKind::State], meta: serde_json::Value::Null };
    /// let mut rec = RecorderNode::new(cfg).unwrap();
    /// let mut out = Outbox::default();
    /// rec.init(&TickCtx { tick: 0, dt: 1e-3 }, &mut out).unwrap();
    /// for k in 1..=10 {
    ///     let mut s = PlantState::default();
    ///     s.acc_vertical = [1.0; 3];
    ///     let inbox = Inbox { state: Some(Stamped { tick: k - 1, sender: SenderId::new("plant").unwrap(), stale: false, body: s }), ..Default::default() };
    ///     rec.step(&TickCtx { tick: k, dt: 1e-3 }, &inbox, &mut out).unwrap();
    /// }
    /// let summary = rec.finish().unwrap();
    /// assert_eq!(summary["points"][0]["rms_acc_vertical"], 1.0);
    /// assert!(dir.join("timeseries.csv").exists());
    /// ```
    pub fn new(cfg: RecorderConfig) -> Result<Self, NodeError> {
        std::fs::create_dir_all(&cfg.out_dir)?;
        let csv = CsvWriter::create(&cfg.out_dir.join("timeseries.csv"))?;
        let n = cfg.end_tick as usize + 1;
        let mut summary = RunSummary {
            version: env!("CARGO_PKG_VERSION").to_owned(),
            settle_s: cfg.settle_s,
            meta: cfg.meta.clone(),
            ..Default::default()
        };
        for k in &cfg.inputs {
            summary.gaps.insert(k.port().to_owned(), Vec::with_capacity(64));
        }
        summary.failsafe.reserve(64);
        summary.active_controllers.reserve(16);
        Ok(Self {
            dt: 0.0,
            pending: Vec::with_capacity(2 * FLUSH_EVERY as usize),
            samples: Vec::with_capacity(n),
            csv: Some(csv),
            gap_open: [None; 4],
            summary,
            failsafe_open: None,
            last_active: None,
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
        if let Some(v) = self.summary.gaps.get_mut(kind.port()) {
            v.push(Gap { from_tick: from, ticks: to - from });
        }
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

    fn stats(&self) -> [PointStats; 3] {
        let first = (self.cfg.settle_s / self.dt.max(1e-12)).ceil() as usize;
        let xs = self.samples.get(first..).unwrap_or(&[]);
        let n = xs.len().max(1) as f64;
        let mut out = [PointStats::default(); 3];
        for (p, o) in out.iter_mut().enumerate() {
            let rms = |f: &dyn Fn(&IndexSample) -> f64| (xs.iter().map(|s| f(s).powi(2)).sum::<f64>() / n).sqrt();
            o.rms_acc_vertical = rms(&|s| s.acc_v[p]);
            o.rms_acc_lateral = rms(&|s| s.acc_l[p]);
            o.rms_disp_vertical = rms(&|s| s.disp_v[p]);
            o.rms_disp_lateral = rms(&|s| s.disp_l[p]);
            o.peak_acc_vertical = xs.iter().map(|s| s.acc_v[p].abs()).fold(0.0, f64::max);
        }
        out
    }
}

impl Node for RecorderNode {
    fn kind(&self) -> &'static str {
        "recorder"
    }
    fn inputs(&self) -> &'static [MsgKind] {
        &MsgKind::ALL
    }
    fn outputs(&self) -> &'static [MsgKind] {
        &[]
    }
    fn init(&mut self, ctx: &TickCtx, _out: &mut Outbox) -> Result<(), NodeError> {
        self.dt = ctx.dt;
        self.summary.dt = ctx.dt;
        Ok(())
    }
    fn step(&mut self, ctx: &TickCtx, inbox: &Inbox, _out: &mut Outbox) -> Result<(), NodeError> {
        let tick = ctx.tick - 1;
        let fresh = |t: Option<u64>, stale: bool| t == Some(tick) && !stale;
        let mut any_stale = false;
        let mut not_fresh = 0u8;
        for i in 0..self.cfg.inputs.len() {
            let kind = self.cfg.inputs[i];
            let stale = match kind {
                MsgKind::Track => inbox.track.is_some_and(|m| m.stale),
                MsgKind::State => inbox.state.is_some_and(|m| m.stale),
                MsgKind::Command => inbox.command.is_some_and(|m| m.stale),
                MsgKind::Force => inbox.force.is_some_and(|m| m.stale),
            };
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
                self.summary.active_controllers.push((f.body.active.as_string(), tick));
            }
        }
        let s = &row.state;
        self.samples.push(IndexSample {
            acc_v: s.acc_vertical,
            acc_l: s.acc_lateral,
            disp_v: s.disp_vertical,
            disp_l: s.disp_lateral,
        });
        self.pending.push(row);
        self.summary.ticks_recorded += 1;
        Ok(())
    }
    fn on_event(&mut self, event: &Event) {
        if let Ok(v) = serde_json::to_value(event) {
            self.summary.events.push(v);
        }
    }
    fn flush(&mut self) -> Result<(), NodeError> {
        if let Some(csv) = self.csv.as_mut() {
            for r in &self.pending {
                csv.write(r)?;
            }
            csv.flush()?;
        }
        self.pending.clear();
        Ok(())
    }
    fn finish(&mut self) -> Result<serde_json::Value, NodeError> {
        self.flush()?;
        let end = self.summary.ticks_recorded;
        for kind in self.cfg.inputs.clone() {
            if let Some(from) = self.gap_open[kind_index(kind)].take() {
                self.close_gap(kind, from, end);
            }
        }
        self.close_failsafe(end);
        self.summary.points = self.stats();
        let v = serde_json::to_value(&self.summary).map_err(|e| NodeError::Model(e.to_string()))?;
        let text = serde_json::to_string_pretty(&v).map_err(|e| NodeError::Model(e.to_string()))?;
        std::fs::write(self.cfg.out_dir.join("summary.json"), text)?;
        Ok(v)
    }
}
