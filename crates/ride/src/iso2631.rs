//! ISO 2631-1 evaluation quantities on frequency-weighted signals (docs/ride-indices.md §2.3): weighted rms,
//! running rms and MTVV, VDV, crest factor and the vibration total value.

use serde::{Deserialize, Serialize};

use crate::filter::{check_fs, weight_fft, Discretization};
use crate::stats::{peak, rms};
use crate::weighting::{WbVariant, Weighting};
use crate::RideError;

/// How a weighting is applied to a record.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub enum WeightingMethod {
    /// Restartable biquad cascade (bilinear transform, see [`crate::filter`]); streaming-capable.
    #[default]
    Iir,
    /// Exact frequency-domain weighting of the whole record ([`weight_fft`]); no warping.
    Fft,
}

/// ISO 2631-1 evaluation settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct IsoConfig {
    /// Weighting method; default IIR.
    pub method: WeightingMethod,
    /// Discretisation of the IIR path; default plain bilinear.
    pub discretization: Discretization,
    /// Wb parameter set for the rail vertical axis (ISO 2631-4); default ISO 8041.
    pub wb: WbVariant,
    /// Integration time of the running rms for MTVV \[s\]; 1 s (ISO 2631-1 §6.3.1, docs/ride-indices.md §2.3).
    pub running_rms_tau_s: f64,
}

impl Default for IsoConfig {
    fn default() -> Self {
        IsoConfig {
            method: WeightingMethod::Iir,
            discretization: Discretization::Bilinear,
            wb: WbVariant::Iso8041,
            running_rms_tau_s: 1.0,
        }
    }
}

/// Weight a whole record `x` \[m/s²\] sampled at `fs` \[Hz\]. The filter starts at rest at `x\[0\]`:
/// discard a settling time afterwards.
pub fn apply_weighting(
    x: &[f64],
    fs: f64,
    weighting: Weighting,
    method: WeightingMethod,
    discretization: Discretization,
) -> Result<Vec<f64>, RideError> {
    match method {
        WeightingMethod::Iir => Ok(weighting.digital(fs, discretization)?.process_vec(x)),
        WeightingMethod::Fft => weight_fft(x, fs, &weighting.analog()),
    }
}

/// Linear (rectangular-window) running rms with integration time `tau_s` \[s\] (ISO 2631-1 eq. 2):
/// value `i` is the rms of the `round(tau·fs)` samples ending at `i + window − 1`. Empty if the
/// record is shorter than the window.
pub fn running_rms(x: &[f64], fs: f64, tau_s: f64) -> Result<Vec<f64>, RideError> {
    let w = window_len(fs, tau_s)?;
    if x.len() < w {
        return Ok(Vec::new());
    }
    let mut out = Vec::with_capacity(x.len() - w + 1);
    // Prefix sums of squares: no drift from repeated add/subtract.
    let mut prefix = Vec::with_capacity(x.len() + 1);
    prefix.push(0.0);
    let mut acc = 0.0;
    for v in x {
        acc += v * v;
        prefix.push(acc);
    }
    for i in 0..=x.len() - w {
        out.push(((prefix[i + w] - prefix[i]).max(0.0) / w as f64).sqrt());
    }
    Ok(out)
}

fn window_len(fs: f64, tau_s: f64) -> Result<usize, RideError> {
    check_fs(fs)?;
    if !(tau_s.is_finite() && tau_s > 0.0) {
        return Err(RideError::InvalidParameter {
            name: "running rms integration time [s]",
            value: tau_s,
            reason: "must be finite and > 0",
        });
    }
    Ok(((tau_s * fs).round() as usize).max(1))
}

/// Maximum transient vibration value: the largest running rms \[m/s²\] (ISO 2631-1 eq. 3). Falls back
/// to the overall rms if the record is shorter than `tau_s`.
pub fn mtvv(x: &[f64], fs: f64, tau_s: f64) -> Result<f64, RideError> {
    let r = running_rms(x, fs, tau_s)?;
    if r.is_empty() {
        Ok(rms(x))
    } else {
        Ok(r.into_iter().fold(0.0, f64::max))
    }
}

/// Vibration dose value VDV = (Σ a_w⁴ / fs)^¼ \[m/s^1.75\] (ISO 2631-1 eq. 5).
pub fn vdv(x: &[f64], fs: f64) -> Result<f64, RideError> {
    check_fs(fs)?;
    Ok((x.iter().map(|v| v.powi(4)).sum::<f64>() / fs).powf(0.25))
}

/// Crest factor = peak |a_w| / a_w,rms (ISO 2631-1 §6.2.1); 0 for an all-zero record.
pub fn crest_factor(x: &[f64]) -> f64 {
    let r = rms(x);
    if r > 0.0 {
        peak(x) / r
    } else {
        0.0
    }
}

/// Vibration total value a_v = √(kx² a_wx² + ky² a_wy² + kz² a_wz²) (ISO 2631-1 eq. 9).
pub fn vibration_total_value(k: [f64; 3], a_w: [f64; 3]) -> f64 {
    k.iter()
        .zip(a_w)
        .map(|(k, a)| (k * a).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// ISO 2631-1 quantities of one weighted axis.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AxisVibration {
    /// The weighting applied.
    pub weighting: Weighting,
    /// Weighted rms a_w \[m/s²\].
    pub a_w_rms: f64,
    /// Maximum transient vibration value (1-s running rms) \[m/s²\].
    pub mtvv: f64,
    /// Vibration dose value \[m/s^1.75\].
    pub vdv: f64,
    /// Peak |a_w| \[m/s²\].
    pub peak: f64,
    /// Crest factor peak / a_w \[-\].
    pub crest_factor: f64,
    /// `true` when CF ≤ 9, i.e. the basic rms method is adequate (ISO 2631-1 §6.2.1).
    pub basic_method_adequate: bool,
}

impl AxisVibration {
    /// Every quantity of an already weighted record `weighted` \[m/s²\] at `fs` \[Hz\], with a
    /// running rms of `tau_s` \[s\] for the MTVV; one pass over the record, the same values as
    /// [`rms`], [`mtvv`], [`vdv`], [`peak`] and [`crest_factor`] one by one.
    pub fn from_weighted(
        weighted: &[f64],
        fs: f64,
        tau_s: f64,
        weighting: Weighting,
    ) -> Result<Self, RideError> {
        let window = window_len(fs, tau_s)?;
        let m = Moments::of(weighted, window);
        let n = weighted.len() as f64;
        let a_w_rms = if weighted.is_empty() {
            0.0
        } else {
            (m.sum_sq / n).sqrt()
        };
        let mtvv = match m.max_window_sum_sq {
            // sqrt and /window rise with their argument: the largest running rms.
            Some(s) => (s / window as f64).sqrt(),
            None => a_w_rms,
        };
        let cf = if a_w_rms > 0.0 { m.peak / a_w_rms } else { 0.0 };
        Ok(AxisVibration {
            weighting,
            a_w_rms,
            mtvv,
            vdv: (m.sum_4 / fs).powf(0.25),
            peak: m.peak,
            crest_factor: cf,
            basic_method_adequate: cf <= 9.0,
        })
    }
}

/// Sums over a weighted record a \[m/s²\], accumulated in sample order (as the one-quantity
/// functions do, so the results are bit for bit theirs).
struct Moments {
    /// Σ a² \[m²/s⁴\].
    sum_sq: f64,
    /// Σ a⁴ \[m⁴/s⁸\].
    sum_4: f64,
    /// max |a| \[m/s²\].
    peak: f64,
    /// The largest Σ a² over `window` consecutive samples (difference of the running Σ a², as
    /// in [`running_rms`], never below 0); `None` if the record is shorter than the window.
    max_window_sum_sq: Option<f64>,
}

impl Moments {
    fn of(x: &[f64], window: usize) -> Self {
        // The running Σ a² at the last `window` samples, a ring (no record-long buffer).
        let mut ring = vec![0.0; window];
        let (mut sum_sq, mut sum_4, mut peak) = (0.0, 0.0, 0.0f64);
        let mut max_window: Option<f64> = None;
        let mut slot = 0;
        for (i, &v) in x.iter().enumerate() {
            sum_sq += v * v;
            sum_4 += v.powi(4);
            peak = peak.max(v.abs());
            // ring[slot] holds the running sum `window` samples back (0 before the start).
            let d = (sum_sq - ring[slot]).max(0.0);
            ring[slot] = sum_sq;
            slot = if slot + 1 == window { 0 } else { slot + 1 };
            if i + 1 >= window {
                max_window = Some(max_window.map_or(d, |m| m.max(d)));
            }
        }
        Moments {
            sum_sq,
            sum_4,
            peak,
            max_window_sum_sq: max_window,
        }
    }
}
