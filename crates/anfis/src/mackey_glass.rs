//! Mackey–Glass chaotic time series and Jang's prediction dataset (docs/anfis.md §3.4; Jang 1993;
//! MATLAB `mgtsdemo`).
//!
//! ```text
//! dx/dt = β x(t−τ)/(1 + x(t−τ)^n) − γ x(t),   β = 0.2, γ = 0.1, n = 10, τ = 17
//! x(0) = 1.2,  x(t) = 0 for t < 0
//! ```
//!
//! integrated by classical RK4 with step Δt = 0.1 and sampled at integer t. How the
//! delayed term is taken at the RK4 stages is not specified anywhere, and the series is
//! chaotic, so two variants are offered ([`DelayVariant`]); [`DelayVariant::Interp`]
//! reproduces the project's golden series.

use crate::dataset::Dataset;
use crate::error::{AnfisError, Result};

/// How `x(t − τ)` is evaluated at the four RK4 stages of the step from `t_n` to `t_n + Δt`
/// (`L = τ/Δt` steps back).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DelayVariant {
    /// `x[n−L]` for all four stages.
    Hold,
    /// Stage 1: `x[n−L]`; stages 2 and 3: `(x[n−L] + x[n−L+1])/2`; stage 4: `x[n−L+1]`.
    /// The golden series of the project.
    #[default]
    Interp,
}

/// Parameters of the Mackey–Glass generator. Times in the equation's time unit.
#[derive(Debug, Clone, PartialEq)]
pub struct MackeyGlassParams {
    /// Production rate β (default 0.2).
    pub beta: f64,
    /// Decay rate γ (default 0.1).
    pub gamma: f64,
    /// Hill exponent n (default 10).
    pub exponent: i32,
    /// Delay τ (default 17); `τ/Δt` must be an integer.
    pub tau: f64,
    /// RK4 step Δt (default 0.1); `1/Δt` must be an integer.
    pub dt: f64,
    /// Initial value x(0) (default 1.2).
    pub x0: f64,
    /// Value of x(t) for t < 0 (default 0).
    pub history: f64,
    /// Last integer time of the series, inclusive (default 1200; Jang used 2000).
    pub t_end: usize,
    /// Delay evaluation at the RK4 stages (default [`DelayVariant::Interp`]).
    pub variant: DelayVariant,
}

impl Default for MackeyGlassParams {
    fn default() -> Self {
        Self {
            beta: 0.2,
            gamma: 0.1,
            exponent: 10,
            tau: 17.0,
            dt: 0.1,
            x0: 1.2,
            history: 0.0,
            t_end: 1200,
            variant: DelayVariant::Interp,
        }
    }
}

/// Number of whole steps in `span / dt`, if it is an integer to 1e-9.
fn whole_steps(span: f64, dt: f64) -> Option<usize> {
    let r = span / dt;
    let n = r.round();
    ((r - n).abs() < 1e-9 && (1.0..1e9).contains(&n)).then_some(n as usize)
}

/// The series `x(0), x(1), …, x(t_end)` (one sample per time unit).
///
/// # Errors
/// [`AnfisError::InvalidOption`] if `Δt` does not divide 1 or τ into whole steps or a
/// parameter is not finite.
pub fn generate(p: &MackeyGlassParams) -> Result<Vec<f64>> {
    for (name, v) in [
        ("beta", p.beta),
        ("gamma", p.gamma),
        ("x0", p.x0),
        ("history", p.history),
    ] {
        if !v.is_finite() {
            return Err(AnfisError::InvalidOption {
                name,
                value: v,
                reason: "must be finite",
            });
        }
    }
    if !(p.dt.is_finite() && p.dt > 0.0) {
        return Err(AnfisError::InvalidOption {
            name: "dt",
            value: p.dt,
            reason: "must be finite and > 0",
        });
    }
    let per_unit = whole_steps(1.0, p.dt).ok_or(AnfisError::InvalidOption {
        name: "dt",
        value: p.dt,
        reason: "1/dt must be a whole number",
    })?;
    let lag = whole_steps(p.tau, p.dt).ok_or(AnfisError::InvalidOption {
        name: "tau",
        value: p.tau,
        reason: "tau/dt must be a whole number >= 1",
    })?;
    let n_steps = p.t_end * per_unit;
    let mut x = Vec::with_capacity(n_steps + 1);
    x.push(p.x0);
    let hist = |x: &[f64], k: isize| -> f64 {
        if k < 0 {
            p.history
        } else {
            x[k as usize]
        }
    };
    let f = |xv: f64, xd: f64| p.beta * xd / (1.0 + xd.powi(p.exponent)) - p.gamma * xv;
    let h = p.dt;
    for n in 0..n_steps {
        let back = n as isize - lag as isize;
        let d0 = hist(&x, back);
        let d1 = hist(&x, back + 1);
        let (d_mid, d_end) = match p.variant {
            DelayVariant::Hold => (d0, d0),
            DelayVariant::Interp => (0.5 * (d0 + d1), d1),
        };
        let xn = x[n];
        let k1 = f(xn, d0);
        let k2 = f(xn + 0.5 * h * k1, d_mid);
        let k3 = f(xn + 0.5 * h * k2, d_mid);
        let k4 = f(xn + h * k3, d_end);
        x.push(xn + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4));
    }
    Ok(x.into_iter().step_by(per_unit).collect())
}

/// Delay-embedding dataset from a series sampled at integer t: for every
/// `t = t_first ..= t_last`, inputs `[x(t − lags[0]), x(t − lags[1]), …]` and target
/// `x(t + horizon)`.
///
/// # Errors
/// [`AnfisError::InvalidOption`] if a lag exceeds `t_first`, the range is empty, or the
/// series is too short for `t_last + horizon`; [`AnfisError::NoInputs`] for no lags.
pub fn embed(
    series: &[f64],
    lags: &[usize],
    horizon: usize,
    t_first: usize,
    t_last: usize,
) -> Result<Dataset> {
    if lags.is_empty() {
        return Err(AnfisError::NoInputs);
    }
    if let Some(&lag) = lags.iter().find(|&&l| l > t_first) {
        return Err(AnfisError::InvalidOption {
            name: "lags",
            value: lag as f64,
            reason: "every lag must be <= t_first",
        });
    }
    if t_last < t_first {
        return Err(AnfisError::InvalidOption {
            name: "t_last",
            value: t_last as f64,
            reason: "must be >= t_first",
        });
    }
    if t_last + horizon >= series.len() {
        return Err(AnfisError::InvalidOption {
            name: "t_last",
            value: t_last as f64,
            reason: "t_last + horizon is beyond the end of the series",
        });
    }
    let mut inputs = Vec::with_capacity((t_last - t_first + 1) * lags.len());
    let mut targets = Vec::with_capacity(t_last - t_first + 1);
    for t in t_first..=t_last {
        inputs.extend(lags.iter().map(|&l| series[t - l]));
        targets.push(series[t + horizon]);
    }
    Dataset::new(lags.len(), inputs, targets)
}

/// Jang's Mackey–Glass task (P = 6): `[x(t−18), x(t−12), x(t−6), x(t)] → x(t+6)` for
/// `t = 118 … 1117` (1000 pairs); returns `(training, checking)` = first and last 500.
///
/// # Errors
/// [`AnfisError::InvalidOption`] if the series ends before t = 1123.
pub fn jang_datasets(series: &[f64]) -> Result<(Dataset, Dataset)> {
    let lags = [18, 12, 6, 0];
    Ok((
        embed(series, &lags, 6, 118, 617)?,
        embed(series, &lags, 6, 618, 1117)?,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn before_the_delay_arrives_the_decay_is_exponential() {
        // x(t−τ) = 0 for t < τ (both variants): x(t) = 1.2 e^{−0.1 t}, RK4 error ~1e-9.
        for variant in [DelayVariant::Hold, DelayVariant::Interp] {
            let s = generate(&MackeyGlassParams {
                t_end: 16,
                variant,
                ..MackeyGlassParams::default()
            })
            .unwrap();
            assert_eq!(s.len(), 17);
            for (t, &x) in s.iter().enumerate() {
                let exact = 1.2 * (-0.1 * t as f64).exp();
                assert!((x - exact).abs() < 1e-9, "t = {t}");
            }
        }
    }

    #[test]
    fn variants_differ_once_the_delay_matters() {
        let a = generate(&MackeyGlassParams {
            t_end: 300,
            variant: DelayVariant::Hold,
            ..MackeyGlassParams::default()
        })
        .unwrap();
        let b = generate(&MackeyGlassParams {
            t_end: 300,
            ..MackeyGlassParams::default()
        })
        .unwrap();
        assert_eq!(a[16], b[16]);
        assert!((a[300] - b[300]).abs() > 1e-6);
    }

    #[test]
    fn bad_steps_are_rejected() {
        let p = MackeyGlassParams {
            dt: 0.3,
            ..MackeyGlassParams::default()
        };
        assert!(matches!(
            generate(&p),
            Err(AnfisError::InvalidOption { name: "dt", .. })
        ));
        let p = MackeyGlassParams {
            tau: 17.05,
            ..MackeyGlassParams::default()
        };
        assert!(matches!(
            generate(&p),
            Err(AnfisError::InvalidOption { name: "tau", .. })
        ));
        assert!(jang_datasets(&[0.0; 1123]).is_err());
        assert!(embed(&[0.0; 50], &[10], 1, 5, 20).is_err());
    }

    #[test]
    fn embedding_layout() {
        let s: Vec<f64> = (0..30).map(|t| t as f64).collect();
        let d = embed(&s, &[4, 0], 2, 5, 7).unwrap();
        assert_eq!(d.len(), 3);
        assert_eq!(d.input(0).unwrap(), &[1.0, 5.0]);
        assert_eq!(d.target(2), Some(9.0));
    }
}
