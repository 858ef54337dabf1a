//! [`WelchStream`]: the Welch PSD of [`crate::psd::welch`] fed one sample at a time, in memory
//! of one segment (for the plots of hours-long runs). Segments start at samples 0, step,
//! 2·step, ... exactly as in the batch form, and each is mean-removed, tapered and transformed
//! with the same operations in the same order, so the result is bit-identical.

use std::sync::Arc;

use rustfft::num_complex::Complex64;
use rustfft::{Fft, FftPlanner};

use crate::filter::check_fs;
use crate::psd::{Psd, WelchConfig, Window};
use crate::RideError;

/// Streaming Welch estimate of a one-sided PSD.
pub struct WelchStream {
    fs: f64,
    l: usize,
    step: usize,
    w: Vec<f64>,
    u: f64,
    fft: Arc<dyn Fft<f64>>,
    ring: Vec<f64>,
    n: usize,
    acc: Vec<f64>,
    buf: Vec<Complex64>,
    /// FFT scratch, allocated once (so `push` never allocates).
    scratch: Vec<Complex64>,
    segments: usize,
}

impl std::fmt::Debug for WelchStream {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("WelchStream")
            .field("segment", &self.l)
            .field("segments", &self.segments)
            .finish()
    }
}

impl WelchStream {
    /// A stream at `fs` [Hz] with the segments of `cfg` (checked as [`crate::psd::welch`]).
    pub fn new(fs: f64, cfg: &WelchConfig) -> Result<Self, RideError> {
        check_fs(fs)?;
        // The batch form checks the settings; one segment of zeros passes them.
        let l = ((cfg.segment_s * fs).round() as usize).max(2);
        if !(cfg.segment_s.is_finite() && cfg.segment_s > 0.0 && (0.0..1.0).contains(&cfg.overlap))
        {
            crate::psd::welch(&[], fs, cfg)?;
        }
        let step = (l - (cfg.overlap * l as f64).round() as usize).max(1);
        let w: Vec<f64> = match cfg.window {
            Window::Hann => (0..l)
                .map(|i| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * i as f64 / l as f64).cos())
                .collect(),
            Window::Rectangular => vec![1.0; l],
        };
        let u: f64 = w.iter().map(|v| v * v).sum();
        let fft = FftPlanner::<f64>::new().plan_fft_forward(l);
        let scratch = vec![Complex64::new(0.0, 0.0); fft.get_inplace_scratch_len()];
        Ok(Self {
            fs,
            l,
            step,
            w,
            u,
            fft,
            ring: vec![0.0; l],
            n: 0,
            acc: vec![0.0; l / 2 + 1],
            buf: vec![Complex64::new(0.0, 0.0); l],
            scratch,
            segments: 0,
        })
    }

    /// One sample (unit of the signal).
    pub fn push(&mut self, x: f64) {
        self.ring[self.n % self.l] = x;
        self.n += 1;
        if self.n >= self.l && (self.n - self.l).is_multiple_of(self.step) {
            self.segment();
        }
    }

    fn segment(&mut self) {
        let (l, first) = (self.l, self.n % self.l);
        let ordered = || self.ring[first..].iter().chain(&self.ring[..first]);
        let m = ordered().sum::<f64>() / l as f64;
        for ((b, &v), &wi) in self.buf.iter_mut().zip(ordered()).zip(&self.w) {
            *b = Complex64::new((v - m) * wi, 0.0);
        }
        self.fft
            .process_with_scratch(&mut self.buf, &mut self.scratch);
        for (k, a) in self.acc.iter_mut().enumerate() {
            let one_sided = if k == 0 || 2 * k == l { 1.0 } else { 2.0 };
            *a += one_sided * self.buf[k].norm_sqr() / (self.fs * self.u);
        }
        self.segments += 1;
    }

    /// The PSD of the samples pushed; an error until one full segment has been seen.
    pub fn psd(&self) -> Result<Psd, RideError> {
        if self.segments == 0 {
            return Err(RideError::TooFewSamples {
                got: self.n,
                need: self.l,
                reason: "the Welch PSD needs one full segment".into(),
            });
        }
        let df = self.fs / self.l as f64;
        Ok(Psd {
            df,
            freq: (0..self.acc.len()).map(|k| k as f64 * df).collect(),
            density: self.acc.iter().map(|a| a / self.segments as f64).collect(),
            segments: self.segments,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streamed_psd_equals_the_batch_one() {
        let fs = 200.0;
        let x: Vec<f64> = (0..7_777)
            .map(|k| (k as f64 * 0.37).sin() + 0.1 * ((k * k) % 17) as f64)
            .collect();
        let cfg = WelchConfig::default();
        let mut s = WelchStream::new(fs, &cfg).unwrap();
        for &v in &x {
            s.push(v);
        }
        assert_eq!(s.psd().unwrap(), crate::psd::welch(&x, fs, &cfg).unwrap());
        let mut short = WelchStream::new(fs, &cfg).unwrap();
        short.push(1.0);
        assert!(short.psd().is_err());
    }
}
