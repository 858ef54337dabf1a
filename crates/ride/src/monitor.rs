//! Incremental ride indices for live publishing, e.g. "every 1 s over the last 5 s".
//!
//! [`RideMonitor`] keeps one restartable IIR weighting filter per axis and weighting, and ring
//! buffers of the last window of raw and weighted samples. [`RideMonitor::push`] runs the filters
//! and stores the results with no allocation; [`RideMonitor::window`] evaluates the indices over
//! the current window (two FFTs of the window length for Sperling, sums over the rings for the
//! rms values). Filter state carries across windows, so windows after the settling time are free
//! of start-up transients; [`RideMonitor::reset`] restarts everything at rest.
//!
//! Over the same samples, the window values equal those of
//! [`RideIndices::compute`](crate::RideIndices::compute) on the whole record with a settling time
//! that leaves exactly the window (tested).

use serde::{Deserialize, Serialize};

use crate::en12299::{n_mv_from_percentiles, En12299Config};
use crate::filter::{check_fs, DigitalFilter, Discretization};
use crate::sperling::{check_band, Direction, SperlingAnalyzer, SperlingWz};
use crate::stats::percentile;
use crate::weighting::{WbVariant, Weighting};
use crate::RideError;

/// Monitor settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MonitorConfig {
    /// Window length \[s\]; default 5 s.
    pub window_s: f64,
    /// Settling time before the first window and the first N_MV block \[s\]; default 5 s
    /// (docs/ride-indices.md §2.5). The caller sets the value it wants.
    pub settle_s: f64,
    /// Sperling band \[Hz\]; default 0.5–30 Hz.
    pub sperling_band_hz: [f64; 2],
    /// Discretisation of the IIR weightings; default plain bilinear.
    pub discretization: Discretization,
    /// Wb set for the ISO 2631-4 vertical value; default ISO 8041.
    pub iso_wb: WbVariant,
    /// EN 12299 settings (Wb set, block length, section length, percentile).
    pub en12299: En12299Config,
    /// Track a longitudinal signal too; default `false`.
    pub longitudinal: bool,
}

impl Default for MonitorConfig {
    fn default() -> Self {
        MonitorConfig {
            window_s: 5.0,
            settle_s: 5.0,
            sperling_band_hz: [0.5, 30.0],
            discretization: Discretization::Bilinear,
            iso_wb: WbVariant::Iso8041,
            en12299: En12299Config::default(),
            longitudinal: false,
        }
    }
}

/// Indices over the current window.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WindowIndices {
    /// Time of the last sample since the monitor (re)start \[s\].
    pub t_end_s: f64,
    /// Window length \[s\].
    pub window_s: f64,
    /// rms vertical acceleration \[m/s²\].
    pub rms_vertical: f64,
    /// rms lateral acceleration \[m/s²\].
    pub rms_lateral: f64,
    /// rms longitudinal acceleration \[m/s²\].
    pub rms_longitudinal: Option<f64>,
    /// Sperling, vertical (filter and classic forms at the window's resolution).
    pub sperling_vertical: SperlingWz,
    /// Sperling, lateral.
    pub sperling_lateral: SperlingWz,
    /// ISO 2631-1 a_w vertical, Wk \[m/s²\].
    pub a_w_vertical_wk: f64,
    /// ISO 2631-4 a_w vertical, Wb \[m/s²\].
    pub a_w_vertical_wb: f64,
    /// ISO 2631-1 a_w lateral, Wd \[m/s²\].
    pub a_w_lateral_wd: f64,
    /// ISO 2631-1 a_w longitudinal, Wd \[m/s²\].
    pub a_w_longitudinal_wd: Option<f64>,
    /// EN 12299 continuous comfort C_cz: window rms of EN-Wb-weighted z \[m/s²\] (C_cy and C_cx are
    /// `a_w_lateral_wd` and `a_w_longitudinal_wd` when the window is 5 s).
    pub cc_z: f64,
    /// N_MV over the last complete 5-s blocks (up to one section); `None` before the first block.
    pub n_mv: Option<f64>,
    /// Blocks behind `n_mv` (60 = a full 5-min section).
    pub n_mv_blocks: usize,
    /// Non-finite input samples replaced by 0 since the (re)start.
    pub non_finite_samples: u64,
}

/// Fixed-capacity ring buffer of the last `cap` samples.
#[derive(Clone, Debug)]
struct Ring {
    data: Vec<f64>,
    head: usize,
    len: usize,
}

impl Ring {
    fn new(cap: usize) -> Self {
        Ring {
            data: vec![0.0; cap],
            head: 0,
            len: 0,
        }
    }
    #[inline]
    fn push(&mut self, x: f64) {
        let cap = self.data.len();
        self.data[self.head] = x;
        self.head = (self.head + 1) % cap;
        self.len = (self.len + 1).min(cap);
    }
    /// Oldest-first as two slices.
    fn slices(&self) -> (&[f64], &[f64]) {
        if self.len < self.data.len() {
            (&self.data[..self.len], &[])
        } else {
            (&self.data[self.head..], &self.data[..self.head])
        }
    }
    fn rms(&self) -> f64 {
        let (a, b) = self.slices();
        let n = a.len() + b.len();
        if n == 0 {
            return 0.0;
        }
        (a.iter().chain(b).map(|v| v * v).sum::<f64>() / n as f64).sqrt()
    }
    fn clear(&mut self) {
        self.data.iter_mut().for_each(|v| *v = 0.0);
        self.head = 0;
        self.len = 0;
    }
}

#[derive(Clone, Debug)]
struct Channel {
    filter: DigitalFilter,
    ring: Ring,
}

impl Channel {
    fn new(w: Weighting, fs: f64, d: Discretization, cap: usize) -> Result<Self, RideError> {
        Ok(Channel {
            filter: w.digital(fs, d)?,
            ring: Ring::new(cap),
        })
    }
    #[inline]
    fn push(&mut self, x: f64) -> f64 {
        let y = self.filter.process(x);
        self.ring.push(y);
        y
    }
    fn reset(&mut self) {
        self.filter.reset();
        self.ring.clear();
    }
}

/// Streaming ride-index monitor; see the module documentation.
#[derive(Debug)]
pub struct RideMonitor {
    cfg: MonitorConfig,
    fs: f64,
    window_len: usize,
    settle_len: u64,
    block_len: usize,
    seen: u64,
    non_finite: u64,
    raw_v: Ring,
    raw_l: Ring,
    raw_x: Ring,
    z_wk: Channel,
    z_wb: Channel,
    z_en: Option<Channel>,
    y_wd: Channel,
    x_wd: Channel,
    sperling: SperlingAnalyzer,
    // EN 12299 block accumulators and the block rms of the last section.
    acc: [f64; 3],
    acc_n: usize,
    blocks_x: Ring,
    blocks_y: Ring,
    blocks_z: Ring,
    scratch: Vec<f64>,
}

fn clean(x: f64, bad: &mut u64) -> f64 {
    if x.is_finite() {
        x
    } else {
        *bad += 1;
        0.0
    }
}

impl RideMonitor {
    /// A monitor at sample rate `fs` \[Hz\].
    pub fn new(fs: f64, cfg: MonitorConfig) -> Result<Self, RideError> {
        check_fs(fs)?;
        check_band(cfg.sperling_band_hz, fs)?;
        if !(cfg.window_s.is_finite() && cfg.window_s > 0.0) {
            return Err(RideError::InvalidParameter {
                name: "monitor window [s]",
                value: cfg.window_s,
                reason: "must be finite and > 0",
            });
        }
        if !(cfg.settle_s.is_finite() && cfg.settle_s >= 0.0) {
            return Err(RideError::InvalidParameter {
                name: "monitor settling time [s]",
                value: cfg.settle_s,
                reason: "must be finite and >= 0",
            });
        }
        let window_len = ((cfg.window_s * fs).round() as usize).max(2);
        let block_len = cfg.en12299.block_len(fs)?;
        let d = cfg.discretization;
        let z_en = if cfg.en12299.wb == cfg.iso_wb {
            None
        } else {
            Some(Channel::new(
                Weighting::Wb(cfg.en12299.wb),
                fs,
                d,
                window_len,
            )?)
        };
        let x_cap = if cfg.longitudinal { window_len } else { 1 };
        let per = cfg.en12299.blocks_per_section;
        Ok(RideMonitor {
            fs,
            window_len,
            settle_len: (cfg.settle_s * fs).round() as u64,
            block_len,
            seen: 0,
            non_finite: 0,
            raw_v: Ring::new(window_len),
            raw_l: Ring::new(window_len),
            raw_x: Ring::new(x_cap),
            z_wk: Channel::new(Weighting::Wk, fs, d, window_len)?,
            z_wb: Channel::new(Weighting::Wb(cfg.iso_wb), fs, d, window_len)?,
            z_en,
            y_wd: Channel::new(Weighting::Wd, fs, d, window_len)?,
            x_wd: Channel::new(Weighting::Wd, fs, d, x_cap)?,
            sperling: SperlingAnalyzer::new(window_len, fs, cfg.sperling_band_hz)?,
            acc: [0.0; 3],
            acc_n: 0,
            blocks_x: Ring::new(per),
            blocks_y: Ring::new(per),
            blocks_z: Ring::new(per),
            scratch: Vec::with_capacity(per),
            cfg,
        })
    }

    /// Push one sample of vertical and lateral acceleration \[m/s²\] (longitudinal = 0 if the
    /// monitor tracks it). Non-finite values are replaced by 0 and counted. No allocation.
    #[inline]
    pub fn push(&mut self, vertical: f64, lateral: f64) {
        self.push_with_longitudinal(vertical, lateral, 0.0);
    }

    /// Push one sample including the longitudinal acceleration \[m/s²\] (ignored unless
    /// [`MonitorConfig::longitudinal`]). No allocation.
    pub fn push_with_longitudinal(&mut self, vertical: f64, lateral: f64, longitudinal: f64) {
        let v = clean(vertical, &mut self.non_finite);
        let l = clean(lateral, &mut self.non_finite);
        let x = if self.cfg.longitudinal {
            clean(longitudinal, &mut self.non_finite)
        } else {
            0.0
        };
        self.raw_v.push(v);
        self.raw_l.push(l);
        self.z_wk.push(v);
        let zb = self.z_wb.push(v);
        let ze = match &mut self.z_en {
            Some(c) => c.push(v),
            None => zb,
        };
        let yw = self.y_wd.push(l);
        let xw = if self.cfg.longitudinal {
            self.raw_x.push(x);
            self.x_wd.push(x)
        } else {
            0.0
        };
        self.seen += 1;
        if self.seen > self.settle_len {
            self.acc[0] += xw * xw;
            self.acc[1] += yw * yw;
            self.acc[2] += ze * ze;
            self.acc_n += 1;
            if self.acc_n == self.block_len {
                let n = self.block_len as f64;
                self.blocks_x.push((self.acc[0] / n).sqrt());
                self.blocks_y.push((self.acc[1] / n).sqrt());
                self.blocks_z.push((self.acc[2] / n).sqrt());
                self.acc = [0.0; 3];
                self.acc_n = 0;
            }
        }
    }

    /// Push slices of equal length (the shorter length is used).
    pub fn push_slices(&mut self, vertical: &[f64], lateral: &[f64]) {
        for (&v, &l) in vertical.iter().zip(lateral) {
            self.push(v, l);
        }
    }

    /// `true` once settling plus one full window have been pushed.
    pub fn is_ready(&self) -> bool {
        self.seen >= self.settle_len + self.window_len as u64
    }

    /// Samples pushed since the (re)start.
    pub fn samples_seen(&self) -> u64 {
        self.seen
    }

    /// Window length \[samples\].
    pub fn window_len(&self) -> usize {
        self.window_len
    }

    /// Restart at rest: clears filters, rings, blocks and counters.
    pub fn reset(&mut self) {
        self.seen = 0;
        self.non_finite = 0;
        self.raw_v.clear();
        self.raw_l.clear();
        self.raw_x.clear();
        self.z_wk.reset();
        self.z_wb.reset();
        if let Some(c) = &mut self.z_en {
            c.reset();
        }
        self.y_wd.reset();
        self.x_wd.reset();
        self.acc = [0.0; 3];
        self.acc_n = 0;
        self.blocks_x.clear();
        self.blocks_y.clear();
        self.blocks_z.clear();
    }

    fn p95(&mut self, which: usize) -> f64 {
        let ring = match which {
            0 => &self.blocks_x,
            1 => &self.blocks_y,
            _ => &self.blocks_z,
        };
        let (a, b) = ring.slices();
        self.scratch.clear();
        self.scratch.extend_from_slice(a);
        self.scratch.extend_from_slice(b);
        let (p, m) = (self.cfg.en12299.percentile, self.cfg.en12299.estimator);
        percentile(&mut self.scratch, p, m).unwrap_or(0.0)
    }

    /// Indices over the last window. Errors with [`RideError::TooFewSamples`] until
    /// [`is_ready`](Self::is_ready).
    pub fn window(&mut self) -> Result<WindowIndices, RideError> {
        if !self.is_ready() {
            let need = self.settle_len as usize + self.window_len;
            return Err(RideError::TooFewSamples {
                got: self.seen as usize,
                need,
                reason: "the monitor needs the settling time plus one full window".into(),
            });
        }
        let (a, b) = self.raw_v.slices();
        let sv = self.sperling.analyze_split(a, b, Direction::Vertical)?;
        let (a, b) = self.raw_l.slices();
        let sl = self.sperling.analyze_split(a, b, Direction::Lateral)?;
        let blocks = self.blocks_z.len;
        let n_mv = if blocks == 0 {
            None
        } else {
            let ax = if self.cfg.longitudinal {
                self.p95(0)
            } else {
                0.0
            };
            let ay = self.p95(1);
            let az = self.p95(2);
            Some(n_mv_from_percentiles(ax, ay, az))
        };
        let lon = self.cfg.longitudinal;
        Ok(WindowIndices {
            t_end_s: self.seen as f64 / self.fs,
            window_s: self.window_len as f64 / self.fs,
            rms_vertical: self.raw_v.rms(),
            rms_lateral: self.raw_l.rms(),
            rms_longitudinal: lon.then(|| self.raw_x.rms()),
            sperling_vertical: sv,
            sperling_lateral: sl,
            a_w_vertical_wk: self.z_wk.ring.rms(),
            a_w_vertical_wb: self.z_wb.ring.rms(),
            a_w_lateral_wd: self.y_wd.ring.rms(),
            a_w_longitudinal_wd: lon.then(|| self.x_wd.ring.rms()),
            cc_z: self
                .z_en
                .as_ref()
                .map_or(self.z_wb.ring.rms(), |c| c.ring.rms()),
            n_mv,
            n_mv_blocks: blocks,
            non_finite_samples: self.non_finite,
        })
    }
}
