//! The paper's deterministic input, Eq. 19-20: a three-harmonic cusp ("dipped joint")
//! profile with a 25 m period (docs/vehicle-model.md §4.1).

use crate::profile::{Profile, ProfileSample};
use std::f64::consts::PI;

/// Z(x) = (4A/pi) [ cos(W x)/3 - cos(2 W x)/15 + cos(3 W x)/35 ], W = 2 pi / wavelength,
/// identical on both rails, faded in linearly over `fade_in` from x = 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HarmonicProfile {
    /// Amplitude A [m]; peak-to-peak is 0.922 A and rms 0.307 A. Default 10 mm (docs/vehicle-model.md §4.1
    /// proposal; the paper does not give A).
    pub amplitude: f64,
    /// Period [m] (paper: 25 m).
    pub wavelength: f64,
    /// Linear fade-in length from x = 0 [m] (reference script: 50 m); 0 disables it.
    pub fade_in: f64,
}

impl Default for HarmonicProfile {
    fn default() -> Self {
        Self {
            amplitude: 0.010,
            wavelength: 25.0,
            fade_in: 50.0,
        }
    }
}

impl HarmonicProfile {
    /// Profile height and slope without the fade-in: (Z [m], dZ/dx [-]).
    pub fn raw(&self, x: f64) -> (f64, f64) {
        let w = 2.0 * PI / self.wavelength;
        let c = 4.0 * self.amplitude / PI;
        let (s1, c1) = (w * x).sin_cos();
        let (s2, c2) = (2.0 * w * x).sin_cos();
        let (s3, c3) = (3.0 * w * x).sin_cos();
        let z = c * (c1 / 3.0 - c2 / 15.0 + c3 / 35.0);
        let dz = c * w * (-s1 / 3.0 + 2.0 * s2 / 15.0 - 3.0 * s3 / 35.0);
        (z, dz)
    }
}

/// Linear fade-in weight and its slope at `x` over `[0, len]`.
pub fn fade(x: f64, len: f64) -> (f64, f64) {
    if len <= 0.0 || x >= len {
        (1.0, 0.0)
    } else if x <= 0.0 {
        (0.0, 0.0)
    } else {
        (x / len, 1.0 / len)
    }
}

impl Profile for HarmonicProfile {
    fn sample(&self, x: f64) -> ProfileSample {
        let (z, dz) = self.raw(x);
        let (w, dw) = fade(x, self.fade_in);
        ProfileSample::vertical(z, dz).faded(w, dw)
    }

    fn describe(&self) -> String {
        format!(
            "eq19 harmonic cusp: A = {} m, wavelength = {} m, fade-in = {} m",
            self.amplitude, self.wavelength, self.fade_in
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn extremes_and_rms_match_spec() {
        let p = HarmonicProfile {
            fade_in: 0.0,
            ..Default::default()
        };
        let n = 25_000;
        let (mut lo, mut hi, mut ss) = (f64::MAX, f64::MIN, 0.0);
        for i in 0..n {
            let (z, _) = p.raw(25.0 * i as f64 / n as f64);
            lo = lo.min(z);
            hi = hi.max(z);
            ss += z * z;
        }
        let a = p.amplitude;
        assert!((hi / a - 0.376).abs() < 2e-3, "max {}", hi / a);
        assert!((lo / a + 0.546).abs() < 2e-3, "min {}", lo / a);
        assert!(((ss / n as f64).sqrt() / a - 0.307).abs() < 1e-3);
    }

    #[test]
    fn slope_is_the_derivative() {
        let p = HarmonicProfile::default();
        for &x in &[3.0, 47.0, 61.3, 80.0] {
            let h = 1e-5;
            let fd = (p.sample(x + h).z_left - p.sample(x - h).z_left) / (2.0 * h);
            assert!((fd - p.sample(x).dz_left).abs() < 1e-8, "x = {x}");
        }
    }
}
