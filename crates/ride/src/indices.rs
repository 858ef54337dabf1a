//! Top-level ride-index computation over a whole record.

use serde::{Deserialize, Serialize};

use crate::en12299::{n_mv_of_blocks, En12299Config, NmvResult};
use crate::filter::{check_fs, max_relative_error};
use crate::iso2631::{vibration_total_value, AxisVibration, IsoConfig, WeightingMethod};
use crate::sperling::{check_band, Direction, SperlingAnalyzer, SperlingConfig, SperlingWz};
use crate::stats::rms;
use crate::weighted::Weighted;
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
    /// Wz of every complete block, in time order; for very long streamed records (more than
    /// [`crate::stream::SERIES_MAX`] blocks) each entry is the largest Wz of
    /// `blocks_per_entry` consecutive blocks.
    pub blocks: Vec<f64>,
    /// Blocks behind each entry of `blocks` (1 unless a streamed record was thinned).
    #[serde(default = "one")]
    pub blocks_per_entry: usize,
}

fn one() -> usize {
    1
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
            blocks_per_entry: 1,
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

pub(crate) fn sperling_set(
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

/// Sperling over `v` and `l` \[m/s²\] (settling dropped) at `fs` \[Hz\]: exact B(f) on the FFT
/// lines of every block of `sp_block` samples and of the whole record, the two directions at
/// once (rayon), sharing the FFT plans.
fn sperling_result(
    v: &[f64],
    l: &[f64],
    fs: f64,
    sp_block: usize,
    cfg: &SperlingConfig,
) -> Result<SperlingResult, RideError> {
    let band = cfg.band_hz;
    let block_an = SperlingAnalyzer::new(sp_block, fs, band)?;
    let whole_an = if v.len() == sp_block {
        None
    } else {
        Some(SperlingAnalyzer::new(v.len(), fs, band)?)
    };
    // One pair of analyzers for both directions, one after the other: a copy of the
    // whole-record one for a second thread (its three record-long buffers) cost more page
    // faults and copying than it saved, the weightings running beside it.
    let (mut block_an, mut whole_an) = (block_an, whole_an);
    let mut direction = |x: &[f64], dir: Direction| {
        let blocks = x
            .chunks_exact(sp_block)
            .map(|b| block_an.analyze(b, dir))
            .collect::<Result<Vec<_>, _>>()?;
        let whole = match &mut whole_an {
            Some(an) => an.analyze(x, dir)?,
            None => blocks[0],
        };
        Ok::<_, RideError>((whole, blocks))
    };
    let (v_whole, v_blocks) = direction(v, Direction::Vertical)?;
    let (l_whole, l_blocks) = direction(l, Direction::Lateral)?;
    Ok(SperlingResult {
        band_hz: band,
        block_s: sp_block as f64 / fs,
        filter: sperling_set(v_whole, l_whole, &v_blocks, &l_blocks, false),
        classic: cfg
            .classic
            .then(|| sperling_set(v_whole, l_whole, &v_blocks, &l_blocks, true)),
    })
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

        // Sperling and the weightings are independent: both at once (rayon, one task each).
        let (sperling, weighted) = rayon::join(
            || sperling_result(v, l, fs, sp_block, &cfg.sperling),
            || Weighted::compute(signals, cfg, n0, en_block),
        );
        let (sperling, weighted) = (sperling?, weighted?);

        // ISO 2631 quantities: the filters ran from sample 0, settling dropped.
        let iso = &cfg.iso;
        let Weighted {
            z_wk: vertical_wk,
            z_wb: vertical_wb,
            y_wd: lateral_wd,
            x_wd: longitudinal_wd,
            en_z,
            en_y,
            en_x,
        } = weighted;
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

        // EN 12299 N_MV (its Wb is the ISO one unless configured otherwise).
        let wb_en = Weighting::Wb(cfg.en12299.wb);
        let en12299 = n_mv_of_blocks(en_x.as_deref(), &en_y, &en_z, m, en_block, &cfg.en12299)?;

        let iir_max_error_pct = iir_max_error_pct(iso, wb_en, fs)?;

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

/// Largest |H_digital/H_analog − 1| over [`IIR_ERROR_BAND_HZ`] of the IIR weightings used \[%\]
/// (Wk, Wd, the ISO Wb and the EN 12299 Wb); `None` with the FFT method.
pub(crate) fn iir_max_error_pct(
    iso: &IsoConfig,
    wb_en: Weighting,
    fs: f64,
) -> Result<Option<f64>, RideError> {
    if iso.method == WeightingMethod::Fft {
        return Ok(None);
    }
    let hi = IIR_ERROR_BAND_HZ[1].min(0.45 * fs);
    let mut worst: f64 = 0.0;
    for w in [Weighting::Wk, Weighting::Wd, Weighting::Wb(iso.wb), wb_en] {
        let d = w.digital(fs, iso.discretization)?;
        worst = worst.max(max_relative_error(
            &w.analog(),
            &d,
            IIR_ERROR_BAND_HZ[0],
            hi,
            200,
        ));
    }
    Ok(Some(100.0 * worst))
}
