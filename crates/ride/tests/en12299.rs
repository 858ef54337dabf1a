//! EN 12299 N_MV test vectors (docs/ride-indices.md §3.3), the percentile estimators and the section logic.

mod common;

use common::{assert_rel, tone};
use railcosim_ride::en12299::{n_mv, n_mv_from_percentiles};
use railcosim_ride::stats::percentile;
use railcosim_ride::{
    En12299Config, PercentileMethod, RideConfig, RideIndices, SignalSet, WbVariant, WeightingMethod,
};

struct Case {
    x: Option<(f64, f64)>,
    y: (f64, f64),
    z: (f64, f64),
    rms_iso: [f64; 3],
    n_mv_iso: f64,
    n_mv_en: f64,
}

const CASES: [Case; 3] = [
    Case {
        x: None,
        y: (0.1, 1.0),
        z: (0.2, 4.0),
        rms_iso: [0.0, 0.07149, 0.12574],
        n_mv_iso: 0.8679,
        n_mv_en: 0.8187,
    },
    Case {
        x: Some((0.05, 2.0)),
        y: (0.1, 1.0),
        z: (0.3, 6.0),
        rms_iso: [0.03147, 0.07149, 0.22381],
        n_mv_iso: 1.4223,
        n_mv_en: 1.3806,
    },
    Case {
        x: None,
        y: (0.0, 1.0),
        z: (1.0, 4.0),
        rms_iso: [0.0, 0.0, 0.62872],
        n_mv_iso: 3.7723,
        n_mv_en: 3.4866,
    },
];

/// `tol`: relative tolerance on N_MV and the P95 values.
fn run(fs: f64, method: WeightingMethod, tol: f64) {
    let settle = 10.0;
    let n = ((300.0 + settle) * fs) as usize;
    for (ci, c) in CASES.iter().enumerate() {
        let y = tone(c.y.0, c.y.1, fs, n);
        let z = tone(c.z.0, c.z.1, fs, n);
        let xs = c.x.map(|(a, f)| tone(a, f, fs, n));
        for (variant, expected) in [
            (WbVariant::Iso8041, c.n_mv_iso),
            (WbVariant::En12299AsCodedByComfpy, c.n_mv_en),
        ] {
            let mut set = SignalSet::new(&z, &y, fs, settle);
            if let Some(x) = &xs {
                set = set.with_longitudinal(x);
            }
            let mut cfg = RideConfig::default();
            cfg.iso.method = method;
            cfg.en12299.wb = variant;
            let r = RideIndices::compute(&set, &cfg).expect("compute");
            let e = &r.en12299;
            assert_eq!(e.blocks, 60);
            assert!(e.full_section);
            assert_eq!(e.sections.len(), 1);
            assert_eq!(e.has_x, c.x.is_some());
            eprintln!(
                "N_MV case {} fs {fs} {method:?} {variant:?}: {:.5} (spec {expected}, {:+.2e})",
                ci + 1,
                e.n_mv,
                (e.n_mv - expected) / expected
            );
            assert_rel("N_MV", e.n_mv, expected, tol);
            if variant == WbVariant::Iso8041 {
                let s = &e.sections[0];
                for (got, exp) in [s.a_x_p95, s.a_y_p95, s.a_z_p95].into_iter().zip(c.rms_iso) {
                    if exp == 0.0 {
                        assert_eq!(got, 0.0);
                    } else {
                        assert_rel("P95 rms", got, exp, tol.max(1e-4));
                    }
                }
            }
            if ci == 0 && variant == WbVariant::Iso8041 {
                // docs/ride-indices.md §3.3: ISO 2631-1 comfort a_v = sqrt(0.07149² + 0.13678²) = 0.15434.
                assert_rel("a_w Wk z", r.iso2631.vertical_wk.a_w_rms, 0.13678, 1e-3);
                assert_rel("a_v", r.iso2631.a_v_comfort, 0.15434, 1e-3);
            }
        }
    }
}

#[test]
fn n_mv_vectors_iir_at_200_hz() {
    // Bilinear warping at 200 Hz: Wb(ISO) is +0.13 % at 4 Hz, so N_MV is up to +0.09 % high.
    run(200.0, WeightingMethod::Iir, 2e-3);
}

#[test]
fn n_mv_vectors_fft_at_200_hz() {
    run(200.0, WeightingMethod::Fft, 2e-4);
}

#[test]
fn n_mv_vectors_iir_at_1_khz() {
    run(1000.0, WeightingMethod::Iir, 2e-4);
}

#[test]
fn percentile_estimators() {
    let mut v: Vec<f64> = (1..=60).rev().map(f64::from).collect();
    let lin = percentile(&mut v, 95.0, PercentileMethod::Linear);
    let near = percentile(&mut v, 95.0, PercentileMethod::NearestRank);
    assert!((lin.unwrap_or(0.0) - 57.05).abs() < 1e-12, "{lin:?}");
    assert_eq!(near, Some(57.0));
    assert_eq!(percentile(&mut v, 0.0, PercentileMethod::Linear), Some(1.0));
    assert_eq!(
        percentile(&mut v, 100.0, PercentileMethod::Linear),
        Some(60.0)
    );
    assert_eq!(percentile(&mut [], 95.0, PercentileMethod::Linear), None);
    assert_eq!(percentile(&mut v, 101.0, PercentileMethod::Linear), None);
}

/// Blocks of constant "weighted" value c_i have rms |c_i|.
fn blocks(values: impl Iterator<Item = f64>, block_len: usize) -> Vec<f64> {
    values
        .flat_map(|c| std::iter::repeat_n(c, block_len))
        .collect()
}

#[test]
fn sections_and_percentiles_over_blocks() {
    let fs = 10.0;
    let bl = 50; // 5 s at 10 Hz
    let cfg = En12299Config::default();
    // 60 blocks with rms 1..60 on z: P95 (linear) = 57.05, N_MV = 6·57.05.
    let z = blocks((1..=60).map(f64::from), bl);
    let y = vec![0.0; z.len()];
    let r = n_mv(None, &y, &z, fs, &cfg).expect("n_mv");
    assert_eq!(r.blocks, 60);
    assert!((r.n_mv - 6.0 * 57.05).abs() < 1e-9, "{}", r.n_mv);
    // Nearest rank takes the 57th value.
    let near = En12299Config {
        estimator: PercentileMethod::NearestRank,
        ..En12299Config::default()
    };
    let r = n_mv(None, &y, &z, fs, &near).expect("n_mv");
    assert!((r.n_mv - 6.0 * 57.0).abs() < 1e-9);
    // 125 blocks: two full sections (1..60, 61..120), 5 blocks unused; headline = worst section.
    let z = blocks((1..=125).map(f64::from), bl);
    let y = vec![0.0; z.len()];
    let r = n_mv(None, &y, &z, fs, &cfg).expect("n_mv");
    assert_eq!(r.sections.len(), 2);
    assert!((r.sections[0].n_mv - 6.0 * 57.05).abs() < 1e-9);
    assert!((r.sections[1].n_mv - 6.0 * 117.05).abs() < 1e-9);
    assert_eq!(r.n_mv, r.sections[1].n_mv);
    // 30 blocks: one partial section, flagged.
    let z = blocks((1..=30).map(f64::from), bl);
    let y = vec![0.0; z.len()];
    let r = n_mv(None, &y, &z, fs, &cfg).expect("n_mv");
    assert!(!r.full_section);
    assert!((r.n_mv - 6.0 * (1.0 + 0.95 * 29.0)).abs() < 1e-9);
    // Three axes combine as 6·sqrt(sum of squares).
    assert!((n_mv_from_percentiles(0.1, 0.2, 0.2) - 6.0 * 0.3).abs() < 1e-12);
    // Length mismatch and too-short input are errors.
    assert!(n_mv(None, &y[1..], &z, fs, &cfg).is_err());
    assert!(n_mv(None, &y[..10], &z[..10], fs, &cfg).is_err());
}
