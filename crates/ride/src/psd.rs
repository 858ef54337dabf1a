//! Welch power spectral density estimate, for plots and for the spectral Sperling forms.

use rustfft::num_complex::Complex64;
use rustfft::FftPlanner;
use serde::{Deserialize, Serialize};

use crate::filter::check_fs;
use crate::sperling::{b_weight, classic_f, Direction, SperlingIndex, WZ_CLASSIC_CONSTANT};
use crate::RideError;

/// Segment taper.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Window {
    /// Periodic Hann window.
    #[default]
    Hann,
    /// No taper.
    Rectangular,
}

/// Welch settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WelchConfig {
    /// Segment length \[s\]; default 10 s (0.1 Hz resolution).
    pub segment_s: f64,
    /// Overlap fraction in [0, 1); default 0.5.
    pub overlap: f64,
    /// Taper; default Hann.
    pub window: Window,
}

impl Default for WelchConfig {
    fn default() -> Self {
        WelchConfig {
            segment_s: 10.0,
            overlap: 0.5,
            window: Window::Hann,
        }
    }
}

/// A one-sided PSD.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Psd {
    /// Line spacing \[Hz\].
    pub df: f64,
    /// Line frequencies \[Hz\], 0 to fs/2.
    pub freq: Vec<f64>,
    /// One-sided density \[(unit)²/Hz\], e.g. \[(m/s²)²/Hz\].
    pub density: Vec<f64>,
    /// Segments averaged.
    pub segments: usize,
}

/// Welch estimate of the one-sided PSD of `x` sampled at `fs` \[Hz\]: mean-removed, tapered segments,
/// averaged periodograms scaled so that Σ G·df equals the variance.
pub fn welch(x: &[f64], fs: f64, cfg: &WelchConfig) -> Result<Psd, RideError> {
    check_fs(fs)?;
    if !(cfg.segment_s.is_finite() && cfg.segment_s > 0.0) {
        return Err(RideError::InvalidParameter {
            name: "Welch segment length [s]",
            value: cfg.segment_s,
            reason: "must be finite and > 0",
        });
    }
    if !(0.0..1.0).contains(&cfg.overlap) {
        return Err(RideError::InvalidParameter {
            name: "Welch overlap",
            value: cfg.overlap,
            reason: "must lie in [0, 1)",
        });
    }
    let l = ((cfg.segment_s * fs).round() as usize).max(2);
    if x.len() < l {
        return Err(RideError::TooFewSamples {
            got: x.len(),
            need: l,
            reason: "the Welch PSD needs one full segment".into(),
        });
    }
    let step = (l - (cfg.overlap * l as f64).round() as usize).max(1);
    let w: Vec<f64> = match cfg.window {
        Window::Hann => (0..l)
            .map(|i| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * i as f64 / l as f64).cos())
            .collect(),
        Window::Rectangular => vec![1.0; l],
    };
    let u: f64 = w.iter().map(|v| v * v).sum();
    let mut planner = FftPlanner::<f64>::new();
    let fft = planner.plan_fft_forward(l);
    let nl = l / 2 + 1;
    let mut acc = vec![0.0; nl];
    let mut buf = vec![Complex64::new(0.0, 0.0); l];
    let mut segments = 0;
    let mut start = 0;
    while start + l <= x.len() {
        let seg = &x[start..start + l];
        let m = seg.iter().sum::<f64>() / l as f64;
        for ((b, &v), &wi) in buf.iter_mut().zip(seg).zip(&w) {
            *b = Complex64::new((v - m) * wi, 0.0);
        }
        fft.process(&mut buf);
        for (k, a) in acc.iter_mut().enumerate() {
            // DC and (for even l) Nyquist appear once in the two-sided spectrum.
            let one_sided = if k == 0 || 2 * k == l { 1.0 } else { 2.0 };
            *a += one_sided * buf[k].norm_sqr() / (fs * u);
        }
        segments += 1;
        start += step;
    }
    let df = fs / l as f64;
    Ok(Psd {
        df,
        freq: (0..nl).map(|k| k as f64 * df).collect(),
        density: acc.into_iter().map(|a| a / segments as f64).collect(),
        segments,
    })
}

impl Psd {
    fn band_lines(&self, band_hz: [f64; 2]) -> impl Iterator<Item = (f64, f64)> + '_ {
        let eps = 1e-9 * self.df;
        self.freq
            .iter()
            .zip(&self.density)
            .filter(move |(f, _)| **f >= band_hz[0] - eps && **f <= band_hz[1] + eps && **f > 0.0)
            .map(|(f, g)| (*f, *g))
    }

    /// ∫ G df over `band_hz` \[Hz\] (rectangle rule on the lines), i.e. the band variance.
    pub fn band_power(&self, band_hz: [f64; 2]) -> f64 {
        self.band_lines(band_hz).map(|(_, g)| g * self.df).sum()
    }

    /// Filter (energy) form of Sperling from the PSD of an acceleration in \[m/s²\]:
    /// Wz = (2·10⁴ ∫ B² G df)^0.15 (docs/ride-indices.md §1.4, as in comfpy).
    pub fn sperling(&self, index: SperlingIndex, dir: Direction, band_hz: [f64; 2]) -> f64 {
        let s: f64 = self
            .band_lines(band_hz)
            .map(|(f, g)| b_weight(index, dir, f).powi(2) * g * self.df)
            .sum();
        (2.0e4 * s).powf(0.15)
    }

    /// Classic form from the PSD, with line amplitudes b_k = 100·√(2 G_k df) \[cm/s²\]:
    /// Wz = 0.896 (Σ b_k³ F/f)^0.1. Depends on the segment length through df (docs/ride-indices.md §1.3).
    pub fn sperling_classic(&self, index: SperlingIndex, dir: Direction, band_hz: [f64; 2]) -> f64 {
        let s: f64 = self
            .band_lines(band_hz)
            .map(|(f, g)| {
                (100.0 * (2.0 * g * self.df).sqrt()).powi(3) * classic_f(index, dir, f) / f
            })
            .sum();
        WZ_CLASSIC_CONSTANT * s.powf(0.1)
    }
}
