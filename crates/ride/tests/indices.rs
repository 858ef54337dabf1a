//! Top-level computation, PRI, ISO 2631 quantities, Welch PSD and the incremental monitor.

mod common;

use common::{assert_rel, tone, tones, Rng};
use railcosim_ride::iso2631::{crest_factor, mtvv, running_rms, vdv, vibration_total_value};
use railcosim_ride::psd::{welch, WelchConfig, Window};
use railcosim_ride::sperling::{wz_classic_tone, wz_filter_tone};
use railcosim_ride::stats::{rms, PriEntry};
use railcosim_ride::{
    pri, Direction, MonitorConfig, PriTable, RideConfig, RideError, RideIndices, RideMonitor,
    SignalSet, SperlingIndex, WbVariant,
};
use Direction::{Lateral, Vertical};
use SperlingIndex::{RideComfort, RideQuality};

const FS: f64 = 1000.0;

#[test]
fn compute_reports_every_index_per_direction() {
    // 5 s settling + 60 s of 0.5 m/s² at 2 Hz vertical and 0.1 m/s² at 1 Hz lateral.
    let n = 65_000;
    let z = tone(0.5, 2.0, FS, n);
    let y = tone(0.1, 1.0, FS, n);
    let x = tone(0.05, 2.0, FS, n);
    let dz = tone(0.01, 2.0, FS, n);
    let cfg = RideConfig {
        sperling: railcosim_ride::SperlingConfig {
            classic: true,
            ..Default::default()
        },
        ..Default::default()
    };
    let set = SignalSet::new(&z, &y, FS, 5.0)
        .with_longitudinal(&x)
        .with_displacements(Some(&dz), None);
    let r = RideIndices::compute(&set, &cfg).expect("compute");
    assert_eq!(r.samples, 60_000);
    assert_eq!(r.settle_s, 5.0);
    assert_eq!(r.duration_s, 60.0);
    assert_rel("rms z", r.rms.vertical_acc, 0.5 / 2f64.sqrt(), 1e-9);
    assert_rel("rms y", r.rms.lateral_acc, 0.1 / 2f64.sqrt(), 1e-9);
    assert_rel(
        "rms disp z",
        r.rms.vertical_disp.unwrap_or(0.0),
        0.01 / 2f64.sqrt(),
        1e-9,
    );
    assert_eq!(r.rms.lateral_disp, None);
    // Sperling filter form, docs/ride-indices.md §3.1 table: RC vert 0.5@2 = 2.7881, RQ 0.5@2 = 2.7190,
    // RC lat 0.1@1 = 1.7215, RQ 0.1@1 = 1.8378. Whole record and every 5-s block (integer cycles).
    let s = &r.sperling.filter;
    assert_eq!(s.vertical.ride_comfort.blocks.len(), 12);
    for (got, exp) in [
        (&s.vertical.ride_comfort, 2.7881),
        (&s.vertical.ride_quality, 2.7190),
        (&s.lateral.ride_comfort, 1.7215),
        (&s.lateral.ride_quality, 1.8378),
    ] {
        assert_rel("whole", got.whole_record, exp, 1e-4);
        assert_rel("block max", got.block_max, exp, 1e-4);
        assert_rel("block mean", got.block_mean, exp, 1e-4);
    }
    let c = r.sperling.classic.as_ref().expect("classic requested");
    assert_rel(
        "classic RC v",
        c.vertical.ride_comfort.whole_record,
        2.7752,
        1e-4,
    );
    assert_rel(
        "classic RC l",
        c.lateral.ride_comfort.whole_record,
        1.7483,
        1e-4,
    );
    // ISO: a_w of a sine = |W|/√2 · A (docs/ride-indices.md §3.2 a_w column), crest factor √2, MTVV = a_w.
    let i = &r.iso2631;
    assert_rel("Wk z", i.vertical_wk.a_w_rms, 0.5 * 0.3758, 2e-4);
    assert_rel("Wb z", i.vertical_wb.a_w_rms, 0.5 * 0.2951, 2e-4);
    assert_rel("Wd y", i.lateral_wd.a_w_rms, 0.1 * 0.7149, 2e-4);
    assert_rel(
        "Wd x",
        i.longitudinal_wd.as_ref().map_or(0.0, |a| a.a_w_rms),
        0.05 * 0.6295,
        2e-4,
    );
    assert_rel("crest", i.vertical_wk.crest_factor, 2f64.sqrt(), 1e-3);
    assert!(i.vertical_wk.basic_method_adequate);
    assert_rel("MTVV", i.vertical_wk.mtvv, i.vertical_wk.a_w_rms, 1e-3);
    // VDV of a sine of rms a over T: a·(1.5·T)^¼... (∫ A⁴ sin⁴ = 3/8 A⁴ T).
    let a_pk = i.vertical_wk.a_w_rms * 2f64.sqrt();
    assert_rel(
        "VDV",
        i.vertical_wk.vdv,
        a_pk * (0.375 * 60.0f64).powf(0.25),
        1e-3,
    );
    assert_rel(
        "a_v",
        i.a_v_comfort,
        (i.vertical_wk.a_w_rms.powi(2) + i.lateral_wd.a_w_rms.powi(2) + (0.05f64 * 0.6295).powi(2))
            .sqrt(),
        2e-4,
    );
    // N_MV: 12 blocks, partial section, default EN Wb variant.
    assert_eq!(r.en12299.wb, WbVariant::En12299AsCodedByComfpy);
    assert_eq!(r.en12299.blocks, 12);
    assert!(!r.en12299.full_section);
    let exp_nmv = 6.0
        * ((0.05f64 * 0.6295).powi(2) + (0.1f64 * 0.7149).powi(2) + (0.5f64 * 0.3088).powi(2))
            .sqrt();
    assert_rel("N_MV", r.en12299.n_mv, exp_nmv, 3e-4);
    let e = r.iir_max_error_pct.expect("IIR");
    assert!(e > 0.1 && e < 0.4, "IIR error {e} %");
    // Display mentions the classic rows too.
    let text = r.to_string();
    assert!(
        text.contains("classic") && text.contains("rms displacement [mm]"),
        "{text}"
    );
}

#[test]
fn settling_removes_the_filter_transient() {
    // A step-like start (gravity left in the signal): the 0.4 Hz high-pass rings for seconds.
    // Without settling the Wb rms is biased; with 5 s settling it matches the steady value.
    let n = 15_000;
    let z: Vec<f64> = tone(1.0, 4.0, FS, n).iter().map(|v| v + 9.81).collect();
    let y = vec![0.0; n];
    let cfg = RideConfig::default();
    let settled = RideIndices::compute(&SignalSet::new(&z, &y, FS, 5.0), &cfg).expect("settled");
    let raw = RideIndices::compute(&SignalSet::new(&z, &y, FS, 0.0), &cfg).expect("raw");
    let steady = 0.6287; // docs/ride-indices.md §3.2 a_w Wb(ISO) at 4 Hz
    assert_rel("settled", settled.iso2631.vertical_wb.a_w_rms, steady, 3e-4);
    let bias = (raw.iso2631.vertical_wb.a_w_rms - steady) / steady;
    eprintln!("Wb rms without settling: {bias:+.3e} relative");
    assert!(bias > 0.01);
    // The DC offset is outside the Sperling band: Wz unaffected.
    assert_rel(
        "Sperling with offset",
        settled.sperling.filter.vertical.ride_comfort.whole_record,
        wz_filter_tone(RideComfort, Vertical, 1.0, 4.0),
        1e-4,
    );
}

#[test]
fn compute_rejects_bad_input() {
    let z = vec![0.0; 20_000];
    let y = vec![0.0; 19_999];
    let cfg = RideConfig::default();
    assert!(matches!(
        RideIndices::compute(&SignalSet::new(&z, &y, FS, 5.0), &cfg),
        Err(RideError::LengthMismatch {
            signal: "lateral",
            len: 19_999,
            expected: 20_000
        })
    ));
    let mut y = vec![0.0; 20_000];
    y[123] = f64::NAN;
    assert!(matches!(
        RideIndices::compute(&SignalSet::new(&z, &y, FS, 5.0), &cfg),
        Err(RideError::NonFiniteSample {
            signal: "lateral",
            index: 123
        })
    ));
    let y = vec![0.0; 20_000];
    assert!(matches!(
        RideIndices::compute(&SignalSet::new(&z, &y, FS, 16.0), &cfg),
        Err(RideError::TooFewSamples {
            got: 20_000,
            need: 21_000,
            ..
        })
    ));
    assert!(RideIndices::compute(&SignalSet::new(&z, &y, 0.0, 1.0), &cfg).is_err());
    assert!(RideIndices::compute(&SignalSet::new(&z, &y, FS, -1.0), &cfg).is_err());
    // Band above Nyquist.
    let low_fs = vec![0.0; 1000];
    assert!(matches!(
        RideIndices::compute(&SignalSet::new(&low_fs, &low_fs, 50.0, 0.0), &cfg),
        Err(RideError::InvalidParameter { .. })
    ));
}

#[test]
fn pri_sign_convention() {
    // PRI = (baseline − x)/baseline·100: lower than baseline is a positive reduction.
    assert!((pri(2.0, 1.5).expect("pri") - 25.0).abs() < 1e-12);
    assert!((pri(2.0, 2.5).expect("pri") + 25.0).abs() < 1e-12);
    assert_eq!(pri(2.0, 2.0).expect("pri"), 0.0);
    assert!(matches!(
        pri(0.0, 1.0),
        Err(RideError::InvalidParameter { .. })
    ));
    assert!(pri(1.0, f64::NAN).is_err());
    let e = PriEntry::new("rms", "PSS", 0.4, 0.3).expect("entry");
    assert!((e.pri_pct - 25.0).abs() < 1e-12);
    assert_eq!(e.baseline, "PSS");

    // Whole table: the case has half the vertical amplitude of the baseline.
    let n = 15_000;
    let y = tone(0.1, 1.0, FS, n);
    let zb = tone(1.0, 4.0, FS, n);
    let zc = tone(0.5, 4.0, FS, n);
    let cfg = RideConfig::default();
    let base = RideIndices::compute(&SignalSet::new(&zb, &y, FS, 5.0), &cfg).expect("base");
    let case = RideIndices::compute(&SignalSet::new(&zc, &y, FS, 5.0), &cfg).expect("case");
    let t = PriTable::compare("PSS", &base, "Sa-C", &case).expect("table");
    let get = |q: &str| {
        t.entries
            .iter()
            .find(|e| e.quantity.starts_with(q))
            .map(|e| e.pri_pct)
            .unwrap_or(f64::NAN)
    };
    assert!((get("rms acceleration vertical") - 50.0).abs() < 1e-9);
    assert!(get("rms acceleration lateral").abs() < 1e-9);
    // Wz ∝ A^0.3: PRI = (1 − 0.5^0.3)·100 = 18.77 %.
    assert!(
        (get("Sperling ride comfort vertical") - 100.0 * (1.0 - 0.5f64.powf(0.3))).abs() < 1e-6
    );
    assert!((get("ISO 2631-1 a_w vertical Wk") - 50.0).abs() < 1e-6);
    assert!(get("EN 12299 N_MV") > 0.0);
    let s = t.to_string();
    assert!(
        s.contains("Sa-C against PSS") && s.contains("50.00 %"),
        "{s}"
    );
}

#[test]
fn iso_quantities_on_known_signals() {
    let fs = 100.0;
    // Running rms of a constant 2 is 2; MTVV of a burst picks the burst.
    let mut x = vec![0.1; 1000];
    for v in &mut x[400..500] {
        *v = 3.0;
    }
    let rr = running_rms(&x, fs, 1.0).expect("running");
    assert_eq!(rr.len(), 901);
    assert_rel("MTVV", mtvv(&x, fs, 1.0).expect("mtvv"), 3.0, 1e-12);
    assert!(crest_factor(&x) > 3.0);
    // VDV of a constant a over T: a·T^¼.
    let c = vec![0.5; 400];
    assert_rel(
        "VDV",
        vdv(&c, fs).expect("vdv"),
        0.5 * 4f64.powf(0.25),
        1e-12,
    );
    assert_eq!(crest_factor(&[0.0; 10]), 0.0);
    assert_rel(
        "a_v",
        vibration_total_value([1.4, 1.4, 1.0], [0.1, 0.2, 0.3]),
        (0.0196f64 + 0.0784 + 0.09).sqrt(),
        1e-12,
    );
    assert!(running_rms(&x, fs, 0.0).is_err());
}

#[test]
fn welch_psd_variance_and_sperling() {
    // A tone: Σ G df equals the variance; the PSD Sperling energy form matches the filter form.
    let fs = 200.0;
    let n = 120 * 200;
    let x = tones(&[(0.3, 4.0), (0.1, 12.0)], fs, n);
    let p = welch(&x, fs, &WelchConfig::default()).expect("welch");
    assert_eq!(p.df, 0.1);
    assert_eq!(p.segments, 23);
    let var = 0.5 * (0.3f64.powi(2) + 0.1f64.powi(2));
    assert_rel("variance", p.band_power([0.0, 100.0]), var, 1e-3);
    let exact = (wz_filter_tone(RideComfort, Vertical, 0.3, 4.0).powf(1.0 / 0.15)
        + wz_filter_tone(RideComfort, Vertical, 0.1, 12.0).powf(1.0 / 0.15))
    .powf(0.15);
    let got = p.sperling(RideComfort, Vertical, [0.5, 30.0]);
    eprintln!("Welch Sperling RC v {got:.5} vs exact {exact:.5}");
    assert_rel("PSD Sperling", got, exact, 2e-3);
    // White noise: flat density ≈ variance / (fs/2).
    let mut rng = Rng::new(3);
    let w: Vec<f64> = (0..n).map(|_| rng.next()).collect();
    let pw = welch(
        &w,
        fs,
        &WelchConfig {
            window: Window::Rectangular,
            overlap: 0.0,
            segment_s: 4.0,
        },
    )
    .expect("welch");
    let mean_g: f64 =
        pw.density[1..pw.density.len() - 1].iter().sum::<f64>() / (pw.density.len() - 2) as f64;
    assert_rel("white noise level", mean_g, rms(&w).powi(2) / 100.0, 0.02);
    // Classic from a PSD of one on-line tone equals the classic tone formula (Hann: leakage).
    let one = tone(0.3, 4.0, fs, n);
    let pr = welch(
        &one,
        fs,
        &WelchConfig {
            window: Window::Rectangular,
            ..Default::default()
        },
    )
    .expect("welch");
    assert_rel(
        "PSD classic",
        pr.sperling_classic(RideQuality, Lateral, [0.5, 30.0]),
        wz_classic_tone(RideQuality, Lateral, 0.3, 4.0),
        1e-6,
    );
    assert!(welch(&x[..100], fs, &WelchConfig::default()).is_err());
}

fn broadband(n: usize, seed: u64) -> (Vec<f64>, Vec<f64>) {
    let mut rng = Rng::new(seed);
    let parts: Vec<(f64, f64, f64)> = (0..60)
        .map(|i| {
            (
                0.5 + 0.5 * i as f64,
                0.05 * (1.0 + rng.next()),
                3.0 * rng.next(),
            )
        })
        .collect();
    let sig = |k: usize, s: f64| -> f64 {
        let t = k as f64 / FS;
        parts
            .iter()
            .map(|(f, a, p)| a * (2.0 * std::f64::consts::PI * f * s * t + p).sin())
            .sum()
    };
    (
        (0..n).map(|k| sig(k, 1.0)).collect(),
        (0..n).map(|k| sig(k, 0.7)).collect(),
    )
}

#[test]
fn monitor_matches_batch_over_the_same_window() {
    let n = 17_345;
    let (z, y) = broadband(n, 11);
    let cfg = MonitorConfig::default();
    let mut mon = RideMonitor::new(FS, cfg).expect("monitor");
    assert!(mon.window().is_err());
    mon.push_slices(&z, &y);
    assert!(mon.is_ready());
    let w = mon.window().expect("window");
    // Batch over the whole record, discarding all but the last 5 s.
    let settle = (n - 5000) as f64 / FS;
    let b = RideIndices::compute(&SignalSet::new(&z, &y, FS, settle), &RideConfig::default())
        .expect("batch");
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs().max(1e-12);
    assert!(close(
        w.sperling_vertical.ride_comfort,
        b.sperling.filter.vertical.ride_comfort.whole_record
    ));
    assert!(close(
        w.sperling_vertical.ride_quality,
        b.sperling.filter.vertical.ride_quality.whole_record
    ));
    assert!(close(
        w.sperling_lateral.ride_comfort,
        b.sperling.filter.lateral.ride_comfort.whole_record
    ));
    assert!(close(
        w.sperling_lateral.ride_quality,
        b.sperling.filter.lateral.ride_quality.whole_record
    ));
    assert!(close(w.a_w_vertical_wk, b.iso2631.vertical_wk.a_w_rms));
    assert!(close(w.a_w_vertical_wb, b.iso2631.vertical_wb.a_w_rms));
    assert!(close(w.a_w_lateral_wd, b.iso2631.lateral_wd.a_w_rms));
    assert!(close(w.rms_vertical, b.rms.vertical_acc));
    assert!(close(w.cc_z, b.en12299.sections[0].a_z_p95));
    assert_eq!(w.t_end_s, n as f64 / FS);
    // Blocks after 5 s settling: (17345 − 5000)/5000 = 2 complete.
    assert_eq!(w.n_mv_blocks, 2);
    assert!(w.n_mv.is_some());
}

#[test]
fn monitor_reset_restarts_and_publishing_is_cheap() {
    let n = 12_000;
    let (z, y) = broadband(n, 5);
    let mut mon = RideMonitor::new(
        FS,
        MonitorConfig {
            settle_s: 2.0,
            ..Default::default()
        },
    )
    .expect("monitor");
    mon.push_slices(&z, &y);
    let first = mon.window().expect("first");
    mon.reset();
    assert_eq!(mon.samples_seen(), 0);
    assert!(!mon.is_ready());
    mon.push_slices(&z, &y);
    let again = mon.window().expect("again");
    assert_eq!(first, again);
    // A fresh monitor gives the same too.
    let mut fresh = RideMonitor::new(
        FS,
        MonitorConfig {
            settle_s: 2.0,
            ..Default::default()
        },
    )
    .expect("fresh");
    fresh.push_slices(&z, &y);
    assert_eq!(fresh.window().expect("fresh"), first);
    // Non-finite samples are replaced and counted, not propagated.
    mon.push(f64::NAN, 0.0);
    mon.push(0.0, f64::INFINITY);
    let w = mon.window().expect("window");
    assert_eq!(w.non_finite_samples, 2);
    assert!(w.sperling_vertical.ride_comfort.is_finite() && w.a_w_vertical_wk.is_finite());
}

#[test]
fn monitor_longitudinal_and_en_variant() {
    let n = 11_000;
    let z = tone(0.2, 4.0, FS, n);
    let y = tone(0.1, 1.0, FS, n);
    let x = tone(0.05, 2.0, FS, n);
    let cfg = MonitorConfig {
        longitudinal: true,
        ..Default::default()
    };
    let mut mon = RideMonitor::new(FS, cfg).expect("monitor");
    for k in 0..n {
        mon.push_with_longitudinal(z[k], y[k], x[k]);
    }
    let w = mon.window().expect("window");
    assert_rel(
        "Wd x",
        w.a_w_longitudinal_wd.unwrap_or(0.0),
        0.05 * 0.6295,
        3e-4,
    );
    assert_rel(
        "rms x",
        w.rms_longitudinal.unwrap_or(0.0),
        0.05 / 2f64.sqrt(),
        1e-6,
    );
    // EN Wb on z: 0.5811 per 1 m/s² at 4 Hz; ISO Wb: 0.6287.
    assert_rel("C_cz (EN Wb)", w.cc_z, 0.2 * 0.5811, 3e-4);
    assert_rel("a_w Wb (ISO)", w.a_w_vertical_wb, 0.2 * 0.6287, 3e-4);
    // One block after settling: N_MV from it.
    assert_eq!(w.n_mv_blocks, 1);
    let exp = 6.0
        * ((0.05f64 * 0.6295).powi(2) + (0.1f64 * 0.7149).powi(2) + (0.2f64 * 0.5811).powi(2))
            .sqrt();
    assert_rel("window N_MV", w.n_mv.unwrap_or(0.0), exp, 3e-4);
}
