//! Criterion-free timings: `cargo bench -p railcosim-anfis`.
//!
//! * evaluation of the 27-rule reference model (ns per call);
//! * training a 27-rule model (3 inputs × 3 MFs) on 25 000 damper-like samples with each
//!   consequent estimator. Epochs default to 5; set `ANFIS_BENCH_EPOCHS=50` for the full
//!   MR-damper workload.

use std::time::Instant;

use railcosim_anfis::benchmarks::{eval_ns_per_call, reference_model_27};
use railcosim_anfis::{Anfis, Dataset, LseMethod, TrainOptions};

/// 25 000 samples of a smooth, damper-like map (x, ẋ, command) → force.
fn damper_like_data(n: usize) -> Dataset {
    let mut inputs = Vec::with_capacity(3 * n);
    let mut targets = Vec::with_capacity(n);
    let tau = std::f64::consts::TAU;
    for p in 0..n {
        let t = p as f64 * 2e-3;
        let x = 0.04 * (tau * 0.7 * t).sin() * (tau * 0.13 * t).cos();
        let v = 0.3 * (tau * 1.1 * t + 0.4).sin() * (tau * 0.05 * t).cos();
        let u = 0.5 + 0.5 * (tau * 0.31 * t + 1.0).sin();
        inputs.extend_from_slice(&[x, v, u]);
        targets.push(1000.0 * ((v / 0.05).tanh() * (0.3 + u) + 2.0 * v + 5.0 * x));
    }
    match Dataset::new(3, inputs, targets) {
        Ok(d) => d,
        Err(e) => panic!("synthetic data: {e}"),
    }
}

fn main() {
    let model = reference_model_27();
    for _ in 0..3 {
        println!(
            "eval, 27 rules (3 inputs x 3 MFs): {:.1} ns/call",
            eval_ns_per_call(&model, 2_000_000)
        );
    }

    let epochs: usize = std::env::var("ANFIS_BENCH_EPOCHS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(5);
    let data = damper_like_data(25_000);
    for lse in [
        LseMethod::Sequential,
        LseMethod::NormalEquations,
        LseMethod::Qr,
    ] {
        let mut m = match Anfis::new_genparam(&[3, 3, 3], &data) {
            Ok(m) => m,
            Err(e) => panic!("genparam: {e}"),
        };
        let opts = TrainOptions {
            epochs,
            lse,
            ..TrainOptions::default()
        };
        let start = Instant::now();
        let rep = match m.train(&data, None, &opts, None) {
            Ok(r) => r,
            Err(e) => panic!("training: {e}"),
        };
        let s = start.elapsed().as_secs_f64();
        println!(
            "train 25000 x 27 rules, {lse:?}: {epochs} epochs in {s:.2} s ({:.3} s/epoch), \
             RMSE {:.3} -> {:.3}",
            s / epochs as f64,
            rep.trn_rmse[0],
            rep.best_trn_rmse
        );
    }
}
