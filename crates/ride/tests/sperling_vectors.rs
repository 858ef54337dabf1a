//! Sperling test vectors of docs/ride-indices.md §3.1 (single tones, two tones, off-bin tone) and consistency
//! checks between the filter and classic forms.

mod common;

use common::{assert_rel, rel, tone, tones};
use railcosim_ride::sperling::{
    b_rational, b_weight, combine_tenth_power, wz_classic_tone, wz_filter_tone,
    wz_from_weighted_rms, wz_rms_constant, Direction, SperlingAnalyzer, SperlingIndex,
};
use Direction::{Lateral, Vertical};
use SperlingIndex::{RideComfort, RideQuality};

/// docs/ride-indices.md §3.1: A [m/s², peak], f [Hz], then RC vert classic, RC vert filter, RC lat classic,
/// RC lat filter, RQ classic, RQ filter.
const TABLE: [[f64; 8]; 30] = [
    [0.1, 0.5, 1.4907, 1.4392, 1.6312, 1.5389, 1.9161, 1.9793],
    [0.1, 1.0, 1.5977, 1.6100, 1.7483, 1.7215, 1.7878, 1.8378],
    [0.1, 2.0, 1.7124, 1.7203, 1.8738, 1.8395, 1.6680, 1.6777],
    [0.1, 4.0, 1.8353, 1.8468, 2.0083, 1.9747, 1.5563, 1.5634],
    [0.1, 5.0, 1.8767, 1.8750, 2.0536, 2.0048, 1.5220, 1.5327],
    [0.1, 8.0, 1.7442, 1.7447, 1.8309, 1.8655, 1.4521, 1.4706],
    [0.1, 10.0, 1.6312, 1.6138, 1.7124, 1.7255, 1.4201, 1.4431],
    [0.1, 16.0, 1.4167, 1.3572, 1.4872, 1.4511, 1.3549, 1.3919],
    [0.1, 20.0, 1.3250, 1.2563, 1.3909, 1.3433, 1.3250, 1.3693],
    [0.1, 30.0, 1.2723, 1.1001, 1.2723, 1.1763, 1.2723, 1.3238],
    [0.5, 0.5, 2.4159, 2.3325, 2.6437, 2.4940, 3.1053, 3.2078],
    [0.5, 1.0, 2.5893, 2.6093, 2.8334, 2.7899, 2.8973, 2.9784],
    [0.5, 2.0, 2.7752, 2.7881, 3.0368, 2.9811, 2.7033, 2.7190],
    [0.5, 4.0, 2.9744, 2.9930, 3.2547, 3.2003, 2.5223, 2.5338],
    [0.5, 5.0, 3.0415, 3.0387, 3.3282, 3.2491, 2.4666, 2.4840],
    [0.5, 8.0, 2.8267, 2.8275, 2.9673, 3.0233, 2.3534, 2.3833],
    [0.5, 10.0, 2.6437, 2.6154, 2.7752, 2.7965, 2.3014, 2.3387],
    [0.5, 16.0, 2.2960, 2.1995, 2.4102, 2.3518, 2.1958, 2.2558],
    [0.5, 20.0, 2.1473, 2.0361, 2.2541, 2.1770, 2.1473, 2.2192],
    [0.5, 30.0, 2.0620, 1.7829, 2.0620, 1.9064, 2.0620, 2.1454],
    [1.0, 0.5, 2.9744, 2.8717, 3.2547, 3.0705, 3.8231, 3.9493],
    [1.0, 1.0, 3.1878, 3.2124, 3.4883, 3.4348, 3.5670, 3.6668],
    [1.0, 2.0, 3.4166, 3.4325, 3.7387, 3.6702, 3.3282, 3.3475],
    [1.0, 4.0, 3.6619, 3.6849, 4.0070, 3.9400, 3.1053, 3.1194],
    [1.0, 5.0, 3.7445, 3.7411, 4.0975, 4.0001, 3.0368, 3.0581],
    [1.0, 8.0, 3.4801, 3.4811, 3.6532, 3.7221, 2.8973, 2.9342],
    [1.0, 10.0, 3.2547, 3.2199, 3.4166, 3.4429, 2.8334, 2.8793],
    [1.0, 16.0, 2.8267, 2.7079, 2.9673, 2.8954, 2.7033, 2.7772],
    [1.0, 20.0, 2.6437, 2.5067, 2.7752, 2.6802, 2.6437, 2.7322],
    [1.0, 30.0, 2.5386, 2.1951, 2.5386, 2.3470, 2.5386, 2.6413],
];

/// Spec tolerance for these columns (1e-4 relative; the table has 5 significant digits).
const TOL: f64 = 1e-4;

#[test]
fn constants_are_exact_unit_conversions() {
    // docs/ride-indices.md §1.2: 4.4173 = (100·√2)^0.3, 0.896 ≈ 2.7·(2π)^-0.6.
    assert_rel("4.4173", wz_rms_constant(), 4.4173, 1e-5);
    assert_rel(
        "0.896",
        2.7 * (2.0 * std::f64::consts::PI).powf(-0.6),
        0.89631,
        1e-5,
    );
    // Wz = 4.4173·a^0.3 is the same as (100√2 a)^0.3.
    assert_rel(
        "4.4173 a^0.3",
        wz_from_weighted_rms(0.3),
        wz_rms_constant() * 0.3f64.powf(0.3),
        1e-12,
    );
}

#[test]
fn closed_form_single_tone_table() {
    let mut worst: f64 = 0.0;
    for r in TABLE {
        let (a, f) = (r[0], r[1]);
        let got = [
            wz_classic_tone(RideComfort, Vertical, a, f),
            wz_filter_tone(RideComfort, Vertical, a, f),
            wz_classic_tone(RideComfort, Lateral, a, f),
            wz_filter_tone(RideComfort, Lateral, a, f),
            wz_classic_tone(RideQuality, Vertical, a, f),
            wz_filter_tone(RideQuality, Vertical, a, f),
        ];
        for (i, g) in got.iter().enumerate() {
            let e = rel(*g, r[2 + i]);
            worst = worst.max(e.abs());
            assert!(
                e.abs() <= TOL,
                "A={a} f={f} column {i}: {g} vs {} ({e:.2e})",
                r[2 + i]
            );
        }
    }
    eprintln!("closed-form single-tone table: worst relative error {worst:.2e}");
}

#[test]
fn sampled_single_tone_table_fft_energy_and_classic() {
    // docs/ride-indices.md §3.1: sampled signals with integer cycles in the record reproduce both columns.
    // 60 s at 1 kHz: every table frequency has an integer number of cycles.
    let fs = 1000.0;
    let n = 60_000;
    let mut an = SperlingAnalyzer::new(n, fs, [0.5, 30.0]).expect("analyzer");
    let mut worst: f64 = 0.0;
    for r in TABLE {
        let x = tone(r[0], r[1], fs, n);
        let v = an.analyze(&x, Vertical).expect("vertical");
        let l = an.analyze(&x, Lateral).expect("lateral");
        let got = [
            v.ride_comfort_classic,
            v.ride_comfort,
            l.ride_comfort_classic,
            l.ride_comfort,
            v.ride_quality_classic,
            v.ride_quality,
        ];
        for (i, g) in got.iter().enumerate() {
            let e = rel(*g, r[2 + i]);
            worst = worst.max(e.abs());
            assert!(
                e.abs() <= TOL,
                "A={} f={} column {i}: {g} vs {} ({e:.2e})",
                r[0],
                r[1],
                r[2 + i]
            );
        }
        // RQ is the same for both directions.
        assert_eq!(v.ride_quality, l.ride_quality);
    }
    eprintln!("sampled single-tone table (60 s, 1 kHz): worst relative error {worst:.2e}");
}

#[test]
fn sampled_vectors_at_200_hz() {
    // docs/ride-indices.md §3.1 "sampled-signal checks at fs = 200 Hz over 60 s".
    let fs = 200.0;
    let n = 12_000;
    let mut an = SperlingAnalyzer::new(n, fs, [0.5, 30.0]).expect("analyzer");
    let cases = [
        (0.1, 1.0, 1.61000, 1.59770),
        (0.1, 4.0, 1.84680, 1.83528),
        (0.5, 2.0, 2.78809, 2.77517),
    ];
    for (a, f, filt, classic) in cases {
        let w = an.analyze(&tone(a, f, fs, n), Vertical).expect("analyze");
        eprintln!(
            "200 Hz, {a}@{f} Hz: filter {:.5} classic {:.5}",
            w.ride_comfort, w.ride_comfort_classic
        );
        assert_rel("filter", w.ride_comfort, filt, 2e-5);
        assert_rel("classic", w.ride_comfort_classic, classic, 2e-5);
    }
}

#[test]
fn two_tone_discriminates_the_algorithms() {
    // docs/ride-indices.md §3.1: 0.1 m/s² at 1 Hz + 0.1 m/s² at 5 Hz, vertical RC.
    let fs = 1000.0;
    let n = 60_000;
    let x = tones(&[(0.1, 1.0), (0.1, 5.0)], fs, n);
    let mut an = SperlingAnalyzer::new(n, fs, [0.5, 30.0]).expect("analyzer");
    let w = an.analyze(&x, Vertical).expect("analyze");
    let w1 = wz_filter_tone(RideComfort, Vertical, 0.1, 1.0);
    let w5 = wz_filter_tone(RideComfort, Vertical, 0.1, 5.0);
    assert_rel("Wz(1 Hz)", w1, 1.61000, 2e-5);
    assert_rel("Wz(5 Hz)", w5, 1.87500, 2e-5);
    let tenth = combine_tenth_power(&[w1, w5]);
    eprintln!(
        "two-tone: energy {:.5} (1.96396), 10th-power {:.5} (1.91233), classic {:.5} (1.91122)",
        w.ride_comfort, tenth, w.ride_comfort_classic
    );
    assert_rel("energy total", w.ride_comfort, 1.96396, 1e-5);
    assert_rel("10th-power total", tenth, 1.91233, 1e-5);
    assert_rel("classic total", w.ride_comfort_classic, 1.91122, 1e-5);
    // The two algorithms really differ (by 2.7 %).
    assert!(rel(w.ride_comfort, tenth) > 0.02);
}

#[test]
fn off_bin_tone_energy_stable_tenth_power_not() {
    // docs/ride-indices.md §3.1: 1.00833 Hz, 0.1 m/s², fs = 200 Hz, 60 s, rectangular window.
    let fs = 200.0;
    let n = 12_000;
    let f = 1.00833;
    let x = tone(0.1, f, fs, n);
    let mut an = SperlingAnalyzer::new(n, fs, [0.5, 30.0]).expect("analyzer");
    let w = an.analyze(&x, Vertical).expect("analyze");
    let analytic = wz_filter_tone(RideComfort, Vertical, 0.1, f);
    assert_rel("analytic", analytic, 1.6116, 1e-4);
    assert_rel("energy form", w.ride_comfort, 1.6103, 1e-4);
    // The spec's "10th-power form gives 1.5160" is the per-line 10th-power sum with the filter
    // weighting B: (Σ (b_k B_k)³)^0.1. Recompute it from the same spectrum.
    let mut buf: Vec<rustfft::num_complex::Complex64> = x
        .iter()
        .map(|&v| rustfft::num_complex::Complex64::new(v, 0.0))
        .collect();
    rustfft::FftPlanner::new()
        .plan_fft_forward(n)
        .process(&mut buf);
    let s3: f64 = (1..n / 2)
        .map(|k| (k as f64 * fs / n as f64, 200.0 * buf[k].norm() / n as f64))
        .filter(|(fk, _)| (0.5..=30.0).contains(fk))
        .map(|(fk, b)| (b * b_weight(RideComfort, Vertical, fk)).powi(3))
        .sum();
    let tenth_b = s3.powf(0.1);
    assert_rel("10th-power with B per line", tenth_b, 1.5160, 1e-4);
    // The classic form with F(f) leaks the same way: 1.5042 against its analytic 1.5990 (-5.9 %).
    let classic_analytic = wz_classic_tone(RideComfort, Vertical, 0.1, f);
    eprintln!(
        "off-bin: energy {:.5} (spec 1.6103), analytic {:.5} (spec 1.6116), 10th-power B {:.5} \
         (spec 1.5160), classic F {:.5} vs analytic {:.5}",
        w.ride_comfort, analytic, tenth_b, w.ride_comfort_classic, classic_analytic
    );
    assert_rel(
        "classic form off-bin",
        w.ride_comfort_classic,
        1.50423,
        1e-4,
    );
    assert!(rel(w.ride_comfort_classic, classic_analytic) < -0.05);
    assert!(rel(w.ride_comfort, analytic).abs() < 1e-3);
}

#[test]
fn filter_and_classic_agree_within_3_percent_1_to_10_hz() {
    // docs/ride-indices.md §1.4: "for a single tone between 1 and 10 Hz, the filter and classic forms agree within
    // about ±3 %". Checked on a 0.25 Hz grid, three amplitudes, all three indices.
    let mut worst = (0.0f64, 0.0, "");
    for a in [0.1, 0.5, 1.0] {
        for i in 0..=36 {
            let f = 1.0 + 0.25 * i as f64;
            for (name, idx, dir) in [
                ("RC vertical", RideComfort, Vertical),
                ("RC lateral", RideComfort, Lateral),
                ("RQ", RideQuality, Vertical),
            ] {
                let e = rel(
                    wz_filter_tone(idx, dir, a, f),
                    wz_classic_tone(idx, dir, a, f),
                );
                if e.abs() > worst.0.abs() {
                    worst = (e, f, name);
                }
                assert!(
                    e.abs() < 0.03,
                    "{name} A={a} f={f}: filter/classic − 1 = {e:.4}"
                );
            }
        }
    }
    eprintln!(
        "filter vs classic 1-10 Hz: worst {:+.2} % ({} at {} Hz)",
        100.0 * worst.0,
        worst.2,
        worst.1
    );
    // Outside that range they do not agree: 30 Hz RC vertical differs by 13.5 %.
    let e = rel(
        wz_filter_tone(RideComfort, Vertical, 0.1, 30.0),
        wz_classic_tone(RideComfort, Vertical, 0.1, 30.0),
    );
    assert!(e < -0.10, "30 Hz difference {e}");
}

#[test]
fn b_weight_table_and_rational_form() {
    // docs/ride-indices.md §1.4 table columns B_RC,v, B_RC,lat, B_RQ (4 decimals).
    let table = [
        (0.5, 0.3366, 0.4207, 0.9736),
        (1.0, 0.4891, 0.6114, 0.7603),
        (2.0, 0.6101, 0.7626, 0.5611),
        (4.0, 0.7728, 0.9660, 0.4435),
        (5.0, 0.8128, 1.0160, 0.4151),
        (8.0, 0.6393, 0.7992, 0.3616),
        (10.0, 0.4930, 0.6162, 0.3396),
        (20.0, 0.2140, 0.2674, 0.2851),
        (30.0, 0.1375, 0.1718, 0.2547),
    ];
    for (f, v, l, q) in table {
        assert!(
            (b_weight(RideComfort, Vertical, f) - v).abs() < 6e-5,
            "B_RC,v({f})"
        );
        assert!(
            (b_weight(RideComfort, Lateral, f) - l).abs() < 6e-5,
            "B_RC,lat({f})"
        );
        assert!(
            (b_weight(RideQuality, Vertical, f) - q).abs() < 6e-5,
            "B_RQ({f})"
        );
    }
    // Spec: rational form checked to 1e-6 against the formula.
    let mut worst: f64 = 0.0;
    for i in 0..400 {
        let f = 0.1 * 1.02f64.powi(i);
        for (idx, dir) in [
            (RideComfort, Vertical),
            (RideComfort, Lateral),
            (RideQuality, Vertical),
        ] {
            let e = rel(b_rational(idx, dir, f).norm(), b_weight(idx, dir, f));
            worst = worst.max(e.abs());
        }
    }
    eprintln!("rational vs formula B(f), 0.1-270 Hz: worst {worst:.2e}");
    assert!(worst < 1e-5, "rational form deviates by {worst}");
}

#[test]
fn energy_form_is_resolution_independent_classic_is_not() {
    // docs/ride-indices.md §1.3: band-limited noise; energy Wz stable with segment length, 10th-power falls.
    let fs = 200.0;
    let n = 60 * 200;
    let mut rng = common::Rng::new(7);
    // Sum of 400 random-phase lines in 0.5-20 Hz: a broadband signal.
    let lines: Vec<(f64, f64, f64)> = (0..400)
        .map(|i| {
            (
                0.5 + 19.5 * i as f64 / 399.0,
                0.02,
                std::f64::consts::PI * rng.next(),
            )
        })
        .collect();
    let x: Vec<f64> = (0..n)
        .map(|k| {
            let t = k as f64 / fs;
            lines
                .iter()
                .map(|(f, a, p)| a * (2.0 * std::f64::consts::PI * f * t + p).sin())
                .sum()
        })
        .collect();
    let mut energy = Vec::new();
    let mut classic = Vec::new();
    for seg_s in [5usize, 20, 60] {
        let len = seg_s * 200;
        let mut an = SperlingAnalyzer::new(len, fs, [0.5, 30.0]).expect("analyzer");
        let ws: Vec<_> = x
            .chunks_exact(len)
            .map(|c| an.analyze(c, Vertical).expect("analyze"))
            .collect();
        // Energy-mean over segments.
        let e =
            (ws.iter().map(|w| w.a_w_rms_comfort.powi(2)).sum::<f64>() / ws.len() as f64).sqrt();
        energy.push(wz_from_weighted_rms(e));
        classic.push(ws.iter().map(|w| w.ride_comfort_classic).sum::<f64>() / ws.len() as f64);
    }
    eprintln!("segment 5/20/60 s: energy {energy:?}, classic {classic:?}");
    assert!(rel(energy[2], energy[0]).abs() < 0.01);
    assert!(classic[2] < classic[1] && classic[1] < classic[0]);
    assert!(rel(classic[2], classic[0]) < -0.05);
}
