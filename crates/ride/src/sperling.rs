//! Sperling's ride index Wz: ride quality (RQ, "Wz for the vehicle") and ride comfort (RC, "Wz for
//! passengers"), vertical and lateral (`docs/ride-indices.md` §1).
//!
//! Two definitions are implemented, each per direction (directions are never combined):
//!
//! - **Filter (energy, rms) form**, the default, spec eq. (3):
//!   Wz = (Σ_k (b_k·B(f_k))²)^0.15 = 4.4173 · a_w,rms^0.3, with b_k the single-sided peak
//!   amplitude in \[cm/s²\] of FFT line k inside the band (default 0.5–30 Hz, inclusive) and
//!   a_w,rms the B-weighted rms in \[m/s²\]. The weighting B(f) is applied exactly on the FFT lines
//!   (no IIR warping, brick-wall band), which is the "FFT energy form" of docs/ride-indices.md §3.1. It is
//!   energy-consistent: the result does not depend on the FFT resolution.
//! - **Classic spectral-sum form** (option), spec eqs. (1)+(2): Wz = 0.896·(Σ_k b_k³ F(f_k)/f_k)^0.1.
//!   This "3rd power, 10th root" sum is **not** energy-consistent: it depends on the frequency
//!   resolution (record or block length) and on leakage, so values are only comparable at equal
//!   block length (docs/ride-indices.md §1.3, Deng et al. VSD 2020).
//!
//! The record is rectangular-windowed; a tone that is not on an FFT line leaks (docs/ride-indices.md §3.1).

use std::f64::consts::SQRT_2;
use std::sync::Arc;

use realfft::{RealFftPlanner, RealToComplex};
use rustfft::num_complex::Complex64;
use serde::{Deserialize, Serialize};

use crate::RideError;

/// Constant of the classic amplitude form for acceleration in \[cm/s²\]: 0.896 = 2.7·(2π)^−0.6
/// rounded (Garg & Dukkipati 1984 via GB 5599-85, docs/ride-indices.md §1.2). The spec's classic test vectors use
/// this rounded value (the unrounded 0.89631 is 3.5e-4 higher).
pub const WZ_CLASSIC_CONSTANT: f64 = 0.896;

/// Which Sperling index.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum SperlingIndex {
    /// Ride quality (Laufgüte): one weighting B_RQ / F = 1 for both directions.
    RideQuality,
    /// Ride comfort (Fahrkomfort): perception weighting differing between vertical and lateral.
    RideComfort,
}

/// Direction of the carbody acceleration.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Direction {
    /// Vertical (z).
    Vertical,
    /// Lateral (y).
    Lateral,
}

/// The exact constant (100·√2)^0.3 = 4.4173 of Wz = c · a_w,rms^0.3 with a_w,rms in \[m/s²\]
/// (docs/ride-indices.md §1.2; the often quoted 4.42 is 0.062 % high).
pub fn wz_rms_constant() -> f64 {
    (100.0 * SQRT_2).powf(0.3)
}

/// Sperling weighting B(f) at `f_hz` \[Hz\], for acceleration in \[cm/s²\] (docs/ride-indices.md §1.4):
///
/// - B_RC,vert = 0.588·√((1.911 f² + (0.25 f²)²)/((1 − 0.277 f²)² + (1.563 f − 0.0368 f³)²)),
///   tobias-bettinger/comfpy `filters.py::Bz`, Gangadharan et al. eqs. (7)–(8);
/// - B_RC,lat = 1.25·B_RC,vert (comfpy `By`);
/// - B_RQ = 1.14·√(((1 − 0.056 f²)² + (0.645 f)²)/((1 − 0.252 f²)² + (1.547 f − 0.00444 f³)²)),
///   janiex/SimulinkMatlab `sperling.m` without its suspect high-pass factor.
pub fn b_weight(index: SperlingIndex, dir: Direction, f_hz: f64) -> f64 {
    let f = f_hz;
    let f2 = f * f;
    match index {
        SperlingIndex::RideComfort => {
            let num = 1.911 * f2 + (0.25 * f2).powi(2);
            let den = (1.0 - 0.277 * f2).powi(2) + (1.563 * f - 0.0368 * f2 * f).powi(2);
            let bz = 0.588 * (num / den).sqrt();
            match dir {
                Direction::Vertical => bz,
                Direction::Lateral => 1.25 * bz,
            }
        }
        SperlingIndex::RideQuality => {
            let num = (1.0 - 0.056 * f2).powi(2) + (0.645 * f).powi(2);
            let den = (1.0 - 0.252 * f2).powi(2) + (1.547 * f - 0.00444 * f2 * f).powi(2);
            1.14 * (num / den).sqrt()
        }
    }
}

/// Causal rational form of B (docs/ride-indices.md §1.4) evaluated at s′ = j·f, f = `f_hz` \[Hz\]:
/// B_RC,vert(s′) = (0.147 s′² + 0.812845 s′)/(0.0368 s′³ + 0.277 s′² + 1.563 s′ + 1),
/// B_RQ(s′) = (0.06384 s′² + 0.7353 s′ + 1.14)/(0.00444 s′³ + 0.252 s′² + 1.547 s′ + 1).
/// |b_rational| equals [`b_weight`] (to the rounding of the printed coefficients); it is the form a
/// time-domain IIR implementation would discretise.
pub fn b_rational(index: SperlingIndex, dir: Direction, f_hz: f64) -> Complex64 {
    let s = Complex64::new(0.0, f_hz);
    let cubic = |c: [f64; 4]| ((s * c[0] + c[1]) * s + c[2]) * s + c[3];
    match index {
        SperlingIndex::RideComfort => {
            let scale = match dir {
                Direction::Vertical => 1.0,
                Direction::Lateral => 1.25,
            };
            cubic([0.0, 0.147, 0.812845, 0.0]) / cubic([0.0368, 0.277, 1.563, 1.0]) * scale
        }
        SperlingIndex::RideQuality => {
            cubic([0.0, 0.06384, 0.7353, 1.14]) / cubic([0.00444, 0.252, 1.547, 1.0])
        }
    }
}

/// Classic frequency-correction factor F(f) at `f_hz` \[Hz\] (docs/ride-indices.md §1.2 table; Garg & Dukkipati
/// 1984 via GB 5599-85, tagged \[R\] in the spec):
///
/// - RC vertical: 0.325 f² (f < 5.9), 400/f² (5.9 ≤ f < 20), 1 (f ≥ 20);
/// - RC lateral: 0.8 f² (f < 5.4), 650/f² (5.4 ≤ f < 26), 1 (f ≥ 26);
/// - RQ: 1 for all f.
///
/// The spec defines the table from 0.5 Hz; below it the first branch is extended.
pub fn classic_f(index: SperlingIndex, dir: Direction, f_hz: f64) -> f64 {
    let f = f_hz;
    match (index, dir) {
        (SperlingIndex::RideQuality, _) => 1.0,
        (SperlingIndex::RideComfort, Direction::Vertical) => {
            if f < 5.9 {
                0.325 * f * f
            } else if f < 20.0 {
                400.0 / (f * f)
            } else {
                1.0
            }
        }
        (SperlingIndex::RideComfort, Direction::Lateral) => {
            if f < 5.4 {
                0.8 * f * f
            } else if f < 26.0 {
                650.0 / (f * f)
            } else {
                1.0
            }
        }
    }
}

/// Wz from a B-weighted rms acceleration `a_w_rms` \[m/s²\]: (100·√2·a_w,rms)^0.3 (spec eq. 3).
pub fn wz_from_weighted_rms(a_w_rms: f64) -> f64 {
    (100.0 * SQRT_2 * a_w_rms).powf(0.3)
}

/// Filter-form Wz of a pure tone of peak amplitude `amplitude` \[m/s²\] at `f_hz` \[Hz\]:
/// (100·A·B(f))^0.3 (docs/ride-indices.md §1.4).
pub fn wz_filter_tone(index: SperlingIndex, dir: Direction, amplitude: f64, f_hz: f64) -> f64 {
    (100.0 * amplitude * b_weight(index, dir, f_hz)).powf(0.3)
}

/// Classic-form Wz of a pure tone of peak amplitude `amplitude` \[m/s²\] at `f_hz` \[Hz\]:
/// 0.896·(b³·F(f)/f)^0.1 with b = 100·A \[cm/s²\] (spec eq. 1).
pub fn wz_classic_tone(index: SperlingIndex, dir: Direction, amplitude: f64, f_hz: f64) -> f64 {
    let b = 100.0 * amplitude;
    WZ_CLASSIC_CONSTANT * (b.powi(3) * classic_f(index, dir, f_hz) / f_hz).powf(0.1)
}

/// The classic 10th-power combination (Σ Wz_i¹⁰)^0.1 (spec eq. 2).
pub fn combine_tenth_power(values: &[f64]) -> f64 {
    values.iter().map(|w| w.powi(10)).sum::<f64>().powf(0.1)
}

/// Sperling configuration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SperlingConfig {
    /// Evaluation band `\[f_lo, f_hi\]` \[Hz\], inclusive; default 0.5–30 Hz (docs/ride-indices.md §1.5 item 4).
    pub band_hz: [f64; 2],
    /// Block length \[s\]; default 5 s (UIC 513, GB/T 5599-2019, docs/ride-indices.md §1.5 item 5).
    pub block_s: f64,
    /// Also compute the classic spectral-sum form (resolution-dependent); default `false`.
    pub classic: bool,
}

impl Default for SperlingConfig {
    fn default() -> Self {
        SperlingConfig {
            band_hz: [0.5, 30.0],
            block_s: 5.0,
            classic: false,
        }
    }
}

/// Wz of one record (or block) in one direction.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SperlingWz {
    /// Ride quality, filter form.
    pub ride_quality: f64,
    /// Ride comfort, filter form.
    pub ride_comfort: f64,
    /// Ride quality, classic form (resolution-dependent).
    pub ride_quality_classic: f64,
    /// Ride comfort, classic form (resolution-dependent).
    pub ride_comfort_classic: f64,
    /// B_RQ-weighted rms acceleration in the band \[m/s²\].
    pub a_w_rms_quality: f64,
    /// B_RC-weighted rms acceleration in the band \[m/s²\].
    pub a_w_rms_comfort: f64,
}

/// Reusable FFT-based Sperling evaluator for records of one fixed length.
///
/// Plans the (real-input) FFT and tabulates the per-line weights once;
/// [`SperlingAnalyzer::analyze`] then only copies into a preallocated buffer and transforms
/// (about 0.1 ms for 5000 samples). A clone shares the plan.
#[derive(Clone)]
pub struct SperlingAnalyzer {
    len: usize,
    fs: f64,
    k_lo: usize,
    fft: Arc<dyn RealToComplex<f64>>,
    input: Vec<f64>,
    spectrum: Vec<Complex64>,
    scratch: Vec<Complex64>,
    // Per line k_lo..=k_hi: B², F/f for RQ, RC vertical, RC lateral.
    b2_rq: Vec<f64>,
    b2_rc_v: Vec<f64>,
    b2_rc_l: Vec<f64>,
    c_rq: Vec<f64>,
    c_rc_v: Vec<f64>,
    c_rc_l: Vec<f64>,
}

impl std::fmt::Debug for SperlingAnalyzer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SperlingAnalyzer")
            .field("len", &self.len)
            .field("fs", &self.fs)
            .field("lines", &self.b2_rq.len())
            .finish()
    }
}

/// Validate a band against a sample rate.
pub(crate) fn check_band(band: [f64; 2], fs: f64) -> Result<(), RideError> {
    let [lo, hi] = band;
    if !(lo.is_finite() && lo > 0.0) {
        return Err(RideError::InvalidParameter {
            name: "Sperling band lower edge [Hz]",
            value: lo,
            reason: "must be finite and > 0",
        });
    }
    if !(hi.is_finite() && hi > lo && hi < 0.5 * fs) {
        return Err(RideError::InvalidParameter {
            name: "Sperling band upper edge [Hz]",
            value: hi,
            reason: "must exceed the lower edge and lie below fs/2",
        });
    }
    Ok(())
}

impl SperlingAnalyzer {
    /// Evaluator for records of `len` samples at `fs` \[Hz\] over `band_hz` \[Hz\].
    pub fn new(len: usize, fs: f64, band_hz: [f64; 2]) -> Result<Self, RideError> {
        crate::filter::check_fs(fs)?;
        check_band(band_hz, fs)?;
        let df = fs / len as f64;
        let eps = 1e-9;
        let k_lo = (band_hz[0] / df - eps).ceil().max(1.0) as usize;
        // Lines strictly below Nyquist only (their single-sided amplitude is 2|X|/N).
        let k_hi = ((band_hz[1] / df + eps).floor() as usize).min(len.saturating_sub(1) / 2);
        if len < 2 || k_hi < k_lo {
            return Err(RideError::TooFewSamples {
                got: len,
                need: (2.0 * fs / band_hz[0]).ceil() as usize,
                reason: "the record must be long enough to resolve the Sperling band".into(),
            });
        }
        let freqs: Vec<f64> = (k_lo..=k_hi).map(|k| k as f64 * df).collect();
        let tab = |g: &dyn Fn(f64) -> f64| freqs.iter().map(|&f| g(f)).collect::<Vec<_>>();
        use Direction::{Lateral, Vertical};
        use SperlingIndex::{RideComfort, RideQuality};
        let fft = RealFftPlanner::<f64>::new().plan_fft_forward(len);
        Ok(SperlingAnalyzer {
            len,
            fs,
            k_lo,
            input: crate::huge_vec(len, 0.0),
            spectrum: crate::huge_vec(len / 2 + 1, Complex64::new(0.0, 0.0)),
            scratch: fft.make_scratch_vec(),
            fft,
            b2_rq: tab(&|f| b_weight(RideQuality, Vertical, f).powi(2)),
            b2_rc_v: tab(&|f| b_weight(RideComfort, Vertical, f).powi(2)),
            b2_rc_l: tab(&|f| b_weight(RideComfort, Lateral, f).powi(2)),
            c_rq: tab(&|f| classic_f(RideQuality, Vertical, f) / f),
            c_rc_v: tab(&|f| classic_f(RideComfort, Vertical, f) / f),
            c_rc_l: tab(&|f| classic_f(RideComfort, Lateral, f) / f),
        })
    }

    /// Record length \[samples\].
    pub fn len(&self) -> usize {
        self.len
    }

    /// Always `false` (a zero-length analyzer cannot be built).
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Sample rate \[Hz\].
    pub fn fs(&self) -> f64 {
        self.fs
    }

    /// Evaluate a record of exactly [`len`](Self::len) samples \[m/s²\].
    pub fn analyze(&mut self, x: &[f64], dir: Direction) -> Result<SperlingWz, RideError> {
        self.analyze_split(x, &[], dir)
    }

    /// Evaluate the record formed by `first` followed by `second` (for ring buffers);
    /// `first.len() + second.len()` must equal [`len`](Self::len). Does not allocate.
    pub fn analyze_split(
        &mut self,
        first: &[f64],
        second: &[f64],
        dir: Direction,
    ) -> Result<SperlingWz, RideError> {
        let got = first.len() + second.len();
        if got != self.len {
            return Err(RideError::LengthMismatch {
                signal: "Sperling record",
                len: got,
                expected: self.len,
            });
        }
        self.input[..first.len()].copy_from_slice(first);
        self.input[first.len()..].copy_from_slice(second);
        self.fft
            .process_with_scratch(&mut self.input, &mut self.spectrum, &mut self.scratch)
            .map_err(crate::filter::fft_failed)?;
        let (b2_rc, c_rc) = match dir {
            Direction::Vertical => (&self.b2_rc_v, &self.c_rc_v),
            Direction::Lateral => (&self.b2_rc_l, &self.c_rc_l),
        };
        // Single-sided peak amplitude in cm/s²: b = 100 · 2|X_k|/N (k strictly inside 0..N/2).
        let amp_scale = 200.0 / self.len as f64;
        let (mut s_rq, mut s_rc, mut c3_rq, mut c3_rc) = (0.0, 0.0, 0.0, 0.0);
        for (i, x) in self.spectrum[self.k_lo..self.k_lo + self.b2_rq.len()]
            .iter()
            .enumerate()
        {
            // |X| as sqrt(re² + im²): glibc's `hypot` (`norm`) guards against overflow these
            // magnitudes never reach, at several times the cost (3 % of `ride-index` on an
            // hour's record); the two differ in the last bit at most.
            let b = amp_scale * x.norm_sqr().sqrt();
            let b2 = b * b;
            s_rq += b2 * self.b2_rq[i];
            s_rc += b2 * b2_rc[i];
            let b3 = b2 * b;
            c3_rq += b3 * self.c_rq[i];
            c3_rc += b3 * c_rc[i];
        }
        // Σ (b B)² = 2·10⁴ · a_w,rms² (b in cm/s² peak, a in m/s² rms).
        Ok(SperlingWz {
            ride_quality: s_rq.powf(0.15),
            ride_comfort: s_rc.powf(0.15),
            ride_quality_classic: WZ_CLASSIC_CONSTANT * c3_rq.powf(0.1),
            ride_comfort_classic: WZ_CLASSIC_CONSTANT * c3_rc.powf(0.1),
            a_w_rms_quality: (s_rq / 2.0e4).sqrt(),
            a_w_rms_comfort: (s_rc / 2.0e4).sqrt(),
        })
    }
}
