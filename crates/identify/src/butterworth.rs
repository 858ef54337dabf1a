//! An even-order Butterworth low-pass as a cascade of biquads (bilinear transform with
//! pre-warping, direct form II transposed): the band limit of the identification
//! excitation. The section is the ride crate's [`Biquad`] (one second-order section in
//! the project); only the design of its coefficients is here.

use railcosim_ride::filter::Biquad;
use std::f64::consts::PI;

/// Low-pass section with cut-off `fc` [Hz] at sample rate `fs` [Hz] and quality `q`: the
/// bilinear transform of 1 / (s²/ω0² + s/(Q ω0) + 1) pre-warped at `fc` (the audio-EQ
/// cookbook form), run by the ride crate's one second-order section.
fn low_pass(fc: f64, fs: f64, q: f64) -> Biquad {
    let w0 = 2.0 * PI * fc / fs;
    let (sin, cos) = w0.sin_cos();
    let alpha = sin / (2.0 * q);
    let a0 = 1.0 + alpha;
    let b1 = (1.0 - cos) / a0;
    Biquad::from_coefficients(
        [0.5 * b1, b1, 0.5 * b1],
        [-2.0 * cos / a0, (1.0 - alpha) / a0],
    )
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
                low_pass(fc, fs, q)
            })
            .collect();
        Some(Self { sections })
    }

    /// Filters one sample.
    #[inline]
    pub fn run(&mut self, x: f64) -> f64 {
        self.sections.iter_mut().fold(x, |v, s| s.process(v))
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
    fn the_cookbook_section_is_the_prewarped_bilinear_transform_of_the_analog_one() {
        use railcosim_ride::filter::AnalogSection;
        let (fc, fs, q) = (2.0, 1000.0, 1.3066);
        let w = 2.0 * PI * fc;
        let analog = AnalogSection {
            num: [0.0, 0.0, 1.0],
            den: [1.0 / (w * w), 1.0 / (q * w), 1.0],
        };
        let c = w / (w / (2.0 * fs)).tan();
        let via_analog = Biquad::from_analog(&analog, c, 1.0).unwrap();
        let cookbook = low_pass(fc, fs, q);
        for f in [0.0, 0.5, 2.0, 10.0, 100.0, 499.0] {
            let (a, b) = (cookbook.response(f, fs), via_analog.response(f, fs));
            assert!(
                (a - b).norm() <= 1e-9 * b.norm().max(1e-6),
                "{f} Hz: {a} vs {b}"
            );
        }
        // Pre-warped at fc: the analog |H(j ω0)| = Q holds exactly there.
        assert!((cookbook.response(fc, fs).norm() - q).abs() < 1e-9);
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
