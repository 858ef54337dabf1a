//! First-order Sugeno ANFIS (adaptive-network-based fuzzy inference system) with Jang's
//! hybrid learning rule, for the railcosim MR-damper models and controllers.
//!
//! * Model ([`Anfis`]): grid partition, generalized bell MFs
//!   `μ = 1/(1 + |(x − c)/a|^(2b))` ([`GBell`]), product T-norm, linear consequents;
//!   any number of inputs and MFs per input (rules = product of the MF counts).
//!   Jang, "ANFIS: adaptive-network-based fuzzy inference system", IEEE Trans. SMC
//!   23(3):665–685, 1993.
//! * Initialisation: MATLAB `genparam` (J.-S. R. Jang) — [`Anfis::new_genparam`].
//! * Training ([`Anfis::train`]): the hybrid rule exactly as MathWorks `learning.c`
//!   (Jang 1994): per-epoch sequential LSE for the consequents ([`lse`]), gradient step of
//!   fixed Euclidean length on the premise parameters, Jang's step-size heuristics
//!   ([`stepsize`]), best-epoch bookkeeping on training and checking data.
//!   The default consequent estimator is MATLAB's (recursive LSE with `S_0 = 10⁶ I`, a
//!   ridge of 10⁻⁶); [`TrainOptions::with_exact_lse`] selects plain least squares, which
//!   is what the project's golden Mackey–Glass values were computed with (see
//!   [`LseMethod`]).
//! * Evaluation ([`Anfis::eval`]): allocation-free with a reusable [`EvalScratch`].
//! * Persistence ([`io`]): versioned, human-readable JSON with typed errors.
//! * Benchmarks ([`benchmarks`]): Jang's sinc, three-input and Mackey–Glass examples
//!   ([`mackey_glass`]), and an evaluation-speed probe.
//!
//! # Example
//!
//! ```
//! use railcosim_anfis::{Anfis, Dataset, TrainOptions};
//!
//! // y = x1 · x2 on a 7 × 7 grid.
//! let mut rows = Vec::new();
//! for i in 0..7 {
//!     for j in 0..7 {
//!         let (x1, x2) = (i as f64 / 6.0, j as f64 / 6.0);
//!         rows.push([x1, x2, x1 * x2]);
//!     }
//! }
//! let data = Dataset::from_rows(&rows)?;
//!
//! let mut model = Anfis::new_genparam(&[2, 2], &data)?;
//! let opts = TrainOptions { epochs: 20, ..TrainOptions::default() };
//! let mut log = Vec::new();
//! let mut progress = |epoch: usize, rmse_trn: f64, _rmse_chk: Option<f64>| log.push((epoch, rmse_trn));
//! let report = model.train(&data, None, &opts, Some(&mut progress))?;
//! assert_eq!(log.len(), 20);
//! assert_eq!(log[19], (20, report.trn_rmse[19]));
//! assert!(report.best_trn_rmse < 1e-3);
//!
//! // Evaluation loop: one scratch, no allocation per call.
//! let mut scratch = model.scratch();
//! for (x, y) in data.iter() {
//!     let o = model.eval(x, &mut scratch);
//!     assert!((o - y).abs() < 5e-3);
//! }
//!
//! // Save and load.
//! let text = model.to_json()?;
//! let back = Anfis::from_json_expecting(&text, 2)?;
//! assert_eq!(back.eval(&[0.3, 0.8], &mut scratch), model.eval(&[0.3, 0.8], &mut scratch));
//! # Ok::<(), railcosim_anfis::AnfisError>(())
//! ```

pub mod benchmarks;
pub mod dataset;
mod dot;
pub mod error;
pub mod io;
pub mod lse;
pub mod mackey_glass;
pub mod membership;
pub mod model;
pub mod semi_normal;
mod simd;
pub mod stepsize;
pub mod train;

pub use benchmarks::{
    eval_ns_per_call, run_benchmark, run_benchmark_with, BenchmarkName, BenchmarkReport,
};
pub use dataset::Dataset;
pub use error::{AnfisError, Result};
pub use membership::GBell;
pub use model::{Anfis, EvalScratch, InputRange};
pub use train::{LseMethod, TrainOptions, TrainReport};
