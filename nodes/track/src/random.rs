//! Random track irregularities synthesised in space by the spectral method
//! (docs/vehicle-model.md §4.3) and sampled by cubic Hermite interpolation.
//!
//! # Method
//!
//! Each enabled process q ∈ {z_v, d, y_t} (mean vertical, half cross-level, alignment; see
//! [`crate::spectrum`]) is the harmonic sum
//!
//! ```text
//! q(x) = Σ_k A_k cos(Ω_k x + φ_k),   Ω_k = k ΔΩ,   ΔΩ = 2π / P,
//! ```
//!
//! with φ_k uniform on [0, 2π) from the project's [`Rng`] (stream
//! `Rng::derive(seed, "track/vertical" | "track/cross-level" | "track/alignment")`) and
//! A_k = sqrt(2 ∫_cell S dΩ), the spec's sqrt(2 S(Ω_k) ΔΩ) with S integrated over the cell
//! [Ω_k − ΔΩ/2, Ω_k + ΔΩ/2] ∩ [Ω1, Ω2] (Simpson). The discrete variance Σ A_k²/2 then equals
//! the PSD integral over the band exactly, also at the band edges where FRA's 1/Ω⁴ tail makes
//! the midpoint rule poor.
//!
//! Because every Ω_k is a multiple of 2π/P, q has period P exactly. P is the smallest power of
//! two (in metres) that is at least the track length up to [`LENGTH_PERIOD_MAX`] (8 192 m),
//! twice the longest wavelength, and `n_freq` × 2π/(Ω2 − Ω1) (so the band holds at least
//! `n_freq` lines). Sampling beyond P **wraps periodically** (x is reduced modulo P): no
//! error is possible, a track up to P never repeats within the requested length, and a
//! longer one repeats with period P, so memory does not grow with the run. Rounding P up to a power of two
//! keeps the track identical for every length in the same octave (a 60 s and a 90 s run see
//! the same rails).
//!
//! The sum is evaluated **exactly** on the grid x_n = n dx, n = 0 .. M − 1, M = P/dx (a power
//! of two), values and derivatives together, by one complex inverse FFT per process:
//! value + i·slope has spectrum (1 − Ω_k) X_k at bin k and (1 + Ω_k) X_k* at bin M − k with
//! X_k = A_k e^{iφ_k}/2. dx = 1/16 m, or finer (a power of two ≤ λ_min/16) for bands below 1 m.
//! The rails are stored premixed, z_L = z_v + d, z_R = z_v − d, y = y_t (docs/vehicle-model.md §4.3 step 2),
//! each with its slope, so [`Profile::sample`] is one cubic Hermite interpolation per rail
//! channel: no allocation, no libm call, about 15-20 ns. Its value error is
//! ≈ (Ω dx)⁴/384 of a line's amplitude (6e-5 at λ = 1 m); the slope returned is the derivative
//! of the interpolant, so it is continuous and consistent with the values.
//!
//! The rustfft scalar planner is used so that a seed gives bit-identical tracks on every
//! machine with the same libm (the SIMD planners pick different algorithms per CPU).

use crate::eq19::fade;
use crate::error::TrackError;
use crate::profile::{Profile, ProfileSample};
use crate::spectrum::{Component, Spectrum};
use railcosim_runtime::rng::Rng;
use rustfft::num_complex::Complex;
use rustfft::FftPlannerScalar;
use std::f64::consts::PI;

/// Default minimum number of spectral lines in the band (docs/vehicle-model.md §4.3: N ≥ 2 000-3 000).
pub const DEFAULT_N_FREQ: usize = 3000;
/// Default linear fade-in from x = 0 [m] (as for Eq. 19).
pub const DEFAULT_FADE_IN: f64 = 50.0;
/// Coarsest grid step [m].
pub const MAX_GRID_STEP: f64 = 1.0 / 16.0;
/// Largest grid (points per period) a band may need; 2^22 points are 200 MB of premixed
/// rails. Only a band whose lines alone need more is refused.
pub const MAX_GRID_POINTS: usize = 1 << 22;
/// Longest period a track's length asks for [m]: 8 192 m. A longer track repeats with the
/// band's period or this one, whichever is longer ([`RandomTrack::repeats`]): with the
/// shipped bands every 8 192 m, at 120 km/h every 4.1 min, at 300 km/h every 98 s. So the
/// grid depends on the band, not on the run's duration: 6.3 MB at 1/16 m (10.5 MB at
/// start-up with the FFT's buffers) for an 8-hour run as for a 2-minute one
/// (docs/vehicle-model.md §4.3). 8 192 m is 27 times the longest wavelength of the shipped
/// bands (FRA: 304.8 m) and holds over 8 000 lines of a band down to 1 m.
pub const LENGTH_PERIOD_MAX: f64 = 8192.0;

/// Which of the three processes a random track contains.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Components {
    /// Mean vertical profile z_v.
    pub vertical: bool,
    /// Half cross-level d.
    pub cross_level: bool,
    /// Alignment y_t.
    pub alignment: bool,
}

impl Default for Components {
    fn default() -> Self {
        Self::ALL
    }
}

impl Components {
    /// All three processes.
    pub const ALL: Components = Components {
        vertical: true,
        cross_level: true,
        alignment: true,
    };

    /// The set named in `list` (duplicates are harmless).
    pub fn from_list(list: &[Component]) -> Self {
        Self {
            vertical: list.contains(&Component::Vertical),
            cross_level: list.contains(&Component::CrossLevel),
            alignment: list.contains(&Component::Alignment),
        }
    }

    /// Whether `c` is included.
    pub fn contains(&self, c: Component) -> bool {
        match c {
            Component::Vertical => self.vertical,
            Component::CrossLevel => self.cross_level,
            Component::Alignment => self.alignment,
        }
    }

    fn names(&self) -> String {
        let v: Vec<&str> = Component::ALL
            .into_iter()
            .filter(|&c| self.contains(c))
            .map(Component::name)
            .collect();
        if v.is_empty() {
            "none".into()
        } else {
            v.join("+")
        }
    }
}

/// Everything that defines a random track. The track is a pure function of these fields.
#[derive(Debug, Clone, PartialEq)]
pub struct RandomTrackSpec {
    /// Spectrum (docs/vehicle-model.md §4.2).
    pub spectrum: Spectrum,
    /// Seed of the phases.
    pub seed: u64,
    /// Shortest wavelength of the band λ_min [m] (Ω2 = 2π/λ_min).
    pub wavelength_min: f64,
    /// Longest wavelength of the band λ_max [m] (Ω1 = 2π/λ_max).
    pub wavelength_max: f64,
    /// Minimum number of spectral lines in the band (more are used when the track is long).
    pub n_freq: usize,
    /// Processes included.
    pub components: Components,
    /// Factor on every amplitude [-].
    pub scale: f64,
    /// Linear fade-in from x = 0 [m]; 0 disables it.
    pub fade_in: f64,
    /// Track length that must not repeat [m] (the period is at least this).
    pub length: f64,
}

impl Default for RandomTrackSpec {
    /// German high interference, seed 0, 1-120 m, 10 km.
    fn default() -> Self {
        Self::new(Spectrum::GermanHigh, 0, 10_000.0)
    }
}

impl RandomTrackSpec {
    /// `spectrum` with its default band, all components, scale 1, 50 m fade-in, 3 000 lines.
    pub fn new(spectrum: Spectrum, seed: u64, length: f64) -> Self {
        let (wavelength_min, wavelength_max) = spectrum.default_band();
        Self {
            spectrum,
            seed,
            wavelength_min,
            wavelength_max,
            n_freq: DEFAULT_N_FREQ,
            components: Components::ALL,
            scale: 1.0,
            fade_in: DEFAULT_FADE_IN,
            length,
        }
    }
}

/// One spectral line of a process.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Line {
    omega: f64,
    amp: f64,
    phase: f64,
}

/// A synthesised random track (see the module docs).
///
/// ```
/// use railcosim_track::{Profile, RandomTrack, RandomTrackSpec, Spectrum};
/// let track = RandomTrack::new(&RandomTrackSpec::new(Spectrum::GermanHigh, 42, 2_000.0)).unwrap();
/// let (v, dt) = (33.3, 1e-3); // speed [m/s], step [s]
/// let mut peak: f64 = 0.0;
/// for k in 0..10_000 {
///     let s = track.sample(17.46 + v * k as f64 * dt); // leading wheelset
///     peak = peak.max(s.z_left.abs());
/// }
/// assert!(peak > 1e-3 && peak < 0.05, "peak {peak} m");
/// ```
#[derive(Debug, Clone)]
pub struct RandomTrack {
    spec: RandomTrackSpec,
    period: f64,
    dx: f64,
    inv_dx: f64,
    /// Grid points per period, M.
    n: usize,
    /// M + 1 rows (the last repeats the first): z_L, z_R, y, dz_L/dx, dz_R/dx, dy/dx.
    grid: Vec<[f64; 6]>,
    /// Lines of z_v, d, y_t (empty when the component is off).
    lines: [Vec<Line>; 3],
}

fn check(ok: bool, msg: impl FnOnce() -> String) -> Result<(), TrackError> {
    if ok {
        Ok(())
    } else {
        Err(TrackError::Config(msg()))
    }
}

/// ∫ f over [a, b] by Simpson with 4 panels.
fn simpson4(f: impl Fn(f64) -> f64, a: f64, b: f64) -> f64 {
    let h = (b - a) / 4.0;
    (f(a) + 4.0 * f(a + h) + 2.0 * f(a + 2.0 * h) + 4.0 * f(a + 3.0 * h) + f(b)) * h / 3.0
}

impl RandomTrack {
    /// Whether the requested length is longer than the period, so the rails repeat within
    /// the run (only past [`LENGTH_PERIOD_MAX`], or the band's own longer period).
    pub fn repeats(&self) -> bool {
        self.spec.length > self.period
    }

    /// Synthesises the track. Errors on a bad parameter or a band whose lines alone need a
    /// grid above [`MAX_GRID_POINTS`]. A track longer than [`LENGTH_PERIOD_MAX`] (8 192 m)
    /// repeats with the period ([`RandomTrack::repeats`]), so memory does not grow with the
    /// run's length past it.
    /// Takes about 0.1 s for 20 km.
    pub fn new(spec: &RandomTrackSpec) -> Result<Self, TrackError> {
        let s = spec;
        check(
            s.wavelength_min.is_finite() && s.wavelength_min > 0.0,
            || format!("wavelength_min must be > 0 m, got {}", s.wavelength_min),
        )?;
        check(
            s.wavelength_max.is_finite() && s.wavelength_max > s.wavelength_min,
            || {
                format!(
                    "wavelength_max must be finite and > wavelength_min = {} m, got {}",
                    s.wavelength_min, s.wavelength_max
                )
            },
        )?;
        check(s.n_freq >= 1, || "n_freq must be >= 1".into())?;
        check(s.scale.is_finite() && s.scale >= 0.0, || {
            format!("scale must be >= 0, got {}", s.scale)
        })?;
        check(s.fade_in.is_finite() && s.fade_in >= 0.0, || {
            format!("fade_in must be >= 0 m, got {}", s.fade_in)
        })?;
        check(s.length.is_finite() && s.length > 0.0, || {
            format!("track length must be > 0 m, got {}", s.length)
        })?;

        let (om1, om2) = (2.0 * PI / s.wavelength_max, 2.0 * PI / s.wavelength_min);
        let p_band = (2.0 * s.wavelength_max)
            .max(s.n_freq as f64 * 2.0 * PI / (om2 - om1))
            .max(1.0);
        let pow2 = |p: f64| 2f64.powi(p.log2().ceil() as i32);
        let mut dx = MAX_GRID_STEP;
        while dx > s.wavelength_min / 16.0 {
            dx *= 0.5;
        }
        // The band alone must fit in the largest grid; the track's length lengthens the period
        // up to LENGTH_PERIOD_MAX only (powers of two, as dx and MAX_GRID_POINTS are).
        let points = pow2(p_band) / dx;
        // `points` may be infinite; NaN is excluded by the checks above.
        if points > MAX_GRID_POINTS as f64 {
            return Err(TrackError::TooLong {
                length: s.length,
                period: pow2(p_band),
                dx,
                points: if points.is_finite() {
                    points as usize
                } else {
                    usize::MAX
                },
                limit: MAX_GRID_POINTS,
            });
        }
        let period = pow2(s.length.min(LENGTH_PERIOD_MAX).max(p_band));
        // Exact: period and dx are powers of two.
        let n = (period / dx) as usize;
        let d_omega = 2.0 * PI / period;

        let mut grid = vec![[0.0f64; 6]; n + 1];
        let mut lines: [Vec<Line>; 3] = Default::default();
        let mut buf = vec![Complex::new(0.0, 0.0); n];
        let fft = FftPlannerScalar::new().plan_fft_inverse(n);
        let mut scratch = vec![Complex::new(0.0, 0.0); fft.get_inplace_scratch_len()];
        // Bins whose cells [k - 1/2, k + 1/2] dΩ meet the band. om1 >= 2 dΩ (period >= 2 λ_max)
        // and om2 <= π/(8 dx) (dx <= λ_min/16), so 1 <= k_lo and k_hi < n/2.
        let k_lo = (om1 / d_omega + 0.5).floor() as usize;
        let k_hi = (om2 / d_omega + 0.5).floor() as usize;

        for (ci, comp) in Component::ALL.into_iter().enumerate() {
            if !s.components.contains(comp) {
                continue;
            }
            let mut rng = Rng::derive(s.seed, &format!("track/{}", comp.name()));
            let mut ls = Vec::with_capacity(k_hi + 1 - k_lo);
            buf.iter_mut().for_each(|c| *c = Complex::new(0.0, 0.0));
            for k in k_lo..=k_hi {
                let phase = 2.0 * PI * rng.uniform();
                let lo = ((k as f64 - 0.5) * d_omega).max(om1);
                let hi = ((k as f64 + 0.5) * d_omega).min(om2);
                if hi <= lo {
                    continue;
                }
                let power = simpson4(|w| s.spectrum.psd(comp, w), lo, hi);
                let amp = (2.0 * power).sqrt();
                let omega = k as f64 * d_omega;
                ls.push(Line { omega, amp, phase });
                let (sn, cs) = phase.sin_cos();
                let xk = Complex::new(0.5 * amp * cs, 0.5 * amp * sn);
                buf[k] = xk * (1.0 - omega);
                buf[n - k] = xk.conj() * (1.0 + omega);
            }
            fft.process_with_scratch(&mut buf, &mut scratch);
            // Rail mix: z_L = z_v + d, z_R = z_v - d, y = y_t.
            let (wl, wr, wy) = match comp {
                Component::Vertical => (1.0, 1.0, 0.0),
                Component::CrossLevel => (1.0, -1.0, 0.0),
                Component::Alignment => (0.0, 0.0, 1.0),
            };
            let (wl, wr, wy) = (wl * s.scale, wr * s.scale, wy * s.scale);
            for (row, c) in grid.iter_mut().zip(&buf) {
                row[0] += wl * c.re;
                row[1] += wr * c.re;
                row[2] += wy * c.re;
                row[3] += wl * c.im;
                row[4] += wr * c.im;
                row[5] += wy * c.im;
            }
            lines[ci] = ls;
        }
        grid[n] = grid[0];
        Ok(Self {
            spec: s.clone(),
            period,
            dx,
            inv_dx: 1.0 / dx,
            n,
            grid,
            lines,
        })
    }

    /// The defining parameters.
    pub fn spec(&self) -> &RandomTrackSpec {
        &self.spec
    }

    /// Period P [m]; the track repeats beyond it.
    pub fn period(&self) -> f64 {
        self.period
    }

    /// Grid step dx [m].
    pub fn grid_step(&self) -> f64 {
        self.dx
    }

    /// Number of spectral lines of `c` (0 when the component is off).
    pub fn lines(&self, c: Component) -> usize {
        self.lines[c as usize].len()
    }

    /// RMS of process `c` as synthesised, before `scale` [m]: sqrt(Σ A_k²/2), equal to the
    /// square root of the PSD integral over the band (0 when the component is off). This is
    /// also the exact mean square over one period.
    pub fn band_rms(&self, c: Component) -> f64 {
        self.lines[c as usize]
            .iter()
            .map(|l| 0.5 * l.amp * l.amp)
            .sum::<f64>()
            .sqrt()
    }

    /// The harmonic sum evaluated directly at `x` (fade-in and scale included): the
    /// reference [`Profile::sample`] interpolates. Slow (one cosine per line); for tests
    /// and validation only.
    pub fn sample_exact(&self, x: f64) -> ProfileSample {
        let mut q = [[0.0; 2]; 3];
        for (qi, ls) in q.iter_mut().zip(&self.lines) {
            for l in ls {
                let (sn, cs) = (l.omega * x + l.phase).sin_cos();
                qi[0] += l.amp * cs;
                qi[1] -= l.amp * l.omega * sn;
            }
        }
        let k = self.spec.scale;
        let [v, d, y] = q;
        let (w, dw) = fade(x, self.spec.fade_in);
        ProfileSample {
            z_left: k * (v[0] + d[0]),
            z_right: k * (v[0] - d[0]),
            y_align: k * y[0],
            dz_left: k * (v[1] + d[1]),
            dz_right: k * (v[1] - d[1]),
            dy_align: k * y[1],
        }
        .faded(w, dw)
    }
}

impl Profile for RandomTrack {
    fn sample(&self, x: f64) -> ProfileSample {
        let (w, dw) = fade(x, self.spec.fade_in);
        // Grid coordinate and its floor without libm: dx and P are powers of two, so the
        // scaling is exact and `& (M - 1)` is the Euclidean remainder modulo M (negative x
        // included). `as` saturates (NaN -> 0, giving a NaN sample); the clamp keeps |x| beyond
        // 2^53 dx (5.6e14 m) in bounds.
        let u = x * self.inv_dx;
        let mut k = u as i64;
        if k as f64 > u {
            k -= 1;
        }
        let t = (u - k as f64).clamp(0.0, 1.0);
        let i = (k as u64 & (self.n as u64 - 1)) as usize;
        let (a, b) = (&self.grid[i], &self.grid[i + 1]);
        let (t2, dx) = (t * t, self.dx);
        let t3 = t2 * t;
        // Cubic Hermite basis and its t-derivatives.
        let (h00, h10, h01, h11) = (
            2.0 * t3 - 3.0 * t2 + 1.0,
            t3 - 2.0 * t2 + t,
            3.0 * t2 - 2.0 * t3,
            t3 - t2,
        );
        let (g0, g10, g11) = (6.0 * (t2 - t), 3.0 * t2 - 4.0 * t + 1.0, 3.0 * t2 - 2.0 * t);
        let val = |c: usize| h00 * a[c] + h01 * b[c] + dx * (h10 * a[c + 3] + h11 * b[c + 3]);
        let der = |c: usize| g0 * (a[c] - b[c]) * self.inv_dx + g10 * a[c + 3] + g11 * b[c + 3];
        ProfileSample {
            z_left: val(0),
            z_right: val(1),
            y_align: val(2),
            dz_left: der(0),
            dz_right: der(1),
            dy_align: der(2),
        }
        .faded(w, dw)
    }

    fn describe(&self) -> String {
        let s = &self.spec;
        let lines = Component::ALL
            .map(|c| self.lines(c))
            .into_iter()
            .max()
            .unwrap_or(0);
        format!(
            "random track: spectrum = {}, seed = {}, band = {}-{} m, components = {}, \
             scale = {}, fade-in = {} m, {} lines on a {} m period ({}), dx = {} m; \
             band rms (before scale) vertical = {:.3} mm, half cross-level = {:.3} mm, \
             alignment = {:.3} mm",
            s.spectrum,
            s.seed,
            s.wavelength_min,
            s.wavelength_max,
            s.components.names(),
            s.scale,
            s.fade_in,
            lines,
            self.period,
            if self.repeats() {
                "the run's track is longer and repeats with it"
            } else {
                "wraps"
            },
            self.dx,
            1e3 * self.band_rms(Component::Vertical),
            1e3 * self.band_rms(Component::CrossLevel),
            1e3 * self.band_rms(Component::Alignment),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small(seed: u64) -> RandomTrack {
        let mut s = RandomTrackSpec::new(Spectrum::Fra5, seed, 1_500.0);
        s.fade_in = 0.0;
        RandomTrack::new(&s).unwrap()
    }

    #[test]
    fn period_grid_and_lines() {
        let t = small(1);
        // FRA band 1.524-304.8 m with 3 000 lines needs >= 4 595 m: 8 192 m.
        assert_eq!(t.period(), 8192.0);
        assert_eq!(t.grid_step(), 1.0 / 16.0);
        assert!(t.lines(Component::Vertical) >= DEFAULT_N_FREQ);
        // A longer track stops lengthening the period at LENGTH_PERIOD_MAX.
        let long =
            RandomTrack::new(&RandomTrackSpec::new(Spectrum::GermanHigh, 1, 20_000.0)).unwrap();
        assert_eq!(long.period(), LENGTH_PERIOD_MAX);
        assert!(long.repeats() && !t.repeats());
        // A band that needs more than LENGTH_PERIOD_MAX gets its own period, whatever the length.
        let mut dense = RandomTrackSpec::new(Spectrum::Fra5, 1, 100.0);
        dense.n_freq = 6000;
        assert_eq!(RandomTrack::new(&dense).unwrap().period(), 16384.0);
        let mut fine = RandomTrackSpec::new(Spectrum::GermanHigh, 1, 100.0);
        fine.wavelength_min = 0.5;
        assert_eq!(RandomTrack::new(&fine).unwrap().grid_step(), 1.0 / 32.0);
    }

    #[test]
    fn grid_nodes_are_the_exact_sum() {
        let t = small(2);
        let rms = t.band_rms(Component::Vertical);
        for i in [0usize, 1, 777, 50_000, 131_071] {
            let x = i as f64 * t.grid_step();
            let (a, b) = (t.sample(x), t.sample_exact(x));
            for (u, v) in [
                (a.z_left, b.z_left),
                (a.z_right, b.z_right),
                (a.y_align, b.y_align),
            ] {
                assert!((u - v).abs() < 1e-12 * rms / 1e-3, "x {x}: {u} vs {v}");
            }
            for (u, v) in [(a.dz_left, b.dz_left), (a.dy_align, b.dy_align)] {
                assert!((u - v).abs() < 1e-11, "x {x}: slope {u} vs {v}");
            }
        }
    }

    #[test]
    fn slope_is_the_derivative_of_the_values() {
        let mut s = RandomTrackSpec::new(Spectrum::GermanHigh, 4, 2_000.0);
        s.fade_in = 50.0;
        let t = RandomTrack::new(&s).unwrap();
        let h = 1e-6;
        for &x in &[0.013, 20.0, 49.99, 50.3, 333.33, 1999.97] {
            let (p, m, c) = (t.sample(x + h), t.sample(x - h), t.sample(x));
            for (fd, d) in [
                ((p.z_left - m.z_left) / (2.0 * h), c.dz_left),
                ((p.z_right - m.z_right) / (2.0 * h), c.dz_right),
                ((p.y_align - m.y_align) / (2.0 * h), c.dy_align),
            ] {
                assert!((fd - d).abs() < 1e-7, "x {x}: fd {fd} vs {d}");
            }
        }
    }

    #[test]
    fn wraps_with_the_period_and_fades_in() {
        let t = small(3);
        let p = t.period();
        for &x in &[0.3, 123.456, 4000.0] {
            let (a, b) = (t.sample(x), t.sample(x + p));
            assert!((a.z_left - b.z_left).abs() < 1e-12);
            assert!((a.dy_align - b.dy_align).abs() < 1e-9);
            let (c, d) = (t.sample(-x), t.sample(p - x));
            assert!((c.z_right - d.z_right).abs() < 1e-12, "x = -{x}");
            assert!((c.dz_left - d.dz_left).abs() < 1e-9, "x = -{x}");
        }
        assert!(t.sample(1e300).z_left.is_finite());
        let faded = RandomTrack::new(&RandomTrackSpec::new(Spectrum::Fra5, 3, 1_500.0)).unwrap();
        assert_eq!(faded.sample(-1.0), ProfileSample::default());
        assert_eq!(faded.sample(0.0).z_left, 0.0);
        let (a, b) = (faded.sample(20.0), t.sample(20.0));
        assert!((a.z_left - 0.4 * b.z_left).abs() < 1e-15);
        assert_eq!(faded.sample(60.0), t.sample(60.0));
        assert!(faded.sample(f64::NAN).z_left.is_nan());
    }

    #[test]
    fn scale_and_components() {
        let mut s = RandomTrackSpec::new(Spectrum::GermanLow, 8, 1_000.0);
        s.fade_in = 0.0;
        let base = RandomTrack::new(&s).unwrap();
        s.scale = 2.5;
        let scaled = RandomTrack::new(&s).unwrap();
        let (a, b) = (base.sample(77.7), scaled.sample(77.7));
        assert!((2.5 * a.z_right - b.z_right).abs() < 1e-15);
        s.components = Components::from_list(&[Component::CrossLevel]);
        let d = RandomTrack::new(&s).unwrap().sample(77.7);
        assert!((d.z_left + d.z_right).abs() < 1e-18 && d.z_left != 0.0);
        assert_eq!(d.y_align, 0.0);
        assert!(RandomTrack::new(&s)
            .unwrap()
            .describe()
            .contains("cross-level"));
    }

    #[test]
    fn bad_parameters_are_errors() {
        let ok = RandomTrackSpec::default();
        let cases: [(&str, RandomTrackSpec); 7] = [
            (
                "wavelength_min",
                RandomTrackSpec {
                    wavelength_min: 0.0,
                    ..ok.clone()
                },
            ),
            (
                "wavelength_max",
                RandomTrackSpec {
                    wavelength_max: 0.5,
                    ..ok.clone()
                },
            ),
            (
                "wavelength_max",
                RandomTrackSpec {
                    wavelength_max: f64::INFINITY,
                    ..ok.clone()
                },
            ),
            (
                "n_freq",
                RandomTrackSpec {
                    n_freq: 0,
                    ..ok.clone()
                },
            ),
            (
                "scale",
                RandomTrackSpec {
                    scale: -1.0,
                    ..ok.clone()
                },
            ),
            (
                "fade_in",
                RandomTrackSpec {
                    fade_in: f64::NAN,
                    ..ok.clone()
                },
            ),
            (
                "length",
                RandomTrackSpec {
                    length: 0.0,
                    ..ok.clone()
                },
            ),
        ];
        for (what, s) in cases {
            let e = RandomTrack::new(&s).unwrap_err().to_string();
            assert!(e.contains(what), "{what}: {e}");
        }
        // A band whose lines alone need more than the largest grid (dx = 2^-18 m for
        // lambda_min = 0.1 mm: 16 m of grid, less than 2 lambda_max).
        let fine = RandomTrackSpec {
            wavelength_min: 1e-4,
            ..ok.clone()
        };
        let e = RandomTrack::new(&fine).unwrap_err();
        assert!(matches!(e, TrackError::TooLong { .. }), "{e}");
        assert!(e.to_string().contains("limit"), "{e}");
    }

    #[test]
    fn a_track_longer_than_the_largest_grid_repeats_with_it() {
        let ok = RandomTrackSpec::default();
        // 960 km (8 h at 120 km/h): the period stops at LENGTH_PERIOD_MAX = 8 192 m.
        let long = RandomTrack::new(&RandomTrackSpec {
            length: 960_117.0,
            ..ok.clone()
        })
        .unwrap();
        assert!(long.repeats());
        assert_eq!(long.period, LENGTH_PERIOD_MAX);
        assert_eq!(
            long.grid.len(),
            (LENGTH_PERIOD_MAX / MAX_GRID_STEP) as usize + 1
        );
        assert!(long.describe().contains("repeats"), "{}", long.describe());
        for x in [1_000.0, 5_432.5, 200_000.25] {
            let (a, b) = (long.sample(x), long.sample(x + long.period));
            assert_eq!(a, b, "x = {x}: the rails repeat after one period");
        }
        // Just inside the cap nothing changes: the same rails as before the cap existed.
        let inside = RandomTrack::new(&RandomTrackSpec {
            length: 8_000.0,
            ..ok
        })
        .unwrap();
        assert!(!inside.repeats());
        assert_eq!(inside.period, long.period);
        assert_eq!(inside.sample(5_432.5), long.sample(5_432.5));
    }
}
