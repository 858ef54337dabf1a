//! Statistical checks of the random-track generator against docs/vehicle-model.md §4.2-4.3:
//! band rms against the PSD integral and the §4.3 table, PSD slope, reproducibility and exact
//! wheelset lags. Run with `--nocapture` to see the figures.

use railcosim_runtime::Rng;
use railcosim_track::{
    Component, Profile, RandomTrack, RandomTrackSpec, Spectrum, TrackConfig, TrackNode,
    WHEELSET_OFFSETS,
};
use rustfft::num_complex::Complex;
use rustfft::FftPlanner;
use std::f64::consts::PI;

const LENGTH: f64 = 20_000.0;

fn track(spectrum: Spectrum, seed: u64, band: Option<(f64, f64)>) -> RandomTrack {
    let mut spec = RandomTrackSpec::new(spectrum, seed, LENGTH);
    if let Some((a, b)) = band {
        spec.wavelength_min = a;
        spec.wavelength_max = b;
    }
    spec.fade_in = 0.0;
    RandomTrack::new(&spec).unwrap()
}

/// ∫ S dΩ over [2π/λ_max, 2π/λ_min] by the trapezoid rule in Ω on 10⁶ panels, refined ×16
/// over the first 1 % of the band where FRA's 1/Ω⁴ tail is steep (independent of
/// `Spectrum::band_variance`, which uses Simpson in ln Ω).
fn psd_integral(sp: Spectrum, c: Component, lmin: f64, lmax: f64) -> f64 {
    let (a, b) = (2.0 * PI / lmax, 2.0 * PI / lmin);
    let trap = |a: f64, b: f64, n: usize| {
        let h = (b - a) / n as f64;
        let mut s = 0.5 * (sp.psd(c, a) + sp.psd(c, b));
        for i in 1..n {
            s += sp.psd(c, a + h * i as f64);
        }
        s * h
    };
    let m = a + 0.01 * (b - a);
    trap(a, m, 160_000) + trap(m, b, 1_000_000)
}

/// (rms z_v, rms d, rms y_t) [m] of `t` sampled every 0.05 m over [0, LENGTH) at off-grid
/// positions (so the interpolation is part of what is tested).
fn sampled_rms(t: &RandomTrack) -> [f64; 3] {
    let n = (LENGTH / 0.05) as usize;
    let mut ss = [0.0; 3];
    for i in 0..n {
        let s = t.sample((i as f64 + 0.37) * 0.05);
        let zv = 0.5 * (s.z_left + s.z_right);
        let d = 0.5 * (s.z_left - s.z_right);
        ss[0] += zv * zv;
        ss[1] += d * d;
        ss[2] += s.y_align * s.y_align;
    }
    ss.map(|v| (v / n as f64).sqrt())
}

/// Band rms within 3 % of the PSD integral, and against the docs/vehicle-model.md §4.3 table.
#[test]
fn band_rms_matches_psd_integral_and_spec_table() {
    use Component::*;
    // (spectrum, long band, [vertical 1-120, vertical long, alignment 1-120, alignment long, d 1-120] mm)
    let table = [
        (
            Spectrum::GermanHigh,
            (1.5, 300.0),
            [4.21, 6.22, 3.17, 4.69, 1.48],
        ),
        (
            Spectrum::Fra5,
            (1.524, 304.8),
            [9.51, 15.6, 5.74, 9.43, 3.29],
        ),
        (
            Spectrum::GermanLow,
            (1.5, 300.0),
            [2.57, 3.80, 1.86, 2.76, 0.91],
        ),
        (
            Spectrum::Fra6,
            (1.524, 304.8),
            [3.83, 6.29, 3.83, 6.29, 1.32],
        ),
        (
            Spectrum::Fra4,
            (1.524, 304.8),
            [15.2, 25.0, 11.4, 18.8, 5.27],
        ),
    ];
    for (sp, long, want) in table {
        for (bi, band) in [(1.0, 120.0), long].into_iter().enumerate() {
            let t = track(sp, 2024, Some(band));
            let got = sampled_rms(&t);
            for (ci, c) in [Vertical, CrossLevel, Alignment].into_iter().enumerate() {
                if bi == 1 && c == CrossLevel {
                    continue; // the table gives d for 1-120 m only
                }
                let integral = psd_integral(sp, c, band.0, band.1).sqrt();
                let err = got[ci] / integral - 1.0;
                let table_mm = match (c, bi) {
                    (Vertical, b) => want[b],
                    (Alignment, b) => want[2 + b],
                    (CrossLevel, _) => want[4],
                };
                let err_table = 1e3 * got[ci] / table_mm - 1.0;
                println!(
                    "{sp:11} {:>5}-{:<5} m {:11}: sampled {:.4} mm, PSD integral {:.4} mm ({:+.2} %), \
                     table {} mm ({:+.2} %)",
                    band.0,
                    band.1,
                    c.name(),
                    1e3 * got[ci],
                    1e3 * integral,
                    100.0 * err,
                    table_mm,
                    100.0 * err_table
                );
                assert!(err.abs() < 0.03, "{sp} {c:?} {band:?}: {err}");
                assert!(
                    err_table.abs() < 0.03,
                    "{sp} {c:?} {band:?} vs table: {err_table}"
                );
                // Over a full period the mean square is exact (Parseval).
                assert!((t.band_rms(c) / integral - 1.0).abs() < 1e-4);
            }
        }
    }
}

/// Welch PSD [m²/(rad/m), one-sided] of `q` sampled every `dx` [m]: Hann window,
/// `n`-point segments, 50 % overlap. Returns (Ω_k, S_k) for k = 1 .. n/2 - 1.
fn welch(q: &[f64], dx: f64, n: usize) -> Vec<(f64, f64)> {
    let fft = FftPlanner::new().plan_fft_forward(n);
    let w: Vec<f64> = (0..n)
        .map(|i| 0.5 - 0.5 * (2.0 * PI * i as f64 / n as f64).cos())
        .collect();
    let u = w.iter().map(|v| v * v).sum::<f64>() / n as f64;
    let mut acc = vec![0.0; n / 2];
    let mut segs = 0;
    let mut buf = vec![Complex::new(0.0, 0.0); n];
    let mut start = 0;
    while start + n <= q.len() {
        for ((b, &x), &wi) in buf.iter_mut().zip(&q[start..start + n]).zip(&w) {
            *b = Complex::new(x * wi, 0.0);
        }
        fft.process(&mut buf);
        for (a, b) in acc.iter_mut().zip(&buf) {
            *a += b.norm_sqr();
        }
        segs += 1;
        start += n / 2;
    }
    let scale = 2.0 * dx / (n as f64 * u * segs as f64 * 2.0 * PI);
    (1..n / 2)
        .map(|k| (2.0 * PI * k as f64 / (n as f64 * dx), acc[k] * scale))
        .collect()
}

/// Least-squares slope of ln S against ln Ω.
fn loglog_slope(pts: &[(f64, f64)]) -> f64 {
    let n = pts.len() as f64;
    let (mx, my) = pts.iter().fold((0.0, 0.0), |(a, b), &(w, s)| {
        (a + w.ln() / n, b + s.ln() / n)
    });
    let (sxy, sxx) = pts.iter().fold((0.0, 0.0), |(a, b), &(w, s)| {
        let dx = w.ln() - mx;
        (a + dx * (s.ln() - my), b + dx * dx)
    });
    sxy / sxx
}

/// The Welch estimate of the synthesised vertical profile has the analytic log-log slope in
/// the short-wave (≈ 1/Ω⁴) region and the right level. The fit runs over Ω = 1.5 rad/m to
/// 90 % of the band's upper end (German: 1.5-5.65 rad/m, λ = 1.1-4.2 m; FRA: 1.5-3.71 rad/m,
/// λ = 1.7-4.2 m), where the local slope d ln S / d ln Ω goes from -3.54 to -3.96; the
/// reference is the least-squares slope of the analytic S over the same bins.
///
/// Tolerance: 204.8 m Hann segments with 50 % overlap over 20 km give ≈ 190 segments,
/// ≈ 360 degrees of freedom per bin, so ln S scatters by ≈ 0.075 per bin; with 72-136 bins
/// over a ln Ω span of 0.9-1.3 the regression slope has a standard error of 0.02-0.05.
/// Measured over 24 seeds: slope difference mean -0.001 (German high) / -0.005 (FRA 5), standard
/// deviation 0.019 / 0.022, largest 0.050; ln level mean 0.0002, standard deviation 0.006.
/// The bounds, 0.10 on the slope and 5 % on the level, are about five and eight standard
/// deviations: a wrong exponent (a 1/Ω² or 1/Ω³ law) or a wrong one-sided factor (2) fails.
#[test]
fn psd_slope_matches_analytic() {
    let dx = 0.05;
    for sp in [Spectrum::GermanHigh, Spectrum::Fra5] {
        let t = track(sp, 99, None);
        let q: Vec<f64> = (0..(LENGTH / dx) as usize)
            .map(|i| {
                let s = t.sample(i as f64 * dx);
                0.5 * (s.z_left + s.z_right)
            })
            .collect();
        // Inside the band: up to 90 % of Ω2 (6.28 rad/m German, 4.12 rad/m FRA).
        let top = 0.9 * 2.0 * PI / sp.default_band().0;
        let est: Vec<(f64, f64)> = welch(&q, dx, 4096)
            .into_iter()
            .filter(|&(w, _)| (1.5..=top).contains(&w))
            .collect();
        let analytic: Vec<(f64, f64)> = est
            .iter()
            .map(|&(w, _)| (w, sp.psd(Component::Vertical, w)))
            .collect();
        let (s_est, s_ana) = (loglog_slope(&est), loglog_slope(&analytic));
        let level = est
            .iter()
            .zip(&analytic)
            .map(|(e, a)| (e.1 / a.1).ln())
            .sum::<f64>()
            / est.len() as f64;
        let local = |w: f64| {
            let h = 1e-4;
            ((sp.psd(Component::Vertical, w * (1.0 + h))).ln()
                - (sp.psd(Component::Vertical, w * (1.0 - h))).ln())
                / ((1.0 + h).ln() - (1.0 - h).ln())
        };
        println!(
            "{sp}: {} bins in 1.5-{top:.2} rad/m, Welch slope {s_est:.3}, analytic fit {s_ana:.3} \
             (local {:.3} at 1.5, {:.3} at {top:.2}), mean level ratio {:.3}",
            est.len(),
            local(1.5),
            local(top),
            level.exp()
        );
        assert!(
            (s_est - s_ana).abs() < 0.10,
            "{sp}: slope {s_est} vs {s_ana}"
        );
        assert!(level.abs() < 0.05, "{sp}: level ratio {}", level.exp());
    }
}

#[test]
fn same_seed_same_track_other_seed_other_track() {
    let bits = |t: &RandomTrack| -> Vec<u64> {
        (0..5000)
            .flat_map(|i| {
                let s = t.sample(3.7 * i as f64);
                [
                    s.z_left, s.z_right, s.y_align, s.dz_left, s.dz_right, s.dy_align,
                ]
                .map(f64::to_bits)
            })
            .collect()
    };
    let a = bits(&track(Spectrum::GermanHigh, 5, None));
    let b = bits(&track(Spectrum::GermanHigh, 5, None));
    assert_eq!(a, b, "same seed must give bit-identical samples");
    let c = track(Spectrum::GermanHigh, 6, None);
    let a_t = track(Spectrum::GermanHigh, 5, None);
    let mut diff: f64 = 0.0;
    for i in 0..5000 {
        let x = 3.7 * i as f64;
        diff = diff.max((a_t.sample(x).z_left - c.sample(x).z_left).abs());
    }
    assert!(
        diff > 1e-3,
        "seeds 5 and 6 give nearly the same track: {diff}"
    );
    // The processes are independent streams: dropping one leaves the others unchanged.
    let mut spec = RandomTrackSpec::new(Spectrum::GermanHigh, 5, LENGTH);
    spec.fade_in = 0.0;
    spec.components.alignment = false;
    spec.components.cross_level = false;
    let v_only = RandomTrack::new(&spec).unwrap();
    for i in 0..1000 {
        let x = 11.3 * i as f64;
        let (f, v) = (a_t.sample(x), v_only.sample(x));
        assert!((0.5 * (f.z_left + f.z_right) - v.z_left).abs() < 1e-15);
        assert_eq!(v.z_left, v.z_right);
        assert_eq!(v.y_align, 0.0);
    }
}

#[test]
fn interpolation_matches_the_harmonic_sum() {
    let t = track(Spectrum::GermanHigh, 3, None);
    let (rms, slope_rms) = {
        let mut s = (0.0, 0.0);
        for i in 0..20_000 {
            let p = t.sample(0.9 * i as f64 + 0.01);
            s.0 += p.z_left * p.z_left;
            s.1 += p.dz_left * p.dz_left;
        }
        ((s.0 / 2e4).sqrt(), (s.1 / 2e4).sqrt())
    };
    let mut rng = Rng::derive(1, "test/interp");
    let (mut ev, mut ed): (f64, f64) = (0.0, 0.0);
    for _ in 0..100 {
        let x = LENGTH * rng.uniform();
        let (a, b) = (t.sample(x), t.sample_exact(x));
        ev = ev
            .max((a.z_left - b.z_left).abs())
            .max((a.y_align - b.y_align).abs());
        ed = ed
            .max((a.dz_right - b.dz_right).abs())
            .max((a.dy_align - b.dy_align).abs());
    }
    println!(
        "interpolation vs harmonic sum: value error {:.2e} of rms, slope error {:.2e} of slope rms",
        ev / rms,
        ed / slope_rms
    );
    assert!(ev < 1e-5 * rms, "value error {ev} vs rms {rms}");
    assert!(
        ed < 1e-3 * slope_rms,
        "slope error {ed} vs slope rms {slope_rms}"
    );
}

#[test]
fn wheelsets_lag_exactly_on_a_random_track() {
    for v in [5.0, 33.3, 83.3] {
        let cfg = TrackConfig::for_run(v, 60.0, 17);
        let p = railcosim_track::ProfileConfig::from_spec("german-high")
            .unwrap()
            .build(&cfg)
            .unwrap();
        let node = TrackNode::new(p, cfg);
        for &t in &[3.0, 17.25, 41.0] {
            let lead = node.rail(0, t);
            for (j, &l) in WHEELSET_OFFSETS.iter().enumerate().skip(1) {
                let r = node.rail(j, t + l / v);
                assert!((r.z_left - lead.z_left).abs() < 1e-12, "v {v} j {j}");
                assert!((r.y_align - lead.y_align).abs() < 1e-12, "v {v} j {j}");
                assert!((r.dz_right - lead.dz_right).abs() < 1e-9, "v {v} j {j}");
            }
            // Rates are V times the spatial slope.
            let h = 1e-6;
            let fd = (node.rail(2, t + h).z_left - node.rail(2, t - h).z_left) / (2.0 * h);
            assert!(
                (fd - node.rail(2, t).dz_left).abs() < 1e-6 * (1.0 + fd.abs()),
                "v {v}"
            );
        }
    }
}
