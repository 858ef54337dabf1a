//! The block layout of [`FftWeigher`] against one transform of the whole record.

use super::*;
use crate::weighting::{WbVariant, Weighting};

/// The samples block `b` yields.
fn yielded(l: &Blocks, n: usize, b: usize) -> std::ops::Range<usize> {
    b * l.step..((b + 1) * l.step).min(n)
}

#[test]
fn blocks_tile_the_record_and_short_records_stay_one_transform() {
    for fs in [0.5, 50.0, 200.0, 1000.0, 5000.0] {
        let guard = (BLOCK_GUARD_S * fs).ceil() as usize;
        let block = (8 * guard).max(MIN_BLOCK).next_power_of_two();
        for n in [1, 1000, block / 2, block / 2 + 1, 3 * block + 17, 720_000] {
            let l = Blocks::new(n, fs);
            if 2 * n <= block {
                assert_eq!(l, Blocks::whole(n), "n {n} at {fs} Hz");
                continue;
            }
            assert_eq!((l.m, l.guard), (block, guard), "n {n} at {fs} Hz");
            assert_eq!(l.step + 2 * l.guard, l.m);
            let mut next = 0;
            for b in 0..l.count {
                let r = yielded(&l, n, b);
                assert_eq!(r.start, next, "block {b} of n {n} at {fs} Hz");
                assert!(!r.is_empty());
                next = r.end;
            }
            assert_eq!(next, n, "n {n} at {fs} Hz");
        }
    }
    // A rate whose block would overflow: one transform, no panic.
    assert_eq!(
        Blocks::new(10, 1e300),
        Blocks {
            m: 20,
            guard: 0,
            step: 10,
            count: 1
        }
    );
}

/// Deterministic white noise in [−1, 1) (a 64-bit LCG's top bits) plus two tones.
fn record(n: usize, fs: f64) -> Vec<f64> {
    let mut state = 0x2545_f491_4f6c_dd1d_u64;
    (0..n)
        .map(|k| {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            let t = k as f64 / fs;
            let noise = (state >> 11) as f64 / (1u64 << 52) as f64 - 1.0;
            noise
                + 0.5 * (2.0 * std::f64::consts::PI * 1.3 * t).sin()
                + 0.3 * (2.0 * std::f64::consts::PI * 11.0 * t).sin()
        })
        .collect()
}

/// `x` at `fs` \[Hz\] weighted with each of `filters` in blocks ([`FftWeigher::new`]) and
/// by one transform of the whole record: the pairs \[blocks, whole\], and the blocks'
/// layout ([`FftWeigher::transforms`]).
fn weighed_both_ways(
    x: &[f64],
    fs: f64,
    filters: &[AnalogFilter],
) -> (Vec<[Vec<f64>; 2]>, (usize, usize)) {
    let n = x.len();
    let blocked = FftWeigher::new(n, fs).expect("weigher");
    let whole = FftWeigher::with_blocks(n, fs, Blocks::whole(n));
    let (mut wb, mut ww) = (blocked.workspace(), whole.workspace());
    blocked.load(&mut wb, x).expect("load");
    whole.load(&mut ww, x).expect("load");
    let pairs = filters
        .iter()
        .map(|f| {
            [
                blocked.weigh(&mut wb, f).expect("blocks"),
                whole.weigh(&mut ww, f).expect("whole"),
            ]
        })
        .collect();
    (pairs, blocked.transforms())
}

/// The largest |a_k − b_k|.
fn largest_difference(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(p, q)| (p - q).abs())
        .fold(0.0, f64::max)
}

#[test]
fn blocks_agree_with_one_transform_of_the_whole_record() {
    // 1 000 s at 200 Hz: two blocks of 131 072 samples against one transform of 400 000.
    // White noise up to Nyquist is the hard case: the bins' response is cut there, and the
    // ripple of that cut decays only as 1/lag, so a block misses a little of it.
    let (fs, n) = (200.0, 200_000);
    let weightings = [
        Weighting::Wk,
        Weighting::Wd,
        Weighting::Wb(WbVariant::Iso8041),
        Weighting::Wf,
    ];
    let filters: Vec<_> = weightings.iter().map(|w| w.analog()).collect();
    let (pairs, layout) = weighed_both_ways(&record(n, fs), fs, &filters);
    assert_eq!(layout, (131_072, 2));
    for (w, [a, b]) in weightings.iter().zip(&pairs) {
        let rms = (b.iter().map(|v| v * v).sum::<f64>() / n as f64).sqrt();
        let worst = largest_difference(a, b);
        eprintln!(
            "{}: largest difference {:.2e} of the rms {rms:.4}",
            w.name(),
            worst / rms
        );
        assert!(
            worst <= 1e-4 * rms,
            "{}: {worst:e} against rms {rms}",
            w.name()
        );
    }
}

#[test]
fn a_block_yields_the_causal_response_to_an_impulse_in_another() {
    // An impulse in the first block; the second block's samples must carry its response,
    // as the whole-record transform gives it.
    let (fs, n) = (200.0, 150_000);
    let mut x = vec![0.0; n];
    x[107_000] = 1.0;
    let (pairs, _) = weighed_both_ways(&x, fs, &[Weighting::Wk.analog()]);
    let [a, b] = &pairs[0];
    let peak = b.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    // The response after the block boundary (sample 107 072), then anywhere.
    for k in [107_072, 107_100, 107_500, 110_000] {
        assert!(
            (a[k] - b[k]).abs() <= 1e-6 * peak,
            "sample {k}: {} against {}",
            a[k],
            b[k]
        );
    }
    let worst = largest_difference(a, b);
    assert!(worst <= 1e-4 * peak, "{worst:e} against the peak {peak}");
    assert!(
        b[107_200].abs() > 1e-6 * peak,
        "the response must reach into the second block"
    );
}
