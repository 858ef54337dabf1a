//! The [`Anfis`] model (first-order Sugeno, grid partition, product T-norm) and its
//! allocation-free evaluation.
//!
//! Layers (Jang 1993; docs/anfis.md §3.1):
//!
//! ```text
//! L1  μ_jk(x_j) = 1 / (1 + |(x_j − c_jk)/a_jk|^(2 b_jk))      generalized bell
//! L2  w_i = Π_j μ_{j, r_ij}(x_j)                               one rule per MF combination
//! L3  w̄_i = w_i / Σ_l w_l
//! L4  w̄_i f_i,   f_i = p_i · x + r_i
//! L5  o = Σ_i w̄_i f_i
//! ```
//!
//! Rule `i` combines MF `r_ij` of every input `j`, with the **last input varying fastest**:
//! `i = Σ_j r_ij · Π_{l>j} m_l`. Consequent row `i` is `[p_i1, …, p_in, r_i]`.

use crate::dataset::Dataset;
use crate::dot::{dot, sum};
use crate::error::{AnfisError, Result};
use crate::membership::GBell;

/// Largest rule count accepted (product of the MF counts).
pub const MAX_RULES: usize = 1 << 20;

/// Observed `[min, max]` of one input (input units).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct InputRange {
    /// Smallest value seen.
    pub min: f64,
    /// Largest value seen.
    pub max: f64,
}

/// Caller-owned scratch for [`Anfis::eval`], so evaluation allocates nothing.
///
/// Create it once with [`Anfis::scratch`] (or `EvalScratch::default()`, which grows on the
/// first call) and reuse it for every evaluation.
#[derive(Debug, Clone, Default)]
pub struct EvalScratch {
    pub(crate) mu: Vec<f64>,
    pub(crate) w: Vec<f64>,
}

impl EvalScratch {
    #[inline]
    pub(crate) fn ensure(&mut self, n_mfs: usize, n_rules: usize) {
        if self.mu.len() != n_mfs {
            self.mu.resize(n_mfs, 0.0);
        }
        if self.w.len() != n_rules {
            self.w.resize(n_rules, 0.0);
        }
    }
}

/// A first-order Sugeno ANFIS with generalized bell MFs on a grid partition.
///
/// Build it with [`Anfis::new_genparam`] (MATLAB `genfis1`/`genparam` initialisation) or
/// [`Anfis::from_parts`], train it with [`Anfis::train`], evaluate it with
/// [`Anfis::eval`], and save/load it with [`Anfis::to_json`]/[`Anfis::from_json`].
#[derive(Debug, Clone, PartialEq)]
pub struct Anfis {
    pub(crate) n_inputs: usize,
    /// MFs per input.
    pub(crate) n_mfs: Vec<usize>,
    /// Index of input j's first MF in `mfs`.
    pub(crate) mf_offset: Vec<usize>,
    /// All MFs, input by input.
    pub(crate) mfs: Vec<GBell>,
    pub(crate) n_rules: usize,
    /// `n_rules × (n_inputs + 1)`, row `i` = `[p_i1..p_in, r_i]`.
    pub(crate) consequents: Vec<f64>,
    /// The same, transposed: `(n_inputs + 1) × n_rules`, for the evaluation's dot products.
    /// Kept in step by [`Anfis::set_consequents_flat`].
    pub(crate) consequents_t: Vec<f64>,
    /// `n_rules × n_inputs`: global MF index used by rule i for input j.
    pub(crate) rule_mf: Vec<usize>,
    pub(crate) input_names: Vec<String>,
    pub(crate) output_name: String,
    pub(crate) ranges: Vec<InputRange>,
}

impl Anfis {
    /// Initial model by MATLAB `genparam` (Jang; docs/anfis.md §3.1): for input `j` with `m` MFs
    /// and data range `[min, max]`, `a = (max − min)/(2(m − 1))`, `b = 2`,
    /// `c = linspace(min, max, m)`. Consequents start at 0.
    ///
    /// With `m = 1` (which `genparam` does not define) the single MF gets
    /// `a = (max − min)/2`, `b = 2`, `c = (min + max)/2`.
    ///
    /// Input ranges are taken from `data`; names default to `x1…xn` and `y`.
    ///
    /// # Errors
    /// [`AnfisError::InputCountMismatch`] if `n_mfs_per_input.len() != data.n_inputs()`,
    /// [`AnfisError::NoMembershipFunctions`], [`AnfisError::TooManyRules`],
    /// [`AnfisError::DegenerateRange`] for a constant input column.
    pub fn new_genparam(n_mfs_per_input: &[usize], data: &Dataset) -> Result<Self> {
        if n_mfs_per_input.len() != data.n_inputs() {
            return Err(AnfisError::InputCountMismatch {
                context: "genparam MF counts vs data",
                expected: data.n_inputs(),
                found: n_mfs_per_input.len(),
            });
        }
        let ranges: Vec<InputRange> = data
            .input_ranges()
            .into_iter()
            .map(|(min, max)| InputRange { min, max })
            .collect();
        Self::new_genparam_ranges(n_mfs_per_input, &ranges)
    }

    /// As [`Anfis::new_genparam`] but with the input ranges given directly (for example
    /// physical limits known in advance).
    ///
    /// # Errors
    /// As [`Anfis::new_genparam`]; a range with `min >= max` or non-finite ends gives
    /// [`AnfisError::DegenerateRange`] / [`AnfisError::InvalidParameter`].
    pub fn new_genparam_ranges(n_mfs_per_input: &[usize], ranges: &[InputRange]) -> Result<Self> {
        if n_mfs_per_input.is_empty() {
            return Err(AnfisError::NoInputs);
        }
        if n_mfs_per_input.len() != ranges.len() {
            return Err(AnfisError::InputCountMismatch {
                context: "genparam MF counts vs ranges",
                expected: ranges.len(),
                found: n_mfs_per_input.len(),
            });
        }
        let mut mfs = Vec::with_capacity(ranges.len());
        for (j, (&m, r)) in n_mfs_per_input.iter().zip(ranges).enumerate() {
            if !(r.min.is_finite() && r.max.is_finite()) || r.min > r.max {
                return Err(AnfisError::InvalidParameter {
                    path: format!("ranges[{j}]"),
                    reason: format!("[{}, {}] is not a finite interval", r.min, r.max),
                });
            }
            if r.min == r.max {
                return Err(AnfisError::DegenerateRange {
                    input: j,
                    value: r.min,
                });
            }
            mfs.push(
                genparam(m, r.min, r.max).ok_or(AnfisError::NoMembershipFunctions { input: j })?,
            );
        }
        let n_rules = rule_count(&mfs)?;
        let consequents = vec![vec![0.0; ranges.len() + 1]; n_rules];
        let mut model = Self::from_parts(mfs, consequents)?;
        model.ranges = ranges.to_vec();
        Ok(model)
    }

    /// Builds a model from its parameters: `mfs[j]` are the MFs of input `j`;
    /// `consequents[i]` is `[p_i1, …, p_in, r_i]` for rule `i` (last input fastest,
    /// see the module docs). Input ranges default to the span of the MF centres.
    ///
    /// # Errors
    /// [`AnfisError::NoInputs`], [`AnfisError::NoMembershipFunctions`],
    /// [`AnfisError::TooManyRules`], [`AnfisError::ConsequentCount`],
    /// [`AnfisError::ConsequentLength`], and [`AnfisError::InvalidParameter`] for a
    /// non-finite parameter or `a == 0` (paths as in the JSON file, e.g.
    /// `inputs[1].mfs[0].a`).
    pub fn from_parts(mfs: Vec<Vec<GBell>>, consequents: Vec<Vec<f64>>) -> Result<Self> {
        let n_inputs = mfs.len();
        if n_inputs == 0 {
            return Err(AnfisError::NoInputs);
        }
        let n_rules = rule_count(&mfs)?;
        for (j, input) in mfs.iter().enumerate() {
            for (k, mf) in input.iter().enumerate() {
                for (name, v) in [("a", mf.a), ("b", mf.b), ("c", mf.c)] {
                    if !v.is_finite() {
                        return Err(AnfisError::InvalidParameter {
                            path: format!("inputs[{j}].mfs[{k}].{name}"),
                            reason: format!("{v} is not finite"),
                        });
                    }
                }
                if mf.a == 0.0 {
                    return Err(AnfisError::InvalidParameter {
                        path: format!("inputs[{j}].mfs[{k}].a"),
                        reason: "the half-width a must be non-zero".to_owned(),
                    });
                }
            }
        }
        if consequents.len() != n_rules {
            return Err(AnfisError::ConsequentCount {
                expected: n_rules,
                found: consequents.len(),
            });
        }
        let mut flat = Vec::with_capacity(n_rules * (n_inputs + 1));
        for (i, row) in consequents.iter().enumerate() {
            if row.len() != n_inputs + 1 {
                return Err(AnfisError::ConsequentLength {
                    rule: i,
                    expected: n_inputs + 1,
                    found: row.len(),
                });
            }
            for (k, &v) in row.iter().enumerate() {
                if !v.is_finite() {
                    return Err(AnfisError::InvalidParameter {
                        path: format!("output.consequents[{i}][{k}]"),
                        reason: format!("{v} is not finite"),
                    });
                }
            }
            flat.extend_from_slice(row);
        }
        let n_mfs: Vec<usize> = mfs.iter().map(Vec::len).collect();
        let mut mf_offset = Vec::with_capacity(n_inputs);
        let mut total = 0;
        for &m in &n_mfs {
            mf_offset.push(total);
            total += m;
        }
        let mut rule_mf = Vec::with_capacity(n_rules * n_inputs);
        for i in 0..n_rules {
            let mut rest = i;
            let start = rule_mf.len();
            rule_mf.resize(start + n_inputs, 0);
            for j in (0..n_inputs).rev() {
                rule_mf[start + j] = mf_offset[j] + rest % n_mfs[j];
                rest /= n_mfs[j];
            }
        }
        let ranges = mfs
            .iter()
            .map(|input| InputRange {
                min: input.iter().map(|m| m.c).fold(f64::INFINITY, f64::min),
                max: input.iter().map(|m| m.c).fold(f64::NEG_INFINITY, f64::max),
            })
            .collect();
        let mut model = Self {
            n_inputs,
            n_mfs,
            mf_offset,
            mfs: mfs.into_iter().flatten().collect(),
            n_rules,
            consequents: Vec::new(),
            consequents_t: vec![0.0; flat.len()],
            rule_mf,
            input_names: (1..=n_inputs).map(|j| format!("x{j}")).collect(),
            output_name: "y".to_owned(),
            ranges,
        };
        model.consequents = flat;
        model.refresh_transposed();
        Ok(model)
    }

    /// Replaces all consequents (`n_rules × (n_inputs + 1)`, row-major) and keeps the
    /// transposed copy in step.
    pub(crate) fn set_consequents_flat(&mut self, theta: &[f64]) {
        self.consequents.copy_from_slice(theta);
        self.refresh_transposed();
    }

    fn refresh_transposed(&mut self) {
        let width = self.n_inputs + 1;
        for (i, row) in self.consequents.chunks_exact(width).enumerate() {
            for (j, &v) in row.iter().enumerate() {
                self.consequents_t[j * self.n_rules + i] = v;
            }
        }
    }

    /// Number of inputs.
    pub fn n_inputs(&self) -> usize {
        self.n_inputs
    }

    /// MFs per input.
    pub fn n_mfs(&self) -> &[usize] {
        &self.n_mfs
    }

    /// Number of rules (product of the MF counts).
    pub fn n_rules(&self) -> usize {
        self.n_rules
    }

    /// Number of premise parameters, `3 Σ_j m_j`.
    pub fn n_premise_params(&self) -> usize {
        3 * self.mfs.len()
    }

    /// Number of consequent parameters, `R (n + 1)`.
    pub fn n_consequent_params(&self) -> usize {
        self.consequents.len()
    }

    /// MF `k` of input `j`, or `None` if out of range.
    pub fn membership(&self, input: usize, k: usize) -> Option<GBell> {
        let &m = self.n_mfs.get(input)?;
        if k >= m {
            return None;
        }
        Some(self.mfs[self.mf_offset[input] + k])
    }

    /// All MFs of input `j`, or `None` if out of range.
    pub fn memberships(&self, input: usize) -> Option<&[GBell]> {
        let &m = self.n_mfs.get(input)?;
        let start = self.mf_offset[input];
        Some(&self.mfs[start..start + m])
    }

    /// Consequent row `[p_i1, …, p_in, r_i]` of rule `i`, or `None` if out of range.
    pub fn consequent(&self, rule: usize) -> Option<&[f64]> {
        let w = self.n_inputs + 1;
        let start = rule.checked_mul(w)?;
        self.consequents.get(start..start + w)
    }

    /// For rule `i`, the MF index (within each input) it uses for every input.
    pub fn rule_mfs(&self, rule: usize) -> Option<Vec<usize>> {
        if rule >= self.n_rules {
            return None;
        }
        let row = &self.rule_mf[rule * self.n_inputs..(rule + 1) * self.n_inputs];
        Some(
            row.iter()
                .zip(&self.mf_offset)
                .map(|(g, off)| g - off)
                .collect(),
        )
    }

    /// Input names (default `x1…xn`).
    pub fn input_names(&self) -> &[String] {
        &self.input_names
    }

    /// Output name (default `y`).
    pub fn output_name(&self) -> &str {
        &self.output_name
    }

    /// Input ranges seen at initialisation and in training.
    pub fn input_ranges(&self) -> &[InputRange] {
        &self.ranges
    }

    /// Sets the input names.
    ///
    /// # Errors
    /// [`AnfisError::InvalidNames`] if the count differs from `n_inputs()` or a name is empty.
    pub fn set_input_names<S: AsRef<str>>(&mut self, names: &[S]) -> Result<()> {
        if names.len() != self.n_inputs {
            return Err(AnfisError::InvalidNames {
                reason: format!("{} names for {} inputs", names.len(), self.n_inputs),
            });
        }
        if let Some(j) = names.iter().position(|n| n.as_ref().trim().is_empty()) {
            return Err(AnfisError::InvalidNames {
                reason: format!("input name {j} is empty"),
            });
        }
        self.input_names = names.iter().map(|n| n.as_ref().to_owned()).collect();
        Ok(())
    }

    /// Sets the output name.
    ///
    /// # Errors
    /// [`AnfisError::InvalidNames`] if the name is empty.
    pub fn set_output_name(&mut self, name: &str) -> Result<()> {
        if name.trim().is_empty() {
            return Err(AnfisError::InvalidNames {
                reason: "the output name is empty".to_owned(),
            });
        }
        self.output_name = name.to_owned();
        Ok(())
    }

    /// Overrides the recorded input ranges.
    ///
    /// # Errors
    /// [`AnfisError::InputCountMismatch`] or [`AnfisError::InvalidParameter`] for a
    /// non-finite or reversed range.
    pub fn set_input_ranges(&mut self, ranges: &[InputRange]) -> Result<()> {
        if ranges.len() != self.n_inputs {
            return Err(AnfisError::InputCountMismatch {
                context: "input ranges",
                expected: self.n_inputs,
                found: ranges.len(),
            });
        }
        check_ranges(ranges)?;
        self.ranges = ranges.to_vec();
        Ok(())
    }

    /// A scratch buffer sized for this model.
    pub fn scratch(&self) -> EvalScratch {
        EvalScratch {
            mu: vec![0.0; self.mfs.len()],
            w: vec![0.0; self.n_rules],
        }
    }

    /// Evaluates the model output `o(x)` (output units). Allocates nothing once
    /// `scratch` has the model's size (it is resized on first use if needed).
    ///
    /// If no rule fires (Σw = 0, which with bell MFs needs inputs about 10²⁵ ranges away
    /// from every centre) the output is 0.
    ///
    /// # Panics
    /// If `x.len() != self.n_inputs()`; use [`Anfis::try_eval`] for a checked call.
    #[inline]
    pub fn eval(&self, x: &[f64], scratch: &mut EvalScratch) -> f64 {
        assert_eq!(
            x.len(),
            self.n_inputs,
            "Anfis::eval: expected {} inputs",
            self.n_inputs
        );
        scratch.ensure(self.mfs.len(), self.n_rules);
        self.layer1(x, &mut scratch.mu);
        self.layer2(&scratch.mu, &mut scratch.w);
        let (num, den) = self.weighted_sum(x, &scratch.w);
        if den == 0.0 {
            0.0
        } else {
            num / den
        }
    }

    /// Checked [`Anfis::eval`].
    ///
    /// # Errors
    /// [`AnfisError::InputCountMismatch`] if `x.len() != self.n_inputs()`.
    pub fn try_eval(&self, x: &[f64], scratch: &mut EvalScratch) -> Result<f64> {
        if x.len() != self.n_inputs {
            return Err(AnfisError::InputCountMismatch {
                context: "evaluation input",
                expected: self.n_inputs,
                found: x.len(),
            });
        }
        Ok(self.eval(x, scratch))
    }

    /// Outputs for every sample of `data`.
    ///
    /// # Errors
    /// [`AnfisError::InputCountMismatch`] if the data has another input count.
    pub fn predict(&self, data: &Dataset) -> Result<Vec<f64>> {
        self.check_data(data, "prediction data")?;
        let mut s = self.scratch();
        Ok(data.iter().map(|(x, _)| self.eval(x, &mut s)).collect())
    }

    /// Root-mean-square error on `data` (output units).
    ///
    /// # Errors
    /// [`AnfisError::InputCountMismatch`].
    pub fn rmse(&self, data: &Dataset) -> Result<f64> {
        self.check_data(data, "RMSE data")?;
        let mut s = self.scratch();
        let sse: f64 = data
            .iter()
            .map(|(x, y)| (y - self.eval(x, &mut s)).powi(2))
            .sum();
        Ok((sse / data.len() as f64).sqrt())
    }

    /// Average percentage error, `APE = (1/P) Σ |T − O|/|T| · 100 %` (Jang 1993; docs/anfis.md §3.3).
    /// A zero target makes it infinite.
    ///
    /// # Errors
    /// [`AnfisError::InputCountMismatch`].
    pub fn ape(&self, data: &Dataset) -> Result<f64> {
        self.check_data(data, "APE data")?;
        let mut s = self.scratch();
        let sum: f64 = data
            .iter()
            .map(|(x, y)| (y - self.eval(x, &mut s)).abs() / y.abs())
            .sum();
        Ok(100.0 * sum / data.len() as f64)
    }

    /// Non-dimensional error index, `NDEI = RMSE / σ(targets)` (Jang 1993; docs/anfis.md §3.3).
    ///
    /// # Errors
    /// [`AnfisError::InputCountMismatch`].
    pub fn ndei(&self, data: &Dataset) -> Result<f64> {
        Ok(self.rmse(data)? / data.target_std())
    }

    pub(crate) fn check_data(&self, data: &Dataset, context: &'static str) -> Result<()> {
        if data.n_inputs() != self.n_inputs {
            return Err(AnfisError::InputCountMismatch {
                context,
                expected: self.n_inputs,
                found: data.n_inputs(),
            });
        }
        Ok(())
    }

    /// Layer 1: all membership values, input by input.
    #[inline]
    pub(crate) fn layer1(&self, x: &[f64], mu: &mut [f64]) {
        for ((&m, &off), &xj) in self.n_mfs.iter().zip(&self.mf_offset).zip(x) {
            for (out, mf) in mu[off..off + m].iter_mut().zip(&self.mfs[off..off + m]) {
                *out = mf.eval(xj);
            }
        }
    }

    /// Layer 2: firing strengths as the running outer product of the inputs' membership
    /// vectors (last input fastest), built in place in `w[..n_rules]`.
    #[inline]
    pub(crate) fn layer2(&self, mu: &[f64], w: &mut [f64]) {
        let mut len = 1;
        w[0] = 1.0;
        for (&m, &off) in self.n_mfs.iter().zip(&self.mf_offset) {
            let mu_j = &mu[off..off + m];
            // Two and three MFs per input (the benchmarks, the damper models) unrolled.
            match *mu_j {
                [a, b] => expand(&mut w[..len * 2], [a, b]),
                [a, b, c] => expand(&mut w[..len * 3], [a, b, c]),
                _ => {
                    for k in (0..len).rev() {
                        let v = w[k];
                        for (dst, &u) in w[k * m..k * m + m].iter_mut().zip(mu_j) {
                            *dst = v * u;
                        }
                    }
                }
            }
            len *= m;
        }
    }

    /// `(Σ w_i f_i, Σ w_i)` for layers 4–5, as
    /// `Σ_j x_j (Σ_i w_i p_ij) + Σ_i w_i r_i`: `n + 2` dot products of length `R` over
    /// the transposed consequents.
    #[inline]
    pub(crate) fn weighted_sum(&self, x: &[f64], w: &[f64]) -> (f64, f64) {
        let r = self.n_rules;
        let mut cols = self.consequents_t.chunks_exact(r);
        let mut num = 0.0;
        for (&xj, col) in x.iter().zip(cols.by_ref()) {
            num += xj * dot(w, col);
        }
        if let Some(col) = cols.next() {
            num += dot(w, col);
        }
        (num, sum(w))
    }

    /// Extends the recorded ranges by the ranges of `data`.
    pub(crate) fn widen_ranges(&mut self, data: &Dataset) {
        for (r, (lo, hi)) in self.ranges.iter_mut().zip(data.input_ranges()) {
            r.min = r.min.min(lo);
            r.max = r.max.max(hi);
        }
    }
}

/// One step of [`Anfis::layer2`] for an input with `M` MFs: `w[k·M + t] = w[k] · μ_t` for
/// every `k` below `w.len() / M`, in place from the last `k` down (block `k` starts at
/// `k·M ≥ k`, so every `w[k]` is read before it is overwritten).
#[inline(always)]
fn expand<const M: usize>(w: &mut [f64], mu: [f64; M]) {
    let (blocks, _) = w.as_chunks_mut::<M>();
    for k in (0..blocks.len()).rev() {
        let v = blocks[k / M][k % M];
        blocks[k] = mu.map(|u| v * u);
    }
}

/// MATLAB `genparam` for one input.
fn genparam(m: usize, min: f64, max: f64) -> Option<Vec<GBell>> {
    match m {
        0 => None,
        1 => Some(vec![GBell::new((max - min) / 2.0, 2.0, 0.5 * (min + max))]),
        _ => {
            let a = (max - min) / (2.0 * (m - 1) as f64);
            let step = (max - min) / (m - 1) as f64;
            Some(
                (0..m)
                    .map(|k| {
                        let c = if k == m - 1 {
                            max
                        } else {
                            min + k as f64 * step
                        };
                        GBell::new(a, 2.0, c)
                    })
                    .collect(),
            )
        }
    }
}

fn rule_count(mfs: &[Vec<GBell>]) -> Result<usize> {
    let mut n: usize = 1;
    for (j, input) in mfs.iter().enumerate() {
        if input.is_empty() {
            return Err(AnfisError::NoMembershipFunctions { input: j });
        }
        n = n
            .checked_mul(input.len())
            .filter(|&n| n <= MAX_RULES)
            .ok_or(AnfisError::TooManyRules { limit: MAX_RULES })?;
    }
    Ok(n)
}

pub(crate) fn check_ranges(ranges: &[InputRange]) -> Result<()> {
    for (j, r) in ranges.iter().enumerate() {
        if !(r.min.is_finite() && r.max.is_finite()) || r.min > r.max {
            return Err(AnfisError::InvalidParameter {
                path: format!("inputs[{j}].min/max"),
                reason: format!("[{}, {}] is not a finite interval", r.min, r.max),
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model_2x3() -> Anfis {
        let mfs = vec![
            vec![GBell::new(1.0, 2.0, 0.0), GBell::new(0.5, 1.5, 1.0)],
            vec![
                GBell::new(1.0, 2.0, -1.0),
                GBell::new(0.8, 2.5, 0.0),
                GBell::new(1.2, 1.0, 1.0),
            ],
        ];
        let consequents = (0..6)
            .map(|i| vec![0.1 * i as f64, -0.2 + 0.05 * i as f64, 0.3 - 0.1 * i as f64])
            .collect();
        Anfis::from_parts(mfs, consequents).unwrap()
    }

    /// The layer-by-layer formula of the module docs, written out naively.
    fn naive_eval(m: &Anfis, x: &[f64]) -> f64 {
        let mut num = 0.0;
        let mut den = 0.0;
        for i in 0..m.n_rules() {
            let r = m.rule_mfs(i).unwrap();
            let w: f64 = (0..m.n_inputs())
                .map(|j| m.membership(j, r[j]).unwrap().eval(x[j]))
                .product();
            let c = m.consequent(i).unwrap();
            let f = c[m.n_inputs()] + (0..m.n_inputs()).map(|j| c[j] * x[j]).sum::<f64>();
            num += w * f;
            den += w;
        }
        num / den
    }

    #[test]
    fn rule_order_is_last_input_fastest() {
        let m = model_2x3();
        assert_eq!(m.n_rules(), 6);
        assert_eq!(m.rule_mfs(0).unwrap(), vec![0, 0]);
        assert_eq!(m.rule_mfs(1).unwrap(), vec![0, 1]);
        assert_eq!(m.rule_mfs(3).unwrap(), vec![1, 0]);
        assert_eq!(m.rule_mfs(5).unwrap(), vec![1, 2]);
        assert!(m.rule_mfs(6).is_none());
        assert_eq!(m.n_premise_params(), 15);
        assert_eq!(m.n_consequent_params(), 18);
    }

    #[test]
    fn eval_matches_the_layer_formula() {
        let m = model_2x3();
        let mut s = EvalScratch::default();
        for &x in &[
            [0.0, 0.0],
            [0.3, -0.7],
            [1.0, 1.0],
            [-2.0, 3.0],
            [0.5, -1.0],
        ] {
            let o = m.eval(&x, &mut s);
            let r = naive_eval(&m, &x);
            assert!((o - r).abs() < 1e-14, "{x:?}: {o} vs {r}");
        }
        assert!(m.try_eval(&[1.0], &mut s).is_err());
    }

    #[test]
    fn genparam_matches_matlab() {
        let d = Dataset::new(2, vec![1.0, -3.0, 5.0, 3.0, 2.0, 0.0], vec![0.0; 3]).unwrap();
        let m = Anfis::new_genparam(&[3, 2], &d).unwrap();
        assert_eq!(m.membership(0, 0).unwrap(), GBell::new(1.0, 2.0, 1.0));
        assert_eq!(m.membership(0, 1).unwrap(), GBell::new(1.0, 2.0, 3.0));
        assert_eq!(m.membership(0, 2).unwrap(), GBell::new(1.0, 2.0, 5.0));
        assert_eq!(m.membership(1, 0).unwrap(), GBell::new(3.0, 2.0, -3.0));
        assert_eq!(m.membership(1, 1).unwrap(), GBell::new(3.0, 2.0, 3.0));
        assert!(m.consequent(5).unwrap().iter().all(|&v| v == 0.0));
        assert_eq!(
            m.input_ranges()[1],
            InputRange {
                min: -3.0,
                max: 3.0
            }
        );
        let one = Anfis::new_genparam(&[1, 2], &d).unwrap();
        assert_eq!(one.membership(0, 0).unwrap(), GBell::new(2.0, 2.0, 3.0));
    }

    #[test]
    fn construction_errors_are_typed() {
        let d = Dataset::new(2, vec![1.0, 2.0, 1.0, 3.0], vec![0.0; 2]).unwrap();
        assert!(matches!(
            Anfis::new_genparam(&[2, 2], &d),
            Err(AnfisError::DegenerateRange { input: 0, .. })
        ));
        assert!(matches!(
            Anfis::new_genparam(&[2], &d),
            Err(AnfisError::InputCountMismatch { .. })
        ));
        let d = Dataset::new(2, vec![1.0, 2.0, 0.0, 3.0], vec![0.0; 2]).unwrap();
        assert!(matches!(
            Anfis::new_genparam(&[2, 0], &d),
            Err(AnfisError::NoMembershipFunctions { input: 1 })
        ));
        assert!(matches!(
            Anfis::new_genparam(&[1024, 1025], &d),
            Err(AnfisError::TooManyRules { .. })
        ));
        let e = Anfis::from_parts(vec![vec![GBell::new(0.0, 2.0, 0.0)]], vec![vec![0.0, 0.0]])
            .unwrap_err();
        assert!(e.to_string().contains("inputs[0].mfs[0].a"), "{e}");
        let mut m = model_2x3();
        assert!(m.set_input_names(&["a"]).is_err());
        assert!(m.set_input_names(&["a", " "]).is_err());
        m.set_input_names(&["disp", "vel"]).unwrap();
        assert_eq!(m.input_names(), &["disp".to_owned(), "vel".to_owned()]);
        assert!(m.set_output_name("").is_err());
    }

    #[test]
    fn metrics_on_a_known_model() {
        // All consequents = [0, 0, 2]: the model is the constant 2 everywhere.
        let mfs = vec![vec![GBell::new(1.0, 2.0, 0.0)]; 2];
        let m = Anfis::from_parts(mfs, vec![vec![0.0, 0.0, 2.0]]).unwrap();
        let d = Dataset::new(2, vec![0.0, 1.0, 5.0, -3.0], vec![1.0, 4.0]).unwrap();
        assert!((m.rmse(&d).unwrap() - (2.5f64).sqrt()).abs() < 1e-15);
        assert!((m.ape(&d).unwrap() - 75.0).abs() < 1e-12);
        assert_eq!(m.predict(&d).unwrap(), vec![2.0, 2.0]);
        assert!((m.ndei(&d).unwrap() - (2.5f64).sqrt() / 1.5).abs() < 1e-15);
    }
}
