//! exp, expm1, tanh and sin for the vehicle's force laws, inlined and branch-free.
//!
//! Why not `f64::exp` and friends: the plant evaluates 26 nonlinear laws per derivative,
//! 104 per tick, and the calls into the platform libm (through the PLT, with their own
//! argument classification) held about a third of the plant's samples in a profile of
//! the in-process run (docs/vehicle-model.md §7.6).
//! These kernels are plain polynomials after one range reduction, so the compiler inlines
//! them next to the element arithmetic and overlaps them; their arguments are bounded by
//! construction (spring deflections of centimetres, damper arguments clamped to
//! [-pi/2, pi/2]). No crate on stable Rust offers this: `libm` is a port of musl with the
//! same argument handling as the platform's, `sleef` needs nightly `portable_simd`.
//!
//! Accuracy (checked in the tests below against the platform libm on dense grids): exp and
//! expm1 within 2 ulp on [-700, 700], tanh within 2 ulp of its value plus 2e-16 absolute,
//! sin within 2 ulp on [-pi/2, pi/2]. Every operation is a plain IEEE add, multiply or
//! bit move, so the results are the same on every x86-64 and aarch64 machine.

use std::f64::consts::LOG2_E;

/// ln 2 split for Cody-Waite reduction: `LN2_HI` (0.693147180369...) has 32 significant
/// bits, so `n LN2_HI` is exact for |n| < 2^20; `LN2_LO` (1.9082149e-10) is the rest
/// (fdlibm's `ln2HI`/`ln2LO`, given by their bits).
const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);
/// 1.5 * 2^52: adding and subtracting it rounds to the nearest integer (ties to even).
const ROUNDER: f64 = 6_755_399_441_055_744.0;
/// Arguments are clamped to this range: 2^n stays a normal number.
const EXP_LIMIT: f64 = 700.0;

/// expm1 on |r| <= ln2/2 by its Taylor series to r^13/13! (remainder below 5e-18 r),
/// evaluated by Estrin's scheme: the pairs, quadruples and octets of terms are independent,
/// so the dependency chain is 5 multiply-adds deep instead of Horner's 13 (the exp kernels
/// held most of the plant's samples when they were one serial chain per call).
#[inline(always)]
fn expm1_reduced(r: f64) -> f64 {
    /// 1/(k+1)! for k = 0..12: the coefficient of r^k in expm1(r)/r.
    const C: [f64; 13] = [
        1.0,                   // 1/1!
        0.5,                   // 1/2!
        1.0 / 6.0,             // 1/3!
        1.0 / 24.0,            // 1/4!
        1.0 / 120.0,           // 1/5!
        1.0 / 720.0,           // 1/6!
        1.0 / 5_040.0,         // 1/7!
        1.0 / 40_320.0,        // 1/8!
        1.0 / 362_880.0,       // 1/9!
        1.0 / 3_628_800.0,     // 1/10!
        1.0 / 39_916_800.0,    // 1/11!
        1.0 / 479_001_600.0,   // 1/12!
        1.0 / 6_227_020_800.0, // 1/13!
    ];
    let r2 = r * r;
    let r4 = r2 * r2;
    let r8 = r4 * r4;
    let pair = |k: usize| C[k] + C[k + 1] * r;
    let low = (pair(0) + pair(2) * r2) + (pair(4) + pair(6) * r2) * r4;
    let high = (pair(8) + pair(10) * r2) + C[12] * r4;
    (low + high * r8) * r
}

/// (2^n, expm1(r)) with x = n ln2 + r, |r| <= ln2/2, for x clamped to +-700.
#[inline(always)]
fn reduce(x: f64) -> (f64, f64) {
    let x = x.clamp(-EXP_LIMIT, EXP_LIMIT);
    let t = x * LOG2_E + ROUNDER;
    let n = t - ROUNDER;
    let r = (x - n * LN2_HI) - n * LN2_LO;
    // The low bits of t hold n (|n| < 2^51) as an integer.
    let ni = (t.to_bits() as i64).wrapping_sub(ROUNDER.to_bits() as i64);
    let scale = f64::from_bits(((ni + 1023) as u64) << 52);
    (scale, expm1_reduced(r))
}

/// e^x [-], for |x| <= 700 (clamped beyond).
#[inline(always)]
pub fn exp(x: f64) -> f64 {
    let (s, p) = reduce(x);
    s + s * p
}

/// e^x - 1 [-] without cancellation near 0, for |x| <= 700 (clamped beyond).
#[inline(always)]
pub fn expm1(x: f64) -> f64 {
    let (s, p) = reduce(x);
    s * p + (s - 1.0)
}

/// tanh x [-]: expm1(2|x|) / (expm1(2|x|) + 2) with the sign of x; |x| is clamped to 20,
/// where tanh already rounds to 1.
#[inline(always)]
pub fn tanh(x: f64) -> f64 {
    let e = expm1(2.0 * x.abs().min(20.0));
    (e / (e + 2.0)).copysign(x)
}

/// sin x [-] for |x| <= pi/2 (the clamped argument of the sine damper laws), by its Taylor
/// series to x^21/21! (remainder below 1.3e-18 at pi/2), in z = x^2 by Estrin's scheme
/// (see [`expm1_reduced`]).
#[inline(always)]
pub fn sin_half_pi(x: f64) -> f64 {
    /// (-1)^(k+1)/(2k+3)! for k = 0..9: the coefficient of z^k in (sin x - x)/(x z).
    const C: [f64; 10] = [
        -1.0 / 6.0,                         // -1/3!
        1.0 / 120.0,                        // 1/5!
        -1.0 / 5_040.0,                     // -1/7!
        1.0 / 362_880.0,                    // 1/9!
        -1.0 / 39_916_800.0,                // -1/11!
        1.0 / 6_227_020_800.0,              // 1/13!
        -1.0 / 1_307_674_368_000.0,         // -1/15!
        1.0 / 355_687_428_096_000.0,        // 1/17!
        -1.0 / 121_645_100_408_832_000.0,   // -1/19!
        1.0 / 51_090_942_171_709_440_000.0, // 1/21!
    ];
    let z = x * x;
    let z2 = z * z;
    let z4 = z2 * z2;
    let z8 = z4 * z4;
    let pair = |k: usize| C[k] + C[k + 1] * z;
    let p = (pair(0) + pair(2) * z2) + (pair(4) + pair(6) * z2) * z4 + pair(8) * z8;
    x + x * (z * p)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    /// Error of `got` against `want` in units of the last place of `want`.
    fn ulps(got: f64, want: f64) -> f64 {
        let ulp = f64::EPSILON * want.abs().max(f64::MIN_POSITIVE);
        (got - want).abs() / ulp
    }

    fn grid(lo: f64, hi: f64, n: usize) -> impl Iterator<Item = f64> {
        (0..=n).map(move |k| lo + (hi - lo) * k as f64 / n as f64)
    }

    #[test]
    fn exp_and_expm1_within_two_ulp() {
        for x in grid(-700.0, 700.0, 200_001).chain(grid(-1e-3, 1e-3, 20_001)) {
            assert!(
                ulps(exp(x), x.exp()) <= 2.0,
                "exp({x}) = {} vs {}",
                exp(x),
                x.exp()
            );
            assert!(
                ulps(expm1(x), x.exp_m1()) <= 2.0,
                "expm1({x}) = {} vs {}",
                expm1(x),
                x.exp_m1()
            );
        }
        assert_eq!(exp(0.0), 1.0);
        assert_eq!(expm1(0.0), 0.0);
        assert_eq!(exp(-1e6), exp(-EXP_LIMIT));
    }

    #[test]
    fn tanh_within_two_ulp() {
        for x in grid(-25.0, 25.0, 200_001).chain(grid(-1e-3, 1e-3, 20_001)) {
            let (got, want) = (tanh(x), x.tanh());
            assert!(
                (got - want).abs() <= 2.0 * f64::EPSILON * want.abs() + 2e-16,
                "tanh({x}) = {got} vs {want}"
            );
        }
        assert_eq!(tanh(0.0), 0.0);
        assert_eq!(tanh(30.0), 1.0);
        assert_eq!(tanh(-30.0), -1.0);
    }

    #[test]
    fn sin_within_two_ulp_on_the_clamped_range() {
        for x in grid(-FRAC_PI_2, FRAC_PI_2, 200_001).chain(grid(-1e-3, 1e-3, 20_001)) {
            assert!(
                ulps(sin_half_pi(x), x.sin()) <= 2.0,
                "sin({x}) = {} vs {}",
                sin_half_pi(x),
                x.sin()
            );
        }
        assert_eq!(sin_half_pi(0.0), 0.0);
    }
}
