//! The paper's Eq. 34 bump, in the general form of docs/vehicle-model.md §5.

use crate::profile::{Profile, ProfileSample};
use std::f64::consts::PI;

/// z(x) = sign * a * sin(pi (x - start) / length) on [start, start + length], else 0.
///
/// The paper writes z_r = a [u(t-5) - u(t-10)] sin(0.2 pi t), a = 0.1 m: on [5, 10] s that is
/// a 0.1 m *dip* (sign = -1) lasting 5 s. In space the width is `length` traversed at V, so
/// the paper's 0.1 Hz case is V = 1 m/s with length 5 m starting 5 m ahead of the wheel, and
/// the "1 Hz" variant a 0.5 s event.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bump {
    /// Amplitude a [m] (paper: 0.1 m).
    pub amplitude: f64,
    /// Track position where the event starts [m].
    pub start: f64,
    /// Length of the event along the track [m] (paper: c = 5 m).
    pub length: f64,
    /// -1 for the dip as written in the paper, +1 for a bump.
    pub sign: f64,
}

impl Default for Bump {
    fn default() -> Self {
        Self {
            amplitude: 0.1,
            start: 5.0,
            length: 5.0,
            sign: -1.0,
        }
    }
}

impl Profile for Bump {
    fn sample(&self, x: f64) -> ProfileSample {
        let s = x - self.start;
        if !(0.0..=self.length).contains(&s) || self.length <= 0.0 {
            return ProfileSample::default();
        }
        let k = PI / self.length;
        let (sn, cs) = (k * s).sin_cos();
        let a = self.sign * self.amplitude;
        ProfileSample::vertical(a * sn, a * k * cs)
    }

    fn describe(&self) -> String {
        format!(
            "eq34 half-sine: a = {} m, sign = {}, from x = {} m over {} m",
            self.amplitude, self.sign, self.start, self.length
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_dip_at_one_metre_per_second() {
        // At V = 1 m/s the wheel at x = t sees the paper's sin(0.2 pi t) on [5, 10].
        let b = Bump::default();
        for &t in &[5.5, 7.5, 9.9] {
            let paper = 0.1 * (0.2 * PI * t).sin();
            assert!((b.sample(t).z_left - paper).abs() < 1e-12);
        }
        assert_eq!(b.sample(4.9).z_left, 0.0);
        assert_eq!(b.sample(10.1).z_left, 0.0);
    }
}
