//! Jang's hybrid learning rule, off-line (batch) form, exactly as MATLAB `learning.c`
//! (J.-S. R. Jang 1994: `anfisLearning`, `anfisOneEpoch1`, `anfisUpdateParameter`,
//! `anfisUpdateStepSize`) and docs/anfis.md §3.2.
//!
//! One epoch `i` (0-based):
//! 1. forward pass to layer 3 for every training pattern; the consequents are set by
//!    least squares over the rows `a_p = [w̄_1·[x_p, 1], …, w̄_R·[x_p, 1]]`
//!    ([`LseMethod::Sequential`]: RLS with `S_0 = γI`, `θ_0 = 0`, reset every epoch);
//! 2. training RMSE (and checking RMSE) with the new consequents, before the premise
//!    update; the parameters of the epoch with the lowest training RMSE (strictly lower
//!    than all earlier ones) and, separately, the lowest checking RMSE are kept;
//! 3. backward pass accumulating `∂E/∂α` over all patterns, `E = Σ_p (y_p − o_p)²`;
//! 4. premise update `α ← α − k ∇E/‖∇E‖₂` (skipped if `‖∇E‖ = 0`), so `k` is the
//!    Euclidean length of the step;
//! 5. the step size used is recorded, then updated by [`crate::stepsize::StepSize`].
//!
//! After the last epoch the model holds the training-best parameters (as MATLAB's
//! first return value); the checking-best model is returned in [`TrainReport`].

use crate::dataset::Dataset;
use crate::error::{AnfisError, Result};
use crate::lse::{GivensLse, NormalEquations, SequentialLse};
use crate::membership::{GBell, GBellEval};
use crate::model::Anfis;
use crate::semi_normal::SemiNormalLse;
use crate::stepsize::StepSize;

/// How the consequent parameters are estimated in each epoch's forward pass.
///
/// All three minimise `‖Aθ − y‖² + γ⁻¹‖θ‖²`. The ridge `γ⁻¹ = 10⁻⁶` of MATLAB's
/// `S_0 = 10⁶ I` is **not** negligible on every problem: on the Mackey–Glass benchmark the
/// smallest singular value of `A` is about 10⁻⁴, so the ridge moves the epoch-1 training
/// RMSE from 0.0028125 (plain least squares, the project's golden values) to 0.0030460.
/// Use [`LseMethod::Qr`] or [`LseMethod::SemiNormal`] with `γ = ∞` ([`TrainOptions::with_exact_lse`]) for the plain
/// least-squares solution; the recursive form cannot deliver it (it would need
/// `γ → ∞`, where it loses all precision).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum LseMethod {
    /// Recursive least squares, `S_0 = γ I` (Jang 1993; MATLAB `anfisKalman`).
    /// The default, as MATLAB; with `γ = 10⁶` it reproduces Jang's published
    /// three-input APEs.
    #[default]
    Sequential,
    /// Batch least squares `(AᵀA + γ⁻¹I) θ = Aᵀy` via Cholesky: the same solution in
    /// exact arithmetic, about a third of the flops per sample (squares the condition
    /// number, so prefer it only for well-conditioned, large problems).
    NormalEquations,
    /// Row-by-row Givens QR (square-root information form) with ridge `1/γ`; with
    /// `γ = ∞` the plain least-squares solution. Numerically the most accurate.
    Qr,
    /// Corrected semi-normal equations ([`crate::semi_normal`]): the QR solution's
    /// accuracy while `ε κ(A)² ≪ 1`, at the normal equations' cost, falling back to
    /// [`LseMethod::Qr`] when it cannot deliver it. With `γ = ∞` the plain least-squares
    /// solution ([`TrainOptions::with_exact_lse`]).
    SemiNormal,
}

/// Options of [`Anfis::train`]. Defaults are MATLAB `anfis.m`'s.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainOptions {
    /// Number of epochs (MATLAB default 10).
    pub epochs: usize,
    /// Initial step size `k₀`: Euclidean length of the premise step (default 0.01).
    pub step_size: f64,
    /// Step-size decrease rate, in (0, 1] (default 0.9; 1 disables).
    pub decrease: f64,
    /// Step-size increase rate, ≥ 1 (default 1.1; 1 disables).
    pub increase: f64,
    /// Consequent estimator (default [`LseMethod::Sequential`]).
    pub lse: LseMethod,
    /// `γ` of `S_0 = γ I`, equivalently a ridge of `1/γ` (default 10⁶, as `learning.c`).
    pub gamma: f64,
}

impl Default for TrainOptions {
    fn default() -> Self {
        Self {
            epochs: 10,
            step_size: 0.01,
            decrease: 0.9,
            increase: 1.1,
            lse: LseMethod::Sequential,
            gamma: 1e6,
        }
    }
}

impl TrainOptions {
    /// The same options with plain (unregularised) least squares for the consequents:
    /// [`LseMethod::SemiNormal`] (QR-accurate, checked against [`LseMethod::Qr`] in the
    /// tests) with `γ = ∞`. This is what reproduces the project's golden Mackey–Glass
    /// values (data/golden_values.json).
    pub fn with_exact_lse(self) -> Self {
        Self {
            lse: LseMethod::SemiNormal,
            gamma: f64::INFINITY,
            ..self
        }
    }

    /// Checks every option.
    ///
    /// # Errors
    /// [`AnfisError::InvalidOption`] naming the option.
    pub fn validate(&self) -> Result<()> {
        let bad = |name, value: f64, reason| {
            Err(AnfisError::InvalidOption {
                name,
                value,
                reason,
            })
        };
        if self.epochs == 0 {
            return bad("epochs", 0.0, "must be at least 1");
        }
        if !(self.step_size.is_finite() && self.step_size > 0.0) {
            return bad("step_size", self.step_size, "must be finite and > 0");
        }
        if !(self.decrease > 0.0 && self.decrease <= 1.0) {
            return bad("decrease", self.decrease, "must be in (0, 1]");
        }
        if !(self.increase.is_finite() && self.increase >= 1.0) {
            return bad("increase", self.increase, "must be finite and >= 1");
        }
        let gamma_ok = match self.lse {
            LseMethod::Qr | LseMethod::SemiNormal => self.gamma > 0.0,
            _ => self.gamma.is_finite() && self.gamma > 0.0,
        };
        if !gamma_ok {
            return bad(
                "gamma",
                self.gamma,
                "must be > 0, and finite except with LseMethod::Qr or SemiNormal",
            );
        }
        Ok(())
    }
}

/// Per-epoch history and best models of one training run. Epoch numbers are 1-based.
#[derive(Debug, Clone)]
pub struct TrainReport {
    /// Training RMSE of every epoch, recorded after the LSE (index 0 = epoch 1).
    pub trn_rmse: Vec<f64>,
    /// Checking RMSE of every epoch (empty without checking data).
    pub chk_rmse: Vec<f64>,
    /// Step size used in every epoch's premise update (MATLAB `ss_array`).
    pub step_sizes: Vec<f64>,
    /// Epoch of the lowest training RMSE; the model now holds its parameters.
    pub best_trn_epoch: usize,
    /// The lowest training RMSE.
    pub best_trn_rmse: f64,
    /// Epoch of the lowest checking RMSE, if checking data were given.
    pub best_chk_epoch: Option<usize>,
    /// The lowest checking RMSE.
    pub best_chk_rmse: Option<f64>,
    /// The model at the lowest checking RMSE (MATLAB's `c_fismat`).
    pub best_chk_model: Option<Anfis>,
}

/// Scratch for the training passes, sized once per run.
pub(crate) struct Workspace {
    /// Layer 1 of every training sample (sample-major, `n_mf` per sample): the LSE pass
    /// and the backward pass of an epoch see the same premises, so each membership is
    /// evaluated once per epoch ([`Anfis::fill_layer1`]).
    parts: Vec<GBellEval>,
    /// The membership values of `parts`, as layer 2 takes them.
    mu: Vec<f64>,
    w: Vec<f64>,
    f: Vec<f64>,
    row: Vec<f64>,
    prefix: Vec<f64>,
    de_dmu: Vec<f64>,
    /// ∂E/∂α, `[a, b, c]` per MF.
    pub(crate) grad: Vec<f64>,
    eval: crate::model::EvalScratch,
}

impl Workspace {
    /// Scratch for training `m` on `samples` samples.
    pub(crate) fn new(m: &Anfis, samples: usize) -> Self {
        let n_mf = m.mfs.len();
        Self {
            parts: vec![
                GBellEval {
                    mu: 0.0,
                    d: 0.0,
                    ln_t2: 0.0
                };
                n_mf * samples
            ],
            mu: vec![0.0; n_mf * samples],
            w: vec![0.0; m.n_rules],
            f: vec![0.0; m.n_rules],
            row: vec![0.0; m.consequents.len()],
            prefix: vec![0.0; m.n_inputs],
            de_dmu: vec![0.0; n_mf],
            grad: vec![0.0; 3 * n_mf],
            eval: m.scratch(),
        }
    }
}

enum Estimator {
    Sequential(SequentialLse),
    Batch(NormalEquations),
    Givens(GivensLse),
    Csne(SemiNormalLse),
}

impl Anfis {
    /// Trains the model by Jang's hybrid rule (see the module docs) on `trn`, recording
    /// the checking RMSE on `chk` if given. `progress`, if given, is called after every
    /// epoch's LSE with `(epoch (1-based), rmse_trn, rmse_chk)`.
    ///
    /// On return the model holds the parameters of the epoch with the lowest training
    /// RMSE, and its input ranges include the ranges of `trn`.
    ///
    /// # Errors
    /// [`AnfisError::InvalidOption`], [`AnfisError::InputCountMismatch`] for data of
    /// another width, [`AnfisError::SingularNormalMatrix`] (batch LSE only), and
    /// [`AnfisError::Diverged`] if the training RMSE or a parameter becomes non-finite
    /// (only with absurd step sizes; the model is then left at the best parameters seen
    /// before, or at its initial ones).
    pub fn train(
        &mut self,
        trn: &Dataset,
        chk: Option<&Dataset>,
        opts: &TrainOptions,
        mut progress: Option<&mut dyn FnMut(usize, f64, Option<f64>)>,
    ) -> Result<TrainReport> {
        opts.validate()?;
        self.check_data(trn, "training data")?;
        if let Some(c) = chk {
            self.check_data(c, "checking data")?;
        }
        self.widen_ranges(trn);

        let n_par = self.consequents.len();
        let mut est = match opts.lse {
            LseMethod::Sequential => Estimator::Sequential(SequentialLse::new(n_par, opts.gamma)),
            LseMethod::NormalEquations => Estimator::Batch(NormalEquations::new(n_par, opts.gamma)),
            LseMethod::Qr => Estimator::Givens(GivensLse::new(n_par, opts.gamma)),
            LseMethod::SemiNormal => Estimator::Csne(SemiNormalLse::new(n_par, opts.gamma)),
        };
        let mut ws = Workspace::new(self, trn.len());
        let mut step = StepSize::new(opts.step_size, opts.decrease, opts.increase);

        let mut report = TrainReport {
            trn_rmse: Vec::with_capacity(opts.epochs),
            chk_rmse: Vec::with_capacity(if chk.is_some() { opts.epochs } else { 0 }),
            step_sizes: Vec::with_capacity(opts.epochs),
            best_trn_epoch: 0,
            best_trn_rmse: f64::INFINITY,
            best_chk_epoch: None,
            best_chk_rmse: None,
            best_chk_model: None,
        };
        let initial = (self.mfs.clone(), self.consequents.clone());
        let mut best_trn: Option<(Vec<GBell>, Vec<f64>)> = None;
        let mut best_chk: Option<(Vec<GBell>, Vec<f64>)> = None;
        let mut min_chk = f64::INFINITY;

        for epoch in 0..opts.epochs {
            // 1. Forward pass and LSE for the consequents.
            self.fill_layer1(trn, &mut ws);
            match &mut est {
                Estimator::Sequential(lse) => {
                    lse.reset();
                    self.lse_pass(trn, &mut ws, |a, y| lse.update(a, y));
                    self.set_consequents_flat(lse.theta());
                }
                Estimator::Batch(ne) => {
                    ne.reset();
                    self.lse_pass(trn, &mut ws, |a, y| ne.update(a, y));
                    let theta = ne.solve()?;
                    self.set_consequents_flat(theta);
                }
                Estimator::Givens(qr) => {
                    qr.reset();
                    self.lse_pass(trn, &mut ws, |a, y| qr.update(a, y));
                    self.set_consequents_flat(qr.solve());
                }
                Estimator::Csne(cs) => {
                    cs.reset();
                    self.lse_pass(trn, &mut ws, |a, y| cs.update(a, y));
                    self.set_consequents_flat(cs.solve());
                }
            }

            // 2. Errors after the LSE; 3. backward pass.
            let sse = self.error_gradient_filled(trn, &mut ws);
            let rmse_trn = (sse / trn.len() as f64).sqrt();
            let broken = if !rmse_trn.is_finite() {
                Some(format!("the training RMSE is {rmse_trn}"))
            } else if !self.params_finite() {
                Some("a model parameter is no longer finite".to_owned())
            } else {
                None
            };
            if let Some(detail) = broken {
                let (mfs, cons) = best_trn.unwrap_or(initial);
                self.mfs = mfs;
                self.set_consequents_flat(&cons);
                return Err(AnfisError::Diverged {
                    epoch: epoch + 1,
                    detail,
                });
            }
            let rmse_chk = chk.map(|c| self.rmse_with(c, &mut ws.eval));
            report.trn_rmse.push(rmse_trn);
            if rmse_trn < report.best_trn_rmse {
                report.best_trn_rmse = rmse_trn;
                report.best_trn_epoch = epoch + 1;
                store(&mut best_trn, &self.mfs, &self.consequents);
            }
            if let Some(rc) = rmse_chk {
                report.chk_rmse.push(rc);
                if rc < min_chk {
                    min_chk = rc;
                    report.best_chk_epoch = Some(epoch + 1);
                    report.best_chk_rmse = Some(rc);
                    store(&mut best_chk, &self.mfs, &self.consequents);
                }
            }
            if let Some(cb) = progress.as_mut() {
                cb(epoch + 1, rmse_trn, rmse_chk);
            }

            // 4. Premise update with a step of Euclidean length k.
            let k = step.get();
            let norm = ws.grad.iter().map(|g| g * g).sum::<f64>().sqrt();
            if norm > 0.0 && norm.is_finite() {
                let eta = k / norm;
                for (mf, g) in self.mfs.iter_mut().zip(ws.grad.chunks_exact(3)) {
                    mf.a -= eta * g[0];
                    mf.b -= eta * g[1];
                    mf.c -= eta * g[2];
                }
            }
            // 5. Step-size heuristics.
            report.step_sizes.push(k);
            step.update(&report.trn_rmse);
        }

        if let Some((mfs, cons)) = best_trn {
            self.mfs = mfs;
            self.set_consequents_flat(&cons);
        }
        if let Some((mfs, cons)) = best_chk {
            let mut m = self.clone();
            m.mfs = mfs;
            m.set_consequents_flat(&cons);
            report.best_chk_model = Some(m);
        }
        Ok(report)
    }

    fn params_finite(&self) -> bool {
        self.mfs
            .iter()
            .all(|m| m.a.is_finite() && m.b.is_finite() && m.c.is_finite() && m.a != 0.0)
            && self.consequents.iter().all(|c| c.is_finite())
    }

    /// Layer 1 with the pieces the derivatives need, for every sample of `data`, into
    /// `ws.parts` and `ws.mu`.
    fn fill_layer1(&self, data: &Dataset, ws: &mut Workspace) {
        let n_mf = self.mfs.len();
        let per_sample = ws
            .parts
            .chunks_exact_mut(n_mf)
            .zip(ws.mu.chunks_exact_mut(n_mf));
        for ((x, _), (parts, mu)) in data.iter().zip(per_sample) {
            for ((&m, &off), &xj) in self.n_mfs.iter().zip(&self.mf_offset).zip(x) {
                for k in off..off + m {
                    let e = self.mfs[k].eval_parts(xj);
                    parts[k] = e;
                    mu[k] = e.mu;
                }
            }
        }
    }

    /// Hands the LSE row of every sample of `data` (layer 1 filled by
    /// [`Anfis::fill_layer1`]) and its target to `add`.
    fn lse_pass(&self, data: &Dataset, ws: &mut Workspace, mut add: impl FnMut(&[f64], f64)) {
        for (p, (x, y)) in data.iter().enumerate() {
            self.lse_row(x, p, ws);
            add(&ws.row, y);
        }
    }

    /// Builds the LSE row `a = [w̄_1·[x, 1], …, w̄_R·[x, 1]]` of sample `p` (inputs `x`,
    /// layer 1 filled by [`Anfis::fill_layer1`]) in `ws.row`.
    fn lse_row(&self, x: &[f64], p: usize, ws: &mut Workspace) {
        let n_mf = self.mfs.len();
        self.layer2(&ws.mu[p * n_mf..(p + 1) * n_mf], &mut ws.w);
        let sum: f64 = ws.w.iter().sum();
        let inv = if sum == 0.0 { 0.0 } else { 1.0 / sum };
        let width = self.n_inputs + 1;
        for (chunk, &wi) in ws.row.chunks_exact_mut(width).zip(&ws.w) {
            let wb = wi * inv;
            for (dst, &xj) in chunk.iter_mut().zip(x) {
                *dst = wb * xj;
            }
            chunk[self.n_inputs] = wb;
        }
    }

    fn rmse_with(&self, data: &Dataset, s: &mut crate::model::EvalScratch) -> f64 {
        let sse: f64 = data
            .iter()
            .map(|(x, y)| (y - self.eval(x, s)).powi(2))
            .sum();
        (sse / data.len() as f64).sqrt()
    }

    /// Sum of squared errors `E = Σ_p (y_p − o_p)²` on `data` and its gradient with
    /// respect to every premise parameter, left in `ws.grad` (`[a, b, c]` per MF).
    ///
    /// `∂E/∂μ_jk = Σ_{rules i using MF k of input j} ∂E/∂w_i · Π_{l≠j} μ_{l, r_il}`,
    /// with the product of the other memberships taken directly (prefix × suffix
    /// products), never as `w_i/μ_jk`; `∂E/∂w_i = −2(y − o)(f_i − o)/Σw`.
    #[cfg(test)]
    pub(crate) fn error_gradient(&self, data: &Dataset, ws: &mut Workspace) -> f64 {
        self.fill_layer1(data, ws);
        self.error_gradient_filled(data, ws)
    }

    /// [`Anfis::error_gradient`] with layer 1 already in `ws` ([`Anfis::fill_layer1`]).
    fn error_gradient_filled(&self, data: &Dataset, ws: &mut Workspace) -> f64 {
        let n = self.n_inputs;
        let width = n + 1;
        let n_mf = self.mfs.len();
        ws.grad.fill(0.0);
        let mut sse = 0.0;
        for (sample, (x, y)) in data.iter().enumerate() {
            let mu = &ws.mu[sample * n_mf..(sample + 1) * n_mf];
            let parts = &ws.parts[sample * n_mf..(sample + 1) * n_mf];
            // Layers 2-5.
            self.layer2(mu, &mut ws.w);
            let mut num = 0.0;
            let mut den = 0.0;
            for ((fi, &wi), row) in
                ws.f.iter_mut()
                    .zip(&ws.w)
                    .zip(self.consequents.chunks_exact(width))
            {
                let mut f = row[n];
                for (&p, &xj) in row.iter().zip(x) {
                    f += p * xj;
                }
                *fi = f;
                num += wi * f;
                den += wi;
            }
            if den == 0.0 {
                sse += y * y;
                continue;
            }
            let o = num / den;
            let err = y - o;
            sse += err * err;
            let de_do = -2.0 * err;
            // Back to the memberships.
            ws.de_dmu.fill(0.0);
            for (&fi, idx) in ws.f.iter().zip(self.rule_mf.chunks_exact(n)) {
                let de_dw = de_do * (fi - o) / den;
                let mut p = 1.0;
                for (pre, &k) in ws.prefix.iter_mut().zip(idx) {
                    *pre = p;
                    p *= mu[k];
                }
                let mut suffix = 1.0;
                for (pre, &k) in ws.prefix.iter().zip(idx).rev() {
                    ws.de_dmu[k] += de_dw * pre * suffix;
                    suffix *= mu[k];
                }
            }
            // Chain rule to the premise parameters.
            for (((g, mf), e), &d) in ws
                .grad
                .chunks_exact_mut(3)
                .zip(&self.mfs)
                .zip(parts)
                .zip(&ws.de_dmu)
            {
                if d == 0.0 {
                    continue;
                }
                let gm = mf.grad(e);
                g[0] += d * gm.da;
                g[1] += d * gm.db;
                g[2] += d * gm.dc;
            }
        }
        sse
    }
}

fn store(slot: &mut Option<(Vec<GBell>, Vec<f64>)>, mfs: &[GBell], cons: &[f64]) {
    match slot {
        Some((m, c)) => {
            m.copy_from_slice(mfs);
            c.copy_from_slice(cons);
        }
        None => *slot = Some((mfs.to_vec(), cons.to_vec())),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn test_model() -> Anfis {
        let mfs = vec![
            vec![
                GBell::new(0.9, 1.8, -0.8),
                GBell::new(0.7, 2.2, 0.1),
                GBell::new(1.1, 1.5, 1.0),
            ],
            vec![GBell::new(1.3, 2.0, -0.5), GBell::new(0.8, 1.2, 0.6)],
        ];
        let cons = (0..6)
            .map(|i| {
                let t = i as f64;
                vec![0.3 - 0.1 * t, 0.05 * t - 0.2, 0.4 + 0.07 * t]
            })
            .collect();
        Anfis::from_parts(mfs, cons).unwrap()
    }

    fn test_data() -> Dataset {
        let mut inputs = Vec::new();
        let mut targets = Vec::new();
        for i in 0..7 {
            for j in 0..5 {
                let x = -1.5 + 0.5 * i as f64;
                let y = -1.0 + 0.45 * j as f64;
                inputs.extend_from_slice(&[x, y]);
                targets.push((x * y).sin() + 0.3 * x);
            }
        }
        // A sample exactly at an MF centre (x = c of input 0, MF 1).
        inputs.extend_from_slice(&[0.1, 0.6]);
        targets.push(0.25);
        Dataset::new(2, inputs, targets).unwrap()
    }

    fn sse_at(m: &Anfis, d: &Dataset) -> f64 {
        let mut s = m.scratch();
        d.iter().map(|(x, y)| (y - m.eval(x, &mut s)).powi(2)).sum()
    }

    #[test]
    fn premise_gradient_matches_central_differences() {
        let m = test_model();
        let d = test_data();
        let mut ws = Workspace::new(&m, d.len());
        let sse = m.error_gradient(&d, &mut ws);
        assert!((sse - sse_at(&m, &d)).abs() < 1e-12 * sse.max(1.0));
        let h = 1e-6;
        for k in 0..m.mfs.len() {
            for p in 0..3 {
                let perturbed = |delta: f64| {
                    let mut q = m.clone();
                    match p {
                        0 => q.mfs[k].a += delta,
                        1 => q.mfs[k].b += delta,
                        _ => q.mfs[k].c += delta,
                    }
                    sse_at(&q, &d)
                };
                let fd = (perturbed(h) - perturbed(-h)) / (2.0 * h);
                let an = ws.grad[3 * k + p];
                assert!(
                    (an - fd).abs() <= 1e-6 * (1.0 + fd.abs()),
                    "mf {k} param {p}: analytic {an}, finite difference {fd}"
                );
            }
        }
        assert!(ws.grad.iter().all(|g| g.is_finite()));
        assert!(ws.grad.iter().any(|&g| g.abs() > 1e-3));
    }

    #[test]
    fn options_are_validated() {
        let ok = TrainOptions::default();
        assert!(ok.validate().is_ok());
        assert!(ok.clone().with_exact_lse().validate().is_ok());
        for bad in [
            TrainOptions {
                epochs: 0,
                ..ok.clone()
            },
            TrainOptions {
                step_size: -1.0,
                ..ok.clone()
            },
            TrainOptions {
                decrease: 1.5,
                ..ok.clone()
            },
            TrainOptions {
                increase: 0.5,
                ..ok.clone()
            },
            TrainOptions {
                gamma: f64::NAN,
                ..ok.clone()
            },
            TrainOptions {
                gamma: f64::INFINITY,
                ..ok.clone()
            },
        ] {
            assert!(matches!(
                bad.validate(),
                Err(AnfisError::InvalidOption { .. })
            ));
        }
    }

    #[test]
    fn training_reduces_the_error_and_keeps_the_best_epoch() {
        let d = test_data();
        let mut m = Anfis::new_genparam(&[3, 2], &d).unwrap();
        let opts = TrainOptions {
            epochs: 30,
            step_size: 0.05,
            ..TrainOptions::default()
        };
        let mut seen = Vec::new();
        let mut cb = |e: usize, t: f64, c: Option<f64>| seen.push((e, t, c));
        let rep = m.train(&d, Some(&d), &opts, Some(&mut cb)).unwrap();
        assert_eq!(seen.len(), 30);
        assert_eq!(seen[0].0, 1);
        assert_eq!(seen[29].1, rep.trn_rmse[29]);
        assert_eq!(seen[29].2, Some(rep.chk_rmse[29]));
        let min = rep.trn_rmse.iter().cloned().fold(f64::INFINITY, f64::min);
        assert_eq!(rep.best_trn_rmse, min);
        assert!(rep.trn_rmse[rep.best_trn_epoch - 1] == min);
        assert!(min < 0.8 * rep.trn_rmse[0], "{:?}", rep.trn_rmse);
        // The model holds the training-best parameters.
        assert!((m.rmse(&d).unwrap() - min).abs() < 1e-12);
        // Checking on the same data: the checking-best model is the same one.
        let cm = rep.best_chk_model.unwrap();
        assert!((cm.rmse(&d).unwrap() - rep.best_chk_rmse.unwrap()).abs() < 1e-12);
        assert_eq!(rep.step_sizes[0], 0.05);
    }

    #[test]
    fn the_three_estimators_agree_with_the_same_ridge() {
        let d = test_data();
        let base = Anfis::new_genparam(&[3, 2], &d).unwrap();
        let run = |lse| {
            let opts = TrainOptions {
                epochs: 5,
                lse,
                ..TrainOptions::default()
            };
            base.clone().train(&d, None, &opts, None).unwrap()
        };
        let seq = run(LseMethod::Sequential);
        let ne = run(LseMethod::NormalEquations);
        let qr = run(LseMethod::Qr);
        for ((x, y), z) in seq.trn_rmse.iter().zip(&ne.trn_rmse).zip(&qr.trn_rmse) {
            assert!((x - y).abs() < 1e-9 * x.max(1e-3), "{x} vs {y}");
            assert!((x - z).abs() < 1e-9 * x.max(1e-3), "{x} vs {z}");
        }
        assert!(seq.chk_rmse.is_empty() && seq.best_chk_model.is_none());
    }

    #[test]
    fn divergence_is_reported_and_the_best_parameters_restored() {
        let d = test_data();
        let mut m = Anfis::new_genparam(&[2, 2], &d).unwrap();
        let opts = TrainOptions {
            epochs: 10,
            step_size: 1e307,
            ..TrainOptions::default()
        };
        let mut first = None;
        let mut cb = |e: usize, t: f64, _: Option<f64>| {
            if e == 1 {
                first = Some(t);
            }
        };
        let e = m.train(&d, None, &opts, Some(&mut cb)).unwrap_err();
        assert!(matches!(e, AnfisError::Diverged { epoch: 2, .. }), "{e:?}");
        assert!(m.params_finite());
        let first = first.unwrap();
        assert!((m.rmse(&d).unwrap() - first).abs() < 1e-14 * first);
        // The restored model still saves and loads.
        assert!(Anfis::from_json(&m.to_json().unwrap()).is_ok());
    }

    #[test]
    fn data_of_the_wrong_width_is_rejected() {
        let d = test_data();
        let mut m = Anfis::new_genparam(&[2, 2], &d).unwrap();
        let narrow = Dataset::new(1, vec![0.0, 1.0], vec![0.0, 1.0]).unwrap();
        let opts = TrainOptions::default();
        assert!(matches!(
            m.train(&narrow, None, &opts, None),
            Err(AnfisError::InputCountMismatch { .. })
        ));
        assert!(matches!(
            m.train(&d, Some(&narrow), &opts, None),
            Err(AnfisError::InputCountMismatch { .. })
        ));
    }
}
