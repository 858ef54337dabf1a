//! EN 12299 mean comfort, standard (simplified) method N_MV (docs/ride-indices.md §2.4; UIC 513):
//!
//! N_MV = 6 · √((a_XP95^Wd)² + (a_YP95^Wd)² + (a_ZP95^Wb)²)   \[a in m/s²\]
//!
//! Floor accelerations are weighted with Wd on x and y and Wb on z, cut into consecutive 5-s
//! blocks, the rms of every block is taken, and the 95th percentile of the block rms values of a
//! 5-min section (60 blocks) enters the formula per axis. The formula is coded identically in
//! ifs-rwth-aachen/PyRidy `calc_comfort_en12999` (non-overlapping 5-s windows, numpy linear
//! percentile).

use serde::{Deserialize, Serialize};

use crate::stats::{percentile, rms, PercentileMethod};
use crate::weighting::WbVariant;
use crate::RideError;

/// The factor 6 of the N_MV formula (EN 12299 / UIC 513, docs/ride-indices.md §2.4).
pub const N_MV_FACTOR: f64 = 6.0;

/// EN 12299 settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct En12299Config {
    /// Wb parameter set for z. Default: the set coded as EN 12299 by comfpy/pyridy, the only
    /// public EN 12299 implementations (docs/ride-indices.md §2.1; not checked against the EN text).
    pub wb: WbVariant,
    /// Block length \[s\]; 5 s.
    pub block_s: f64,
    /// Blocks per evaluation section; 60 (5 min).
    pub blocks_per_section: usize,
    /// Percentile \[%\]; 95.
    pub percentile: f64,
    /// Percentile estimator; default linear interpolation (numpy/pyridy).
    pub estimator: PercentileMethod,
}

impl Default for En12299Config {
    fn default() -> Self {
        En12299Config {
            wb: WbVariant::En12299AsCodedByComfpy,
            block_s: 5.0,
            blocks_per_section: 60,
            percentile: 95.0,
            estimator: PercentileMethod::Linear,
        }
    }
}

impl En12299Config {
    /// Block length in samples at `fs` \[Hz\].
    pub fn block_len(&self, fs: f64) -> Result<usize, RideError> {
        crate::filter::check_fs(fs)?;
        if !(self.block_s.is_finite() && self.block_s > 0.0) {
            return Err(RideError::InvalidParameter {
                name: "EN 12299 block length [s]",
                value: self.block_s,
                reason: "must be finite and > 0",
            });
        }
        if self.blocks_per_section == 0 {
            return Err(RideError::InvalidParameter {
                name: "EN 12299 blocks per section",
                value: 0.0,
                reason: "must be >= 1",
            });
        }
        if !(0.0..=100.0).contains(&self.percentile) {
            return Err(RideError::InvalidParameter {
                name: "EN 12299 percentile [%]",
                value: self.percentile,
                reason: "must lie in 0..=100",
            });
        }
        Ok(((self.block_s * fs).round() as usize).max(1))
    }
}

/// N_MV from the three 95th-percentile weighted rms values \[m/s²\].
pub fn n_mv_from_percentiles(a_x: f64, a_y: f64, a_z: f64) -> f64 {
    N_MV_FACTOR * (a_x * a_x + a_y * a_y + a_z * a_z).sqrt()
}

/// Rms of every complete block of `block_len` samples (a trailing partial block is dropped).
pub fn block_rms(weighted: &[f64], block_len: usize) -> Vec<f64> {
    if block_len == 0 {
        return Vec::new();
    }
    weighted.chunks_exact(block_len).map(rms).collect()
}

/// N_MV of one section.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct NmvSection {
    /// Mean comfort N_MV \[-\].
    pub n_mv: f64,
    /// Blocks in the section.
    pub blocks: usize,
    /// P95 of Wd-weighted x block rms \[m/s²\] (0 when no longitudinal signal is given).
    pub a_x_p95: f64,
    /// P95 of Wd-weighted y block rms \[m/s²\].
    pub a_y_p95: f64,
    /// P95 of Wb-weighted z block rms \[m/s²\].
    pub a_z_p95: f64,
}

/// N_MV of a record.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NmvResult {
    /// Headline N_MV: the largest (worst) section value \[-\].
    pub n_mv: f64,
    /// Wb parameter set used on z.
    pub wb: WbVariant,
    /// `true` if a longitudinal (x) signal entered the formula.
    pub has_x: bool,
    /// Complete 5-s blocks in the record.
    pub blocks: usize,
    /// `true` if the headline comes from at least one full section (60 blocks); `false` if the
    /// record is shorter and all its blocks were used as one partial section.
    pub full_section: bool,
    /// Every evaluated section. Full sections only when there is at least one; blocks after the
    /// last full section are not used.
    pub sections: Vec<NmvSection>,
}

/// N_MV from already weighted signals: `x_wd` (optional) and `y_wd` Wd-weighted, `z_wb`
/// Wb-weighted, all \[m/s²\], equal length, sampled at `fs` \[Hz\], settling already removed.
pub fn n_mv(
    x_wd: Option<&[f64]>,
    y_wd: &[f64],
    z_wb: &[f64],
    fs: f64,
    cfg: &En12299Config,
) -> Result<NmvResult, RideError> {
    let bl = cfg.block_len(fs)?;
    let n = z_wb.len();
    if y_wd.len() != n {
        return Err(RideError::LengthMismatch {
            signal: "lateral (Wd)",
            len: y_wd.len(),
            expected: n,
        });
    }
    if let Some(x) = x_wd {
        if x.len() != n {
            return Err(RideError::LengthMismatch {
                signal: "longitudinal (Wd)",
                len: x.len(),
                expected: n,
            });
        }
    }
    let (bz, by) = (block_rms(z_wb, bl), block_rms(y_wd, bl));
    let bx = x_wd.map(|x| block_rms(x, bl));
    n_mv_of_blocks(bx.as_deref(), &by, &bz, n, bl, cfg)
}

/// N_MV from the block rms \[m/s²\] of the weighted signals ([`block_rms`] of blocks of
/// `block_len` = [`En12299Config::block_len`] samples): `bx` (optional) and `by` Wd, `bz`
/// Wb, of one count; `samples` is the records' length, for the error when there is no block.
pub(crate) fn n_mv_of_blocks(
    bx: Option<&[f64]>,
    by: &[f64],
    bz: &[f64],
    samples: usize,
    block_len: usize,
    cfg: &En12299Config,
) -> Result<NmvResult, RideError> {
    let blocks = bz.len();
    if blocks == 0 {
        return Err(RideError::TooFewSamples {
            got: samples,
            need: block_len,
            reason: "EN 12299 N_MV needs at least one 5-s block".into(),
        });
    }
    let per = cfg.blocks_per_section;
    let full = blocks / per;
    let ranges: Vec<(usize, usize)> = if full > 0 {
        (0..full).map(|s| (s * per, (s + 1) * per)).collect()
    } else {
        vec![(0, blocks)]
    };
    let p95 = |v: &[f64]| {
        let mut v = v.to_vec();
        percentile(&mut v, cfg.percentile, cfg.estimator).unwrap_or(0.0)
    };
    let sections: Vec<NmvSection> = ranges
        .iter()
        .map(|&(a, b)| {
            let ax = bx.map_or(0.0, |bx| p95(&bx[a..b]));
            let ay = p95(&by[a..b]);
            let az = p95(&bz[a..b]);
            NmvSection {
                n_mv: n_mv_from_percentiles(ax, ay, az),
                blocks: b - a,
                a_x_p95: ax,
                a_y_p95: ay,
                a_z_p95: az,
            }
        })
        .collect();
    Ok(NmvResult {
        n_mv: sections.iter().map(|s| s.n_mv).fold(0.0, f64::max),
        wb: cfg.wb,
        has_x: bx.is_some(),
        blocks,
        full_section: full > 0,
        sections,
    })
}
