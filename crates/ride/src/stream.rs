//! [`RideStream`]: the ride indices of [`RideIndices::compute`] fed one sample at a time, in
//! memory that does not grow with the record (for hours-long runs).
//!
//! Every quantity is accumulated online with the batch code's floating-point operations in
//! the same order, so for the IIR weighting method the streamed indices are **bit-identical**
//! to [`RideIndices::compute`] over the same record, with one bounded exception:
//!
//! - the whole-record Sperling Wz is an FFT of the whole record. Up to
//!   [`EXACT_RECORD_MAX`] samples after settling (131 s at 1 kHz) the record is kept (in a
//!   buffer allocated at the start) and transformed at the end (bit-identical). Past it the
//!   record is dropped and the filter-form whole-record value comes from a streaming Welch
//!   PSD of the record (Hann, [`WHOLE_SEGMENT_S`] segments, 50 % overlap) weighted with the
//!   exact B(f) on its lines inside the band: Wz = (2·10⁴ ∫ B² G df)^0.15
//!   (docs/ride-indices.md §1.8). The energy mean of the 5-s blocks is **not** used for it:
//!   a 5-s rectangular block has 0.2-Hz lines, so a component between two lines leaks
//!   into neighbouring lines of other weights and out of the band (a 0.7-Hz tone lies
//!   half-way between 0.6 and 0.8 Hz and leaks about 7 % of its energy below the 0.5-Hz
//!   edge); that was 2.3 % off the whole-record FFT on the test signal of
//!   `tests/stream.rs`, the Welch form reads within 0.1 %.
//!   The classic form has no energy-consistent whole-record value (it depends on the line
//!   spacing, docs/ride-indices.md §1.3); past the limit it is 0.896·(mean Σ b³F/f)^0.1
//!   over the 5-s blocks;
//! - the block series are exact up to [`SERIES_MAX`] blocks (1.4 h of 5-s blocks); past it
//!   each entry is the largest Wz of `blocks_per_entry` consecutive blocks (block max and
//!   mean stay exact), and EN 12299 sections past [`crate::stream_parts::SECTIONS_MAX`] are
//!   merged likewise.
//!
//! Nothing grows per sample: every buffer is allocated in [`RideStream::new`].
//!
//! The FFT weighting method needs the whole record and is not streamed: with it
//! [`RideStream`] keeps every sample and calls [`RideIndices::compute`] at the end (callers
//! bound the record length, see [`FFT_RECORD_MAX`]).

use crate::en12299::NmvResult;
use crate::filter::{check_fs, DigitalFilter};
use crate::indices::{
    iir_max_error_pct, sperling_set, IsoResult, RideConfig, RideIndices, RmsValues, SignalSet,
    SperlingResult, WzSeries,
};
use crate::iso2631::{vibration_total_value, WeightingMethod};
use crate::psd::{WelchConfig, Window};
use crate::series::Thinned;
use crate::sperling::{
    check_band, Direction, SperlingAnalyzer, SperlingIndex, SperlingWz, WZ_CLASSIC_CONSTANT,
};
use crate::stream_parts::{AxisStream, NmvStream};
use crate::weighting::Weighting;
use crate::welch_stream::WelchStream;
use crate::RideError;

/// Samples after settling up to which the whole-record Sperling Wz is the exact FFT of the
/// whole record (2^17: 131 s at 1 kHz, 1 MB per signal kept).
pub const EXACT_RECORD_MAX: usize = 1 << 17;
/// Segment of the streaming Welch PSD behind the whole-record filter-form Wz of records past
/// [`EXACT_RECORD_MAX`] [s]: 16 s, 1/16-Hz lines, so the Hann main lobe (±2 lines) of a
/// component at 0.7 Hz stays inside the 0.5-Hz band edge.
pub const WHOLE_SEGMENT_S: f64 = 16.0;
/// Most entries of a Sperling block series (1024 x 5 s = 85 min).
pub const SERIES_MAX: usize = 1024;
/// Longest record (samples, settling included) the FFT weighting method may be asked for:
/// it keeps every sample (2^22: 70 min at 1 kHz, 32 MB per signal).
pub const FFT_RECORD_MAX: u64 = 1 << 22;

fn field_max(a: SperlingWz, b: SperlingWz) -> SperlingWz {
    SperlingWz {
        ride_quality: a.ride_quality.max(b.ride_quality),
        ride_comfort: a.ride_comfort.max(b.ride_comfort),
        ride_quality_classic: a.ride_quality_classic.max(b.ride_quality_classic),
        ride_comfort_classic: a.ride_comfort_classic.max(b.ride_comfort_classic),
        a_w_rms_quality: a.a_w_rms_quality.max(b.a_w_rms_quality),
        a_w_rms_comfort: a.a_w_rms_comfort.max(b.a_w_rms_comfort),
    }
}

/// Running sums of the block values of one direction.
#[derive(Clone, Copy, Debug, Default)]
struct BlockSums {
    /// Sums of the four Wz forms (for the block means).
    wz: [f64; 4],
    /// Largest of the four Wz forms.
    max: [f64; 4],
    /// Sums of a_w,rms² (quality, comfort) and of the classic sums Σ b³F/f (quality, comfort).
    energy: [f64; 4],
}

fn forms(w: &SperlingWz) -> [f64; 4] {
    [
        w.ride_quality,
        w.ride_comfort,
        w.ride_quality_classic,
        w.ride_comfort_classic,
    ]
}

impl BlockSums {
    fn add(&mut self, w: &SperlingWz) {
        for (i, f) in forms(w).into_iter().enumerate() {
            self.wz[i] += f;
            self.max[i] = self.max[i].max(f);
        }
        let c3 = |wz: f64| (wz / WZ_CLASSIC_CONSTANT).powi(10);
        self.energy[0] += w.a_w_rms_quality.powi(2);
        self.energy[1] += w.a_w_rms_comfort.powi(2);
        self.energy[2] += c3(w.ride_quality_classic);
        self.energy[3] += c3(w.ride_comfort_classic);
    }

    /// Whole-record Wz of a record past [`EXACT_RECORD_MAX`]: the filter form from the
    /// streamed Welch PSD `welch` (direction `dir`), the classic form from the block sums.
    fn whole(
        &self,
        blocks: usize,
        welch: &WelchStream,
        dir: Direction,
        band: [f64; 2],
    ) -> Result<SperlingWz, RideError> {
        let n = blocks.max(1) as f64;
        let e = self.energy.map(|s| s / n);
        let psd = welch.psd()?;
        let rq = psd.sperling(SperlingIndex::RideQuality, dir, band);
        let rc = psd.sperling(SperlingIndex::RideComfort, dir, band);
        // Wz = (2·10⁴ a_w²)^0.15, so a_w = sqrt(Wz^(1/0.15) / 2·10⁴).
        let a_w = |wz: f64| (wz.powf(1.0 / 0.15) / 2.0e4).sqrt();
        Ok(SperlingWz {
            ride_quality: rq,
            ride_comfort: rc,
            ride_quality_classic: WZ_CLASSIC_CONSTANT * e[2].powf(0.1),
            ride_comfort_classic: WZ_CLASSIC_CONSTANT * e[3].powf(0.1),
            a_w_rms_quality: a_w(rq),
            a_w_rms_comfort: a_w(rc),
        })
    }
}

/// Sperling, online: 5-s blocks as they complete, the whole record while it is short.
struct SperlingStream {
    an: SperlingAnalyzer,
    bv: Vec<f64>,
    bl: Vec<f64>,
    series: [Thinned<SperlingWz>; 2],
    sums: [BlockSums; 2],
    blocks: usize,
    /// The record while it is at most [`EXACT_RECORD_MAX`] samples (capacity allocated once).
    whole: Option<[Vec<f64>; 2]>,
    /// Welch PSDs of the record (vertical, lateral), for records past the limit.
    welch: [WelchStream; 2],
}

impl SperlingStream {
    fn push(&mut self, v: f64, l: f64) -> Result<(), RideError> {
        if let Some(w) = self.whole.as_mut() {
            if w[0].len() < EXACT_RECORD_MAX {
                w[0].push(v);
                w[1].push(l);
            } else {
                self.whole = None;
            }
        }
        self.welch[0].push(v);
        self.welch[1].push(l);
        self.bv.push(v);
        self.bl.push(l);
        if self.bv.len() == self.an.len() {
            let r = [
                self.an.analyze(&self.bv, Direction::Vertical)?,
                self.an.analyze(&self.bl, Direction::Lateral)?,
            ];
            for (d, w) in r.iter().enumerate() {
                self.series[d].push(*w, field_max);
                self.sums[d].add(w);
            }
            self.blocks += 1;
            self.bv.clear();
            self.bl.clear();
        }
        Ok(())
    }

    fn series(&self, d: usize, whole: f64, form: usize) -> WzSeries {
        let blocks: Vec<f64> = self.series[d]
            .to_vec()
            .iter()
            .map(|w| forms(w)[form])
            .collect();
        WzSeries {
            whole_record: whole,
            block_max: self.sums[d].max[form],
            block_mean: if self.blocks == 0 {
                0.0
            } else {
                self.sums[d].wz[form] / self.blocks as f64
            },
            blocks,
            blocks_per_entry: self.series[d].per_entry(),
        }
    }
}

/// The ISO weightings of the streamed path.
struct Filters {
    wk: DigitalFilter,
    wb: DigitalFilter,
    wd: DigitalFilter,
    /// EN 12299's Wb when it differs from the ISO one.
    wb_en: Option<DigitalFilter>,
}

/// Longest segment of that Welch PSD [samples]: 2^16 (1 MB per signal), half of
/// [`EXACT_RECORD_MAX`] so a record past the limit always holds a segment; it shortens the
/// segment below [`WHOLE_SEGMENT_S`] only above 4096 Hz.
pub const WHOLE_SEGMENT_MAX: usize = 1 << 16;

/// The streaming Welch PSD of the whole-record filter-form Wz past [`EXACT_RECORD_MAX`].
fn welch(fs: f64) -> Result<WelchStream, RideError> {
    let cfg = WelchConfig {
        segment_s: WHOLE_SEGMENT_S.min(WHOLE_SEGMENT_MAX as f64 / fs),
        overlap: 0.5,
        window: Window::Hann,
    };
    WelchStream::new(fs, &cfg)
}

/// Everything accumulated after settling.
struct Online {
    f: Filters,
    sum2: [f64; 4],
    iso: [AxisStream; 3],
    nmv: NmvStream,
    sp: SperlingStream,
}

/// Ride indices of vertical and lateral carbody accelerations (and optionally displacements)
/// fed sample by sample; see the module documentation for what is exact.
///
/// ```
/// use railcosim_ride::{RideConfig, RideIndices, RideStream, SignalSet};
/// let fs = 1000.0;
/// let v: Vec<f64> = (0..20_000).map(|k| 0.1 * (2.0 * std::f64::consts::PI * k as f64 / fs).sin()).collect();
/// let l = vec![0.0; v.len()];
/// let mut s = RideStream::new(fs, 5.0, &RideConfig::default())?;
/// for k in 0..v.len() {
///     s.push(v[k], l[k], None);
/// }
/// let streamed = s.finish()?;
/// let batch = RideIndices::compute(&SignalSet::new(&v, &l, fs, 5.0), &RideConfig::default())?;
/// assert_eq!(streamed, batch);
/// # Ok::<(), railcosim_ride::RideError>(())
/// ```
pub struct RideStream {
    fs: f64,
    settle_s: f64,
    cfg: RideConfig,
    n0: usize,
    n: usize,
    need: usize,
    has_disp: bool,
    bad: [Option<usize>; 4],
    online: Option<Box<Online>>,
    /// FFT weighting: every sample (vertical, lateral, vertical and lateral displacement).
    kept: Option<[Vec<f64>; 4]>,
}

impl std::fmt::Debug for RideStream {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RideStream")
            .field("fs", &self.fs)
            .field("settle_s", &self.settle_s)
            .field("samples", &self.n)
            .finish()
    }
}

impl RideStream {
    /// A stream at `fs` [Hz] discarding `settle_s` [s], with the settings of `cfg`; the
    /// settings are checked here as [`RideIndices::compute`] checks them.
    pub fn new(fs: f64, settle_s: f64, cfg: &RideConfig) -> Result<Self, RideError> {
        check_fs(fs)?;
        if !(settle_s.is_finite() && settle_s >= 0.0) {
            return Err(RideError::InvalidParameter {
                name: "settling time [s]",
                value: settle_s,
                reason: "must be finite and >= 0",
            });
        }
        check_band(cfg.sperling.band_hz, fs)?;
        if !(cfg.sperling.block_s.is_finite() && cfg.sperling.block_s > 0.0) {
            return Err(RideError::InvalidParameter {
                name: "Sperling block length [s]",
                value: cfg.sperling.block_s,
                reason: "must be finite and > 0",
            });
        }
        let n0 = (settle_s * fs).round() as usize;
        let sp_block = ((cfg.sperling.block_s * fs).round() as usize).max(1);
        let en_block = cfg.en12299.block_len(fs)?;
        let online = match cfg.iso.method {
            WeightingMethod::Fft => None,
            WeightingMethod::Iir => Some(Box::new(Self::online(fs, sp_block, cfg)?)),
        };
        let kept = online.is_none().then(Default::default);
        Ok(Self {
            fs,
            settle_s,
            cfg: cfg.clone(),
            n0,
            n: 0,
            need: n0 + sp_block.max(en_block),
            has_disp: false,
            bad: [None; 4],
            online,
            kept,
        })
    }

    fn online(fs: f64, sp_block: usize, cfg: &RideConfig) -> Result<Online, RideError> {
        let iso = &cfg.iso;
        let d = |w: Weighting| w.digital(fs, iso.discretization);
        let wb_en = Weighting::Wb(cfg.en12299.wb);
        let tau = iso.running_rms_tau_s;
        Ok(Online {
            f: Filters {
                wk: d(Weighting::Wk)?,
                wb: d(Weighting::Wb(iso.wb))?,
                wd: d(Weighting::Wd)?,
                wb_en: (cfg.en12299.wb != iso.wb).then(|| d(wb_en)).transpose()?,
            },
            sum2: [0.0; 4],
            iso: [
                AxisStream::new(fs, tau)?,
                AxisStream::new(fs, tau)?,
                AxisStream::new(fs, tau)?,
            ],
            nmv: NmvStream::new(&cfg.en12299, fs)?,
            sp: SperlingStream {
                an: SperlingAnalyzer::new(sp_block, fs, cfg.sperling.band_hz)?,
                bv: Vec::with_capacity(sp_block),
                bl: Vec::with_capacity(sp_block),
                series: [Thinned::new(SERIES_MAX), Thinned::new(SERIES_MAX)],
                sums: [BlockSums::default(); 2],
                blocks: 0,
                whole: Some([
                    Vec::with_capacity(EXACT_RECORD_MAX),
                    Vec::with_capacity(EXACT_RECORD_MAX),
                ]),
                welch: [welch(fs)?, welch(fs)?],
            },
        })
    }

    /// Samples pushed (settling included).
    pub fn samples(&self) -> usize {
        self.n
    }

    /// One sample: vertical and lateral acceleration [m/s^2], optionally vertical and lateral
    /// displacement [m] (give them on every sample or on none).
    pub fn push(&mut self, vertical: f64, lateral: f64, disp: Option<(f64, f64)>) {
        let (dv, dl) = disp.unwrap_or((0.0, 0.0));
        self.has_disp |= disp.is_some();
        for (i, x) in [vertical, lateral, dv, dl].into_iter().enumerate() {
            if !x.is_finite() && self.bad[i].is_none() {
                self.bad[i] = Some(self.n);
            }
        }
        let post = self.n >= self.n0;
        self.n += 1;
        if let Some(k) = self.kept.as_mut() {
            for (v, x) in k.iter_mut().zip([vertical, lateral, dv, dl]) {
                v.push(x);
            }
            return;
        }
        let Some(o) = self.online.as_mut() else {
            return;
        };
        let z_wk = o.f.wk.process(vertical);
        let z_wb = o.f.wb.process(vertical);
        let y_wd = o.f.wd.process(lateral);
        let z_en = o.f.wb_en.as_mut().map_or(z_wb, |f| f.process(vertical));
        if !post || self.bad.iter().any(Option::is_some) {
            return;
        }
        for (s, x) in o.sum2.iter_mut().zip([vertical, lateral, dv, dl]) {
            *s += x * x;
        }
        o.iso[0].push(z_wk);
        o.iso[1].push(z_wb);
        o.iso[2].push(y_wd);
        o.nmv.push(y_wd, z_en);
        // A block analysis fails only on a length mismatch, which the stream cannot produce.
        let _ = o.sp.push(vertical, lateral);
    }

    fn check(&self) -> Result<(), RideError> {
        let names = [
            "vertical",
            "lateral",
            "vertical displacement",
            "lateral displacement",
        ];
        for (i, name) in names.into_iter().enumerate() {
            if let Some(index) = self.bad[i] {
                return Err(RideError::NonFiniteSample {
                    signal: name,
                    index,
                });
            }
        }
        if self.n < self.need {
            let block = (self.need - self.n0) as f64 / self.fs;
            return Err(RideError::TooFewSamples {
                got: self.n,
                need: self.need,
                reason: format!(
                    "{:.3} s settling plus one {:.3} s block at {} Hz",
                    self.settle_s, block, self.fs
                ),
            });
        }
        Ok(())
    }

    /// The indices of the samples pushed.
    pub fn finish(&self) -> Result<RideIndices, RideError> {
        if let Some(k) = &self.kept {
            let set = SignalSet::new(&k[0], &k[1], self.fs, self.settle_s).with_displacements(
                self.has_disp.then_some(&k[2][..]),
                self.has_disp.then_some(&k[3][..]),
            );
            return RideIndices::compute(&set, &self.cfg);
        }
        self.check()?;
        let o = self.online.as_ref().ok_or(RideError::InvalidParameter {
            name: "ride stream",
            value: 0.0,
            reason: "has no accumulators",
        })?;
        let m = self.n - self.n0;
        let rms = |i: usize| (o.sum2[i] / m as f64).sqrt();
        let rms_values = RmsValues {
            vertical_acc: rms(0),
            lateral_acc: rms(1),
            longitudinal_acc: None,
            vertical_disp: self.has_disp.then(|| rms(2)),
            lateral_disp: self.has_disp.then(|| rms(3)),
        };
        Ok(RideIndices {
            fs_hz: self.fs,
            settle_s: self.n0 as f64 / self.fs,
            samples: m,
            duration_s: m as f64 / self.fs,
            rms: rms_values,
            sperling: self.sperling(&o.sp)?,
            iso2631: self.iso(o),
            en12299: self.nmv(o)?,
            iir_max_error_pct: iir_max_error_pct(
                &self.cfg.iso,
                Weighting::Wb(self.cfg.en12299.wb),
                self.fs,
            )?,
        })
    }

    fn sperling(&self, sp: &SperlingStream) -> Result<SperlingResult, RideError> {
        let band = self.cfg.sperling.band_hz;
        let (v_whole, l_whole) = match &sp.whole {
            Some(w) => {
                let mut an = SperlingAnalyzer::new(w[0].len(), self.fs, band)?;
                (
                    an.analyze(&w[0], Direction::Vertical)?,
                    an.analyze(&w[1], Direction::Lateral)?,
                )
            }
            None => (
                sp.sums[0].whole(sp.blocks, &sp.welch[0], Direction::Vertical, band)?,
                sp.sums[1].whole(sp.blocks, &sp.welch[1], Direction::Lateral, band)?,
            ),
        };
        // The block series and their statistics come from the stream; `sperling_set` only
        // arranges the forms, so it is given no blocks and they are filled in after.
        let set = |classic: bool| {
            let mut s = sperling_set(v_whole, l_whole, &[], &[], classic);
            let f = if classic { 2 } else { 0 };
            for (d, dir) in [&mut s.vertical, &mut s.lateral].into_iter().enumerate() {
                dir.ride_quality = sp.series(d, dir.ride_quality.whole_record, f);
                dir.ride_comfort = sp.series(d, dir.ride_comfort.whole_record, f + 1);
            }
            s
        };
        Ok(SperlingResult {
            band_hz: band,
            block_s: sp.an.len() as f64 / self.fs,
            filter: set(false),
            classic: self.cfg.sperling.classic.then(|| set(true)),
        })
    }

    fn iso(&self, o: &Online) -> IsoResult {
        let iso = &self.cfg.iso;
        let vertical_wk = o.iso[0].result(self.fs, Weighting::Wk);
        let vertical_wb = o.iso[1].result(self.fs, Weighting::Wb(iso.wb));
        let lateral_wd = o.iso[2].result(self.fs, Weighting::Wd);
        IsoResult {
            a_v_comfort: vibration_total_value(
                [1.0; 3],
                [0.0, lateral_wd.a_w_rms, vertical_wk.a_w_rms],
            ),
            a_v_rail: vibration_total_value(
                [1.0; 3],
                [0.0, lateral_wd.a_w_rms, vertical_wb.a_w_rms],
            ),
            vertical_wk,
            vertical_wb,
            lateral_wd,
            longitudinal_wd: None,
        }
    }

    fn nmv(&self, o: &Online) -> Result<NmvResult, RideError> {
        o.nmv.result()
    }
}
