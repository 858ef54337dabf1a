//! The streamed ride indices equal the batch ones: bit-identical below the whole-record
//! limit, the Welch-form whole-record Wz close to the FFT one past it, bounded series.

use railcosim_ride::stream::{EXACT_RECORD_MAX, SERIES_MAX};
use railcosim_ride::{RideConfig, RideIndices, RideStream, SignalSet, WbVariant};
use std::f64::consts::PI;

/// A broadband-ish deterministic carbody signal: tones at 0.7-12 Hz plus a hash noise [m/s^2].
fn signal(n: usize, fs: f64, seed: u64) -> Vec<f64> {
    let mut h = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    (0..n)
        .map(|k| {
            let t = k as f64 / fs;
            h ^= h << 13;
            h ^= h >> 7;
            h ^= h << 17;
            let noise = (h >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            0.3 * (2.0 * PI * 0.7 * t).sin()
                + 0.2 * (2.0 * PI * 1.3 * t + 0.4).sin()
                + 0.1 * (2.0 * PI * 12.0 * t).sin()
                + 0.05 * noise
        })
        .collect()
}

fn streamed(
    v: &[f64],
    l: &[f64],
    d: &[f64],
    fs: f64,
    settle: f64,
    cfg: &RideConfig,
) -> RideIndices {
    let mut s = RideStream::new(fs, settle, cfg).unwrap();
    for k in 0..v.len() {
        s.push(v[k], l[k], Some((d[k], -d[k])));
    }
    s.finish().unwrap()
}

#[test]
fn streamed_equals_batch_bit_for_bit() {
    let fs = 1000.0;
    let mut cfg = RideConfig::default();
    cfg.sperling.classic = true;
    for (n, wb) in [
        (20_000, WbVariant::Iso8041),
        (37_345, WbVariant::En12299AsCodedByComfpy),
    ] {
        cfg.iso.wb = wb;
        let (v, l, d) = (signal(n, fs, 1), signal(n, fs, 2), signal(n, fs, 3));
        let neg: Vec<f64> = d.iter().map(|x| -x).collect();
        let set = SignalSet::new(&v, &l, fs, 5.0).with_displacements(Some(&d), Some(&neg));
        let batch = RideIndices::compute(&set, &cfg).unwrap();
        assert_eq!(streamed(&v, &l, &d, fs, 5.0, &cfg), batch, "n = {n}");
    }
}

#[test]
fn long_records_use_the_welch_form_and_stay_close() {
    // 300 s at 500 Hz after 5 s settling: 150 000 samples, past the exact limit.
    let fs = 500.0;
    let n = 305 * 500;
    assert!(n - 2500 > EXACT_RECORD_MAX);
    let (v, l, d) = (signal(n, fs, 4), signal(n, fs, 5), signal(n, fs, 6));
    let cfg = RideConfig::default();
    let neg: Vec<f64> = d.iter().map(|x| -x).collect();
    let set = SignalSet::new(&v, &l, fs, 5.0).with_displacements(Some(&d), Some(&neg));
    let batch = RideIndices::compute(&set, &cfg).unwrap();
    let s = streamed(&v, &l, &d, fs, 5.0, &cfg);
    let (a, b) = (&s.sperling.filter.vertical, &batch.sperling.filter.vertical);
    assert_eq!(a.ride_comfort.blocks, b.ride_comfort.blocks);
    assert_eq!(a.ride_comfort.block_mean, b.ride_comfort.block_mean);
    let rel = (a.ride_comfort.whole_record / b.ride_comfort.whole_record - 1.0).abs();
    eprintln!(
        "whole-record RC Wz: streamed {} batch {} (rel {rel:e})",
        a.ride_comfort.whole_record, b.ride_comfort.whole_record
    );
    // The Welch form reads 1.2e-4 off here (the 5-s block energy mean was 2.3e-2 off).
    assert!(rel < 1e-3, "whole-record Wz differs by {rel}");
    assert!(a.ride_comfort.whole_record != b.ride_comfort.whole_record);
    // Everything else is still bit-identical.
    assert_eq!(s.iso2631, batch.iso2631);
    assert_eq!(s.en12299, batch.en12299);
    assert_eq!(s.rms, batch.rms);
}

#[test]
fn block_series_are_bounded_and_keep_the_worst_block() {
    // 2.5 x SERIES_MAX blocks of 5 s at 100 Hz (the lowest round rate above twice the
    // Sperling band's 30 Hz).
    let fs = 100.0;
    let n = (SERIES_MAX * 5 * 100) * 5 / 2;
    let mut v = signal(n, fs, 7);
    v[n / 3] = 40.0; // one violent block
    let l = vec![0.0; n];
    let cfg = RideConfig::default();
    let batch = RideIndices::compute(&SignalSet::new(&v, &l, fs, 0.0), &cfg).unwrap();
    let mut s = RideStream::new(fs, 0.0, &cfg).unwrap();
    for &x in &v {
        s.push(x, 0.0, None);
    }
    let s = s.finish().unwrap();
    let (a, b) = (
        &s.sperling.filter.vertical.ride_comfort,
        &batch.sperling.filter.vertical.ride_comfort,
    );
    assert!(a.blocks.len() <= SERIES_MAX + 1 && a.blocks_per_entry == 4);
    assert_eq!(a.block_max, b.block_max);
    assert!(a.blocks.contains(&b.block_max));
    assert!(((a.block_mean - b.block_mean) / b.block_mean).abs() < 1e-12);
    assert_eq!(s.en12299.n_mv, batch.en12299.n_mv);
}

#[test]
fn a_rate_below_twice_the_sperling_band_is_a_clear_error() {
    // 50 Hz cannot resolve the 0.5-30 Hz band: refused up front, naming the edge and fs/2.
    let e = RideStream::new(50.0, 0.0, &RideConfig::default())
        .expect_err("50 Hz refused")
        .to_string();
    assert!(
        e.contains("upper edge") && e.contains("30") && e.contains("fs/2"),
        "{e}"
    );
    assert!(RideStream::new(61.0, 0.0, &RideConfig::default()).is_ok());
}
