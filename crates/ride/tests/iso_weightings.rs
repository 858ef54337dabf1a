//! ISO 8041 weightings: reference values and Annex B factors (docs/ride-indices.md §2.2), the §3.2 magnitude
//! table, tolerance bands, and the digital (IIR and FFT) implementations.

mod common;

use common::{assert_rel, rel, tone};
use railcosim_ride::filter::{max_relative_error, weight_fft, Discretization};
use railcosim_ride::stats::rms;
use railcosim_ride::weighting::{whole_body_tolerance, WbVariant, Weighting};

const WB: Weighting = Weighting::Wb(WbVariant::Iso8041);
const WB_EN: Weighting = Weighting::Wb(WbVariant::En12299AsCodedByComfpy);

#[test]
fn reference_values_at_100_rad_per_s() {
    // docs/ride-indices.md §2.2 (ZETLAB, phonometry; Wk computed) and §3.2 "more reference points".
    let f = 100.0 / (2.0 * std::f64::consts::PI);
    let cases = [
        (WB, 0.81256, 1e-4),
        (Weighting::Wc, 0.51445, 1e-4),
        (Weighting::Wd, 0.12608, 1e-4),
        (Weighting::We, 0.06287, 2e-4),
        (Weighting::Wj, 1.019, 5e-4),
        (Weighting::Wk, 0.77182, 1e-4),
        (WB_EN, 0.92073, 1e-4),
    ];
    for (w, expected, tol) in cases {
        let m = w.magnitude(f);
        eprintln!(
            "{:>40} at 15.915 Hz: {m:.5} (spec {expected}, {:+.2e})",
            w.name(),
            rel(m, expected)
        );
        assert_rel(w.name(), m, expected, tol);
        assert_eq!(w.reference_frequency(), f);
    }
    // Wf at 2.5 rad/s: 0.3889 (computed in the spec).
    let wf = Weighting::Wf.magnitude(Weighting::Wf.reference_frequency());
    eprintln!("Wf at 0.3979 Hz: {wf:.5} (spec 0.3889)");
    assert_rel("Wf", wf, 0.3889, 2e-4);
}

#[test]
fn annex_b_design_goals() {
    // ISO 8041-1:2017 Annex B at true 1/3-octave centres 10^(n/10) Hz (docs/ride-indices.md §2.2).
    // The analog formulas reproduce them within 5e-4 relative.
    let centre = |n: i32| 10f64.powf(n as f64 / 10.0);
    let cols = [0, 3, 6, 8, 10, 12, 20]; // 1, 1.995, 3.981, 6.31, 10, 15.85, 100 Hz
    let table: [(Weighting, [Option<f64>; 7]); 3] = [
        (
            Weighting::Wk,
            [
                Some(0.4825),
                Some(0.5308),
                Some(0.9648),
                Some(1.054),
                Some(0.9884),
                Some(0.7743),
                Some(0.08873),
            ],
        ),
        (
            Weighting::Wd,
            [
                Some(1.011),
                Some(0.8913),
                Some(0.5143),
                None,
                Some(0.2017),
                Some(0.1266),
                Some(0.01414),
            ],
        ),
        (
            WB,
            [
                Some(0.3853),
                Some(0.4168),
                Some(0.8850),
                Some(1.054),
                Some(0.9745),
                Some(0.8144),
                Some(0.1154),
            ],
        ),
    ];
    let mut worst: f64 = 0.0;
    for (w, vals) in table {
        for (n, v) in cols.iter().zip(vals) {
            let Some(v) = v else { continue };
            let e = rel(w.magnitude(centre(*n)), v);
            worst = worst.max(e.abs());
            assert!(e.abs() < 5e-4, "{} at {} Hz: {e:.2e}", w.name(), centre(*n));
        }
    }
    eprintln!("Annex B design goals: worst relative error {worst:.2e}");
    // ISO 2631-1 Table 3 prints Wk(1 Hz) = 0.482.
    assert!((Weighting::Wk.magnitude(1.0) - 0.482).abs() < 5e-4);
}

/// docs/ride-indices.md §3.2: f, Wk, Wd, Wc, Wb ISO, Wb EN, a_w Wk, a_w Wd, a_w Wb ISO, a_w Wb EN (1 m/s² peak).
const TABLE_3_2: [[f64; 10]; 13] = [
    [
        0.5, 0.4182, 0.8528, 0.8431, 0.3342, 0.3354, 0.2957, 0.6030, 0.2363, 0.2372,
    ],
    [
        1.0, 0.4825, 1.0110, 0.9910, 0.3853, 0.3911, 0.3412, 0.7149, 0.2724, 0.2765,
    ],
    [
        2.0, 0.5314, 0.8902, 1.0117, 0.4173, 0.4367, 0.3758, 0.6295, 0.2951, 0.3088,
    ],
    [
        4.0, 0.9672, 0.5119, 1.0238, 0.8891, 0.8218, 0.6839, 0.3620, 0.6287, 0.5811,
    ],
    [
        5.0, 1.0388, 0.4091, 1.0128, 1.0253, 0.9570, 0.7346, 0.2893, 0.7250, 0.6767,
    ],
    [
        6.3, 1.0544, 0.3231, 0.9743, 1.0546, 1.0309, 0.7456, 0.2285, 0.7457, 0.7290,
    ],
    [
        8.0, 1.0364, 0.2531, 0.8909, 1.0251, 1.0559, 0.7328, 0.1790, 0.7248, 0.7467,
    ],
    [
        10.0, 0.9884, 0.2017, 0.7762, 0.9745, 1.0484, 0.6989, 0.1426, 0.6891, 0.7414,
    ],
    [
        16.0, 0.7687, 0.1254, 0.5118, 0.8103, 0.9183, 0.5436, 0.0887, 0.5729, 0.6493,
    ],
    [
        20.0, 0.6359, 0.1002, 0.4088, 0.7076, 0.7979, 0.4497, 0.0708, 0.5004, 0.5642,
    ],
    [
        31.5, 0.4048, 0.0632, 0.2560, 0.4923, 0.5309, 0.2862, 0.0447, 0.3481, 0.3754,
    ],
    [
        63.0, 0.1861, 0.0295, 0.1185, 0.2393, 0.2450, 0.1316, 0.0209, 0.1692, 0.1732,
    ],
    [
        80.0, 0.1324, 0.0211, 0.0844, 0.1715, 0.1740, 0.0936, 0.0149, 0.1213, 0.1231,
    ],
];

#[test]
fn magnitude_table_3_2() {
    let ws = [Weighting::Wk, Weighting::Wd, Weighting::Wc, WB, WB_EN];
    for r in TABLE_3_2 {
        for (i, w) in ws.iter().enumerate() {
            let m = w.magnitude(r[0]);
            // 4 decimals printed: half a unit of the last digit.
            assert!(
                (m - r[1 + i]).abs() <= 5.1e-5,
                "{} at {} Hz: {m} vs {}",
                w.name(),
                r[0],
                r[1 + i]
            );
        }
        for (i, w) in [Weighting::Wk, Weighting::Wd, WB, WB_EN].iter().enumerate() {
            let aw = w.magnitude(r[0]) / std::f64::consts::SQRT_2;
            assert!(
                (aw - r[6 + i]).abs() <= 5.1e-5,
                "a_w {} at {} Hz: {aw} vs {}",
                w.name(),
                r[0],
                r[6 + i]
            );
        }
    }
    // EN-as-coded relative to ISO Wb: -7.6 % at 4 Hz, +7.6 % at 10 Hz, +13.3 % at 16 Hz (docs/ride-indices.md §2.1).
    let d = |f: f64| rel(WB_EN.magnitude(f), WB.magnitude(f));
    assert!((d(4.0) + 0.076).abs() < 1e-3, "{}", d(4.0));
    assert!((d(10.0) - 0.076).abs() < 1e-3, "{}", d(10.0));
    assert!((d(16.0) - 0.133).abs() < 1e-3, "{}", d(16.0));
}

fn all_whole_body() -> [Weighting; 7] {
    [
        WB,
        WB_EN,
        Weighting::Wc,
        Weighting::Wd,
        Weighting::We,
        Weighting::Wj,
        Weighting::Wk,
    ]
}

#[test]
fn iir_at_1khz_meets_1_percent_to_30_hz_and_iso_tolerances() {
    let fs = 1000.0;
    let mut worst_30: f64 = 0.0;
    for w in all_whole_body()
        .into_iter()
        .chain([Weighting::Wp, Weighting::BandLimit])
    {
        let d = w.digital(fs, Discretization::Bilinear).expect("digital");
        let e4 = max_relative_error(&w.analog(), &d, 0.1, 4.0, 400);
        let e8 = max_relative_error(&w.analog(), &d, 0.1, 8.0, 400);
        let e30 = max_relative_error(&w.analog(), &d, 0.1, 30.0, 600);
        eprintln!(
            "{:>40}: IIR at 1 kHz, max error 0.1-4 Hz {:.1e}, 0.1-8 Hz {:.1e}, 0.1-30 Hz {:.3} %",
            w.name(),
            e4,
            e8,
            100.0 * e30
        );
        // Warping error ≈ (π f/fs)²/3 times the log-slope of |W|: 2.1e-4 at 8 Hz for Wd (slope -1).
        assert!(e4 < 1e-4, "{}: {e4}", w.name());
        assert!(e8 < 2.5e-4, "{}: {e8}", w.name());
        assert!(e30 < 0.01, "{}: {e30}", w.name());
        worst_30 = worst_30.max(e30);
        // Digital response inside the ISO 8041 tolerance around the design value, 0.1-450 Hz.
        if w != Weighting::Wp && w != Weighting::BandLimit {
            for i in 0..=300 {
                let f = 0.1 * (4500f64).powf(i as f64 / 300.0);
                let (lo, hi) = whole_body_tolerance(f);
                let r = d.response(f).norm() / w.magnitude(f);
                assert!(
                    r >= lo && r <= hi,
                    "{} at {f} Hz: ratio {r} outside [{lo}, {hi}]",
                    w.name()
                );
            }
        }
    }
    eprintln!(
        "worst IIR error to 30 Hz at 1 kHz: {:.3} %",
        100.0 * worst_30
    );
    // Wf (0.08-0.63 Hz) at 1 kHz: the narrow low-frequency band is still accurate.
    let wf = Weighting::Wf;
    let d = wf.digital(fs, Discretization::Bilinear).expect("Wf");
    let e = max_relative_error(&wf.analog(), &d, 0.02, 2.0, 300);
    eprintln!("Wf IIR at 1 kHz, 0.02-2 Hz: {e:.2e}");
    assert!(e < 1e-4);
}

#[test]
fn bilinear_error_table_matches_spec_2_5() {
    // docs/ride-indices.md §2.5 measured bilinear error of Wk without prewarping.
    let rows = [
        (
            200.0,
            [(4.0, 0.0007), (16.0, -0.016), (31.5, -0.087), (50.0, -0.25)],
        ),
        (
            500.0,
            [
                (4.0, 0.0001),
                (16.0, -0.0026),
                (31.5, -0.014),
                (50.0, -0.038),
            ],
        ),
        (
            1000.0,
            [(4.0, 0.0), (16.0, -0.0006), (31.5, -0.0034), (50.0, -0.009)],
        ),
    ];
    for (fs, pts) in rows {
        let d = Weighting::Wk
            .digital(fs, Discretization::Bilinear)
            .expect("Wk");
        for (f, expected) in pts {
            let e = d.response(f).norm() / Weighting::Wk.magnitude(f) - 1.0;
            eprintln!(
                "Wk fs {fs} Hz at {f} Hz: {:+.3} % (spec {:+.2} %)",
                100.0 * e,
                100.0 * expected
            );
            // The spec rounds to two significant digits.
            assert!(
                (e - expected).abs() <= 0.1 * expected.abs() + 1e-4,
                "fs {fs} f {f}: {e}"
            );
        }
    }
}

#[test]
fn prewarping_trades_low_for_high_frequency_accuracy() {
    let fs = 1000.0;
    let w = Weighting::Wk;
    let plain = w.digital(fs, Discretization::Bilinear).expect("plain");
    let pre = w
        .digital(fs, Discretization::Prewarped { f_hz: 20.0 })
        .expect("prewarped");
    let err = |d: &railcosim_ride::filter::DigitalFilter, f: f64| {
        (d.response(f).norm() / w.magnitude(f) - 1.0).abs()
    };
    eprintln!(
        "Wk 1 kHz: plain 4 Hz {:.2e} / 30 Hz {:.2e}; prewarped@20 Hz 4 Hz {:.2e} / 30 Hz {:.2e}",
        err(&plain, 4.0),
        err(&plain, 30.0),
        err(&pre, 4.0),
        err(&pre, 30.0)
    );
    assert!(err(&pre, 30.0) < err(&plain, 30.0));
    assert!(err(&pre, 4.0) > err(&plain, 4.0));
    assert!(w
        .digital(fs, Discretization::Prewarped { f_hz: 600.0 })
        .is_err());
}

#[test]
fn time_domain_weighted_rms_at_1khz() {
    // docs/ride-indices.md §3.2: bilinear SOS at fs = 1 kHz, rms over 10-20 s of a 1 m/s² sine.
    // Tolerance 1e-4 relative up to 8 Hz, 1e-3 at 16 Hz.
    let fs = 1000.0;
    let cases = [
        (Weighting::Wk, 1.0, 0.34116),
        (Weighting::Wk, 4.0, 0.68392),
        (Weighting::Wk, 8.0, 0.73280),
        (Weighting::Wk, 16.0, 0.54320),
        (Weighting::Wd, 1.0, 0.71490),
        (Weighting::Wd, 4.0, 0.36196),
        (WB, 1.0, 0.27241),
        (WB, 4.0, 0.62875),
    ];
    for (w, f, expected) in cases {
        let x = tone(1.0, f, fs, 20_000);
        let iir = w
            .digital(fs, Discretization::Bilinear)
            .expect("digital")
            .process_vec(&x);
        let fft = weight_fft(&x, fs, &w.analog()).expect("fft");
        let (a_iir, a_fft) = (rms(&iir[10_000..]), rms(&fft[10_000..]));
        let tol = if f > 8.0 { 1e-3 } else { 1e-4 };
        eprintln!(
            "{} {f} Hz: IIR {a_iir:.5} ({:+.1e}), FFT {a_fft:.5} ({:+.1e}), spec {expected}",
            w.name(),
            rel(a_iir, expected),
            rel(a_fft, expected)
        );
        assert_rel("IIR a_w", a_iir, expected, tol);
        assert_rel("FFT a_w", a_fft, expected, tol);
    }
}

#[test]
fn fft_weighting_is_exact_and_agrees_with_iir_at_low_frequency() {
    // At fs = 200 Hz the IIR warps (-8.7 % for Wk at 31.5 Hz); the FFT path does not.
    let fs = 200.0;
    let n = 40 * 200;
    let w = Weighting::Wk;
    let x = tone(1.0, 31.5, fs, n);
    let fft = weight_fft(&x, fs, &w.analog()).expect("fft");
    let exact = w.magnitude(31.5) / std::f64::consts::SQRT_2;
    let a = rms(&fft[10 * 200..]);
    eprintln!("Wk 31.5 Hz at 200 Hz: FFT {a:.5} vs analytic {exact:.5}");
    assert_rel("FFT at 200 Hz", a, exact, 2e-3);
    let iir = w
        .digital(fs, Discretization::Bilinear)
        .expect("iir")
        .process_vec(&x);
    assert!(rel(rms(&iir[10 * 200..]), exact) < -0.08);
}

#[test]
fn filter_is_restartable_and_chunk_invariant() {
    let fs = 1000.0;
    let x = tone(0.7, 3.3, fs, 5000);
    let mut d = Weighting::Wk
        .digital(fs, Discretization::Bilinear)
        .expect("Wk");
    let whole = d.process_vec(&x);
    d.reset();
    let mut chunked = vec![0.0; x.len()];
    for (xi, yi) in x.chunks(333).zip(chunked.chunks_mut(333)) {
        d.process_into(xi, yi);
    }
    assert_eq!(whole, chunked);
    d.reset();
    assert_eq!(d.process_vec(&x), whole);
    assert_eq!(d.fs(), fs);
    assert_eq!(d.order_sections(), 4);
}

#[test]
fn responses_evaluated_lane_by_lane_match_one_at_a_time_to_the_bit() {
    // AnalogFilter::response_lanes (the FFT weighting's bins, four at once) gives what
    // AnalogFilter::response gives at each frequency, to the last bit, DC included.
    let all = [
        WB,
        WB_EN,
        Weighting::Wc,
        Weighting::Wd,
        Weighting::We,
        Weighting::Wf,
        Weighting::Wj,
        Weighting::Wk,
    ];
    for w in all {
        let h = w.analog();
        for start in [0.0, 0.013, 0.49, 3.7, 15.9, 79.0, 400.0] {
            let f: [f64; 4] = std::array::from_fn(|l| start + 0.37 * l as f64);
            let lanes = h.response_lanes(f);
            for (fk, z) in f.iter().zip(lanes) {
                let one = h.response(*fk);
                assert_eq!(
                    (z.re.to_bits(), z.im.to_bits()),
                    (one.re.to_bits(), one.im.to_bits()),
                    "{w:?} at {fk} Hz"
                );
            }
        }
    }
}
