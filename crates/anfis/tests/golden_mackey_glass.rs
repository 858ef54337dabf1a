//! Golden checks against the project's reference reproduction (docs/anfis.md §3.4, tests (a) and
//! (b); data/golden_values.json and the two CSVs copied from shared/data/anfis).
//!
//! The golden RMSEs are those of plain least squares for the consequents
//! (`TrainOptions::with_exact_lse`): MATLAB's recursive form with `S_0 = 10⁶ I` is a ridge
//! of 10⁻⁶, which on this data moves the epoch-1 RMSE to 0.0030460 (checked below).

use railcosim_anfis::mackey_glass::{self, DelayVariant, MackeyGlassParams};
use railcosim_anfis::{Anfis, Dataset, LseMethod, TrainOptions, TrainReport};
use serde_json::Value;

const GOLDEN: &str = include_str!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/data/golden_values.json"
));
const TRAIN_CSV: &str = include_str!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/data/mg_jang_interp_train.csv"
));
const CHECK_CSV: &str = include_str!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/data/mg_jang_interp_check.csv"
));

fn golden() -> Value {
    serde_json::from_str(GOLDEN).unwrap()
}

fn golden_f64(v: &Value, path: &[&str]) -> f64 {
    let mut v = v;
    for p in path {
        v = &v[*p];
    }
    v.as_f64()
        .unwrap_or_else(|| panic!("golden value {path:?} missing"))
}

fn csv_data() -> (Dataset, Dataset) {
    (
        Dataset::from_csv(TRAIN_CSV).unwrap(),
        Dataset::from_csv(CHECK_CSV).unwrap(),
    )
}

fn train_csv(opts: TrainOptions) -> (Anfis, TrainReport) {
    let (trn, chk) = csv_data();
    let mut model = Anfis::new_genparam(&[2, 2, 2, 2], &trn).unwrap();
    let report = model.train(&trn, Some(&chk), &opts, None).unwrap();
    (model, report)
}

fn exact(epochs: usize) -> TrainOptions {
    TrainOptions {
        epochs,
        step_size: 0.01,
        ..TrainOptions::default()
    }
    .with_exact_lse()
}

#[test]
fn interp_series_matches_the_golden_values() {
    let g = golden();
    let series = mackey_glass::generate(&MackeyGlassParams::default()).unwrap();
    assert_eq!(series.len(), 1201);
    let table = g["mg_series_interp_h0.1"].as_object().unwrap();
    assert!(table.len() >= 16);
    for (t, v) in table {
        let t: usize = t.parse().unwrap();
        let expect = v.as_f64().unwrap();
        let got = series[t];
        assert!(
            (got - expect).abs() < 1e-9,
            "x({t}) = {got:.12}, golden {expect}"
        );
    }
}

#[test]
fn hold_variant_differs_from_the_golden_series() {
    // docs/anfis.md §3.4: the two delay variants differ by up to 0.5 over t in [118, 1124].
    let hold = mackey_glass::generate(&MackeyGlassParams {
        variant: DelayVariant::Hold,
        ..MackeyGlassParams::default()
    })
    .unwrap();
    let interp = mackey_glass::generate(&MackeyGlassParams::default()).unwrap();
    let max_diff = (118..=1124)
        .map(|t| (hold[t] - interp[t]).abs())
        .fold(0.0, f64::max);
    assert!(
        max_diff > 0.3 && max_diff < 0.7,
        "max |hold - interp| = {max_diff}"
    );
}

#[test]
fn generated_pairs_match_the_csv_files() {
    let series = mackey_glass::generate(&MackeyGlassParams::default()).unwrap();
    let (trn, chk) = mackey_glass::jang_datasets(&series).unwrap();
    let (csv_trn, csv_chk) = csv_data();
    for (ours, theirs) in [(&trn, &csv_trn), (&chk, &csv_chk)] {
        assert_eq!(ours.len(), 500);
        assert_eq!(theirs.len(), 500);
        assert_eq!(ours.n_inputs(), 4);
        for (a, b) in ours.inputs().iter().zip(theirs.inputs()) {
            assert!((a - b).abs() < 1e-11, "{a} vs {b}");
        }
        for (a, b) in ours.targets().iter().zip(theirs.targets()) {
            assert!((a - b).abs() < 1e-11, "{a} vs {b}");
        }
    }
    // First pair: x(100), x(106), x(112), x(118) -> x(124).
    assert_eq!(trn.input(0).unwrap()[0], series[100]);
    assert_eq!(trn.input(0).unwrap()[3], series[118]);
    assert_eq!(trn.target(0), Some(series[124]));
    assert_eq!(chk.target(499), Some(series[1123]));
}

#[test]
fn genparam_on_the_csv_matches_the_golden_initial_mfs() {
    let g = golden();
    let (trn, _) = csv_data();
    let model = Anfis::new_genparam(&[2, 2, 2, 2], &trn).unwrap();
    let init = g["mg_anfis_interp"]["init_mfs"].as_array().unwrap();
    for (j, input) in init.iter().enumerate() {
        for (k, abc) in input.as_array().unwrap().iter().enumerate() {
            let mf = model.membership(j, k).unwrap();
            let abc: Vec<f64> = abc
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect();
            for (ours, theirs) in [mf.a, mf.b, mf.c].into_iter().zip(abc) {
                assert!(
                    (ours - theirs).abs() < 1e-12,
                    "input {j} mf {k}: {ours} vs {theirs}"
                );
            }
        }
    }
    assert_eq!(model.n_rules(), 16);
    assert_eq!(model.n_premise_params() + model.n_consequent_params(), 104);
}

#[test]
fn first_ten_epochs_match_the_golden_rmse_and_step_sizes() {
    let g = golden();
    let gm = &g["mg_anfis_interp"];
    let (_, rep) = train_csv(exact(10));
    // Epoch 1 is the pure LSE on the genparam MFs.
    assert!(
        (rep.trn_rmse[0] - 0.002812498027).abs() < 1e-9,
        "{}",
        rep.trn_rmse[0]
    );
    assert!(
        (rep.chk_rmse[0] - 0.003616265613).abs() < 1e-9,
        "{}",
        rep.chk_rmse[0]
    );
    for epoch in [1usize, 2, 3, 5, 10] {
        let key = epoch.to_string();
        let trn = golden_f64(gm, &["trn", &key]);
        let chk = golden_f64(gm, &["chk", &key]);
        let (t, c) = (rep.trn_rmse[epoch - 1], rep.chk_rmse[epoch - 1]);
        println!(
            "epoch {epoch:>3}: trn {t:.15} (golden {trn:.15}), chk {c:.15} (golden {chk:.15})"
        );
        let tol = if epoch == 1 { 1e-9 } else { 1e-6 };
        assert!((t - trn).abs() < tol, "epoch {epoch} trn {t} vs {trn}");
        assert!((c - chk).abs() < tol, "epoch {epoch} chk {c} vs {chk}");
    }
    for epoch in [1usize, 5, 10] {
        let ss = golden_f64(gm, &["ss", &epoch.to_string()]);
        let ours = rep.step_sizes[epoch - 1];
        assert!((ours - ss).abs() < 1e-15, "epoch {epoch} ss {ours} vs {ss}");
    }
    // Two increases by epoch 10: after epochs 5 and 9.
    assert_eq!(rep.step_sizes[4], 0.01);
    assert!((rep.step_sizes[5] - 0.011).abs() < 1e-15);
    assert!((rep.step_sizes[9] - 0.0121).abs() < 1e-15);
}

#[test]
fn five_hundred_epochs_reach_the_acceptance_bounds() {
    let g = golden();
    let gm = &g["mg_anfis_interp"];
    let (model, rep) = train_csv(exact(500));
    let (_, chk) = csv_data();
    let t = rep.trn_rmse[499];
    let c = rep.chk_rmse[499];
    let ndei = c / golden_f64(gm, &["std_chk"]);
    for epoch in [50usize, 100, 500] {
        let key = epoch.to_string();
        println!(
            "epoch {epoch:>3}: trn {:.10} (golden {:.10}), chk {:.10} (golden {:.10}), ss {:.10} (golden {:.10})",
            rep.trn_rmse[epoch - 1],
            golden_f64(gm, &["trn", &key]),
            rep.chk_rmse[epoch - 1],
            golden_f64(gm, &["chk", &key]),
            rep.step_sizes[epoch - 1],
            golden_f64(gm, &["ss", &key]),
        );
    }
    println!(
        "best trn epoch {} ({:.10}), best chk epoch {:?} ({:?}), NDEI_chk {ndei:.5}",
        rep.best_trn_epoch, rep.best_trn_rmse, rep.best_chk_epoch, rep.best_chk_rmse
    );
    // docs/anfis.md §3.4 (b).
    assert!(t < 0.0015, "RMSE_trn {t}");
    assert!(c < 0.0035, "RMSE_chk {c}");
    assert!(ndei < 0.016, "NDEI_chk {ndei}");
    // The whole trajectory follows the golden run, step sizes included.
    for epoch in [50usize, 100, 500] {
        let key = epoch.to_string();
        let gt = golden_f64(gm, &["trn", &key]);
        let gc = golden_f64(gm, &["chk", &key]);
        let gs = golden_f64(gm, &["ss", &key]);
        assert!(
            (rep.trn_rmse[epoch - 1] - gt).abs() < 1e-6,
            "epoch {epoch} trn vs {gt}"
        );
        assert!(
            (rep.chk_rmse[epoch - 1] - gc).abs() < 1e-6,
            "epoch {epoch} chk vs {gc}"
        );
        assert!(
            (rep.step_sizes[epoch - 1] - gs).abs() < 1e-9 * gs,
            "epoch {epoch} ss vs {gs}"
        );
    }
    // The returned model is the training-best one.
    assert!((model.rmse(&csv_data().0).unwrap() - rep.best_trn_rmse).abs() < 1e-15);
    assert!(
        (rep.best_chk_model.unwrap().rmse(&chk).unwrap() - rep.best_chk_rmse.unwrap()).abs()
            < 1e-15
    );
}

#[test]
fn golden_checking_std_is_the_population_std_of_the_csv_targets() {
    let (_, chk) = csv_data();
    let (trn, _) = csv_data();
    let g = golden();
    assert!((chk.target_std() - golden_f64(&g["mg_anfis_interp"], &["std_chk"])).abs() < 1e-10);
    assert!((trn.target_std() - golden_f64(&g["mg_anfis_interp"], &["std_trn"])).abs() < 1e-10);
}

#[test]
fn matlab_recursive_lse_is_a_ridge_and_still_meets_the_bounds() {
    // Epoch 1 with S0 = 1e6 I equals batch least squares with a 1e-6 ridge, by all three
    // estimators, and differs from the plain least-squares golden value.
    let opts = |lse| TrainOptions {
        epochs: 1,
        lse,
        ..TrainOptions::default()
    };
    let (_, seq) = train_csv(opts(LseMethod::Sequential));
    let (_, ne) = train_csv(opts(LseMethod::NormalEquations));
    let (_, qr) = train_csv(opts(LseMethod::Qr));
    println!(
        "epoch 1 with ridge 1e-6: trn {:.13} chk {:.13}",
        seq.trn_rmse[0], seq.chk_rmse[0]
    );
    for other in [&ne, &qr] {
        assert!((seq.trn_rmse[0] - other.trn_rmse[0]).abs() < 1e-12);
        assert!((seq.chk_rmse[0] - other.chk_rmse[0]).abs() < 1e-11);
    }
    assert!((seq.trn_rmse[0] - 0.0030460086294).abs() < 1e-12);
    assert!((seq.trn_rmse[0] - 0.002812498027).abs() > 2e-4);

    // 500 epochs of the MATLAB-default training: spec bounds (b) hold.
    let (_, rep) = train_csv(TrainOptions {
        epochs: 500,
        ..TrainOptions::default()
    });
    let (t, c) = (rep.trn_rmse[499], rep.chk_rmse[499]);
    let ndei = c / golden_f64(&golden()["mg_anfis_interp"], &["std_chk"]);
    println!("MATLAB-default LSE, 500 epochs: trn {t:.10} chk {c:.10} NDEI_chk {ndei:.5}");
    assert!(t < 0.0015, "RMSE_trn {t}");
    assert!(c < 0.0035, "RMSE_chk {c}");
    assert!(ndei < 0.016, "NDEI_chk {ndei}");
}

#[test]
fn semi_normal_and_givens_give_the_same_exact_lse_trajectory() {
    // The exact LSE (corrected semi-normal equations) against the row-by-row Givens QR
    // of the same plain least-squares problem: epoch 1 to 1e-12 and 20 epochs of the
    // hybrid rule on the same trajectory, step sizes included.
    let qr = TrainOptions {
        lse: LseMethod::Qr,
        ..exact(20)
    };
    let (_, a) = train_csv(exact(20));
    let (_, b) = train_csv(qr);
    assert!((a.trn_rmse[0] - b.trn_rmse[0]).abs() < 1e-12);
    assert!((a.chk_rmse[0] - b.chk_rmse[0]).abs() < 1e-12);
    println!(
        "epoch 1: csne {:.16} givens {:.16}",
        a.trn_rmse[0], b.trn_rmse[0]
    );
    for e in 0..20 {
        assert!(
            (a.trn_rmse[e] - b.trn_rmse[e]).abs() < 1e-11,
            "epoch {}",
            e + 1
        );
        assert_eq!(a.step_sizes[e], b.step_sizes[e], "epoch {}", e + 1);
    }
}
