//! Jang's (1993) benchmark problems, run end to end, and an evaluation-speed probe.
//!
//! | name | problem | ANFIS | training | reference (docs/anfis.md §3.3–3.4) |
//! |---|---|---|---|---|
//! | `mackey-glass` | x(t+6) from x(t−18), x(t−12), x(t−6), x(t); 500 + 500 pairs | 2 MFs × 4 inputs, 16 rules, 104 params | 500 epochs, k₀ = 0.01 | published RMSE 0.0016/0.0015; reproduction 0.00109/0.00269 |
//! | `three-input` | o = (1 + x^0.5 + y^−1 + z^−1.5)², 6³ grid on \[1, 6\]³, 5³ grid on \[1.5, 5.5\]³ | 2 MFs × 3, 8 rules, 50 params | 200 epochs, k₀ = 0.1 | published APE 0.043 %/1.066 %; reproduction 0.0439/1.068 |
//! | `sinc` | z = sin x/x · sin y/y, 11 × 11 grid on [−10,10]² | 4 MFs × 2, 16 rules, 72 params | 250 epochs, k₀ = 0.5 | RMSE 0.1050 after the first LSE, 0.0031 final |
//!
//! [`run_benchmark`] trains with the crate default (MATLAB's recursive LSE, `S_0 = 10⁶ I`);
//! [`run_benchmark_with`] picks the consequent estimator. The project's golden
//! Mackey–Glass values were produced with plain least squares, i.e.
//! `run_benchmark_with(BenchmarkName::MackeyGlass, LseMethod::Qr, f64::INFINITY)`;
//! Jang's published three-input APEs are matched by the default.
//!
//! The sinc run with k₀ = 0.5 is sensitive to rounding: once the step size has grown, the
//! step-size heuristics' discrete decisions amplify differences of 10⁻¹² into different
//! end points (0.0017 to 0.029 for three implementations of the same ridge solution),
//! so its final RMSE is an indication, not a golden value. Epoch 1 (0.1050) is exact.
//!
//! Wall times are measured with [`std::time::Instant`] around [`Anfis::train`] only.

use std::fmt;
use std::str::FromStr;
use std::time::Instant;

use serde::Serialize;

use crate::dataset::Dataset;
use crate::error::{AnfisError, Result};
use crate::mackey_glass::{self, MackeyGlassParams};
use crate::membership::GBell;
use crate::model::Anfis;
use crate::train::{LseMethod, TrainOptions};

/// The three benchmarks, named as on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum BenchmarkName {
    /// Mackey–Glass time-series prediction (Jang 1993 example 4).
    MackeyGlass,
    /// Three-input nonlinear function (Jang 1993 example 2).
    ThreeInput,
    /// Two-input sinc function (Jang 1993 example 1).
    Sinc,
}

impl BenchmarkName {
    /// All benchmarks.
    pub const ALL: [BenchmarkName; 3] = [Self::MackeyGlass, Self::ThreeInput, Self::Sinc];

    /// The command-line name.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::MackeyGlass => "mackey-glass",
            Self::ThreeInput => "three-input",
            Self::Sinc => "sinc",
        }
    }
}

impl fmt::Display for BenchmarkName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for BenchmarkName {
    type Err = AnfisError;

    /// Accepts `mackey-glass`, `three-input`, `sinc` (case-insensitive; `_` for `-`).
    fn from_str(s: &str) -> Result<Self> {
        let norm = s.trim().to_ascii_lowercase().replace('_', "-");
        Self::ALL
            .into_iter()
            .find(|b| b.as_str() == norm)
            .ok_or_else(|| AnfisError::UnknownBenchmark { name: s.to_owned() })
    }
}

/// Everything needed to run one benchmark.
#[derive(Debug, Clone)]
pub struct BenchmarkSetup {
    /// Which benchmark.
    pub name: BenchmarkName,
    /// One-line description of the problem.
    pub description: &'static str,
    /// Training data.
    pub trn: Dataset,
    /// Checking data, if the benchmark has them.
    pub chk: Option<Dataset>,
    /// MFs per input.
    pub n_mfs: Vec<usize>,
    /// Training options.
    pub options: TrainOptions,
    /// Whether APE (rather than only RMSE) is the benchmark's figure of merit.
    pub report_ape: bool,
    /// Whether NDEI on the checking data is reported.
    pub report_ndei: bool,
    /// Published and reference figures.
    pub references: Vec<Reference>,
}

/// A published or reference figure to compare with.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Reference {
    /// What it is and where it comes from.
    pub label: String,
    /// The value (RMSE in output units, APE in %, NDEI dimensionless).
    pub value: f64,
}

/// Figures of one epoch.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct EpochFigures {
    /// One-based epoch.
    pub epoch: usize,
    /// Training RMSE after the LSE.
    pub rmse_trn: f64,
    /// Checking RMSE after the LSE.
    pub rmse_chk: Option<f64>,
    /// Step size used in the epoch's premise update.
    pub step_size: f64,
}

/// Result of [`run_benchmark`].
#[derive(Debug, Clone, Serialize)]
pub struct BenchmarkReport {
    /// Which benchmark.
    pub name: BenchmarkName,
    /// Problem description.
    pub description: String,
    /// Epochs trained.
    pub epochs: usize,
    /// Initial step size k₀.
    pub step_size: f64,
    /// Consequent estimator.
    pub lse: LseMethod,
    /// Ridge `1/γ` of the estimator (0 = plain least squares).
    pub ridge: f64,
    /// Model inputs.
    pub inputs: usize,
    /// Rules.
    pub rules: usize,
    /// Premise parameters.
    pub premise_params: usize,
    /// Consequent parameters.
    pub consequent_params: usize,
    /// All parameters.
    pub params: usize,
    /// Training samples.
    pub trn_samples: usize,
    /// Checking samples (0 if none).
    pub chk_samples: usize,
    /// Training RMSE of epoch 1 (pure LSE on the genparam MFs).
    pub first_rmse_trn: f64,
    /// Checking RMSE of epoch 1.
    pub first_rmse_chk: Option<f64>,
    /// Training RMSE recorded at the last epoch.
    pub final_rmse_trn: f64,
    /// Checking RMSE recorded at the last epoch.
    pub final_rmse_chk: Option<f64>,
    /// Epoch with the lowest training RMSE (the returned model).
    pub best_trn_epoch: usize,
    /// Lowest training RMSE.
    pub best_rmse_trn: f64,
    /// APE (%) of the returned model on the training data.
    pub ape_trn: Option<f64>,
    /// APE (%) of the returned model on the checking data.
    pub ape_chk: Option<f64>,
    /// NDEI of the returned model on the checking data.
    pub ndei_chk: Option<f64>,
    /// Wall time of training (s).
    pub train_seconds: f64,
    /// Every epoch's figures.
    pub history: Vec<EpochFigures>,
    /// Published and reference figures.
    pub references: Vec<Reference>,
}

fn reference(label: &str, value: f64) -> Reference {
    Reference {
        label: label.to_owned(),
        value,
    }
}

/// Jang's three-input function `o = (1 + x^0.5 + y^−1 + z^−1.5)²`.
pub fn three_input_function(x: f64, y: f64, z: f64) -> f64 {
    (1.0 + x.sqrt() + 1.0 / y + 1.0 / (z * z.sqrt())).powi(2)
}

/// `sin(x)/x · sin(y)/y`, with `sin(0)/0 = 1`.
pub fn sinc2(x: f64, y: f64) -> f64 {
    let s = |v: f64| if v == 0.0 { 1.0 } else { v.sin() / v };
    s(x) * s(y)
}

fn grid(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| lo + (hi - lo) * k as f64 / (n - 1) as f64)
        .collect()
}

fn grid3(points: &[f64]) -> Result<Dataset> {
    let mut inputs = Vec::with_capacity(points.len().pow(3) * 3);
    let mut targets = Vec::with_capacity(points.len().pow(3));
    for &x in points {
        for &y in points {
            for &z in points {
                inputs.extend_from_slice(&[x, y, z]);
                targets.push(three_input_function(x, y, z));
            }
        }
    }
    Dataset::new(3, inputs, targets)
}

/// Three-input data: 216 training points on the 6³ grid of {1, …, 6}³ and 125 checking
/// points on the 5³ grid of {1.5, …, 5.5}³.
///
/// # Errors
/// None in practice (the data are fixed); propagates [`Dataset::new`] errors.
pub fn three_input_datasets() -> Result<(Dataset, Dataset)> {
    Ok((grid3(&grid(1.0, 6.0, 6))?, grid3(&grid(1.5, 5.5, 5))?))
}

/// Sinc data: 121 points on the 11 × 11 grid of [−10, 10]².
///
/// # Errors
/// None in practice; propagates [`Dataset::new`] errors.
pub fn sinc_dataset() -> Result<Dataset> {
    let g = grid(-10.0, 10.0, 11);
    let mut inputs = Vec::with_capacity(242);
    let mut targets = Vec::with_capacity(121);
    for &x in &g {
        for &y in &g {
            inputs.extend_from_slice(&[x, y]);
            targets.push(sinc2(x, y));
        }
    }
    Dataset::new(2, inputs, targets)
}

/// Mackey–Glass data (interp variant, Δt = 0.1): Jang's 500 training and 500 checking pairs.
///
/// # Errors
/// Propagates generator errors (none with the default parameters).
pub fn mackey_glass_datasets() -> Result<(Dataset, Dataset)> {
    let series = mackey_glass::generate(&MackeyGlassParams::default())?;
    mackey_glass::jang_datasets(&series)
}

/// The data, model size and options of a benchmark.
///
/// # Errors
/// Propagates data-generation errors (none in practice).
pub fn setup(name: BenchmarkName) -> Result<BenchmarkSetup> {
    Ok(match name {
        BenchmarkName::MackeyGlass => {
            let (trn, chk) = mackey_glass_datasets()?;
            BenchmarkSetup {
                name,
                description: "Mackey-Glass (tau 17, RK4 dt 0.1, interp delay) x(t+6) from \
                              x(t-18), x(t-12), x(t-6), x(t); Jang 1993 example 4",
                trn,
                chk: Some(chk),
                n_mfs: vec![2; 4],
                options: TrainOptions {
                    epochs: 500,
                    step_size: 0.01,
                    ..TrainOptions::default()
                },
                report_ape: false,
                report_ndei: true,
                references: vec![
                    reference("Jang 1993, 500 epochs: RMSE_trn", 0.0016),
                    reference("Jang 1993, 500 epochs: RMSE_chk", 0.0015),
                    reference("Jang 1993: NDEI_chk", 0.007),
                    reference("reference reproduction (plain LS): RMSE_trn", 0.00109),
                    reference("reference reproduction (plain LS): RMSE_chk", 0.00269),
                    reference("reference reproduction (plain LS): NDEI_chk", 0.0118),
                ],
            }
        }
        BenchmarkName::ThreeInput => {
            let (trn, chk) = three_input_datasets()?;
            BenchmarkSetup {
                name,
                description: "o = (1 + x^0.5 + y^-1 + z^-1.5)^2, 6^3 training grid on [1,6]^3, \
                              5^3 checking grid on [1.5,5.5]^3; Jang 1993 example 2",
                trn,
                chk: Some(chk),
                n_mfs: vec![2; 3],
                options: TrainOptions {
                    epochs: 200,
                    step_size: 0.1,
                    ..TrainOptions::default()
                },
                report_ape: true,
                report_ndei: false,
                references: vec![
                    reference("Jang 1993: APE_trn (%)", 0.043),
                    reference("Jang 1993: APE_chk (%)", 1.066),
                    reference("reference reproduction (spec 3.3): APE_trn (%)", 0.0439),
                    reference("reference reproduction (spec 3.3): APE_chk (%)", 1.068),
                ],
            }
        }
        BenchmarkName::Sinc => BenchmarkSetup {
            name,
            description: "z = sin(x)/x * sin(y)/y, 11x11 training grid on [-10,10]^2; \
                          Jang 1993 example 1",
            trn: sinc_dataset()?,
            chk: None,
            n_mfs: vec![4; 2],
            options: TrainOptions {
                epochs: 250,
                step_size: 0.5,
                ..TrainOptions::default()
            },
            report_ape: false,
            report_ndei: false,
            references: vec![
                reference("reference reproduction: RMSE after the first LSE", 0.1050),
                reference(
                    "reference reproduction (plain LS): RMSE, 250 epochs",
                    0.0031,
                ),
            ],
        },
    })
}

/// Runs a benchmark with the default training options (MATLAB's recursive LSE):
/// genparam initialisation, hybrid training, figures.
///
/// # Errors
/// Propagates setup and training errors; none occur with the fixed benchmark data.
pub fn run_benchmark(name: BenchmarkName) -> Result<BenchmarkReport> {
    let d = TrainOptions::default();
    run_benchmark_with(name, d.lse, d.gamma)
}

/// As [`run_benchmark`] with the consequent estimator and its `γ` (ridge `1/γ`;
/// `f64::INFINITY` with [`LseMethod::Qr`] for plain least squares).
///
/// # Errors
/// [`AnfisError::InvalidOption`] for an invalid `gamma`; otherwise as [`run_benchmark`].
pub fn run_benchmark_with(
    name: BenchmarkName,
    lse: LseMethod,
    gamma: f64,
) -> Result<BenchmarkReport> {
    let mut s = setup(name)?;
    s.options.lse = lse;
    s.options.gamma = gamma;
    let mut model = Anfis::new_genparam(&s.n_mfs, &s.trn)?;
    let start = Instant::now();
    let rep = model.train(&s.trn, s.chk.as_ref(), &s.options, None)?;
    let train_seconds = start.elapsed().as_secs_f64();
    let history: Vec<EpochFigures> = rep
        .trn_rmse
        .iter()
        .enumerate()
        .map(|(i, &t)| EpochFigures {
            epoch: i + 1,
            rmse_trn: t,
            rmse_chk: rep.chk_rmse.get(i).copied(),
            step_size: rep.step_sizes[i],
        })
        .collect();
    let (first, last) = match (history.first(), history.last()) {
        (Some(f), Some(l)) => (*f, *l),
        _ => {
            return Err(AnfisError::InvalidOption {
                name: "epochs",
                value: 0.0,
                reason: "must be at least 1",
            })
        }
    };
    let ape_trn = if s.report_ape {
        Some(model.ape(&s.trn)?)
    } else {
        None
    };
    let ape_chk = match (&s.chk, s.report_ape) {
        (Some(c), true) => Some(model.ape(c)?),
        _ => None,
    };
    let ndei_chk = match (&s.chk, s.report_ndei) {
        (Some(c), true) => Some(model.ndei(c)?),
        _ => None,
    };
    Ok(BenchmarkReport {
        name,
        description: s.description.to_owned(),
        epochs: s.options.epochs,
        step_size: s.options.step_size,
        lse,
        ridge: 1.0 / gamma,
        inputs: model.n_inputs(),
        rules: model.n_rules(),
        premise_params: model.n_premise_params(),
        consequent_params: model.n_consequent_params(),
        params: model.n_premise_params() + model.n_consequent_params(),
        trn_samples: s.trn.len(),
        chk_samples: s.chk.as_ref().map_or(0, Dataset::len),
        first_rmse_trn: first.rmse_trn,
        first_rmse_chk: first.rmse_chk,
        final_rmse_trn: last.rmse_trn,
        final_rmse_chk: last.rmse_chk,
        best_trn_epoch: rep.best_trn_epoch,
        best_rmse_trn: rep.best_trn_rmse,
        ape_trn,
        ape_chk,
        ndei_chk,
        train_seconds,
        history,
        references: s.references,
    })
}

impl fmt::Display for BenchmarkReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "benchmark  {}: {}", self.name, self.description)?;
        writeln!(
            f,
            "model      {} inputs, {} rules, {} parameters ({} premise + {} consequent)",
            self.inputs, self.rules, self.params, self.premise_params, self.consequent_params
        )?;
        writeln!(
            f,
            "training   {} epochs, k0 = {}, {} training / {} checking samples, {:.3} s",
            self.epochs, self.step_size, self.trn_samples, self.chk_samples, self.train_seconds
        )?;
        let lse = match self.lse {
            LseMethod::Sequential => "recursive LSE (MATLAB learning.c)",
            LseMethod::NormalEquations => "normal equations (Cholesky)",
            LseMethod::Qr => "Givens QR",
            LseMethod::SemiNormal => "corrected semi-normal equations",
        };
        if self.ridge == 0.0 {
            writeln!(f, "LSE        {lse}, no ridge (plain least squares)")?;
        } else {
            writeln!(f, "LSE        {lse}, ridge {:e}", self.ridge)?;
        }
        writeln!(f)?;
        writeln!(
            f,
            "{:>6}  {:>14}  {:>14}  {:>10}",
            "epoch", "RMSE_trn", "RMSE_chk", "step"
        )?;
        let marks = [1, 2, 5, 10, 20, 50, 100, 200, 500, 1000];
        for h in self
            .history
            .iter()
            .filter(|h| marks.contains(&h.epoch) || h.epoch == self.epochs)
        {
            let chk = h
                .rmse_chk
                .map_or_else(|| "-".to_owned(), |c| format!("{c:.10}"));
            writeln!(
                f,
                "{:>6}  {:>14.10}  {:>14}  {:>10.6}",
                h.epoch, h.rmse_trn, chk, h.step_size
            )?;
        }
        writeln!(f)?;
        writeln!(
            f,
            "returned model: epoch {} (lowest RMSE_trn {:.10})",
            self.best_trn_epoch, self.best_rmse_trn
        )?;
        if let Some(a) = self.ape_trn {
            writeln!(f, "APE_trn    {a:.4} %")?;
        }
        if let Some(a) = self.ape_chk {
            writeln!(f, "APE_chk    {a:.4} %")?;
        }
        if let Some(n) = self.ndei_chk {
            writeln!(f, "NDEI_chk   {n:.5}")?;
        }
        if !self.references.is_empty() {
            writeln!(f)?;
            writeln!(f, "references")?;
            for r in &self.references {
                writeln!(f, "  {:<52} {}", r.label, r.value)?;
            }
        }
        Ok(())
    }
}

/// A 27-rule model (3 inputs × 3 MFs, the inverse-damper size of docs/anfis.md §2.3) with
/// non-trivial consequents, for timing [`Anfis::eval`]. Inputs span `[−1, 1]³`.
pub fn reference_model_27() -> Anfis {
    let mfs: Vec<Vec<GBell>> = (0..3)
        .map(|j| {
            (0..3)
                .map(|k| GBell::new(1.0 + 0.05 * j as f64, 2.0 + 0.1 * k as f64, -1.0 + k as f64))
                .collect()
        })
        .collect();
    let consequents: Vec<Vec<f64>> = (0..27)
        .map(|i| {
            let t = i as f64;
            vec![0.1 * t - 1.0, 0.5 - 0.03 * t, 0.02 * t, 1.0 - 0.01 * t]
        })
        .collect();
    match Anfis::from_parts(mfs, consequents) {
        Ok(m) => m,
        // The parameters above are fixed and valid; from_parts cannot fail on them.
        Err(e) => unreachable!("reference_model_27: {e}"),
    }
}

/// Mean wall time of one [`Anfis::eval`] in nanoseconds, over `n` calls (at least 1) on
/// inputs spread over the model's input ranges (a fixed pseudo-random set of 1024 points,
/// generated before timing).
pub fn eval_ns_per_call(model: &Anfis, n: usize) -> f64 {
    const POINTS: usize = 1024;
    let n = n.max(1);
    let ni = model.n_inputs();
    let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut xs = Vec::with_capacity(POINTS * ni);
    for _ in 0..POINTS {
        for r in model.input_ranges() {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let u = (state >> 11) as f64 / (1u64 << 53) as f64;
            let (lo, hi) = if r.max > r.min {
                (r.min, r.max)
            } else {
                (r.min - 1.0, r.min + 1.0)
            };
            xs.push(lo + (hi - lo) * (1.2 * u - 0.1));
        }
    }
    let mut scratch = model.scratch();
    let mut acc = 0.0;
    for x in xs.chunks_exact(ni).take(POINTS.min(n)) {
        acc += model.eval(x, &mut scratch);
    }
    let start = Instant::now();
    let mut done = 0;
    while done < n {
        for x in xs.chunks_exact(ni).take(n - done) {
            acc += model.eval(std::hint::black_box(x), &mut scratch);
            done += 1;
        }
    }
    let ns = start.elapsed().as_secs_f64() * 1e9 / n as f64;
    std::hint::black_box(acc);
    ns
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_and_print() {
        for b in BenchmarkName::ALL {
            assert_eq!(b.to_string().parse::<BenchmarkName>().unwrap(), b);
        }
        assert_eq!(
            "Mackey_Glass".parse::<BenchmarkName>().unwrap(),
            BenchmarkName::MackeyGlass
        );
        let e = "narendra".parse::<BenchmarkName>().unwrap_err();
        assert!(
            e.to_string().contains("unknown benchmark `narendra`"),
            "{e}"
        );
        assert!(
            e.to_string().contains("mackey-glass, three-input, sinc"),
            "{e}"
        );
        assert_eq!(
            serde_json::to_string(&BenchmarkName::ThreeInput).unwrap(),
            "\"three-input\""
        );
    }

    #[test]
    fn benchmark_data_shapes() {
        let (trn, chk) = three_input_datasets().unwrap();
        assert_eq!((trn.len(), chk.len()), (216, 125));
        assert_eq!(trn.input_ranges(), vec![(1.0, 6.0); 3]);
        assert_eq!(chk.input_ranges(), vec![(1.5, 5.5); 3]);
        assert_eq!(trn.target(0), Some(16.0));
        let s = sinc_dataset().unwrap();
        assert_eq!(s.len(), 121);
        assert_eq!(s.target(60), Some(1.0)); // (0, 0) is the centre point
        let m = reference_model_27();
        assert_eq!((m.n_rules(), m.n_inputs()), (27, 3));
        let ns = eval_ns_per_call(&m, 2000);
        assert!(ns.is_finite() && ns > 0.0);
    }
}
