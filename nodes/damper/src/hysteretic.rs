//! Exact evolution of the Bouc-Wen variable z along the hysteretic displacement ξ.
//!
//! With r = ẋ − ẏ and ξ = ∫ r dt, the z-equation is ż = r G(z, sgn r) with
//! G(z, s) = A − |z|^n (β + γ s sgn z): an autonomous scalar ODE in ξ,
//! dz/dξ = G(z, sgn dξ). This is where the stiffness lives (|∂ż/∂z| ≈ 10^4 s^-1 at
//! 0.24 m/s), and for n = 1 and n = 2 it has closed-form solutions, so z can be advanced
//! over any increment of ξ exactly (as long as ξ is monotonic over it):
//!
//! * loading (z moving away from zero, `s z ≥ 0`): z saturates at
//!   z_s = (A/(β+γ))^(1/n); n = 2: z = z_s tanh(atanh(z0/z_s) + √(A(β+γ)) Δξ);
//!   n = 1: |z| = z_s + (|z0| − z_s) e^(−(β+γ)|Δξ|).
//! * unloading (z moving towards zero): dz/dξ = A − (β−γ)|z|^n, which is linear for β = γ
//!   (Spencer's table), tanh-like for β > γ and tan-like for β < γ (n = 2), exponential
//!   for n = 1; after z crosses zero the rest of Δξ is loading.
//!
//! Other exponents have no closed form; use the RK4 scheme for them.

use crate::spencer::SpencerParams;

/// Unloading law dq/dσ = −(A − c_u q^n) for q = |z| moving to zero.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Unload {
    /// c_u = 0: q decreases by A σ.
    Linear,
    /// n = 2, c_u > 0: q = z_u tanh(atanh(q0/z_u) − k σ).
    Tanh { zu: f64, k: f64 },
    /// n = 2, c_u < 0: q = z_u tan(atan(q0/z_u) − k σ).
    Tan { zu: f64, k: f64 },
    /// n = 1, c_u ≠ 0: q = A/c_u + (q0 − A/c_u) e^(c_u σ).
    Exp { cu: f64 },
}

/// The exact z(ξ) map for n = 1 or n = 2.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HystereticMap {
    a: f64,
    /// 1/A.
    inv_a: f64,
    /// β + γ.
    cl: f64,
    /// β − γ.
    cu: f64,
    square: bool,
    /// Loading saturation z_s [m].
    zs: f64,
    /// Loading rate: √(A(β+γ)) [1/m] for n = 2, β + γ for n = 1.
    kl: f64,
    unload: Unload,
}

impl HystereticMap {
    /// The map for `p`, or `None` when n is neither 1 nor 2 (or β + γ ≤ 0).
    pub fn new(p: &SpencerParams) -> Option<Self> {
        let (a, cl, cu) = (p.a, p.beta + p.gamma, p.beta - p.gamma);
        if !(a > 0.0 && cl > 0.0) {
            return None;
        }
        if p.n == 2.0 {
            let unload = if cu == 0.0 {
                Unload::Linear
            } else if cu > 0.0 {
                Unload::Tanh {
                    zu: (a / cu).sqrt(),
                    k: (a * cu).sqrt(),
                }
            } else {
                Unload::Tan {
                    zu: (a / -cu).sqrt(),
                    k: (a * -cu).sqrt(),
                }
            };
            Some(Self {
                a,
                inv_a: 1.0 / a,
                cl,
                cu,
                square: true,
                zs: (a / cl).sqrt(),
                kl: (a * cl).sqrt(),
                unload,
            })
        } else if p.n == 1.0 {
            let unload = if cu == 0.0 {
                Unload::Linear
            } else {
                Unload::Exp { cu }
            };
            Some(Self {
                a,
                inv_a: 1.0 / a,
                cl,
                cu,
                square: false,
                zs: a / cl,
                kl: cl,
                unload,
            })
        } else {
            None
        }
    }

    /// Saturation |z|max [m].
    pub fn z_saturation(&self) -> f64 {
        self.zs
    }

    /// dz/dξ [-] at `z` [m] for motion in the direction of `dir` (its sign).
    #[inline]
    pub fn slope(&self, z: f64, dir: f64) -> f64 {
        let c = if z * dir >= 0.0 { self.cl } else { self.cu };
        let zn = if self.square { z * z } else { z.abs() };
        (self.a - c * zn).max(0.0)
    }

    /// Whether z is saturated for motion in the direction of `dir`: moving away from zero
    /// with dz/dξ below `tol` A.
    #[inline]
    pub fn saturated(&self, z: f64, dir: f64, tol: f64) -> bool {
        z * dir > 0.0 && self.slope(z, dir) < tol * self.a
    }

    /// z after the hysteretic displacement `d` = Δξ [m] from `z` [m].
    #[inline]
    pub fn advance(&self, z: f64, d: f64) -> f64 {
        if d == 0.0 {
            return z;
        }
        let s = if d > 0.0 { 1.0 } else { -1.0 };
        let mut sigma = d.abs();
        let mut p = s * z;
        if p < 0.0 {
            let q = -p;
            match self.unload {
                Unload::Linear => {
                    let left = q - self.a * sigma;
                    if left > 0.0 {
                        return -s * left;
                    }
                    sigma -= q * self.inv_a;
                }
                Unload::Tanh { zu, k } => {
                    let w = (q / zu).min(1.0);
                    let t = (k * sigma).tanh();
                    if t < w {
                        return -s * zu * (w - t) / (1.0 - w * t);
                    }
                    sigma -= w.atanh() / k;
                }
                Unload::Tan { zu, k } => {
                    let w = q / zu;
                    let ang = w.atan();
                    if k * sigma < ang {
                        let t = (k * sigma).tan();
                        return -s * zu * (w - t) / (1.0 + w * t);
                    }
                    sigma -= ang / k;
                }
                Unload::Exp { cu } => {
                    let sigma0 = -(-cu * q * self.inv_a).ln_1p() / cu;
                    if sigma < sigma0 {
                        let qa = self.a / cu;
                        return -s * (qa + (q - qa) * (cu * sigma).exp());
                    }
                    sigma -= sigma0;
                }
            }
            p = 0.0;
        }
        let w = (p / self.zs).min(1.0);
        let p_new = if self.square {
            // tanh(atanh(w) + kσ) with e = exp(−2kσ): ((1+w) − e(1−w)) / ((1+w) + e(1−w)).
            let e = (-2.0 * self.kl * sigma.max(0.0)).exp();
            self.zs * ((1.0 + w) - e * (1.0 - w)) / ((1.0 + w) + e * (1.0 - w))
        } else {
            self.zs + (p - self.zs) * (-self.kl * sigma.max(0.0)).exp()
        };
        s * p_new
    }

    /// β − γ (the unloading coefficient).
    pub fn unloading_coefficient(&self) -> f64 {
        self.cu
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// z(ξ) by RK4 in ξ with tiny steps.
    fn reference(p: &SpencerParams, z0: f64, d: f64) -> f64 {
        let n = 50_000;
        let h = d / n as f64;
        let s = d.signum();
        let g = |z: f64| p.a - z.abs().powf(p.n) * (p.beta + p.gamma * s * z.signum());
        let mut z = z0;
        for _ in 0..n {
            let k1 = g(z);
            let k2 = g(z + 0.5 * h * k1);
            let k3 = g(z + 0.5 * h * k2);
            let k4 = g(z + h * k3);
            z += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        }
        z
    }

    #[test]
    fn matches_fine_integration_for_every_branch() {
        let base = SpencerParams::default();
        let cases = [
            base,
            SpencerParams {
                beta: 5.0e6,
                gamma: 2.0e6,
                ..base
            },
            SpencerParams {
                beta: 1.0e6,
                gamma: 4.0e6,
                ..base
            },
            SpencerParams {
                n: 1.0,
                beta: 300.0,
                gamma: 300.0,
                a: 1.2,
                ..base
            },
            SpencerParams {
                n: 1.0,
                beta: 500.0,
                gamma: 100.0,
                a: 1.2,
                ..base
            },
            SpencerParams {
                n: 1.0,
                beta: 100.0,
                gamma: 500.0,
                a: 1.2,
                ..base
            },
        ];
        for p in cases {
            let m = HystereticMap::new(&p).unwrap();
            let zs = m.z_saturation();
            assert!((zs - p.z_max()).abs() < 1e-12 * zs.max(1.0));
            let xi = zs / p.a; // ξ needed to load from 0 to about z_s
            for &z0 in &[0.0, 0.3 * zs, -0.7 * zs, 0.999 * zs, -zs] {
                for &d in &[
                    0.05 * xi,
                    0.5 * xi,
                    -0.5 * xi,
                    2.0 * xi,
                    -4.0 * xi,
                    30.0 * xi,
                ] {
                    let (got, want) = (m.advance(z0, d), reference(&p, z0, d));
                    assert!(
                        (got - want).abs() < 1e-9 * zs,
                        "{p:?} z0 {z0} d {d}: {got} vs {want}"
                    );
                    assert!(got.abs() <= zs * (1.0 + 1e-12));
                }
            }
            assert_eq!(m.advance(0.3 * zs, 0.0), 0.3 * zs);
        }
        let none = SpencerParams { n: 1.5, ..base };
        assert!(HystereticMap::new(&none).is_none());
    }

    #[test]
    fn slope_is_the_z_equation() {
        let p = SpencerParams::default();
        let m = HystereticMap::new(&p).unwrap();
        let z = 0.4 * p.z_max();
        assert!((m.slope(z, 1.0) - (p.a - 2.0 * p.beta * z * z)).abs() < 1e-9);
        assert_eq!(m.slope(z, -1.0), p.a);
        assert_eq!(m.slope(p.z_max() * 1.01, 1.0), 0.0);
    }
}
