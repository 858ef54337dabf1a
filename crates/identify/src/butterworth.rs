//! An even-order Butterworth low-pass as a cascade of biquads (bilinear transform with
//! pre-warping, direct form II transposed): the band limit of the identification
//! excitation.

use std::f64::consts::PI;

/// One second-order section.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Biquad {
    b0: f64,
    b1: f64,
    b2: f64,
    a1: f64,
    a2: f64,
    z1: f64,
    z2: f64,
}

impl Biquad {
    /// Low-pass section with cut-off `fc` [Hz] at sample rate `fs` [Hz] and quality `q`.
    fn low_pass(fc: f64, fs: f64, q: f64) -> Self {
        let w0 = 2.0 * PI * fc / fs;
        let (sin, cos) = w0.sin_cos();
        let alpha = sin / (2.0 * q);
        let a0 = 1.0 + alpha;
        let b1 = (1.0 - cos) / a0;
        Self {
            b0: 0.5 * b1,
            b1,
            b2: 0.5 * b1,
            a1: -2.0 * cos / a0,
            a2: (1.0 - alpha) / a0,
            z1: 0.0,
            z2: 0.0,
        }
    }

    #[inline]
    fn run(&mut self, x: f64) -> f64 {
        let y = self.b0 * x + self.z1;
        self.z1 = self.b1 * x - self.a1 * y + self.z2;
        self.z2 = self.b2 * x - self.a2 * y;
        y
    }
}

/// Butterworth low-pass filter of even order.
#[derive(Debug, Clone, PartialEq)]
pub struct Butterworth {
    sections: Vec<Biquad>,
}

impl Butterworth {
    /// Filter of `order` (even, 2 to 16) with cut-off `fc` [Hz] (−3 dB) at sample rate
    /// `fs` [Hz]; needs 0 < fc < fs/2.
    pub fn new(order: usize, fc: f64, fs: f64) -> Option<Self> {
        if !(fc > 0.0
            && fs.is_finite()
            && fc < 0.5 * fs
            && (2..=16).contains(&order)
            && order.is_multiple_of(2))
        {
            return None;
        }
        // Pole pair k of an order-n Butterworth: Q = 1 / (2 cos((2k − 1) π / (2n))).
        let n = order as f64;
        let sections = (1..=order / 2)
            .map(|k| {
                let q = 1.0 / (2.0 * ((2.0 * k as f64 - 1.0) * PI / (2.0 * n)).cos());
                Biquad::low_pass(fc, fs, q)
            })
            .collect();
        Some(Self { sections })
    }

    /// Filters one sample.
    #[inline]
    pub fn run(&mut self, x: f64) -> f64 {
        self.sections.iter_mut().fold(x, |v, s| s.run(v))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Steady-state gain at frequency f [Hz].
    fn gain(order: usize, fc: f64, f: f64) -> f64 {
        let fs = 1000.0;
        let mut b = Butterworth::new(order, fc, fs).unwrap();
        let n = 20_000;
        let mut peak: f64 = 0.0;
        for k in 0..n {
            let y = b.run((2.0 * PI * f * k as f64 / fs).sin());
            if k > n / 2 {
                peak = peak.max(y.abs());
            }
        }
        peak
    }

    #[test]
    fn butterworth_magnitude() {
        // |H| = 1/sqrt(1 + (f/fc)^(2n)): 1 at DC, 0.707 at fc, 1/sqrt(1 + 2^(2n)) at 2 fc.
        for order in [4, 8] {
            assert!((gain(order, 2.0, 0.2) - 1.0).abs() < 1e-3);
            assert!(
                (gain(order, 2.0, 2.0) - 0.5f64.sqrt()).abs() < 5e-3,
                "{order}"
            );
            let at2 = 1.0 / (1.0 + 2f64.powi(2 * order as i32)).sqrt();
            assert!(
                (gain(order, 2.0, 4.0) - at2).abs() < 0.1 * at2 + 1e-4,
                "{order}"
            );
        }
        assert!(Butterworth::new(8, 600.0, 1000.0).is_none());
        assert!(Butterworth::new(3, 2.0, 1000.0).is_none());
    }
}
