//! Shared test helpers.
#![allow(dead_code)]

use std::f64::consts::PI;

/// `n` samples of a·sin(2π f t) at `fs` [Hz].
pub fn tone(a: f64, f: f64, fs: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| a * (2.0 * PI * f * k as f64 / fs).sin())
        .collect()
}

/// Sum of tones (amplitude [m/s²], frequency [Hz]).
pub fn tones(parts: &[(f64, f64)], fs: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| {
            let t = k as f64 / fs;
            parts
                .iter()
                .map(|(a, f)| a * (2.0 * PI * f * t).sin())
                .sum()
        })
        .collect()
}

/// Relative error (x − reference)/reference.
pub fn rel(x: f64, reference: f64) -> f64 {
    (x - reference) / reference
}

/// Assert |rel| ≤ tol with a message.
#[track_caller]
pub fn assert_rel(what: &str, x: f64, reference: f64, tol: f64) {
    let e = rel(x, reference);
    assert!(
        e.abs() <= tol,
        "{what}: got {x}, expected {reference}, relative error {e:.3e} > {tol:.1e}"
    );
}

/// Deterministic pseudo-random numbers in [-1, 1) (xorshift64*).
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed.max(1))
    }
    pub fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let v = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D);
        (v >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}
