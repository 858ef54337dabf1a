//! Plain statistics: rms, percentiles and the percentage reduction index (PRI).

use serde::{Deserialize, Serialize};

use crate::RideError;

/// Root mean square of `x` (about zero, mean not removed), in the unit of `x`; 0 for an empty slice.
pub fn rms(x: &[f64]) -> f64 {
    if x.is_empty() {
        return 0.0;
    }
    (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt()
}

/// Arithmetic mean; 0 for an empty slice.
pub fn mean(x: &[f64]) -> f64 {
    if x.is_empty() {
        return 0.0;
    }
    x.iter().sum::<f64>() / x.len() as f64
}

/// Largest |x|; 0 for an empty slice.
pub fn peak(x: &[f64]) -> f64 {
    x.iter().fold(0.0, |m, v| m.max(v.abs()))
}

/// Percentile estimator (docs/ride-indices.md §2.4: the EN 12299 text does not pin it down).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum PercentileMethod {
    /// Linear interpolation between order statistics at rank p/100·(n − 1) (numpy default, used by
    /// pyridy `np.percentile`).
    #[default]
    Linear,
    /// Nearest rank: the ⌈p/100·n⌉-th smallest value (the 57th of 60 for p = 95).
    NearestRank,
}

/// The `p`-th percentile (0 ≤ p ≤ 100) of `values`; sorts `values` in place. `None` if empty or
/// `p` out of range.
pub fn percentile(values: &mut [f64], p: f64, method: PercentileMethod) -> Option<f64> {
    let n = values.len();
    if n == 0 || !(0.0..=100.0).contains(&p) {
        return None;
    }
    values.sort_by(f64::total_cmp);
    match method {
        PercentileMethod::Linear => {
            let r = p / 100.0 * (n - 1) as f64;
            let lo = r.floor() as usize;
            let hi = (lo + 1).min(n - 1);
            let t = r - lo as f64;
            Some(values[lo] + t * (values[hi] - values[lo]))
        }
        PercentileMethod::NearestRank => {
            let rank = ((p / 100.0 * n as f64).ceil() as usize).clamp(1, n);
            Some(values[rank - 1])
        }
    }
}

/// Percentage reduction index PRI = (baseline − value)/baseline · 100 \[%\] (seed paper Tables 4–7).
///
/// Positive means `value` is lower (better) than the baseline; negative means worse. Errors if the
/// baseline is zero or either input is not finite.
pub fn pri(baseline: f64, value: f64) -> Result<f64, RideError> {
    if !baseline.is_finite() || baseline == 0.0 {
        return Err(RideError::InvalidParameter {
            name: "PRI baseline",
            value: baseline,
            reason: "must be finite and non-zero",
        });
    }
    if !value.is_finite() {
        return Err(RideError::InvalidParameter {
            name: "PRI value",
            value,
            reason: "must be finite",
        });
    }
    Ok((baseline - value) / baseline * 100.0)
}

/// One PRI entry of a quantity against a named baseline.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PriEntry {
    /// Quantity name, e.g. `"rms acceleration vertical \[m/s^2\]"`.
    pub quantity: String,
    /// Baseline name, e.g. `"PSS"`.
    pub baseline: String,
    /// Baseline value.
    pub baseline_value: f64,
    /// Compared value.
    pub value: f64,
    /// PRI \[%\]; positive = reduction.
    pub pri_pct: f64,
}

impl PriEntry {
    /// Build an entry, computing PRI with [`pri`].
    pub fn new(
        quantity: impl Into<String>,
        baseline: impl Into<String>,
        baseline_value: f64,
        value: f64,
    ) -> Result<Self, RideError> {
        Ok(PriEntry {
            quantity: quantity.into(),
            baseline: baseline.into(),
            baseline_value,
            value,
            pri_pct: pri(baseline_value, value)?,
        })
    }
}
