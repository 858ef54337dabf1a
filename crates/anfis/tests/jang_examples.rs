//! Jang's (1993) examples through the `benchmarks` module (docs/anfis.md §3.3).

use railcosim_anfis::benchmarks::{self, BenchmarkName};
use railcosim_anfis::{run_benchmark, run_benchmark_with, LseMethod};

#[test]
fn three_input_function_matches_the_published_ape() {
    // Default training = MATLAB learning.c (recursive LSE, S0 = 1e6 I), k0 = 0.1, 200 epochs.
    let r = run_benchmark(BenchmarkName::ThreeInput).unwrap();
    println!("{r}");
    assert_eq!((r.rules, r.params, r.premise_params), (8, 50, 18));
    assert_eq!((r.trn_samples, r.chk_samples, r.epochs), (216, 125, 200));
    let (ape_trn, ape_chk) = (r.ape_trn.unwrap(), r.ape_chk.unwrap());
    println!("three-input, default LSE: APE_trn {ape_trn:.5} %, APE_chk {ape_chk:.5} %");
    assert!((ape_trn / 0.043 - 1.0).abs() < 0.02, "APE_trn {ape_trn}");
    assert!((ape_chk / 1.066 - 1.0).abs() < 0.02, "APE_chk {ape_chk}");
    assert_eq!(r.history.len(), 200);
    assert_eq!(r.history[0].step_size, 0.1);

    let exact =
        run_benchmark_with(BenchmarkName::ThreeInput, LseMethod::Qr, f64::INFINITY).unwrap();
    println!(
        "three-input, plain LS: APE_trn {:.5} %, APE_chk {:.5} %",
        exact.ape_trn.unwrap(),
        exact.ape_chk.unwrap()
    );
    assert_eq!(exact.ridge, 0.0);
    // Both are far better than the published competitors (GMDH 4.7/5.7 %, fuzzy 0.59/3.4 %).
    assert!(exact.ape_trn.unwrap() < 0.1 && exact.ape_chk.unwrap() < 1.5);
}

#[test]
fn sinc_first_lse_and_final_rmse() {
    let r = run_benchmark(BenchmarkName::Sinc).unwrap();
    println!("{r}");
    assert_eq!((r.rules, r.params, r.premise_params), (16, 72, 24));
    assert_eq!((r.trn_samples, r.chk_samples), (121, 0));
    assert!(
        (r.first_rmse_trn - 0.1050).abs() < 1e-3,
        "{}",
        r.first_rmse_trn
    );
    assert!(r.first_rmse_chk.is_none() && r.ape_trn.is_none());

    // With k0 = 0.5 the run is sensitive to rounding: once the step size has grown, the
    // discrete step-size decisions amplify 1e-12 differences, and the three estimators
    // of the same ridge solution end in different basins (measured: 0.0017, 0.029,
    // 0.0028; plain LS 0.0056). Bound every run, and require most to get near 0.003.
    let mut finals = Vec::new();
    for (lse, gamma) in [
        (LseMethod::Sequential, 1e6),
        (LseMethod::NormalEquations, 1e6),
        (LseMethod::Qr, 1e6),
        (LseMethod::Qr, f64::INFINITY),
    ] {
        let r = run_benchmark_with(BenchmarkName::Sinc, lse, gamma).unwrap();
        println!(
            "sinc, {lse:?}, ridge {:e}: first {:.6}, final {:.6}",
            r.ridge, r.first_rmse_trn, r.final_rmse_trn
        );
        assert!(
            (r.first_rmse_trn - 0.1050).abs() < 1e-3,
            "{}",
            r.first_rmse_trn
        );
        assert!(r.final_rmse_trn < 0.035, "{lse:?}: {}", r.final_rmse_trn);
        finals.push(r.final_rmse_trn);
    }
    finals.sort_by(f64::total_cmp);
    assert!(finals[2] < 0.01, "{finals:?}");
}

#[test]
fn mackey_glass_benchmark_on_generated_data() {
    let exact =
        run_benchmark_with(BenchmarkName::MackeyGlass, LseMethod::Qr, f64::INFINITY).unwrap();
    println!("{exact}");
    assert_eq!(
        (exact.rules, exact.params, exact.premise_params),
        (16, 104, 24)
    );
    // The generated series equals the CSV to ~1e-12, so the golden trajectory is followed.
    assert!((exact.first_rmse_trn - 0.002812498027215089).abs() < 1e-9);
    assert!((exact.final_rmse_trn - 0.0010924421557148407).abs() < 1e-6);
    assert!((exact.final_rmse_chk.unwrap() - 0.0026890787281429835).abs() < 1e-6);
    assert!((exact.ndei_chk.unwrap() - 0.0118).abs() < 1e-4);

    let r = run_benchmark(BenchmarkName::MackeyGlass).unwrap();
    println!(
        "mackey-glass, default LSE: final trn {:.6} chk {:.6} NDEI {:.5}, {:.2} s",
        r.final_rmse_trn,
        r.final_rmse_chk.unwrap(),
        r.ndei_chk.unwrap(),
        r.train_seconds
    );
    assert!(r.final_rmse_trn < 0.0015 && r.final_rmse_chk.unwrap() < 0.0035);
    assert!(r.train_seconds > 0.0);
}

#[test]
fn report_serialises_and_prints() {
    let s = benchmarks::setup(BenchmarkName::ThreeInput).unwrap();
    assert_eq!(
        (s.options.epochs, s.options.step_size, s.n_mfs.as_slice()),
        (200, 0.1, &[2, 2, 2][..])
    );
    let r = run_benchmark(BenchmarkName::Sinc).unwrap();
    let v = serde_json::to_value(&r).unwrap();
    assert_eq!(v["name"], "sinc");
    assert_eq!(v["lse"], "sequential");
    assert_eq!(v["rules"], 16);
    assert_eq!(v["history"].as_array().unwrap().len(), 250);
    assert!(v["train_seconds"].as_f64().unwrap() > 0.0);
    let text = r.to_string();
    assert!(text.contains("benchmark  sinc"), "{text}");
    assert!(
        text.contains("16 rules, 72 parameters (24 premise + 48 consequent)"),
        "{text}"
    );
    assert!(
        text.lines().any(|l| l.trim_start().starts_with("250 ")),
        "{text}"
    );
}

#[test]
fn eval_timing_of_the_27_rule_model() {
    let m = benchmarks::reference_model_27();
    let ns = benchmarks::eval_ns_per_call(&m, 200_000);
    println!("27-rule eval: {ns:.1} ns/call");
    // Generous bound: a debug build or a loaded CI machine must still pass; release is ~0.2 µs.
    assert!(ns > 0.0 && ns < 20_000.0, "{ns}");
}
