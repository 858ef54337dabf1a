//! The online accumulators behind [`crate::stream::RideStream`]: one ISO 2631-1 weighted axis
//! and the EN 12299 5-s blocks. Each reproduces its batch counterpart
//! ([`AxisVibration::from_weighted`], [`crate::en12299::n_mv`]) with the same floating-point
//! operations in the same order, so the results are bit-identical.

use crate::en12299::{n_mv_from_percentiles, En12299Config, NmvResult, NmvSection};
use crate::iso2631::AxisVibration;
use crate::series::Thinned;
use crate::stats::percentile;
use crate::weighting::Weighting;
use crate::RideError;

/// Most EN 12299 sections kept in [`NmvResult::sections`] (2048 x 5 min, about a week);
/// beyond, neighbouring sections are merged into the worse of the two.
pub const SECTIONS_MAX: usize = 2048;

/// One weighted axis: rms, 1-s running rms maximum (MTVV), VDV and peak, online.
#[derive(Clone, Debug)]
pub(crate) struct AxisStream {
    w: usize,
    n: usize,
    sum2: f64,
    sum4: f64,
    peak: f64,
    /// Prefix sums of squares at indices n-w..=n, at `index % (w + 1)`.
    prefix: Vec<f64>,
    run_max: f64,
}

impl AxisStream {
    /// Running rms over `tau_s` [s] at `fs` [Hz] (validated as [`crate::iso2631::running_rms`]).
    pub(crate) fn new(fs: f64, tau_s: f64) -> Result<Self, RideError> {
        crate::iso2631::running_rms(&[], fs, tau_s)?;
        let w = ((tau_s * fs).round() as usize).max(1);
        Ok(Self {
            w,
            n: 0,
            sum2: 0.0,
            sum4: 0.0,
            peak: 0.0,
            prefix: vec![0.0; w + 1],
            run_max: 0.0,
        })
    }

    /// One weighted sample [m/s^2].
    #[inline]
    pub(crate) fn push(&mut self, v: f64) {
        self.sum2 += v * v;
        self.sum4 += v.powi(4);
        self.peak = self.peak.max(v.abs());
        self.n += 1;
        let len = self.w + 1;
        self.prefix[self.n % len] = self.sum2;
        if self.n >= self.w {
            let old = self.prefix[(self.n - self.w) % len];
            let r = ((self.sum2 - old).max(0.0) / self.w as f64).sqrt();
            self.run_max = self.run_max.max(r);
        }
    }

    /// The ISO 2631-1 quantities of the samples pushed.
    pub(crate) fn result(&self, fs: f64, weighting: Weighting) -> AxisVibration {
        let rms = if self.n == 0 {
            0.0
        } else {
            (self.sum2 / self.n as f64).sqrt()
        };
        let cf = if rms > 0.0 { self.peak / rms } else { 0.0 };
        AxisVibration {
            weighting,
            a_w_rms: rms,
            mtvv: if self.n < self.w { rms } else { self.run_max },
            vdv: (self.sum4 / fs).powf(0.25),
            peak: self.peak,
            crest_factor: cf,
            basic_method_adequate: cf <= 9.0,
        }
    }
}

/// EN 12299 N_MV from 5-s block rms values of the Wd-weighted lateral and Wb-weighted
/// vertical accelerations; keeps only the current section's block values.
#[derive(Clone, Debug)]
pub(crate) struct NmvStream {
    cfg: En12299Config,
    bl: usize,
    n: usize,
    in_block: usize,
    sum_y: f64,
    sum_z: f64,
    sec_y: Vec<f64>,
    sec_z: Vec<f64>,
    /// Sorting space of the percentiles, allocated once (a section closes inside `push`).
    scratch: Vec<f64>,
    blocks: usize,
    full: usize,
    sections: Thinned<NmvSection>,
}

fn worse(a: NmvSection, b: NmvSection) -> NmvSection {
    if b.n_mv > a.n_mv {
        b
    } else {
        a
    }
}

/// The section of the block rms values `y`, `z` [m/s^2]; `scratch` (capacity >= the
/// section's blocks) is the sorting space, so nothing is allocated.
fn section(cfg: &En12299Config, y: &[f64], z: &[f64], scratch: &mut Vec<f64>) -> NmvSection {
    let mut p95 = |v: &[f64]| {
        scratch.clear();
        scratch.extend_from_slice(v);
        percentile(scratch, cfg.percentile, cfg.estimator).unwrap_or(0.0)
    };
    let (ay, az) = (p95(y), p95(z));
    NmvSection {
        n_mv: n_mv_from_percentiles(0.0, ay, az),
        blocks: z.len(),
        a_x_p95: 0.0,
        a_y_p95: ay,
        a_z_p95: az,
    }
}

impl NmvStream {
    pub(crate) fn new(cfg: &En12299Config, fs: f64) -> Result<Self, RideError> {
        let bl = cfg.block_len(fs)?;
        Ok(Self {
            bl,
            n: 0,
            in_block: 0,
            sum_y: 0.0,
            sum_z: 0.0,
            sec_y: Vec::with_capacity(cfg.blocks_per_section),
            sec_z: Vec::with_capacity(cfg.blocks_per_section),
            scratch: Vec::with_capacity(cfg.blocks_per_section),
            blocks: 0,
            full: 0,
            sections: Thinned::new(SECTIONS_MAX),
            cfg: cfg.clone(),
        })
    }

    /// One sample of Wd-weighted y and Wb-weighted z [m/s^2].
    #[inline]
    pub(crate) fn push(&mut self, y_wd: f64, z_wb: f64) {
        self.n += 1;
        self.sum_y += y_wd * y_wd;
        self.sum_z += z_wb * z_wb;
        self.in_block += 1;
        if self.in_block < self.bl {
            return;
        }
        self.sec_y.push((self.sum_y / self.bl as f64).sqrt());
        self.sec_z.push((self.sum_z / self.bl as f64).sqrt());
        (self.sum_y, self.sum_z, self.in_block) = (0.0, 0.0, 0);
        self.blocks += 1;
        if self.sec_z.len() == self.cfg.blocks_per_section {
            let s = section(&self.cfg, &self.sec_y, &self.sec_z, &mut self.scratch);
            self.sections.push(s, worse);
            self.full += 1;
            self.sec_y.clear();
            self.sec_z.clear();
        }
    }

    /// N_MV: full sections only when there is one, else all blocks as one partial section.
    pub(crate) fn result(&self) -> Result<NmvResult, RideError> {
        if self.blocks == 0 {
            return Err(RideError::TooFewSamples {
                got: self.n,
                need: self.bl,
                reason: "EN 12299 N_MV needs at least one 5-s block".into(),
            });
        }
        let sections = if self.full > 0 {
            self.sections.to_vec()
        } else {
            let mut scratch = Vec::with_capacity(self.sec_z.len());
            vec![section(&self.cfg, &self.sec_y, &self.sec_z, &mut scratch)]
        };
        Ok(NmvResult {
            n_mv: sections.iter().map(|s| s.n_mv).fold(0.0, f64::max),
            wb: self.cfg.wb,
            has_x: false,
            blocks: self.blocks,
            full_section: self.full > 0,
            sections,
        })
    }
}
