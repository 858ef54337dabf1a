//! Spencer's modified Bouc-Wen MR damper model (Spencer, Dyke, Sain & Carlson, "Phenomenological
//! model for magnetorheological dampers", J. Eng. Mech. 123(3):230-238, 1997), which is
//! the target paper's Eq. 21-25 (docs/damper-and-control.md §1.1, docs/vehicle-model.md §3.7).
//!
//! ```text
//! ż = −γ |ẋ−ẏ| z |z|^(n−1) − β (ẋ−ẏ) |z|^n + A (ẋ−ẏ)
//! ẏ = [α z + c0 ẋ + k0 (x − y)] / (c0 + c1)
//! F = α z + c0 (ẋ − ẏ) + k0 (x − y) + k1 (x − x0)  =  c1 ẏ + k1 (x − x0)
//! α = αa + αb u,  c0 = c0a + c0b u,  c1 = c1a + c1b u,  u̇ = −η (u − v)
//! ```
//!
//! x is the piston displacement (extension positive) [m], v the command voltage [V], u the
//! filtered voltage [V], F the force, tension (extension-resisting) positive [N].
//!
//! **Scaling (docs/damper-and-control.md §1.3, exact).** [`SpencerParams::scaled`] multiplies c0a, c0b, c1a, c1b,
//! k0, k1, αa, αb by S and keeps γ, β, A, n, η, x0: ẏ, y and z are unchanged and F scales
//! exactly by S.
//!
//! **Static preload (`mr_static_preload`).** The accumulator term k1 (x − x0) gives the
//! constant force k1 (0 − x0) = −71.5 N × S at x = 0 ([`SpencerParams::static_preload`]),
//! which is why Spencer's loops are asymmetric (|F_min| > F_max by 143 N at S = 1). The
//! golden values of docs/damper-and-control.md §1.2 include it. In the vehicle the strokes are measured from
//! static equilibrium and the springs carry the load, so the damper node removes it by
//! default (`static_preload = "remove"`): F_vehicle = F − k1 (0 − x0) = c1 ẏ + k1 x, zero at
//! rest. `static_preload = "include"` keeps Spencer's force as published.

use crate::error::DamperError;
use serde::{Deserialize, Serialize};

/// Parameters of the modified Bouc-Wen model, SI units.
///
/// [`Default`] is Spencer et al. (1997), "parameters for the generalized model" table,
/// converted to SI (docs/damper-and-control.md §1.1): a laboratory damper of about ±1.5 kN at
/// 2.25 V.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SpencerParams {
    /// Viscous coefficient at large velocity, field-independent part c0a [N s/m] (21.0 N s/cm).
    pub c0a: f64,
    /// Field-dependent part of c0, c0b [N s/(m V)] (3.50 N s/(cm V)).
    pub c0b: f64,
    /// Stiffness at large velocity k0 [N/m] (46.9 N/cm).
    pub k0: f64,
    /// Low-velocity viscous coefficient c1a [N s/m] (283 N s/cm).
    pub c1a: f64,
    /// Field-dependent part of c1, c1b [N s/(m V)] (2.95 N s/(cm V)).
    pub c1b: f64,
    /// Accumulator stiffness k1 [N/m] (5.00 N/cm).
    pub k1: f64,
    /// Initial displacement of the accumulator spring x0 [m] (14.3 cm).
    pub x0: f64,
    /// Bouc-Wen force coefficient, field-independent part αa [N/m] (140 N/cm).
    pub alpha_a: f64,
    /// Field-dependent part of α, αb [N/(m V)] (695 N/(cm V)).
    pub alpha_b: f64,
    /// Hysteresis shape γ [m^-n] (363 cm^-2).
    pub gamma: f64,
    /// Hysteresis shape β [m^-n] (363 cm^-2).
    pub beta: f64,
    /// Hysteresis gain A [-] (301).
    #[serde(rename = "A", alias = "a")]
    pub a: f64,
    /// Hysteresis exponent n [-] (2).
    pub n: f64,
    /// First-order lag of the current driver and fluid η [1/s] (190 s^-1).
    pub eta: f64,
}

impl Default for SpencerParams {
    fn default() -> Self {
        Self {
            c0a: 2100.0,
            c0b: 350.0,
            k0: 4690.0,
            c1a: 28300.0,
            c1b: 295.0,
            k1: 500.0,
            x0: 0.143,
            alpha_a: 14000.0,
            alpha_b: 69500.0,
            gamma: 3.63e6,
            beta: 3.63e6,
            a: 301.0,
            n: 2.0,
            eta: 190.0,
        }
    }
}

/// Voltage-dependent coefficients at one filtered voltage u, plus 1/(c0 + c1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coefficients {
    /// α(u) [N/m].
    pub alpha: f64,
    /// c0(u) [N s/m].
    pub c0: f64,
    /// c1(u) [N s/m].
    pub c1: f64,
    /// 1/(c0 + c1) [m/(N s)].
    pub inv: f64,
}

/// The model's state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SpencerState {
    /// Internal displacement y [m].
    pub y: f64,
    /// Evolutionary (hysteretic) variable z [m].
    pub z: f64,
    /// Filtered voltage u [V].
    pub u: f64,
}

impl SpencerParams {
    /// The parameters of a damper S times stronger (exact scaling, docs/damper-and-control.md §1.3).
    pub fn scaled(&self, s: f64) -> Self {
        Self {
            c0a: self.c0a * s,
            c0b: self.c0b * s,
            k0: self.k0 * s,
            c1a: self.c1a * s,
            c1b: self.c1b * s,
            k1: self.k1 * s,
            alpha_a: self.alpha_a * s,
            alpha_b: self.alpha_b * s,
            ..*self
        }
    }

    /// Checks the values: all finite; c0a, c1a, A, η > 0; the field parts, k0, k1, αa
    /// and γ non-negative; β + γ > 0 (so z saturates); n ≥ 1.
    pub fn validate(&self) -> Result<(), DamperError> {
        let all = [
            self.c0a,
            self.c0b,
            self.k0,
            self.c1a,
            self.c1b,
            self.k1,
            self.x0,
            self.alpha_a,
            self.alpha_b,
            self.gamma,
            self.beta,
            self.a,
            self.n,
            self.eta,
        ];
        let bad = |what: &str| {
            Err(DamperError::Config(format!(
                "Spencer parameters: {what} (got {self:?})"
            )))
        };
        if all.iter().any(|v| !v.is_finite()) {
            return bad("every value must be finite");
        }
        if !(self.c0a > 0.0 && self.c1a > 0.0 && self.a > 0.0 && self.eta > 0.0) {
            return bad("c0a, c1a, A and eta must be positive");
        }
        if [
            self.c0b,
            self.c1b,
            self.k0,
            self.k1,
            self.alpha_a,
            self.alpha_b,
            self.gamma,
        ]
        .iter()
        .any(|&v| v < 0.0)
        {
            return bad("c0b, c1b, k0, k1, alpha_a, alpha_b and gamma must not be negative");
        }
        if self.beta + self.gamma <= 0.0 {
            return bad("beta + gamma must be positive");
        }
        if self.n < 1.0 {
            return bad("n must be at least 1");
        }
        Ok(())
    }

    /// Saturation of z, |z|max = (A/(γ + β))^(1/n) [m] (6.44 mm for the default table).
    pub fn z_max(&self) -> f64 {
        (self.a / (self.gamma + self.beta)).powf(1.0 / self.n)
    }

    /// Accumulator force at x = 0, k1 (0 − x0) [N] (−71.5 N for the default table).
    pub fn static_preload(&self) -> f64 {
        -self.k1 * self.x0
    }

    /// Coefficients at filtered voltage `u` [V].
    #[inline]
    pub fn coefficients(&self, u: f64) -> Coefficients {
        let c0 = self.c0a + self.c0b * u;
        let c1 = self.c1a + self.c1b * u;
        Coefficients {
            alpha: self.alpha_a + self.alpha_b * u,
            c0,
            c1,
            inv: 1.0 / (c0 + c1),
        }
    }

    /// ẏ [m/s] at displacement `x` [m] and velocity `xd` [m/s].
    #[inline]
    pub fn y_rate(&self, co: &Coefficients, s: &SpencerState, x: f64, xd: f64) -> f64 {
        (co.alpha * s.z + co.c0 * xd + self.k0 * (x - s.y)) * co.inv
    }

    /// Time derivatives (ẏ [m/s], ż [m/s], u̇ [V/s]) at displacement `x` [m], velocity
    /// `xd` [m/s] and command voltage `v` [V].
    #[inline]
    pub fn rates(&self, s: &SpencerState, x: f64, xd: f64, v: f64) -> SpencerState {
        let co = self.coefficients(s.u);
        let yd = self.y_rate(&co, s, x, xd);
        let r = xd - yd;
        let (zn1, zn) = if self.n == 2.0 {
            (s.z * s.z.abs(), s.z * s.z)
        } else if self.n == 1.0 {
            (s.z, s.z.abs())
        } else {
            let p = s.z.abs().powf(self.n - 1.0);
            (s.z * p, s.z.abs() * p)
        };
        SpencerState {
            y: yd,
            z: -self.gamma * r.abs() * zn1 - self.beta * r * zn + self.a * r,
            u: -self.eta * (s.u - v),
        }
    }

    /// Spencer's force F = c1 ẏ + k1 (x − x0) [N] (static preload included) at
    /// displacement `x` [m] and velocity `xd` [m/s].
    #[inline]
    pub fn force(&self, s: &SpencerState, x: f64, xd: f64) -> f64 {
        let co = self.coefficients(s.u);
        co.c1 * self.y_rate(&co, s, x, xd) + self.k1 * (x - self.x0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derived_values_match_spec() {
        let p = SpencerParams::default();
        p.validate().unwrap();
        assert!((p.z_max() - 6.44e-3).abs() < 5e-6);
        assert!(((p.alpha_a + p.alpha_b * 2.25) * p.z_max() - 1100.0).abs() < 10.0);
        assert!((p.static_preload() + 71.5).abs() < 1e-9);
    }

    #[test]
    fn scaling_is_exact() {
        let p = SpencerParams::default();
        let q = p.scaled(6.0);
        let s = SpencerState {
            y: 1e-3,
            z: 3e-3,
            u: 1.2,
        };
        let (a, b) = (p.rates(&s, 4e-3, 0.2, 2.0), q.rates(&s, 4e-3, 0.2, 2.0));
        assert!((a.y - b.y).abs() < 1e-15 && (a.z - b.z).abs() < 1e-12 && a.u == b.u);
        assert!((q.force(&s, 4e-3, 0.2) / p.force(&s, 4e-3, 0.2) - 6.0).abs() < 1e-12);
        assert_eq!(q.z_max(), p.z_max());
    }

    #[test]
    fn rejects_bad_values() {
        let ok = SpencerParams::default();
        for bad in [
            SpencerParams { c0a: 0.0, ..ok },
            SpencerParams {
                eta: f64::NAN,
                ..ok
            },
            SpencerParams { gamma: -1.0, ..ok },
            SpencerParams {
                beta: 0.0,
                gamma: 0.0,
                ..ok
            },
            SpencerParams { n: 0.5, ..ok },
        ] {
            assert!(bad.validate().is_err(), "{bad:?}");
        }
        let p: SpencerParams = serde_json::from_str(r#"{"A": 150.0, "eta": 100.0}"#).unwrap();
        assert_eq!((p.a, p.eta, p.c0a), (150.0, 100.0, 2100.0));
        assert!(serde_json::from_str::<SpencerParams>(r#"{"alpha": 1.0}"#).is_err());
    }
}
