//! Top-level ride-index computation over a whole record.

use serde::{Deserialize, Serialize};

use crate::en12299::{n_mv, En12299Config, NmvResult};
use crate::filter::{check_fs, max_relative_error};
use crate::iso2631::{
    apply_weighting, vibration_total_value, AxisVibration, IsoConfig, WeightingMethod,
};
use crate::sperling::{check_band, Direction, SperlingAnalyzer, SperlingConfig, SperlingWz};
use crate::stats::rms;
use crate::weighting::Weighting;
use crate::RideError;

/// Frequency range over which the IIR warping error is stated \[Hz\] (docs/ride-indices.md §2.2: aim < 1 % up to
/// 30 Hz).
pub const IIR_ERROR_BAND_HZ: [f64; 2] = [0.5, 30.0];

/// A uniformly sampled set of carbody signals.
#[derive(Clone, Copy, Debug)]
pub struct SignalSet<'a> {
    /// Vertical acceleration \[m/s²\] (dynamic part, gravity removed).
    pub vertical: &'a [f64],
    /// Lateral acceleration \[m/s²\].
    pub lateral: &'a [f64],
    /// Optional longitudinal acceleration \[m/s²\].
    pub longitudinal: Option<&'a [f64]>,
    /// Optional vertical displacement \[m\] (for the rms displacement only).
    pub vertical_displacement: Option<&'a [f64]>,
    /// Optional lateral displacement \[m\].
    pub lateral_displacement: Option<&'a [f64]>,
    /// Sample rate \[Hz\].
    pub fs: f64,
    /// Leading time discarded from every index \[s\]; the weighting filters still run over it, so
    /// their start-up transient is gone (docs/ride-indices.md §2.5 suggests ≥ 5 s).
    pub settle_s: f64,
}

impl<'a> SignalSet<'a> {
    /// Vertical and lateral accelerations \[m/s²\] at `fs` \[Hz\], discarding `settle_s` \[s\].
    pub fn new(vertical: &'a [f64], lateral: &'a [f64], fs: f64, settle_s: f64) -> Self {
        SignalSet {
            vertical,
            lateral,
            longitudinal: None,
            vertical_displacement: None,
            lateral_displacement: None,
            fs,
            settle_s,
        }
    }

    /// Add a longitudinal acceleration \[m/s²\].
    pub fn with_longitudinal(mut self, x: &'a [f64]) -> Self {
        self.longitudinal = Some(x);
        self
    }

    /// Add displacements \[m\] for the rms displacement.
    pub fn with_displacements(
        mut self,
        vertical: Option<&'a [f64]>,
        lateral: Option<&'a [f64]>,
    ) -> Self {
        self.vertical_displacement = vertical;
        self.lateral_displacement = lateral;
        self
    }

    fn validate(&self) -> Result<usize, RideError> {
        check_fs(self.fs)?;
        if !(self.settle_s.is_finite() && self.settle_s >= 0.0) {
            return Err(RideError::InvalidParameter {
                name: "settling time [s]",
                value: self.settle_s,
                reason: "must be finite and >= 0",
            });
        }
        let n = self.vertical.len();
        let all: [(&'static str, Option<&[f64]>); 5] = [
            ("vertical", Some(self.vertical)),
            ("lateral", Some(self.lateral)),
            ("longitudinal", self.longitudinal),
            ("vertical displacement", self.vertical_displacement),
            ("lateral displacement", self.lateral_displacement),
        ];
        for (name, sig) in all {
            let Some(sig) = sig else { continue };
            if sig.len() != n {
                return Err(RideError::LengthMismatch {
                    signal: name,
                    len: sig.len(),
                    expected: n,
                });
            }
            if let Some(i) = sig.iter().position(|v| !v.is_finite()) {
                return Err(RideError::NonFiniteSample {
                    signal: name,
                    index: i,
                });
            }
        }
        Ok(n)
    }
}

/// Every setting of the ride-index computation.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RideConfig {
    /// Sperling settings.
    pub sperling: SperlingConfig,
    /// ISO 2631-1 settings.
    pub iso: IsoConfig,
    /// EN 12299 settings.
    pub en12299: En12299Config,
}

/// rms values of the raw signals after settling.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RmsValues {
    /// Vertical acceleration rms \[m/s²\].
    pub vertical_acc: f64,
    /// Lateral acceleration rms \[m/s²\].
    pub lateral_acc: f64,
    /// Longitudinal acceleration rms \[m/s²\].
    pub longitudinal_acc: Option<f64>,
    /// Vertical displacement rms \[m\].
    pub vertical_disp: Option<f64>,
    /// Lateral displacement rms \[m\].
    pub lateral_disp: Option<f64>,
}

/// Wz over the whole record and per block.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WzSeries {
    /// Wz of the whole analysed record.
    pub whole_record: f64,
    /// Largest block Wz.
    pub block_max: f64,
    /// Mean of the block Wz.
    pub block_mean: f64,
    /// Wz of every complete block, in time order.
    pub blocks: Vec<f64>,
}

impl WzSeries {
    fn new(whole_record: f64, blocks: Vec<f64>) -> Self {
        let block_max = blocks.iter().copied().fold(0.0, f64::max);
        let block_mean = crate::stats::mean(&blocks);
        WzSeries {
            whole_record,
            block_max,
            block_mean,
            blocks,
        }
    }
}

/// Ride quality and ride comfort of one direction.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SperlingDirection {
    /// Ride quality Wz (RQ).
    pub ride_quality: WzSeries,
    /// Ride comfort Wz (RC).
    pub ride_comfort: WzSeries,
}

/// Sperling results of one form, per direction (never combined).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SperlingSet {
    /// Vertical.
    pub vertical: SperlingDirection,
    /// Lateral.
    pub lateral: SperlingDirection,
}

/// Sperling results.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SperlingResult {
    /// Band used \[Hz\].
    pub band_hz: [f64; 2],
    /// Block length \[s\].
    pub block_s: f64,
    /// Filter (energy, rms) form, spec eq. (3).
    pub filter: SperlingSet,
    /// Classic spectral-sum form, spec eqs. (1)+(2), if requested; depends on the resolution
    /// (the whole-record value uses the whole-record resolution, the blocks the block resolution).
    pub classic: Option<SperlingSet>,
}

/// ISO 2631-1 / 2631-4 results.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct IsoResult {
    /// Vertical, Wk (ISO 2631-1 general).
    pub vertical_wk: AxisVibration,
    /// Vertical, Wb (ISO 2631-4 rail), variant per [`IsoConfig::wb`].
    pub vertical_wb: AxisVibration,
    /// Lateral, Wd.
    pub lateral_wd: AxisVibration,
    /// Longitudinal, Wd.
    pub longitudinal_wd: Option<AxisVibration>,
    /// Comfort vibration total value √(a_wx² + a_wy² + a_wz²), Wd/Wd/Wk, k = 1 \[m/s²\].
    pub a_v_comfort: f64,
    /// The same with Wb on z (ISO 2631-4) \[m/s²\].
    pub a_v_rail: f64,
}

/// Every ride index of one record.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RideIndices {
    /// Sample rate \[Hz\].
    pub fs_hz: f64,
    /// Settling time discarded \[s\].
    pub settle_s: f64,
    /// Samples analysed (after settling).
    pub samples: usize,
    /// Duration analysed \[s\].
    pub duration_s: f64,
    /// rms of the raw signals.
    pub rms: RmsValues,
    /// Sperling indices.
    pub sperling: SperlingResult,
    /// ISO 2631 weighted quantities.
    pub iso2631: IsoResult,
    /// EN 12299 mean comfort, standard method.
    pub en12299: NmvResult,
    /// Largest |H_digital/H_analog − 1| of the IIR weightings used, over 0.5–30 Hz \[%\]; `None`
    /// with the FFT method (exact).
    pub iir_max_error_pct: Option<f64>,
}

fn sperling_set(
    v_whole: SperlingWz,
    l_whole: SperlingWz,
    v_blocks: &[SperlingWz],
    l_blocks: &[SperlingWz],
    classic: bool,
) -> SperlingSet {
    let pick = |w: &SperlingWz, q: bool| match (classic, q) {
        (false, true) => w.ride_quality,
        (false, false) => w.ride_comfort,
        (true, true) => w.ride_quality_classic,
        (true, false) => w.ride_comfort_classic,
    };
    let dir = |whole: &SperlingWz, blocks: &[SperlingWz]| SperlingDirection {
        ride_quality: WzSeries::new(
            pick(whole, true),
            blocks.iter().map(|b| pick(b, true)).collect(),
        ),
        ride_comfort: WzSeries::new(
            pick(whole, false),
            blocks.iter().map(|b| pick(b, false)).collect(),
        ),
    };
    SperlingSet {
        vertical: dir(&v_whole, v_blocks),
        lateral: dir(&l_whole, l_blocks),
    }
}

impl RideIndices {
    /// Compute every index of `signals` with `cfg`.
    ///
    /// Weighting filters run over the whole record from rest; every index uses only the samples
    /// after `signals.settle_s`. Sperling uses non-overlapping blocks of `cfg.sperling.block_s`
    /// from the end of settling (a trailing partial block is dropped from the block series but is
    /// part of the whole-record value).
    pub fn compute(signals: &SignalSet<'_>, cfg: &RideConfig) -> Result<Self, RideError> {
        let n = signals.validate()?;
        let fs = signals.fs;
        check_band(cfg.sperling.band_hz, fs)?;
        if !(cfg.sperling.block_s.is_finite() && cfg.sperling.block_s > 0.0) {
            return Err(RideError::InvalidParameter {
                name: "Sperling block length [s]",
                value: cfg.sperling.block_s,
                reason: "must be finite and > 0",
            });
        }
        let n0 = (signals.settle_s * fs).round() as usize;
        let sp_block = ((cfg.sperling.block_s * fs).round() as usize).max(1);
        let en_block = cfg.en12299.block_len(fs)?;
        let need = n0 + sp_block.max(en_block);
        if n < need {
            return Err(RideError::TooFewSamples {
                got: n,
                need,
                reason: format!(
                    "{:.3} s settling plus one {:.3} s block at {} Hz",
                    signals.settle_s,
                    (sp_block.max(en_block)) as f64 / fs,
                    fs
                ),
            });
        }
        let post = |x: &[f64]| -> Vec<f64> { x[n0..].to_vec() };
        let v = &signals.vertical[n0..];
        let l = &signals.lateral[n0..];
        let m = n - n0;

        let rms_values = RmsValues {
            vertical_acc: rms(v),
            lateral_acc: rms(l),
            longitudinal_acc: signals.longitudinal.map(|x| rms(&x[n0..])),
            vertical_disp: signals.vertical_displacement.map(|x| rms(&x[n0..])),
            lateral_disp: signals.lateral_displacement.map(|x| rms(&x[n0..])),
        };

        // Sperling: exact B(f) on the FFT lines of each block and of the whole record.
        let band = cfg.sperling.band_hz;
        let mut block_an = SperlingAnalyzer::new(sp_block, fs, band)?;
        let mut v_blocks = Vec::with_capacity(m / sp_block);
        let mut l_blocks = Vec::with_capacity(m / sp_block);
        for (bv, bl) in v.chunks_exact(sp_block).zip(l.chunks_exact(sp_block)) {
            v_blocks.push(block_an.analyze(bv, Direction::Vertical)?);
            l_blocks.push(block_an.analyze(bl, Direction::Lateral)?);
        }
        let (v_whole, l_whole) = if m == sp_block {
            (v_blocks[0], l_blocks[0])
        } else {
            let mut whole = SperlingAnalyzer::new(m, fs, band)?;
            (
                whole.analyze(v, Direction::Vertical)?,
                whole.analyze(l, Direction::Lateral)?,
            )
        };
        let sperling = SperlingResult {
            band_hz: band,
            block_s: sp_block as f64 / fs,
            filter: sperling_set(v_whole, l_whole, &v_blocks, &l_blocks, false),
            classic: cfg
                .sperling
                .classic
                .then(|| sperling_set(v_whole, l_whole, &v_blocks, &l_blocks, true)),
        };

        // ISO 2631 weighted signals (filters run from sample 0, settling then dropped).
        let iso = &cfg.iso;
        let weigh = |x: &[f64], w: Weighting| -> Result<Vec<f64>, RideError> {
            let y = apply_weighting(x, fs, w, iso.method, iso.discretization)?;
            Ok(post(&y))
        };
        let wb_iso = Weighting::Wb(iso.wb);
        let wb_en = Weighting::Wb(cfg.en12299.wb);
        let z_wk = weigh(signals.vertical, Weighting::Wk)?;
        let z_wb = weigh(signals.vertical, wb_iso)?;
        let y_wd = weigh(signals.lateral, Weighting::Wd)?;
        let x_wd = match signals.longitudinal {
            Some(x) => Some(weigh(x, Weighting::Wd)?),
            None => None,
        };
        let tau = iso.running_rms_tau_s;
        let vertical_wk = AxisVibration::from_weighted(&z_wk, fs, tau, Weighting::Wk)?;
        let vertical_wb = AxisVibration::from_weighted(&z_wb, fs, tau, wb_iso)?;
        let lateral_wd = AxisVibration::from_weighted(&y_wd, fs, tau, Weighting::Wd)?;
        let longitudinal_wd = match &x_wd {
            Some(x) => Some(AxisVibration::from_weighted(x, fs, tau, Weighting::Wd)?),
            None => None,
        };
        let ax = longitudinal_wd.as_ref().map_or(0.0, |a| a.a_w_rms);
        let iso2631 = IsoResult {
            a_v_comfort: vibration_total_value(
                [1.0; 3],
                [ax, lateral_wd.a_w_rms, vertical_wk.a_w_rms],
            ),
            a_v_rail: vibration_total_value(
                [1.0; 3],
                [ax, lateral_wd.a_w_rms, vertical_wb.a_w_rms],
            ),
            vertical_wk,
            vertical_wb,
            lateral_wd,
            longitudinal_wd,
        };

        // EN 12299 N_MV.
        let z_en = if wb_en == wb_iso {
            z_wb
        } else {
            weigh(signals.vertical, wb_en)?
        };
        let en12299 = n_mv(x_wd.as_deref(), &y_wd, &z_en, fs, &cfg.en12299)?;

        let iir_max_error_pct = match iso.method {
            WeightingMethod::Fft => None,
            WeightingMethod::Iir => {
                let hi = IIR_ERROR_BAND_HZ[1].min(0.45 * fs);
                let mut worst: f64 = 0.0;
                for w in [Weighting::Wk, Weighting::Wd, wb_iso, wb_en] {
                    let d = w.digital(fs, iso.discretization)?;
                    worst = worst.max(max_relative_error(
                        &w.analog(),
                        &d,
                        IIR_ERROR_BAND_HZ[0],
                        hi,
                        200,
                    ));
                }
                Some(100.0 * worst)
            }
        };

        Ok(RideIndices {
            fs_hz: fs,
            settle_s: n0 as f64 / fs,
            samples: m,
            duration_s: m as f64 / fs,
            rms: rms_values,
            sperling,
            iso2631,
            en12299,
            iir_max_error_pct,
        })
    }
}
