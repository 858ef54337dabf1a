//! [`Weighted`]: the ISO 2631 quantities and EN 12299 block rms of the frequency-weighted
//! signals.

use crate::en12299::block_rms;
use crate::filter::FftWeigher;
use crate::indices::{RideConfig, SignalSet};
use crate::iso2631::{apply_weighting, AxisVibration, WeightingMethod};
use crate::weighting::Weighting;
use crate::RideError;

/// What the indices take of the weighted signals \[m/s²\] (filters from rest at sample 0,
/// the settling time then dropped), each signal weighted once and reduced at once, the
/// vertical ones and the horizontal ones at once (rayon). No weighted record is kept: on the
/// FFT path each is reduced in its workspace's one output buffer, which the next weighting
/// overwrites.
pub(crate) struct Weighted {
    /// Vertical, Wk (ISO 2631-1).
    pub z_wk: AxisVibration,
    /// Vertical, the ISO 2631-4 Wb ([`crate::IsoConfig::wb`]).
    pub z_wb: AxisVibration,
    /// Lateral, Wd.
    pub y_wd: AxisVibration,
    /// Longitudinal, Wd, if given.
    pub x_wd: Option<AxisVibration>,
    /// EN 12299 block rms \[m/s²\] of z with the EN 12299 Wb (the ISO one's signal when the
    /// two sets agree).
    pub en_z: Vec<f64>,
    /// EN 12299 block rms \[m/s²\] of y, Wd.
    pub en_y: Vec<f64>,
    /// EN 12299 block rms \[m/s²\] of x, Wd, if given.
    pub en_x: Option<Vec<f64>>,
}

/// Vertical: Wk, the ISO Wb, the EN 12299 block rms.
type Vertical = (AxisVibration, AxisVibration, Vec<f64>);
/// One horizontal axis: Wd, its EN 12299 block rms.
type Axis = (AxisVibration, Vec<f64>);

/// How a weighted record is reduced: settling dropped, then the ISO 2631 quantities or the
/// EN 12299 block rms.
struct Reduce {
    /// Settling samples dropped.
    n0: usize,
    /// Sample rate \[Hz\].
    fs: f64,
    /// Running rms integration time of the MTVV \[s\].
    tau_s: f64,
    /// EN 12299 block length \[samples\].
    en_block: usize,
}

impl Reduce {
    /// `w` after settling.
    fn settled<'a>(&self, w: &'a [f64]) -> &'a [f64] {
        &w[self.n0.min(w.len())..]
    }

    /// ISO 2631 quantities of `w` weighted with `weighting`.
    fn iso(&self, w: &[f64], weighting: Weighting) -> Result<AxisVibration, RideError> {
        AxisVibration::from_weighted(self.settled(w), self.fs, self.tau_s, weighting)
    }

    /// EN 12299 block rms of `w`.
    fn en(&self, w: &[f64]) -> Vec<f64> {
        block_rms(self.settled(w), self.en_block)
    }

    /// Both, of a horizontal axis (Wd).
    fn axis(&self, w: &[f64]) -> Result<Axis, RideError> {
        Ok((self.iso(w, Weighting::Wd)?, self.en(w)))
    }
}

impl Weighted {
    /// Every weighted quantity of `signals` with the weightings and method of `cfg`, settling
    /// `n0` samples dropped, EN 12299 blocks of `en_block` samples.
    pub fn compute(
        signals: &SignalSet<'_>,
        cfg: &RideConfig,
        n0: usize,
        en_block: usize,
    ) -> Result<Self, RideError> {
        let wb_iso = Weighting::Wb(cfg.iso.wb);
        let wb_en = Weighting::Wb(cfg.en12299.wb);
        let en = (wb_en != wb_iso).then_some(wb_en);
        let (z, y, x) = (signals.vertical, signals.lateral, signals.longitudinal);
        let r = Reduce {
            n0,
            fs: signals.fs,
            tau_s: cfg.iso.running_rms_tau_s,
            en_block,
        };
        let (vertical, horizontal) = match cfg.iso.method {
            WeightingMethod::Iir => {
                let iir = |x: &[f64], w: Weighting| {
                    apply_weighting(
                        x,
                        signals.fs,
                        w,
                        WeightingMethod::Iir,
                        cfg.iso.discretization,
                    )
                };
                rayon::join(
                    || -> Result<Vertical, RideError> {
                        let ((wk, wb), z_en) = rayon::join(
                            || {
                                rayon::join(
                                    || r.iso(&iir(z, Weighting::Wk)?, Weighting::Wk),
                                    || {
                                        let w = iir(z, wb_iso)?;
                                        let z_en = en.is_none().then(|| r.en(&w));
                                        Ok::<_, RideError>((r.iso(&w, wb_iso)?, z_en))
                                    },
                                )
                            },
                            || {
                                en.map(|w| Ok::<_, RideError>(r.en(&iir(z, w)?)))
                                    .transpose()
                            },
                        );
                        let ((wb, wb_en), z_en) = (wb?, z_en?);
                        Ok((wk?, wb, z_en.or(wb_en).unwrap_or_default()))
                    },
                    || -> Result<(Axis, Option<Axis>), RideError> {
                        let (y, x) = rayon::join(
                            || r.axis(&iir(y, Weighting::Wd)?),
                            || x.map(|x| r.axis(&iir(x, Weighting::Wd)?)).transpose(),
                        );
                        Ok((y?, x?))
                    },
                )
            }
            // Each group transforms its records once and reuses one workspace.
            WeightingMethod::Fft => {
                let fw = FftWeigher::new(z.len(), signals.fs)?;
                rayon::join(
                    || -> Result<Vertical, RideError> {
                        let mut ws = fw.workspace();
                        fw.load(&mut ws, z)?;
                        let wk = r.iso(
                            fw.weigh_in_place(&mut ws, &Weighting::Wk.analog())?,
                            Weighting::Wk,
                        )?;
                        let w = fw.weigh_in_place(&mut ws, &wb_iso.analog())?;
                        let wb = r.iso(w, wb_iso)?;
                        let z_en = match en {
                            None => r.en(w),
                            Some(e) => r.en(fw.weigh_in_place(&mut ws, &e.analog())?),
                        };
                        Ok((wk, wb, z_en))
                    },
                    || -> Result<(Axis, Option<Axis>), RideError> {
                        let (mut ws, wd) = (fw.workspace(), Weighting::Wd.analog());
                        let mut axis = |a: &[f64]| {
                            fw.load(&mut ws, a)?;
                            r.axis(fw.weigh_in_place(&mut ws, &wd)?)
                        };
                        Ok((axis(y)?, x.map(axis).transpose()?))
                    },
                )
            }
        };
        let ((z_wk, z_wb, en_z), ((y_wd, en_y), x)) = (vertical?, horizontal?);
        let (x_wd, en_x) = x.unzip();
        Ok(Weighted {
            z_wk,
            z_wb,
            y_wd,
            x_wd,
            en_z,
            en_y,
            en_x,
        })
    }
}
