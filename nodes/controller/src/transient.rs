//! Transient metrics of a bump response that returns to zero (carbody velocity or
//! acceleration), docs/damper-and-control.md §5.4 "first-peak" definitions (MATLAB `stepinfo` assumes a
//! non-zero final value and does not apply):
//!
//! * p1: the first local extremum after |y| first exceeds 1 % of max|y|;
//! * rise time: t(|y| reaches 90 % of |p1|) − t(|y| reaches 10 % of |p1|) on the edge
//!   leading to p1 (crossings linearly interpolated between samples);
//! * overshoot: 100 · (largest excursion of the opposite sign after p1) / |p1| [%];
//! * settling time: last time |y| exceeds 2 % of max|y|, measured from the bump onset t0.

use serde::Serialize;

/// Metric definitions, as printed beside the comparison table.
pub const DEFINITIONS: &str = "\
first-peak metrics (docs/damper-and-control.md §5.4), on the carbody velocity above the front damper:
  p1         first local extremum after |y| first exceeds 1 % of max|y|
  rise       t(|y| = 90 % |p1|) - t(|y| = 10 % |p1|) on the edge leading to p1 (interpolated)
  settling   last time |y| > 2 % of max|y|, from the bump onset t0
  overshoot  100 x (largest opposite-sign excursion after p1) / |p1|
  max force  largest |total secondary damper force| on the carbody over the run (both dampers)";

/// Metrics of one response.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FirstPeak {
    /// First peak value p1 (signal units).
    pub p1: f64,
    /// Time of p1 [s].
    pub t_p1: f64,
    /// Largest |y| [signal units].
    pub max_abs: f64,
    /// Rise time [s].
    pub rise_s: f64,
    /// Settling time from the onset [s].
    pub settling_s: f64,
    /// Overshoot [%].
    pub overshoot_pct: f64,
}

/// Time at which `|y|` first reaches `level` on [i0, i1], interpolated.
fn crossing(t: &[f64], y: &[f64], i0: usize, i1: usize, level: f64) -> Option<f64> {
    for k in i0..=i1 {
        if y[k].abs() >= level {
            if k == 0 {
                return Some(t[0]);
            }
            let (a, b) = (y[k - 1].abs(), y[k].abs());
            let f = if b > a {
                ((level - a) / (b - a)).clamp(0.0, 1.0)
            } else {
                1.0
            };
            return Some(t[k - 1] + f * (t[k] - t[k - 1]));
        }
    }
    None
}

/// First-peak metrics of `y` sampled at times `t` [s] for a bump starting at `t0` [s].
/// `None` for empty, mismatched or all-zero signals, or one without a turning point.
pub fn first_peak(t: &[f64], y: &[f64], t0: f64) -> Option<FirstPeak> {
    let n = y.len();
    if n < 3 || t.len() != n {
        return None;
    }
    let max_abs = y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if !(max_abs > 0.0 && max_abs.is_finite()) {
        return None;
    }
    let i0 = y.iter().position(|v| v.abs() > 0.01 * max_abs)?;
    let dir = y[i0].signum();
    // Walk along the edge until |y| stops growing in the direction of the excursion.
    let mut ip = i0;
    while ip + 1 < n && (y[ip + 1] - y[ip]) * dir > 0.0 {
        ip += 1;
    }
    if ip + 1 == n {
        return None;
    }
    let p1 = y[ip];
    let lo = crossing(t, y, i0.saturating_sub(1), ip, 0.1 * p1.abs())?;
    let hi = crossing(t, y, i0.saturating_sub(1), ip, 0.9 * p1.abs())?;
    let opposite = y[ip + 1..].iter().map(|v| -dir * v).fold(0.0f64, f64::max);
    let last = y.iter().rposition(|v| v.abs() > 0.02 * max_abs)?;
    Some(FirstPeak {
        p1,
        t_p1: t[ip],
        max_abs,
        rise_s: hi - lo,
        settling_s: (t[last] - t0).max(0.0),
        overshoot_pct: 100.0 * opposite / p1.abs(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn damped_oscillation_has_the_analytic_metrics() {
        // y = e^(−στ) sin(ωτ) after t0 = 1 s: the first peak at ωτ = atan(ω/σ), the opposite
        // one half a period later, so overshoot = 100 e^(−σπ/ω).
        let (sigma, w, t0) = (0.5, 2.0 * std::f64::consts::PI, 1.0);
        let dt = 1e-4;
        let t: Vec<f64> = (0..100_000).map(|k| k as f64 * dt).collect();
        let y: Vec<f64> = t
            .iter()
            .map(|&t| {
                if t < t0 {
                    0.0
                } else {
                    (-(sigma) * (t - t0)).exp() * (w * (t - t0)).sin()
                }
            })
            .collect();
        let m = first_peak(&t, &y, t0).unwrap();
        let tp = (w / sigma).atan() / w;
        assert!((m.t_p1 - (t0 + tp)).abs() < 2e-4, "{m:?}");
        let expect = 100.0 * (-sigma * std::f64::consts::PI / w).exp();
        assert!(
            (m.overshoot_pct - expect).abs() < 0.05,
            "{} vs {expect}",
            m.overshoot_pct
        );
        // Settling: the envelope e^(−στ) falls below 2 % of max|y| at about ln(50 max)/σ.
        let settle = (1.0 / (0.02 * m.max_abs)).ln() / sigma;
        assert!(
            (m.settling_s - settle).abs() < 0.6,
            "{} vs {settle}",
            m.settling_s
        );
        // Rise on the first edge: between the 10 % and 90 % crossings of p1.
        assert!(m.rise_s > 0.0 && m.rise_s < tp);
    }

    #[test]
    fn negative_first_peak_and_degenerate_signals() {
        let t: Vec<f64> = (0..1000).map(|k| k as f64 * 1e-2).collect();
        let y: Vec<f64> = t
            .iter()
            .map(|&t| -(t * 2.0).sin() * (-0.3 * t).exp())
            .collect();
        let m = first_peak(&t, &y, 0.0).unwrap();
        assert!(m.p1 < 0.0 && m.overshoot_pct > 0.0 && m.overshoot_pct < 100.0);
        assert!(first_peak(&t, &vec![0.0; 1000], 0.0).is_none());
        assert!(first_peak(&t[..2], &y[..2], 0.0).is_none());
        // A monotone signal has no turning point.
        let ramp: Vec<f64> = t.to_vec();
        assert!(first_peak(&t, &ramp, 0.0).is_none());
    }
}
