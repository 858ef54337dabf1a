//! The identification excitation of target paper §2.4.2 / docs/anfis.md §2.3: band-limited
//! Gaussian white noise (an 8th-order Butterworth low-pass by default) for the damper stroke, scaled to peak at
//! ±4 cm, and for the command, mapped min-max onto the full range [0, 1]; both seeded with
//! the project's generator (`railcosim_runtime::Rng`), 1 kHz.

use super::butterworth::Butterworth;
use super::IdentifyError;
use railcosim_runtime::Rng;

/// Excitation parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExcitationParams {
    /// Seed of both noise streams.
    pub seed: u64,
    /// Sample interval [s].
    pub dt: f64,
    /// Recorded duration [s] (the paper: 50 s).
    pub duration: f64,
    /// Extra lead-in before the record [s]: lets the filters and the damper state forget
    /// their initial conditions.
    pub lead_in: f64,
    /// Peak |stroke| [m] (±4 cm).
    pub x_peak: f64,
    /// Stroke band limit [Hz] (0-2 Hz).
    pub x_band: f64,
    /// Command band limit [Hz] (up to 2 Hz).
    pub c_band: f64,
    /// Order of the Butterworth band limit (even).
    pub filter_order: usize,
}

impl Default for ExcitationParams {
    fn default() -> Self {
        Self {
            seed: 1,
            dt: 1e-3,
            duration: 50.0,
            lead_in: 5.0,
            x_peak: 0.04,
            x_band: 2.0,
            c_band: 2.0,
            filter_order: 8,
        }
    }
}

impl ExcitationParams {
    /// Samples in the lead-in.
    pub fn lead_samples(&self) -> usize {
        (self.lead_in / self.dt).round() as usize
    }
    /// Samples recorded.
    pub fn samples(&self) -> usize {
        (self.duration / self.dt).round() as usize
    }
}

/// Stroke and command series over lead-in plus record.
#[derive(Debug, Clone, PartialEq)]
pub struct Excitation {
    /// Stroke x_k [m].
    pub x: Vec<f64>,
    /// Normalised command c_k [-], held over [t_k, t_k+1].
    pub c: Vec<f64>,
}

fn filtered_noise(
    seed: u64,
    purpose: &str,
    n: usize,
    fc: f64,
    fs: f64,
    order: usize,
) -> Result<Vec<f64>, IdentifyError> {
    let mut f = Butterworth::new(order, fc, fs).ok_or_else(|| {
        IdentifyError::Config(format!("band limit {fc} Hz must be in (0, {}) Hz and the filter order even, 2 to 16 (got {order})", 0.5 * fs))
    })?;
    let mut rng = Rng::derive(seed, purpose);
    // Let the filter settle on the noise before the first kept sample.
    let settle = (5.0 * fs / fc) as usize;
    for _ in 0..settle {
        f.run(rng.normal());
    }
    Ok((0..n).map(|_| f.run(rng.normal())).collect())
}

/// Generates the excitation.
pub fn generate(p: &ExcitationParams) -> Result<Excitation, IdentifyError> {
    if !(p.dt > 0.0 && p.duration > 0.0 && p.lead_in >= 0.0 && p.x_peak > 0.0) {
        return Err(IdentifyError::Config(format!(
            "unusable excitation parameters {p:?}"
        )));
    }
    let n = p.lead_samples() + p.samples();
    let fs = 1.0 / p.dt;
    let mut x = filtered_noise(p.seed, "identify/stroke", n, p.x_band, fs, p.filter_order)?;
    let peak = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    x.iter_mut().for_each(|v| *v *= p.x_peak / peak);
    let mut c = filtered_noise(p.seed, "identify/command", n, p.c_band, fs, p.filter_order)?;
    let (lo, hi) = c
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| {
            (l.min(v), h.max(v))
        });
    c.iter_mut()
        .for_each(|v| *v = ((*v - lo) / (hi - lo)).clamp(0.0, 1.0));
    Ok(Excitation { x, c })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_and_band_limit() {
        let p = ExcitationParams {
            duration: 20.0,
            ..Default::default()
        };
        let e = generate(&p).unwrap();
        assert_eq!(e.x.len(), 25_000);
        let peak = e.x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!((peak - 0.04).abs() < 1e-15);
        let (lo, hi) =
            e.c.iter()
                .fold((1.0f64, 0.0f64), |(l, h), &v| (l.min(v), h.max(v)));
        assert_eq!((lo, hi), (0.0, 1.0));
        // Band limit: bounded stroke rate, and the rate rms below 2π f_b times the stroke
        // rms (it would be far above it for a broadband signal).
        let rms = |v: &[f64]| (v.iter().map(|a| a * a).sum::<f64>() / v.len() as f64).sqrt();
        let vel: Vec<f64> = e.x.windows(2).map(|w| (w[1] - w[0]) / p.dt).collect();
        let vmax = vel.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(vmax < 1.0, "peak stroke rate {vmax} m/s");
        assert!(
            rms(&vel) < 2.0 * std::f64::consts::PI * 2.0 * rms(&e.x),
            "{} vs {}",
            rms(&vel),
            rms(&e.x)
        );
        // Seeded: same seed, same series; another seed, another one.
        assert_eq!(generate(&p).unwrap(), e);
        assert_ne!(
            generate(&ExcitationParams { seed: 2, ..p }).unwrap().x[100],
            e.x[100]
        );
    }
}
