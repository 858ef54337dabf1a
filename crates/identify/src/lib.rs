//! MR-damper identification with ANFIS (target paper §2.4, docs/anfis.md §2.3).
//!
//! 1. [`excitation`]: band-limited Gaussian white noise stroke (±4 cm, 0-2 Hz) and command
//!    (full range [0, 1], up to 2 Hz), seeded, 1 kHz, 50 s after a 5 s lead-in.
//! 2. [`simulate`]: the damper model (`railcosim_damper::MrDamper`, the scheme and scale of
//!    the damper node) driven by that stroke (cubic Hermite between samples, central
//!    difference slopes) with the command held over each tick; the force at t_k is paired
//!    with the command held over [t_{k−1}, t_k] and with the stroke rate from the
//!    second-order backward difference x'_k = (3x_k − 4x_{k−1} + x_{k−2}) / (2 dt), as the
//!    paper does.
//! 3. Split **interleaved**: even samples train (25 000), odd samples check (25 000), as the
//!    spec's reference run.
//! 4. Forward model (x, x', c → F) and inverse model (x, x', F → c), 3 generalized bells per
//!    input (27 rules), genparam initialisation, Jang's hybrid rule (MATLAB's sequential
//!    LSE), trained on min-max normalised data and rewritten in physical units
//!    ([`scaling`]); the training-best epoch is kept.
//! 5. Normalised errors E_t, E_x, E_x' of the forward model ([`error_norms`]) over the
//!    checking samples of the first 10 s.

pub mod butterworth;
pub mod error_norms;
pub mod excitation;
pub mod scaling;

use crate::error_norms::{error_norms, ErrorNorms};
use crate::excitation::{generate, ExcitationParams};
use crate::scaling::{normalise, to_physical, Affine};
use railcosim_anfis::{Anfis, AnfisError, Dataset, TrainOptions};
use railcosim_damper::{MrConfig, MrDamper, DEFAULT_SCALE};
use serde::Serialize;
use std::time::Instant;

/// Identification failure.
#[derive(Debug, thiserror::Error)]
pub enum IdentifyError {
    /// Unusable parameters or data.
    #[error("{0}")]
    Config(String),
    /// ANFIS construction or training failed.
    #[error(transparent)]
    Anfis(#[from] AnfisError),
    /// The damper model refused its configuration.
    #[error("damper model: {0}")]
    Damper(String),
}

/// The recorded identification data (after the lead-in), one entry per 1 ms sample.
#[derive(Debug, Clone, PartialEq)]
pub struct DamperRecord {
    /// Sample interval [s].
    pub dt: f64,
    /// Time from the start of the record [s].
    pub t: Vec<f64>,
    /// Stroke [m].
    pub x: Vec<f64>,
    /// Stroke rate, second-order backward difference [m/s].
    pub xd: Vec<f64>,
    /// Stroke acceleration, second-order backward difference of `xd` [m/s^2].
    pub xdd: Vec<f64>,
    /// Command held over the tick ending at the sample [-].
    pub c: Vec<f64>,
    /// Damper force at the sample, tension positive [N].
    pub f: Vec<f64>,
    /// The damper's filtered command at the sample, u / v_max (u̇ = −η (u − v)) [-].
    pub u: Vec<f64>,
}

impl DamperRecord {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }
    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
}

/// Simulates the damper `cfg` under the excitation `p`.
pub fn simulate(cfg: &MrConfig, p: &ExcitationParams) -> Result<DamperRecord, IdentifyError> {
    if p.lead_samples() < 2 {
        return Err(IdentifyError::Config(
            "the lead-in must cover at least two samples".into(),
        ));
    }
    let exc = generate(p)?;
    let damper = MrDamper::new(cfg).map_err(|e| IdentifyError::Damper(e.to_string()))?;
    let dt = p.dt;
    let plan = damper.plan(dt);
    let n = exc.x.len();
    let x = &exc.x;
    // Central-difference slopes for the Hermite motion between samples.
    let slope = |k: usize| -> f64 {
        match k {
            0 => (x[1] - x[0]) / dt,
            k if k + 1 == n => (x[k] - x[k - 1]) / dt,
            k => (x[k + 1] - x[k - 1]) / (2.0 * dt),
        }
    };
    let mut state = damper.initial_state(exc.c[0]);
    state.y = x[0];
    let lead = p.lead_samples();
    let m = n - lead;
    let mut rec = DamperRecord {
        dt,
        t: Vec::with_capacity(m),
        x: Vec::with_capacity(m),
        xd: Vec::with_capacity(m),
        xdd: Vec::with_capacity(m),
        c: Vec::with_capacity(m),
        f: Vec::with_capacity(m),
        u: Vec::with_capacity(m),
    };
    let mut xd_hist = [0.0f64; 3];
    for k in 1..n {
        let (x0, x1, v0, v1) = (x[k - 1], x[k], slope(k - 1), slope(k));
        let motion = |tau: f64| {
            let s = tau / dt;
            let (s2, s3) = (s * s, s * s * s);
            let pos = (2.0 * s3 - 3.0 * s2 + 1.0) * x0
                + (s3 - 2.0 * s2 + s) * dt * v0
                + (-2.0 * s3 + 3.0 * s2) * x1
                + (s3 - s2) * dt * v1;
            let vel = ((6.0 * s2 - 6.0 * s) * x0
                + (3.0 * s2 - 4.0 * s + 1.0) * dt * v0
                + (-6.0 * s2 + 6.0 * s) * x1
                + (3.0 * s2 - 2.0 * s) * dt * v1)
                / dt;
            (pos, vel)
        };
        let c = exc.c[k - 1];
        damper.advance(&plan, &mut state, c, &motion);
        let f = damper.force(&state, x1, v1);
        if !f.is_finite() {
            return Err(IdentifyError::Damper(format!(
                "force not finite at sample {k}"
            )));
        }
        let xd = if k >= 2 {
            (3.0 * x[k] - 4.0 * x[k - 1] + x[k - 2]) / (2.0 * dt)
        } else {
            v1
        };
        xd_hist = [xd_hist[1], xd_hist[2], xd];
        let xdd = (3.0 * xd_hist[2] - 4.0 * xd_hist[1] + xd_hist[0]) / (2.0 * dt);
        if k >= lead {
            rec.t.push((k - lead) as f64 * dt);
            rec.x.push(x1);
            rec.xd.push(xd);
            rec.xdd.push(xdd);
            rec.c.push(c);
            rec.f.push(f);
            rec.u.push(state.u / cfg.command_map.v_max);
        }
    }
    Ok(rec)
}

/// Identification options.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IdentifyOptions {
    /// Excitation (seed, duration, ranges).
    pub excitation: ExcitationParams,
    /// Damper model (default: the damper node's rail-size MR damper, S = 6).
    pub damper: MrConfig,
    /// Training epochs of each model.
    pub epochs: usize,
    /// Initial step size k₀ (normalised units; 0.1: with MATLAB's 0.01 the premise moves too
    /// slowly to shape the stroke-rate knee in 50 epochs).
    pub step_size: f64,
    /// Bell MFs per input.
    pub mfs: usize,
    /// Window of the error norms, from the start of the record [s].
    pub window_s: f64,
}

impl Default for IdentifyOptions {
    fn default() -> Self {
        Self {
            excitation: ExcitationParams::default(),
            damper: MrConfig::default(),
            epochs: railcosim_controller::inverse::SHIPPED_EPOCHS,
            step_size: 0.1,
            mfs: 3,
            window_s: 10.0,
        }
    }
}

impl IdentifyOptions {
    /// The options the shipped inverse model was trained with: rail scale, seed and epochs
    /// of [`crate::inverse`].
    pub fn shipped() -> Self {
        let mut o = Self {
            epochs: railcosim_controller::inverse::SHIPPED_EPOCHS,
            ..Self::default()
        };
        o.excitation.seed = railcosim_controller::inverse::SHIPPED_SEED;
        o.damper.scale = DEFAULT_SCALE;
        o
    }
}

/// Training figures of one model, in the target's physical units.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FitReport {
    /// Training RMSE of the returned (training-best) model.
    pub rmse_trn: f64,
    /// Checking RMSE of the returned model.
    pub rmse_chk: f64,
    /// Epoch of the returned model.
    pub best_epoch: usize,
    /// Epochs trained.
    pub epochs: usize,
    /// Wall time of training [s].
    pub train_seconds: f64,
    /// Training RMSE per epoch (physical units).
    pub history_trn: Vec<f64>,
    /// Checking RMSE per epoch (physical units).
    pub history_chk: Vec<f64>,
}

/// A trained model and its figures.
#[derive(Debug, Clone)]
pub struct Fit {
    /// The model in physical units.
    pub model: Anfis,
    /// Training figures.
    pub report: FitReport,
}

/// Everything `identify-damper` reports.
#[derive(Debug, Clone, Serialize)]
pub struct IdentifyReport {
    /// Damper force scale S.
    pub scale: f64,
    /// Excitation seed.
    pub seed: u64,
    /// Samples recorded.
    pub samples: usize,
    /// Training samples.
    pub trn_samples: usize,
    /// Checking samples.
    pub chk_samples: usize,
    /// How the samples were split.
    pub split: &'static str,
    /// Rules per model.
    pub rules: usize,
    /// Measured force range [N].
    pub force_range: [f64; 2],
    /// Standard deviation of the measured force [N].
    pub force_std: f64,
    /// Peak stroke rate [m/s].
    pub stroke_rate_peak: f64,
    /// Forward model figures (RMSE in N).
    pub forward: FitReport,
    /// Forward model error norms over the checking samples of the window.
    pub forward_norms: ErrorNorms,
    /// Window of the norms [s].
    pub window_s: f64,
    /// Checking samples in the window.
    pub window_samples: usize,
    /// Inverse model figures (RMSE as a normalised command).
    pub inverse: FitReport,
    /// Inverse checking RMSE in volts (2.25 V full scale) [V].
    pub inverse_rmse_chk_volts: f64,
    /// Inverse checking RMSE in amperes (3 A full scale) [A].
    pub inverse_rmse_chk_amps: f64,
    /// The paper's Table 2 (E_t, E_x, E_xdot) for comparison.
    pub paper_table2: [f64; 3],
}

/// Both trained models and the report.
#[derive(Debug, Clone)]
pub struct Identified {
    /// Forward model (x, x', c → F).
    pub forward: Anfis,
    /// Inverse model (x, x', F → c).
    pub inverse: Anfis,
    /// Figures.
    pub report: IdentifyReport,
}

/// Target paper Table 2: E_t, E_x, E_xdot over 10 s.
pub const PAPER_TABLE2: [f64; 3] = [0.0869, 0.0573, 0.1136];

type Rows = Vec<Vec<f64>>;

/// Interleaved split of `rec` into rows `[inputs..., target]` built by `row`.
pub fn split(rec: &DamperRecord, row: impl Fn(usize) -> Vec<f64>) -> (Rows, Rows) {
    let (mut trn, mut chk) = (
        Vec::with_capacity(rec.len() / 2 + 1),
        Vec::with_capacity(rec.len() / 2 + 1),
    );
    for i in 0..rec.len() {
        if i % 2 == 0 {
            trn.push(row(i))
        } else {
            chk.push(row(i))
        }
    }
    (trn, chk)
}

fn unit_rows(rows: &Rows, maps: &[Affine], out: Affine) -> Result<Dataset, IdentifyError> {
    let unit: Vec<Vec<f64>> = rows
        .iter()
        .map(|r| {
            let n = r.len() - 1;
            let mut u: Vec<f64> = r[..n]
                .iter()
                .zip(maps)
                .map(|(v, m)| m.to_unit(*v))
                .collect();
            u.push(out.to_unit(r[n]));
            u
        })
        .collect();
    Ok(Dataset::from_rows(&unit)?)
}

/// Trains one model on physical rows; returns it in physical units.
pub fn fit(
    trn: &Rows,
    chk: &Rows,
    names: &[&str],
    output: &str,
    opts: &IdentifyOptions,
) -> Result<Fit, IdentifyError> {
    let (data, maps, out) = normalise(trn)?;
    let check = unit_rows(chk, &maps, out)?;
    let mut model = Anfis::new_genparam(&vec![opts.mfs; maps.len()], &data)?;
    let train = TrainOptions {
        epochs: opts.epochs,
        step_size: opts.step_size,
        ..TrainOptions::default()
    };
    let started = Instant::now();
    let rep = model.train(&data, Some(&check), &train, None)?;
    let train_seconds = started.elapsed().as_secs_f64();
    let mut phys = to_physical(&model, &maps, out)?;
    phys.set_input_names(names)?;
    phys.set_output_name(output)?;
    let best = rep.best_trn_epoch.max(1) - 1;
    Ok(Fit {
        report: FitReport {
            rmse_trn: rep.trn_rmse[best] * out.span,
            rmse_chk: rep.chk_rmse.get(best).copied().unwrap_or(f64::NAN) * out.span,
            best_epoch: rep.best_trn_epoch,
            epochs: opts.epochs,
            train_seconds,
            history_trn: rep.trn_rmse.iter().map(|v| v * out.span).collect(),
            history_chk: rep.chk_rmse.iter().map(|v| v * out.span).collect(),
        },
        model: phys,
    })
}

const X_NAMES: [&str; 2] = ["x [m]", "xdot [m/s]"];

/// Trains the inverse model (x, x', F → c) only.
pub fn inverse_model(opts: &IdentifyOptions) -> Result<Fit, IdentifyError> {
    let rec = simulate(&opts.damper, &opts.excitation)?;
    inverse_from(&rec, opts)
}

fn inverse_from(rec: &DamperRecord, opts: &IdentifyOptions) -> Result<Fit, IdentifyError> {
    let (trn, chk) = split(rec, |i| vec![rec.x[i], rec.xd[i], rec.f[i], rec.c[i]]);
    fit(
        &trn,
        &chk,
        &[X_NAMES[0], X_NAMES[1], "F [N]"],
        "command [-]",
        opts,
    )
}

/// Runs the whole identification: data, forward and inverse models, figures.
pub fn identify(opts: &IdentifyOptions) -> Result<Identified, IdentifyError> {
    let rec = simulate(&opts.damper, &opts.excitation)?;
    let (trn, chk) = split(&rec, |i| vec![rec.x[i], rec.xd[i], rec.c[i], rec.f[i]]);
    // The two models are independent: trained side by side (one per core), each exactly
    // as it would be alone.
    let (forward, inverse) = rayon::join(
        || {
            fit(
                &trn,
                &chk,
                &[X_NAMES[0], X_NAMES[1], "command [-]"],
                "F [N]",
                opts,
            )
        },
        || inverse_from(&rec, opts),
    );
    let (forward, inverse) = (forward?, inverse?);

    // Error norms over the checking samples of the first `window_s` seconds.
    let idx: Vec<usize> = (0..rec.len())
        .filter(|&i| i % 2 == 1 && rec.t[i] < opts.window_s)
        .collect();
    let mut scratch = forward.model.scratch();
    let measured: Vec<f64> = idx.iter().map(|&i| rec.f[i]).collect();
    let predicted: Vec<f64> = idx
        .iter()
        .map(|&i| {
            forward
                .model
                .eval(&[rec.x[i], rec.xd[i], rec.c[i]], &mut scratch)
        })
        .collect();
    let xd: Vec<f64> = idx.iter().map(|&i| rec.xd[i]).collect();
    let xdd: Vec<f64> = idx.iter().map(|&i| rec.xdd[i]).collect();
    let norms = error_norms(&measured, &predicted, &xd, &xdd).ok_or_else(|| {
        IdentifyError::Config(format!("no checking data in the first {} s", opts.window_s))
    })?;
    let n = rec.len() as f64;
    let mean = rec.f.iter().sum::<f64>() / n;
    let force_std = (rec.f.iter().map(|f| (f - mean).powi(2)).sum::<f64>() / n).sqrt();
    let (lo, hi) = rec
        .f
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| {
            (l.min(v), h.max(v))
        });
    let map = opts.damper.command_map;
    let report = IdentifyReport {
        scale: opts.damper.scale,
        seed: opts.excitation.seed,
        samples: rec.len(),
        trn_samples: trn.len(),
        chk_samples: chk.len(),
        split: "interleaved (even samples train, odd samples check)",
        rules: forward.model.n_rules(),
        force_range: [lo, hi],
        force_std,
        stroke_rate_peak: rec.xd.iter().fold(0.0f64, |m, v| m.max(v.abs())),
        forward: forward.report,
        forward_norms: norms,
        window_s: opts.window_s,
        window_samples: idx.len(),
        inverse_rmse_chk_volts: inverse.report.rmse_chk * map.v_max,
        inverse_rmse_chk_amps: inverse.report.rmse_chk * map.i_max,
        inverse: inverse.report,
        paper_table2: PAPER_TABLE2,
    };
    Ok(Identified {
        forward: forward.model,
        inverse: inverse.model,
        report,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn record_shapes_and_physics() {
        let p = ExcitationParams {
            duration: 4.0,
            ..Default::default()
        };
        let rec = simulate(&MrConfig::default(), &p).unwrap();
        assert_eq!(rec.len(), 4000);
        assert!(rec.x.iter().all(|x| x.abs() <= 0.04 + 1e-15));
        assert!(rec.c.iter().all(|c| (0.0..=1.0).contains(c)));
        // The damper dissipates: force and stroke rate mostly share their sign once the
        // rate is clear of the pre-yield region.
        let (same, total) = rec
            .xd
            .iter()
            .zip(&rec.f)
            .filter(|(v, _)| v.abs() > 0.05)
            .fold((0, 0), |(s, t), (v, f)| {
                (s + usize::from(v * f > 0.0), t + 1)
            });
        assert!(
            total > 100 && same as f64 > 0.95 * total as f64,
            "{same}/{total}"
        );
        // Exact force scaling: S = 1 and S = 6 (both with the preload removed) differ by 6.
        let one = simulate(
            &MrConfig {
                scale: 1.0,
                ..MrConfig::default()
            },
            &p,
        )
        .unwrap();
        for (a, b) in rec.f.iter().zip(&one.f).step_by(97) {
            assert!(
                (a - 6.0 * b).abs() < 1e-6 * a.abs().max(1.0),
                "{a} vs 6 x {b}"
            );
        }
    }

    #[test]
    fn interleaved_split() {
        let rec = DamperRecord {
            dt: 1e-3,
            t: vec![0.0; 5],
            x: (0..5).map(f64::from).collect(),
            xd: vec![0.0; 5],
            xdd: vec![0.0; 5],
            c: vec![0.0; 5],
            f: vec![0.0; 5],
            u: vec![0.0; 5],
        };
        let (trn, chk) = split(&rec, |i| vec![rec.x[i]]);
        assert_eq!(trn, vec![vec![0.0], vec![2.0], vec![4.0]]);
        assert_eq!(chk, vec![vec![1.0], vec![3.0]]);
    }
}
