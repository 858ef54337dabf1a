//! Analog rational filters, their bilinear discretisation into second-order sections, and exact
//! frequency-domain weighting via the FFT.
//!
//! Design choice (`docs/ride-indices.md` §2.5): the time-domain path is a cascade of biquads, one
//! per analog stage, each converted with the bilinear transform s = c·(1 − z⁻¹)/(1 + z⁻¹) and run
//! in transposed direct form II. By default c = 2·fs (no prewarping): at fs = 1 kHz this keeps the
//! magnitude within 1e-4 of the analog weighting up to 8 Hz and within 0.4 % up to 30 Hz (measured
//! by [`max_relative_error`] in the tests). Prewarping at one frequency is available through
//! [`Discretization::Prewarped`]; it moves the exact point up in frequency but costs accuracy
//! below it. The stages are never multiplied into one high-order polynomial (ill-conditioned as
//! fs grows, docs/ride-indices.md §2.5). [`weight_fft`] is the warping-free alternative for offline records.

use std::sync::Arc;

use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};
use rustfft::num_complex::Complex64;
use serde::{Deserialize, Serialize};

use crate::RideError;

/// One analog section (b2·s² + b1·s + b0)/(a2·s² + a1·s + a0), s in \[rad/s\].
///
/// Coefficients are stored in descending powers of s: `num = \[b2, b1, b0\]`, `den = \[a2, a1, a0\]`.
/// A first-order section has `b2 = a2 = 0`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct AnalogSection {
    /// Numerator `\[b2, b1, b0\]`.
    pub num: [f64; 3],
    /// Denominator `\[a2, a1, a0\]`.
    pub den: [f64; 3],
}

/// `c[0]·s² + c[1]·s + c[2]` at s = j·`w` (`w` in \[rad/s\]): (c2 − c0·w²) + j·c1·w, three
/// real products (the weightings' FFT path evaluates it on every bin of an hour's record).
fn poly2_jw(c: &[f64; 3], w: f64) -> Complex64 {
    Complex64::new(c[2] - c[0] * w * w, c[1] * w)
}

/// ω = 2π·`f_hz` \[rad/s\].
fn omega(f_hz: f64) -> f64 {
    2.0 * std::f64::consts::PI * f_hz
}

impl AnalogSection {
    /// Complex response at frequency `f_hz` \[Hz\] (s = j·2π·f).
    pub fn response(&self, f_hz: f64) -> Complex64 {
        let w = omega(f_hz);
        poly2_jw(&self.num, w) / poly2_jw(&self.den, w)
    }
}

/// An analog filter `gain · Π sections`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AnalogFilter {
    /// Overall gain (the K of ISO 8041), applied to the first digital section.
    pub gain: f64,
    /// The cascade of sections.
    pub sections: Vec<AnalogSection>,
}

impl AnalogFilter {
    /// Complex response at `f_hz` \[Hz\]; negative frequencies give the complex conjugate.
    pub fn response(&self, f_hz: f64) -> Complex64 {
        // Numerators and denominators multiplied apart, one division at the end.
        let w = omega(f_hz);
        let one = Complex64::new(1.0, 0.0);
        let (num, den) = self.sections.iter().fold((one, one), |(n, d), s| {
            (n * poly2_jw(&s.num, w), d * poly2_jw(&s.den, w))
        });
        num / den * self.gain
    }

    /// [`Self::response`] at `L` frequencies `f_hz` \[Hz\] at once: the same operations in
    /// the same order on each (so the same bits), lane by lane, which the compiler
    /// vectorises (the FFT weighting evaluates an hour's record on 720 000 bins).
    #[inline(always)]
    pub fn response_lanes<const L: usize>(&self, f_hz: [f64; L]) -> [Complex64; L] {
        let w = f_hz.map(omega);
        let (mut nr, mut ni, mut dr, mut di) = ([1.0; L], [0.0; L], [1.0; L], [0.0; L]);
        for s in &self.sections {
            for l in 0..L {
                // n · poly2_jw(num), d · poly2_jw(den), as Complex64's product.
                let (pr, pi) = (s.num[2] - s.num[0] * w[l] * w[l], s.num[1] * w[l]);
                let (qr, qi) = (s.den[2] - s.den[0] * w[l] * w[l], s.den[1] * w[l]);
                (nr[l], ni[l]) = (nr[l] * pr - ni[l] * pi, nr[l] * pi + ni[l] * pr);
                (dr[l], di[l]) = (dr[l] * qr - di[l] * qi, dr[l] * qi + di[l] * qr);
            }
        }
        // num / den · gain, as Complex64's quotient and scaling.
        let mut out = [Complex64::new(0.0, 0.0); L];
        for l in 0..L {
            let norm = dr[l] * dr[l] + di[l] * di[l];
            let re = (nr[l] * dr[l] + ni[l] * di[l]) / norm;
            let im = (ni[l] * dr[l] - nr[l] * di[l]) / norm;
            out[l] = Complex64::new(re * self.gain, im * self.gain);
        }
        out
    }

    /// Magnitude |H(j·2π·f)| at `f_hz` \[Hz\].
    pub fn magnitude(&self, f_hz: f64) -> f64 {
        self.response(f_hz).norm()
    }

    /// Discretise at sample rate `fs` \[Hz\] into a biquad cascade.
    pub fn discretize(&self, fs: f64, method: Discretization) -> Result<DigitalFilter, RideError> {
        check_fs(fs)?;
        let c = method.bilinear_constant(fs)?;
        let mut sections = Vec::with_capacity(self.sections.len().max(1));
        for (i, s) in self.sections.iter().enumerate() {
            let gain = if i == 0 { self.gain } else { 1.0 };
            sections.push(Biquad::from_analog(s, c, gain)?);
        }
        if sections.is_empty() {
            // A pure gain: one pass-through section carrying it.
            let unit = AnalogSection {
                num: [0.0, 0.0, 1.0],
                den: [0.0, 0.0, 1.0],
            };
            sections.push(Biquad::from_analog(&unit, c, self.gain)?);
        }
        Ok(DigitalFilter { sections, fs })
    }
}

pub(crate) fn check_fs(fs: f64) -> Result<(), RideError> {
    if fs.is_finite() && fs > 0.0 {
        Ok(())
    } else {
        Err(RideError::InvalidParameter {
            name: "fs",
            value: fs,
            reason: "the sample rate must be finite and > 0 Hz",
        })
    }
}

/// How analog sections are mapped to the z-plane.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub enum Discretization {
    /// Plain bilinear transform, c = 2·fs: exact at DC, frequency warping grows as tan(π f/fs).
    #[default]
    Bilinear,
    /// Bilinear transform prewarped to be exact at `f_hz` \[Hz\], c = ω/tan(ω/(2 fs)), applied to
    /// every section; `0 < f_hz < fs/2`.
    Prewarped {
        /// The frequency mapped exactly \[Hz\].
        f_hz: f64,
    },
}

impl Discretization {
    fn bilinear_constant(self, fs: f64) -> Result<f64, RideError> {
        match self {
            Discretization::Bilinear => Ok(2.0 * fs),
            Discretization::Prewarped { f_hz } => {
                if !(f_hz.is_finite() && f_hz > 0.0 && f_hz < 0.5 * fs) {
                    return Err(RideError::InvalidParameter {
                        name: "prewarp frequency",
                        value: f_hz,
                        reason: "must lie strictly between 0 Hz and fs/2",
                    });
                }
                let w = 2.0 * std::f64::consts::PI * f_hz;
                Ok(w / (w / (2.0 * fs)).tan())
            }
        }
    }
}

/// One digital biquad (B0 + B1 z⁻¹ + B2 z⁻²)/(1 + A1 z⁻¹ + A2 z⁻²) in transposed direct form II.
///
/// The project's one second-order section: the ride weightings build it from analog
/// sections ([`Biquad::from_analog`]), the identification's Butterworth band limit
/// (`crates/identify/src/butterworth.rs`) from its own digital design
/// ([`Biquad::from_coefficients`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Biquad {
    b0: f64,
    b1: f64,
    b2: f64,
    a1: f64,
    a2: f64,
    s1: f64,
    s2: f64,
}

impl Biquad {
    /// Bilinear transform of one analog section with constant `c` \[1/s\] and extra numerator gain
    /// (formulas of docs/ride-indices.md §2.5).
    pub fn from_analog(s: &AnalogSection, c: f64, gain: f64) -> Result<Self, RideError> {
        let [b2, b1, b0] = s.num;
        let [a2, a1, a0] = s.den;
        let c2 = c * c;
        let nb0 = b2 * c2 + b1 * c + b0;
        let nb1 = 2.0 * (b0 - b2 * c2);
        let nb2 = b2 * c2 - b1 * c + b0;
        let na0 = a2 * c2 + a1 * c + a0;
        let na1 = 2.0 * (a0 - a2 * c2);
        let na2 = a2 * c2 - a1 * c + a0;
        if na0 == 0.0 || !na0.is_finite() {
            return Err(RideError::InvalidParameter {
                name: "bilinear denominator A0",
                value: na0,
                reason: "the analog section has a pole at s = -c",
            });
        }
        Ok(Biquad {
            b0: gain * nb0 / na0,
            b1: gain * nb1 / na0,
            b2: gain * nb2 / na0,
            a1: na1 / na0,
            a2: na2 / na0,
            s1: 0.0,
            s2: 0.0,
        })
    }

    /// Section with normalised digital coefficients `b = [B0, B1, B2]`, `a = [A1, A2]`
    /// (A0 = 1), at rest.
    pub fn from_coefficients(b: [f64; 3], a: [f64; 2]) -> Self {
        let ([b0, b1, b2], [a1, a2]) = (b, a);
        Biquad {
            b0,
            b1,
            b2,
            a1,
            a2,
            s1: 0.0,
            s2: 0.0,
        }
    }

    /// Filter one sample (no allocation).
    #[inline]
    pub fn process(&mut self, x: f64) -> f64 {
        let y = self.b0 * x + self.s1;
        self.s1 = self.b1 * x - self.a1 * y + self.s2;
        self.s2 = self.b2 * x - self.a2 * y;
        y
    }

    /// Clear the state (filter at rest).
    pub fn reset(&mut self) {
        self.s1 = 0.0;
        self.s2 = 0.0;
    }

    /// Complex response at `f_hz` \[Hz\] for sample rate `fs` \[Hz\].
    pub fn response(&self, f_hz: f64, fs: f64) -> Complex64 {
        let z1 = Complex64::from_polar(1.0, -2.0 * std::f64::consts::PI * f_hz / fs);
        let z2 = z1 * z1;
        (z1 * self.b1 + z2 * self.b2 + self.b0) / (z1 * self.a1 + z2 * self.a2 + 1.0)
    }
}

/// A restartable biquad cascade at a fixed sample rate.
///
/// State persists between calls, so a signal may be fed sample by sample or in chunks of any size
/// with identical output; [`DigitalFilter::reset`] restarts it at rest.
#[derive(Clone, Debug, PartialEq)]
pub struct DigitalFilter {
    sections: Vec<Biquad>,
    fs: f64,
}

impl DigitalFilter {
    /// Filter one sample (no allocation).
    #[inline]
    pub fn process(&mut self, x: f64) -> f64 {
        self.sections.iter_mut().fold(x, |v, s| s.process(v))
    }

    /// Filter `input` into `output` (same length; the shorter length is used).
    pub fn process_into(&mut self, input: &[f64], output: &mut [f64]) {
        for (o, &x) in output.iter_mut().zip(input) {
            *o = self.process(x);
        }
    }

    /// Filter a whole slice into a new vector.
    pub fn process_vec(&mut self, input: &[f64]) -> Vec<f64> {
        input.iter().map(|&x| self.process(x)).collect()
    }

    /// Clear every section's state.
    pub fn reset(&mut self) {
        self.sections.iter_mut().for_each(Biquad::reset);
    }

    /// Sample rate \[Hz\].
    pub fn fs(&self) -> f64 {
        self.fs
    }

    /// Number of biquad sections.
    pub fn order_sections(&self) -> usize {
        self.sections.len()
    }

    /// Complex response at `f_hz` \[Hz\].
    pub fn response(&self, f_hz: f64) -> Complex64 {
        self.sections
            .iter()
            .fold(Complex64::new(1.0, 0.0), |acc, s| {
                acc * s.response(f_hz, self.fs)
            })
    }
}

/// Largest |(|H_digital| / |H_analog|) − 1| on `points` log-spaced frequencies in
/// [`f_lo`, `f_hi`] \[Hz\] (both > 0). Used to state the warping error of an IIR weighting.
pub fn max_relative_error(
    analog: &AnalogFilter,
    digital: &DigitalFilter,
    f_lo: f64,
    f_hi: f64,
    points: usize,
) -> f64 {
    let n = points.max(2);
    let (l0, l1) = (f_lo.ln(), f_hi.ln());
    (0..n)
        .map(|i| {
            let f = (l0 + (l1 - l0) * i as f64 / (n - 1) as f64).exp();
            let a = analog.magnitude(f);
            if a > 0.0 {
                (digital.response(f).norm() / a - 1.0).abs()
            } else {
                0.0
            }
        })
        .fold(0.0, f64::max)
}

/// Exact frequency-domain weighting of a record sampled at `fs` \[Hz\]: rFFT, multiply every bin by
/// the analog H(j·2π·f), inverse FFT. No frequency warping at any fs.
///
/// A record is zero-padded to twice its length, or, when that is longer than a block
/// ([`FftWeigher`]), weighted in overlapping blocks; either way the product is a linear (not
/// circular) convolution (in blocks, up to the response beyond ±60 s): the result equals the
/// causal analog filter started at rest, like the IIR path, so the same settling time must be
/// discarded (docs/ride-indices.md §2.5).
/// Allocates; meant for offline records.
///
/// For several weightings of one record, [`FftWeigher`] transforms it once.
pub fn weight_fft(x: &[f64], fs: f64, filter: &AnalogFilter) -> Result<Vec<f64>, RideError> {
    if x.is_empty() {
        check_fs(fs)?;
        return Ok(Vec::new());
    }
    let weigher = FftWeigher::new(x.len(), fs)?;
    let mut ws = weigher.workspace();
    weigher.load(&mut ws, x)?;
    weigher.weigh(&mut ws, filter)
}

/// Time each block reaches beyond the samples it yields, on either side \[s\]: the slowest
/// decay of the ISO 8041 weightings is Wf's 0.08 Hz high-pass (τ = 2Q/ω ≈ 2.8 s), so what a
/// block misses of the analog response is below e^(−60/2.8) ≈ 5·10⁻¹⁰ of it; Wb, Wd and Wk
/// (τ ≈ 0.56 s) miss below 10⁻⁴⁶.
pub const BLOCK_GUARD_S: f64 = 60.0;

/// Shortest block \[samples\]: below it a block's transforms cost more in calls than in
/// points (a rate under 8.5 Hz, where 8 · 60 s is fewer samples).
const MIN_BLOCK: usize = 4096;

/// How a record of n samples is cut into transforms of m samples (docs/ride-indices.md §2.5).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Blocks {
    /// Transform length m \[samples\].
    m: usize,
    /// Samples each block reads beyond those it yields, on either side.
    guard: usize,
    /// Samples each block yields.
    step: usize,
    /// Number of blocks.
    count: usize,
}

impl Blocks {
    /// The layout for `n` samples at `fs` \[Hz\]: one transform of 2·n samples when that
    /// is no longer than a block, else blocks, each yielding m − 2·guard samples. A guard is
    /// [`BLOCK_GUARD_S`] of samples, a block the power of two of at least eight guards and
    /// [`MIN_BLOCK`] samples (none at a rate whose block would overflow).
    fn new(n: usize, fs: f64) -> Self {
        // The cast saturates: a rate of 1e300 Hz has no block.
        let guard = (BLOCK_GUARD_S * fs).ceil() as usize;
        let block = guard
            .checked_mul(8)
            .and_then(|b| b.max(MIN_BLOCK).checked_next_power_of_two());
        match block {
            Some(m) if 2 * n > m => {
                let step = m - 2 * guard;
                Blocks {
                    m,
                    guard,
                    step,
                    count: n.div_ceil(step),
                }
            }
            _ => Blocks::whole(n),
        }
    }

    /// One transform of the whole record of `n` samples, zero-padded to 2·n.
    fn whole(n: usize) -> Self {
        Blocks {
            m: 2 * n,
            guard: 0,
            step: n,
            count: 1,
        }
    }

    /// One-sided bins of a transform, m/2 + 1.
    fn bins(&self) -> usize {
        self.m / 2 + 1
    }
}

/// [`weight_fft`] for records of one length: the real FFTs are planned once (planning
/// computes m twiddle factors, as costly as a transform), a record is transformed once for
/// all its weightings ([`FftWeigher::load`]), and the buffers of an [`FftWorkspace`] serve
/// record after record. Spectra are one-sided (m/2 + 1 bins): the record and the weighted
/// result are real, so the negative-frequency half is the complex conjugate. Plans are
/// shared: one weigher serves several threads, each with its own workspace.
///
/// Transforms are of m = 2·n samples (the record zero-padded) up to a block, the power of
/// two of at least 8 · 60 s of samples (2^17 at 200 Hz, so a record of up to 65 536 samples
/// is one transform). A longer record is weighted in overlapping blocks (overlap-save):
/// each block transforms
/// the samples it yields plus 60 s ([`BLOCK_GUARD_S`]) before and after them (zeros beyond
/// the record's ends), and keeps the middle. Against one transform of the whole record, the
/// blocks' results differ only by the response beyond ±60 s, and they keep every buffer a
/// few blocks long: an hour at 200 Hz plans two 131 072-point transforms instead of two of
/// 1.44 M points and touches 16 MB per workspace instead of 35.
#[derive(Clone)]
pub struct FftWeigher {
    n: usize,
    fs: f64,
    blocks: Blocks,
    forward: Arc<dyn RealToComplex<f64>>,
    inverse: Arc<dyn ComplexToReal<f64>>,
}

impl std::fmt::Debug for FftWeigher {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FftWeigher")
            .field("n", &self.n)
            .field("fs", &self.fs)
            .field("blocks", &self.blocks)
            .finish()
    }
}

/// The buffers of one thread's [`FftWeigher`] work (allocated once).
#[derive(Debug)]
pub struct FftWorkspace {
    /// m real samples: a block zero-padded (the forward transform's input, overwritten by
    /// it), then the inverse transform's output.
    real: Vec<f64>,
    /// One-sided spectra of the loaded record's blocks, one after the other.
    spectra: Vec<Complex64>,
    /// The response on the bins.
    response: Vec<Complex64>,
    /// Spectrum × response (the inverse transform's input, overwritten by it).
    product: Vec<Complex64>,
    /// The weighted record, n samples.
    out: Vec<f64>,
    scratch: Vec<Complex64>,
}

impl FftWeigher {
    /// A weigher of records of `n` (> 0) samples at `fs` \[Hz\].
    pub fn new(n: usize, fs: f64) -> Result<Self, RideError> {
        check_fs(fs)?;
        if n == 0 {
            return Err(RideError::TooFewSamples {
                got: 0,
                need: 1,
                reason: "frequency-domain weighting of an empty record".into(),
            });
        }
        let blocks = Blocks::new(n, fs);
        // Planning computes the twiddle factors: the two plans at once.
        let (forward, inverse) = rayon::join(
            || RealFftPlanner::<f64>::new().plan_fft_forward(blocks.m),
            || RealFftPlanner::<f64>::new().plan_fft_inverse(blocks.m),
        );
        Ok(FftWeigher {
            n,
            fs,
            blocks,
            forward,
            inverse,
        })
    }

    /// A weigher of the given layout (tests: one transform of a record longer than a block).
    #[cfg(test)]
    fn with_blocks(n: usize, fs: f64, blocks: Blocks) -> Self {
        FftWeigher {
            n,
            fs,
            blocks,
            forward: RealFftPlanner::<f64>::new().plan_fft_forward(blocks.m),
            inverse: RealFftPlanner::<f64>::new().plan_fft_inverse(blocks.m),
        }
    }

    /// Record length n \[samples\].
    pub fn len(&self) -> usize {
        self.n
    }

    /// Always `false` (a weigher of empty records cannot be built).
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Sample rate \[Hz\].
    pub fn fs(&self) -> f64 {
        self.fs
    }

    /// Transform length m and number of blocks of a record (1: the whole record, m = 2·n).
    pub fn transforms(&self) -> (usize, usize) {
        (self.blocks.m, self.blocks.count)
    }

    /// Buffers for [`Self::load`] and [`Self::weigh`].
    pub fn workspace(&self) -> FftWorkspace {
        let scratch_len = self
            .forward
            .get_scratch_len()
            .max(self.inverse.get_scratch_len());
        let (m, bins) = (self.blocks.m, self.blocks.bins());
        let zero = Complex64::new(0.0, 0.0);
        FftWorkspace {
            real: crate::huge_vec(m, 0.0),
            spectra: crate::huge_vec(bins * self.blocks.count, zero),
            response: crate::huge_vec(bins, zero),
            product: crate::huge_vec(bins, zero),
            out: crate::huge_vec(self.n, 0.0),
            scratch: vec![zero; scratch_len],
        }
    }

    /// Transforms `x` (n samples) into `ws`, block by block, for [`Self::weigh`].
    pub fn load(&self, ws: &mut FftWorkspace, x: &[f64]) -> Result<(), RideError> {
        if x.len() != self.n {
            return Err(RideError::LengthMismatch {
                signal: "weighted record",
                len: x.len(),
                expected: self.n,
            });
        }
        let Blocks { guard, step, .. } = self.blocks;
        let scratch_len = self.forward.get_scratch_len();
        for (b, spectrum) in ws.spectra.chunks_exact_mut(self.blocks.bins()).enumerate() {
            // Samples b·step − guard .. (b + 1)·step + guard, zeros outside the record.
            let (first, last) = (
                (b * step).saturating_sub(guard),
                ((b + 1) * step + guard).min(self.n),
            );
            let at = first + guard - b * step;
            ws.real.fill(0.0);
            ws.real[at..at + last - first].copy_from_slice(&x[first..last]);
            self.forward
                .process_with_scratch(&mut ws.real, spectrum, &mut ws.scratch[..scratch_len])
                .map_err(fft_failed)?;
        }
        Ok(())
    }

    /// The record loaded in `ws` weighted with `filter` \[unit of the record\]: each
    /// block's spectrum times the analog H(j·2π·f_k) on the bins f_k = k·fs/m, inverse FFT,
    /// the samples the block yields. A workspace never loaded holds the all-zero record.
    pub fn weigh(
        &self,
        ws: &mut FftWorkspace,
        filter: &AnalogFilter,
    ) -> Result<Vec<f64>, RideError> {
        self.weigh_in_place(ws, filter).map(<[f64]>::to_vec)
    }

    /// [`Self::weigh`] into the workspace: the weighted record (n samples) lives there
    /// until the next call, and the loaded spectra are kept for another weighting. Spares
    /// a record-long vector per weighting (an hour at 200 Hz: 5.8 MB of fresh pages).
    pub fn weigh_in_place<'w>(
        &self,
        ws: &'w mut FftWorkspace,
        filter: &AnalogFilter,
    ) -> Result<&'w [f64], RideError> {
        let Blocks { m, guard, step, .. } = self.blocks;
        tabulate(&mut ws.response, filter, self.fs / m as f64);
        let scratch_len = self.inverse.get_scratch_len();
        let scale = 1.0 / m as f64;
        let bins = self.blocks.bins();
        for (b, spectrum) in ws.spectra.chunks_exact(bins).enumerate() {
            multiply(spectrum, &ws.response, &mut ws.product);
            // DC and Nyquist of a real signal's spectrum are real: the imaginary part the
            // complex transform gives there adds nothing to the real part of its inverse.
            ws.product[0].im = 0.0;
            ws.product[bins - 1].im = 0.0;
            self.inverse
                .process_with_scratch(
                    &mut ws.product,
                    &mut ws.real,
                    &mut ws.scratch[..scratch_len],
                )
                .map_err(fft_failed)?;
            let first = b * step;
            let out = &mut ws.out[first..(first + step).min(self.n)];
            let kept = &ws.real[guard..guard + out.len()];
            out.iter_mut().zip(kept).for_each(|(o, &v)| *o = v * scale);
        }
        Ok(&ws.out)
    }
}

/// `at(k, H(j·2π·f_k))` for the bins k = 0..`bins`, f_k = k·`df` \[Hz\], in order, four
/// bins at a time ([`AnalogFilter::response_lanes`]).
#[inline(always)]
fn respond(filter: &AnalogFilter, df: f64, bins: usize, mut at: impl FnMut(usize, Complex64)) {
    const L: usize = 4;
    for i in 0..bins / L {
        let f = std::array::from_fn(|l| (i * L + l) as f64 * df);
        for (l, h) in filter.response_lanes::<L>(f).into_iter().enumerate() {
            at(i * L + l, h);
        }
    }
    for k in bins / L * L..bins {
        at(k, filter.response(k as f64 * df));
    }
}

// The weightings' responses, compiled for AVX2 where the CPU has it (same bits: no FMA).
railcosim_simd::multiversion! {
    /// `response_k = H(j·2π·k·df)` on every bin, `df` \[Hz\].
    fn tabulate(response: &mut [Complex64], filter: &AnalogFilter, df: f64) {
        respond(filter, df, response.len(), |k, h| response[k] = h);
    }
}

railcosim_simd::multiversion! {
    /// `product_k = spectrum_k · response_k` on every bin.
    fn multiply(spectrum: &[Complex64], response: &[Complex64], product: &mut [Complex64]) {
        for ((p, s), h) in product.iter_mut().zip(spectrum).zip(response) {
            *p = s * h;
        }
    }
}

/// A real FFT refused its buffers: cannot happen with buffers made by the plan itself.
pub(crate) fn fft_failed(e: realfft::FftError) -> RideError {
    RideError::Fft {
        reason: e.to_string(),
    }
}

#[cfg(test)]
#[path = "filter_tests.rs"]
mod tests;
