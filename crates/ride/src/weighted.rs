//! [`Weighted`]: the frequency-weighted signals behind the ISO 2631 and EN 12299 indices.

use crate::filter::FftWeigher;
use crate::indices::{RideConfig, SignalSet};
use crate::iso2631::{apply_weighting, WeightingMethod};
use crate::weighting::Weighting;
use crate::RideError;

/// The weighted signals \[m/s²\] over the whole record (filters from rest at sample 0; the
/// settling time is not yet dropped), each computed once, the vertical ones and the horizontal
/// ones at once (rayon).
pub(crate) struct Weighted {
    /// Vertical, Wk (ISO 2631-1).
    pub z_wk: Vec<f64>,
    /// Vertical, the ISO 2631-4 Wb ([`crate::IsoConfig::wb`]).
    pub z_wb: Vec<f64>,
    /// Vertical, the EN 12299 Wb when it differs from the ISO one (else `z_wb` serves both).
    pub z_en: Option<Vec<f64>>,
    /// Lateral, Wd.
    pub y_wd: Vec<f64>,
    /// Longitudinal, Wd, if given.
    pub x_wd: Option<Vec<f64>>,
}

/// Vertical weightings: Wk, the ISO Wb, and the EN 12299 Wb if it differs.
type Vertical = (Vec<f64>, Vec<f64>, Option<Vec<f64>>);
/// Horizontal weightings: lateral Wd, longitudinal Wd.
type Horizontal = (Vec<f64>, Option<Vec<f64>>);

impl Weighted {
    /// Every weighted signal of `signals` with the weightings and method of `cfg`.
    pub fn compute(signals: &SignalSet<'_>, cfg: &RideConfig) -> Result<Self, RideError> {
        let wb_iso = Weighting::Wb(cfg.iso.wb);
        let wb_en = Weighting::Wb(cfg.en12299.wb);
        let en = (wb_en != wb_iso).then_some(wb_en);
        let (z, y, x) = (signals.vertical, signals.lateral, signals.longitudinal);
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
                        let ((wk, wb), en) = rayon::join(
                            || rayon::join(|| iir(z, Weighting::Wk), || iir(z, wb_iso)),
                            || en.map(|w| iir(z, w)).transpose(),
                        );
                        Ok((wk?, wb?, en?))
                    },
                    || -> Result<Horizontal, RideError> {
                        let (y, x) = rayon::join(
                            || iir(y, Weighting::Wd),
                            || x.map(|x| iir(x, Weighting::Wd)).transpose(),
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
                        let wk = fw.weigh(&mut ws, &Weighting::Wk.analog())?;
                        let wb = fw.weigh(&mut ws, &wb_iso.analog())?;
                        let en = en.map(|w| fw.weigh(&mut ws, &w.analog())).transpose()?;
                        Ok((wk, wb, en))
                    },
                    || -> Result<Horizontal, RideError> {
                        let (mut ws, wd) = (fw.workspace(), Weighting::Wd.analog());
                        let mut weigh = |x: &[f64]| {
                            fw.load(&mut ws, x)?;
                            fw.weigh(&mut ws, &wd)
                        };
                        let y = weigh(y)?;
                        Ok((y, x.map(weigh).transpose()?))
                    },
                )
            }
        };
        let ((z_wk, z_wb, z_en), (y_wd, x_wd)) = (vertical?, horizontal?);
        Ok(Weighted {
            z_wk,
            z_wb,
            z_en,
            y_wd,
            x_wd,
        })
    }
}
